"""Exact dynamic stiffness of one uniform Euler–Bernoulli segment, without overflow.

A uniform segment of length h obeys EI w'''' + ρA s² w = 0. In the coordinate ξ = x/h
this is w'''' = q w with the frequency parameter

    q = −s² ρA h⁴ / EI        (q = (βh)⁴ > 0 on the undamped imaginary axis s = jω).

The end forces ``f = [V₀, M₀, V_h, M_h]`` and end displacements ``d = [w₀, θ₀, w_h, θ_h]``
are related by the dynamic stiffness ``f = D d``, with the same sign convention as the
finite elements (``D = K + s²M + O(s⁴)``). In nondimensional form

    D = (EI / h³) · S · D̂(q) · S,     S = diag(1, h, 1, h),

and D̂ depends on q alone: it is a meromorphic function of s (no branch cut), real and
symmetric on the undamped imaginary axis.

No library provides this matrix, so it is written here, in two forms that are each
well-conditioned where they are used:

* ``|q|^¼ ≤ SERIES_LIMIT``: the Krylov–Duncan basis S, T/z, U/z², V/z³ (z = q^¼). Their
  values and derivatives at ξ = 1 are the entire functions gⱼ(q) = Σₖ qᵏ/(4k + j)!, summed as
  power series: no cancellation at low frequency (the closed-form cos/cosh expressions lose
  ~4·log₁₀(1/βh) digits there) and no branch to choose.
* above it: the wave basis e^(−z₁ξ), e^(−z₁(1−ξ)), e^(−z₂ξ), e^(−z₂(1−ξ)) with
  Re z₁, Re z₂ ≥ 0, so every entry is bounded by 1 in magnitude and the matrices stay
  well-conditioned up to any frequency (the naive cosh/sinh transfer matrix overflows and
  becomes singular in floating point once βh exceeds ~40).

In both forms ``D̂ = F W⁻¹`` with W the end values of the basis and F its end forces
(closed-form 2×2 block inverses for the series form, a closed-form symmetric/antisymmetric
split for the wave form: no batched solves, so 10⁵ frequencies take a fraction of a second).
"""

from __future__ import annotations

import math

import numpy as np

SERIES_LIMIT = 1.5
"""Switch from the power-series to the decaying-exponential basis at ``|q|^¼`` = this."""

SERIES_TERMS = 10
"""Terms of each gⱼ series; at ``|q| = 1.5⁴`` the first omitted term is below 1e-40."""

# 1 / (4k + j)! for k = 0..SERIES_TERMS−1, j = 0..3
_INV_FACTORIAL = np.array(
    [[1.0 / math.factorial(4 * k + j) for j in range(4)] for k in range(SERIES_TERMS)]
)


def _series_functions(q: np.ndarray) -> tuple[np.ndarray, ...]:
    """gⱼ(q) = Σₖ qᵏ/(4k + j)! for j = 0..3 (Horner, highest power first)."""
    out = []
    for j in range(4):
        g = np.full(q.shape, _INV_FACTORIAL[-1, j], dtype=complex)
        for k in range(SERIES_TERMS - 2, -1, -1):
            g *= q
            g += _INV_FACTORIAL[k, j]
        out.append(g)
    return tuple(out)


def _matmul2(a, b):
    """Product of 2×2 matrices given as nested tuples of arrays."""
    return tuple(tuple(a[i][0] * b[0][j] + a[i][1] * b[1][j] for j in range(2)) for i in range(2))


def _series_stiffness(q: np.ndarray) -> np.ndarray:
    # Krylov–Duncan basis: at ξ = 0 the value, slope, curvature and shear rows are the unit
    # vectors, so W = [[I, 0], [A, B]] and W⁻¹ = [[I, 0], [−B⁻¹A, B⁻¹]] in closed form;
    # det B = g₂² − g₁g₃ → 1/12 at q = 0 (no cancellation).
    g0, g1, g2, g3 = _series_functions(q)
    a = ((g0, g1), (q * g3, g0))  # value and slope at ξ = 1 of the first two basis functions
    det = g2 * g2 - g1 * g3
    b_inv = ((g2 / det, -g3 / det), (-g1 / det, g2 / det))
    b_inv_a = _matmul2(b_inv, a)
    # End forces at ξ = 1: −shear and +curvature rows, split into the same column blocks.
    f10 = ((-q * g1, -q * g2), (q * g2, q * g3))
    f11 = ((-q * g3, -g0), (g0, g1))
    top_left = ((-b_inv_a[1][0], -b_inv_a[1][1]), (b_inv_a[0][0], b_inv_a[0][1]))
    top_right = ((b_inv[1][0], b_inv[1][1]), (-b_inv[0][0], -b_inv[0][1]))
    f11_b_inv_a = _matmul2(f11, b_inv_a)
    bottom_left = tuple(tuple(f10[i][j] - f11_b_inv_a[i][j] for j in range(2)) for i in range(2))
    bottom_right = _matmul2(f11, b_inv)
    rows = [top_left[i] + top_right[i] for i in range(2)]
    rows += [bottom_left[i] + bottom_right[i] for i in range(2)]
    return _fill(rows, q.shape)


def wave_numbers(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two nondimensional wave numbers z₁, z₂ (z⁴ = q) with non-negative real parts.

    z₁ is the principal fourth root (|arg z₁| ≤ π/4, the evanescent/decaying wave) and
    z₂ = ∓j z₁ the one of the remaining roots whose real part is ``|Im z₁|`` ≥ 0 (the
    propagating wave; purely imaginary on the undamped axis).
    """
    z1 = np.sqrt(np.sqrt(np.asarray(q, dtype=complex)))  # principal: |arg| ≤ π/4
    z2 = np.where(z1.imag >= 0.0, -1j * z1, 1j * z1)
    return z1, z2


def _half_problem(z1, z2, even1, odd1, even2, odd2):
    """Closed-form 2×2 end-0 stiffness F W⁻¹ of a half problem (symmetric or antisymmetric).

    W = [[even₁, even₂], [−z₁ odd₁, −z₂ odd₂]] (value and slope at ξ = 0) and
    F = [[−z₁³ odd₁, −z₂³ odd₂], [−z₁² even₁, −z₂² even₂]] (V₀ and M₀).
    """
    det = z1 * odd1 * even2 - z2 * odd2 * even1
    diff = z1 * z1 - z2 * z2
    d11 = z1 * z2 * odd1 * odd2 * diff / det
    d12 = (z1**3 * odd1 * even2 - z2**3 * odd2 * even1) / det
    d21 = z1 * z2 * (z1 * even1 * odd2 - z2 * even2 * odd1) / det
    d22 = even1 * even2 * diff / det
    return d11, 0.5 * (d12 + d21), d22


def _wave_stiffness(q: np.ndarray) -> np.ndarray:
    # The segment is mirror-symmetric, so D̂ splits into a symmetric and an antisymmetric
    # 2×2 problem, each in closed form: the basis pairs e^(−zξ) ± e^(−z(1−ξ)) have end
    # values 1 ± e^(−z), bounded by 2, so nothing overflows. (d12 and d21 are equal in
    # exact arithmetic; their mean keeps D̂ exactly symmetric.)
    z1, z2 = wave_numbers(q)
    e1, e2 = np.exp(-z1), np.exp(-z2)
    sym = _half_problem(z1, z2, 1 + e1, 1 - e1, 1 + e2, 1 - e2)
    anti = _half_problem(z1, z2, 1 - e1, 1 + e1, 1 - e2, 1 + e2)
    # End-0 block A = (Dₛ + Dₐ)/2, coupling B = (Dₛ − Dₐ)/2 · R, far-end block R A R, with
    # R = diag(1, −1) the mirror of [w, θ].
    a11, a12, a22 = ((s + a) * 0.5 for s, a in zip(sym, anti, strict=True))
    b11, b12, b22 = ((s - a) * 0.5 for s, a in zip(sym, anti, strict=True))
    rows = (
        (a11, a12, b11, -b12),
        (a12, a22, b12, -b22),
        (b11, b12, a11, -a12),
        (-b12, -b22, -a12, a22),
    )
    return _fill(rows, q.shape)


def _fill(rows, shape) -> np.ndarray:
    out = np.empty((*shape, 4, 4), dtype=complex)
    for i, row in enumerate(rows):
        for j, value in enumerate(row):
            out[..., i, j] = value
    return out


def unit_segment_stiffness(q: np.ndarray) -> np.ndarray:
    """Nondimensional dynamic stiffness D̂(q) of a unit segment, shape ``q.shape + (4, 4)``.

    Parameters
    ----------
    q
        Frequency parameter −s²ρAh⁴/EI (dimensionless, complex), any shape; finite.

    Returns
    -------
    numpy.ndarray
        Complex symmetric D̂ with ``D̂(0)`` the static Hermite stiffness
        ``[[12, 6, −12, 6], [6, 4, −6, 2], …]``; infinite entries at the clamped–clamped
        natural frequencies of the segment.
    """
    q = np.asarray(q, dtype=complex)
    if not np.all(np.isfinite(q)):
        raise ValueError("q must be finite")
    out = np.empty((*q.shape, 4, 4), dtype=complex)
    small = np.abs(q) <= SERIES_LIMIT**4
    if np.any(small):
        out[small] = _series_stiffness(q[small])
    if not np.all(small):
        out[~small] = _wave_stiffness(q[~small])
    return out


def clamped_count(z: np.ndarray) -> np.ndarray:
    """Number of clamped–clamped natural frequencies of a unit segment below βh = ``z`` (real ≥ 0).

    The Wittrick–Williams J₀ term: with i = ⌊z/π⌋ and σ = sign(1 − cos z cosh z),
    J₀ = i − (1 − (−1)ⁱ σ)/2. The sign is taken from the bounded form
    2e^(−z) − cos z (1 + e^(−2z)) = 2e^(−z)(1 − cos z cosh z), which does not overflow.

    Below π (i = 0) J₀ is 0 without the sign: 1 − cos z cosh z = z⁴/6 + … is positive up
    to the first root 4.730, but the bounded form computes it as a difference of two
    numbers near 2, and below z ≈ 2e-4 (z⁴/3 under their rounding, 4e-16) its sign is noise:
    J₀ came out −1 there, and a structure's count at a low frequency went negative.
    """
    z = np.asarray(z, dtype=float)
    i = np.floor(z / np.pi)
    sign = np.sign(2.0 * np.exp(-z) - np.cos(z) * (1.0 + np.exp(-2.0 * z)))
    parity = 1.0 - 2.0 * np.mod(i, 2.0)
    count = (i - (1.0 - parity * sign) / 2.0).astype(np.int64)
    return np.where(i == 0.0, 0, count)
