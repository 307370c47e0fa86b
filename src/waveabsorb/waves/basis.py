"""Spatial state space of a uniform Euler–Bernoulli segment and its travelling-wave basis.

In the Laplace domain the cross-section state ``Y = [ẇ, θ̇, (a/EI)M, (a/EI)Q]`` of a uniform
beam obeys ``dY/dx = A(p) Y`` (thesis eq. 2.17) with ``p = s/a`` and ``a² = EI/(ρA)``
(eq. 2.8, whose printed ``6A`` is ``ρA``). The eigenvalues are ``μ = c·λ`` with
``c = √(p/2)`` and ``λ ∈ {1+i, 1−i, −1+i, −1−i}``; the eigenvector of ``μ`` is
``[1, μ, μ²/p, μ³/p]``. The real-Jordan basis ``P`` (eq. 2.25, printed ``p^(2/3)`` is
``p^(3/2)``) splits ``Y = P V`` into incoming ``(a1, a2)`` and outgoing ``(b1, b2)`` amplitudes.

Branch: ``√`` is NumPy's principal square root, so ``Re c > 0`` whenever ``Re s > 0`` and
``|arg c| ≤ π/4`` on the closed right half-plane. There the two "incoming" waves
(``λ = 1 ± i``) decay towards ``−x`` and the two "outgoing" ones towards ``+x``: for a junction at
``x = 0`` of a beam on ``x > 0`` the incoming waves arrive at the junction. In the open left
half-plane the same formulas are the analytic continuation (``S``, ``B``, ``T``, ``G`` stay
analytic), but one incoming/outgoing pair no longer decays in its nominal direction. The
negative real axis is the branch cut of ``√s`` and ``s = 0`` makes ``P`` singular; both are
rejected.

Every function is vectorized over a 1-D array of ``s`` (rad/s, complex); matrices come out with
``s`` on the first axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam


#: The four λ of eq. (2.22), ordered as the wave amplitudes (a1, a2 | b1, b2) use them.
LAMBDAS = np.array([1 + 1j, 1 - 1j, -1 + 1j, -1 - 1j])

_SQRT2 = math.sqrt(2.0)
# Largest real exponent np.exp takes without overflow (about 709.78).
_EXP_LIMIT = math.log(np.finfo(float).max)


@dataclass(frozen=True)
class WaveMedium:
    """The two properties of a uniform beam that its waves depend on.

    Attributes
    ----------
    flexural_rigidity_n_m2
        EI (N·m²), positive and finite.
    linear_density_kg_m
        ρA (kg/m), positive and finite.
    """

    flexural_rigidity_n_m2: float
    linear_density_kg_m: float

    def __post_init__(self) -> None:
        for name in ("flexural_rigidity_n_m2", "linear_density_kg_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number (got {value!r})")

    @classmethod
    def from_beam(cls, beam: Beam) -> WaveMedium:
        """EI and ρA of a :class:`~waveabsorb.beam.description.Beam`."""
        return cls(beam.flexural_rigidity_n_m2, beam.linear_density_kg_m)

    @property
    def a_m2_per_s(self) -> float:
        """a = √(EI/ρA) (m²/s), so that ω = a k² for a wave of wavenumber k."""
        return math.sqrt(self.flexural_rigidity_n_m2 / self.linear_density_kg_m)

    @property
    def moment_scale(self) -> float:
        """EI/a (N·s): the factor from the normalized ``(a/EI)M`` back to M (N·m per m/s)."""
        return self.flexural_rigidity_n_m2 / self.a_m2_per_s


def check_s(s: complex | np.ndarray, name: str = "s") -> np.ndarray:
    """``s`` as a 1-D complex array, rejecting values where the wave basis is undefined.

    Raises
    ------
    ValueError
        Empty or non-finite input, ``s = 0``, or ``s`` on the negative real axis (the branch
        cut of the principal ``√s``).
    """
    values = np.asarray(s, dtype=complex)
    if values.ndim > 1:
        raise ValueError(f"{name} must be a scalar or a 1-D array (got shape {values.shape})")
    values = np.atleast_1d(values)
    if values.size == 0:
        raise ValueError(f"{name} is empty: give at least one Laplace variable")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} must be finite (got {values[~np.isfinite(values)][0]})")
    on_cut = (values.imag == 0.0) & (values.real <= 0.0)
    if np.any(on_cut):
        bad = values[on_cut][0]
        what = "s = 0 makes the wave basis singular" if bad == 0 else "s is on the branch cut"
        raise ValueError(
            f"{name} = {bad} is not allowed: {what} (the principal √s is used; "
            "s must not be zero or negative real)"
        )
    return values


def wavenumber_p(s: complex | np.ndarray, medium: WaveMedium) -> tuple[np.ndarray, np.ndarray]:
    """``p = s/a`` (1/m²) and ``c = √(p/2)`` (1/m, principal branch), shape ``(n,)`` each."""
    p = check_s(s) / medium.a_m2_per_s
    return p, np.sqrt(p / 2.0)


def state_matrix(s: complex | np.ndarray, medium: WaveMedium) -> np.ndarray:
    """``A(p)`` of ``dY/dx = A Y`` (eq. 2.17), shape ``(n, 4, 4)``."""
    p, _ = wavenumber_p(s, medium)
    a = np.zeros((p.size, 4, 4), dtype=complex)
    a[:, 0, 1] = 1.0
    a[:, 1, 2] = p
    a[:, 2, 3] = 1.0
    a[:, 3, 0] = -p
    return a


def eigen_decomposition(
    s: complex | np.ndarray, medium: WaveMedium
) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues ``μ = c·λ`` (1/m, ``(n, 4)``) and eigenvectors ``U`` (``(n, 4, 4)``, columns).

    Column ``k`` of ``U`` is ``[1, μ_k, μ_k²/p, μ_k³/p]`` (so its ẇ component is 1), in the order
    of :data:`LAMBDAS`: ``A U = U diag(μ)``.
    """
    p, c = wavenumber_p(s, medium)
    mu = c[:, None] * LAMBDAS[None, :]
    u = np.stack([np.ones_like(mu), mu, mu**2 / p[:, None], mu**3 / p[:, None]], axis=1)
    return mu, u


def wave_basis(s: complex | np.ndarray, medium: WaveMedium) -> np.ndarray:
    """The real-Jordan wave basis ``P`` of eq. (2.25), ``Y = P [a1, a2, b1, b2]``, ``(n, 4, 4)``.

    ``P = (p/√2)·U·K`` with K of eq. (2.23): the columns are the "real" and "imaginary" parts
    of the eigenvectors for ``λ = 1+i`` (incoming) and ``λ = −1+i`` (outgoing), scaled by
    ``p/√2`` as printed in the thesis::

        P = (p/√2) [[ 1, 0,  1,  0],
                    [ c, c, -c,  c],
                    [ 0, 1,  0, -1],
                    [-c, c,  c,  c]]

    with ``c = √(p/2)``, i.e. ``(p/√2)c = p^(3/2)/2`` (the printed ``p^(2/3)``).
    """
    p, c = wavenumber_p(s, medium)
    one, zero = np.ones_like(c), np.zeros_like(c)
    rows = [
        [one, zero, one, zero],
        [c, c, -c, c],
        [zero, one, zero, -one],
        [-c, c, c, c],
    ]
    basis = np.stack([np.stack(row, axis=-1) for row in rows], axis=1)
    return (p / _SQRT2)[:, None, None] * basis


def wave_generator(s: complex | np.ndarray, medium: WaveMedium) -> np.ndarray:
    """``Ā = P⁻¹ A P`` of ``dV/dx = Ā V`` (eq. 2.28 corrected), shape ``(n, 4, 4)``.

    ``Ā = c·blockdiag([[1, 1], [−1, 1]], [[−1, 1], [−1, −1]])``: the printed (2.28) has the
    sign of the (2,1) entry lost; (2.34)–(2.35) are consistent with this form.
    """
    _, c = wavenumber_p(s, medium)
    pattern = np.array([[1, 1, 0, 0], [-1, 1, 0, 0], [0, 0, -1, 1], [0, 0, -1, -1]], dtype=complex)
    return c[:, None, None] * pattern[None]


def _rotation_blocks(c: np.ndarray, length: float, sign: float) -> tuple[np.ndarray, ...]:
    """``e^{sign·cL}cos(cL)`` and ``e^{sign·cL}sin(cL)`` from single exponentials.

    Written as sums of ``e^{c(sign ± i)L}`` so that no growing factor multiplies a decaying
    one (the product form overflows long before the result does).
    """
    plus = np.exp(c * (sign + 1j) * length)
    minus = np.exp(c * (sign - 1j) * length)
    return (plus + minus) / 2.0, (plus - minus) / 2j


def _check_length(length: float) -> float:
    value = float(length)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"length_m must be a finite non-negative number (got {length!r})")
    return value


def propagation_matrix(s: complex | np.ndarray, length_m: float, medium: WaveMedium) -> np.ndarray:
    """Transfer form ``V(x) = e^{Ā x} V(0)`` over ``x = length_m`` (eq. 2.35), ``(n, 4, 4)``.

    The incoming block grows like ``e^{cx}``; for long segments or large ``|s|`` use
    :func:`segment_scattering`, which never overflows.

    Raises
    ------
    ValueError
        If an entry would overflow a float (``Re c(1 ± i)·x`` beyond ~709).
    """
    length = _check_length(length_m)
    _, c = wavenumber_p(s, medium)
    exponent = np.max(np.abs(np.real(c[:, None] * LAMBDAS[None, :]))) * length
    if exponent > _EXP_LIMIT - 1.0:
        raise ValueError(
            f"propagation over length_m = {length} at |s| up to {np.max(np.abs(s))} overflows "
            f"(growth e^{exponent:.0f}); use segment_scattering, the decaying form"
        )
    grow_cos, grow_sin = _rotation_blocks(c, length, 1.0)
    decay_cos, decay_sin = _rotation_blocks(c, length, -1.0)
    out = np.zeros((c.size, 4, 4), dtype=complex)
    out[:, 0, 0] = out[:, 1, 1] = grow_cos
    out[:, 0, 1], out[:, 1, 0] = grow_sin, -grow_sin
    out[:, 2, 2] = out[:, 3, 3] = decay_cos
    out[:, 2, 3], out[:, 3, 2] = decay_sin, -decay_sin
    return out


def segment_scattering(s: complex | np.ndarray, length_m: float, medium: WaveMedium) -> np.ndarray:
    """Scattering form of a uniform segment ``[0, L]``: ``[a(0), b(L)] = Φ [a(L), b(0)]``.

    Each amplitude is carried in the direction in which it decays: the incoming pair from
    ``x = L`` back to ``x = 0`` (``Φ_a = e^{−Ā₁L}``) and the outgoing pair from 0 to L
    (``Φ_b = e^{Ā₂L}``), both ``e^{−cL}``-rotations. For ``Re s ≥ 0`` every entry has modulus
    ≤ 1, whatever ``|s|`` and ``L``. Shape ``(n, 4, 4)``; the off-diagonal blocks are zero.
    """
    length = _check_length(length_m)
    _, c = wavenumber_p(s, medium)
    cos, sin = _rotation_blocks(c, length, -1.0)
    out = np.zeros((c.size, 4, 4), dtype=complex)
    out[:, 0, 0] = out[:, 1, 1] = cos
    out[:, 0, 1], out[:, 1, 0] = -sin, sin
    out[:, 2, 2] = out[:, 3, 3] = cos
    out[:, 2, 3], out[:, 3, 2] = sin, -sin
    return out
