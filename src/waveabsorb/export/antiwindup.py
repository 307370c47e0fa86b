"""Anti-windup for the exported cascade that provably comes off the limit.

The scheme is **tracking (observer-form) anti-windup** (Åström & Rundqwist 1989; the
general form of Kothare et al. 1994): with the cascade written as x⁺ = A x + B e,
u = C x + D e, the saturated controller runs

    x⁺ = A x + B e + K (sat(u) − u),        output sat(u),

so while the output is clipped the states are steered towards the ones that would have
produced the clipped output, and while it is not, the controller is exactly the linear one.
Freezing the states instead (conditional integration, the earlier export) latches: the
frozen states keep the output beyond the limit for ever under zero input.

Why it recovers, for any order: let x̄ be the unsaturated controller's state on the same
input and δ = x − x̄. While the unsaturated output ū stays within ±L, the dead zone
φ(u) = u − sat(u) satisfies φ(ū + Cδ) = α Cδ with α ∈ [0, 1], so

    δ⁺ = (A − α K C) δ.

K is chosen from a Lyapunov metric P of A (AᵀPA ≺ P): K = A P⁻¹Cᵀ / (C P⁻¹Cᵀ) makes
A − KC = A·Π with Π the P-orthogonal projection off C, so ‖A − αKC‖_P ≤ ‖A‖_P = ρ < 1 for
every α, and

    ‖δ_k‖_P ≤ ρᵏ ‖δ₀‖_P,   |u_k − ū_k| ≤ ‖C‖_P* ρᵏ ‖δ₀‖_P   (‖C‖_P* = √(C P⁻¹ Cᵀ)).

P solves (A/γ)ᵀP(A/γ) − P = −I with γ just above the spectral radius r of A (the slowest
controller pole), which gives ρ < γ: the recovery is as fast as the controller's own
slowest pole allows, and no faster scheme can converge to the unsaturated controller's
output (its memory decays at that pole). The bound is checked on the stored coefficients.

Written by hand: python-control and SciPy have no anti-windup design; the Lyapunov
equation is SciPy's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GAMMA_EXPONENT = 0.9
"""γ = r^0.9: between the spectral radius r and 1, close to r (ρ < γ), with P still well
conditioned (the condition number of P grows as γ approaches r)."""


def cascade_state_space(sos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(A, B, C, D) of a cascade of transposed direct form II sections.

    The state vector is the sections' states in storage order,
    ``[s[0][0], s[0][1], s[1][0], …]``: x⁺ = A x + B e, u = C x + D e.

    Parameters
    ----------
    sos
        ``(n, 6)`` sections ``[b0, b1, b2, 1, a1, a2]``.

    Returns
    -------
    tuple
        ``A (2n, 2n)``, ``B (2n,)``, ``C (2n,)``, ``D`` (float).
    """
    sos = np.asarray(sos, dtype=float)
    size = 2 * sos.shape[0]
    a, b = np.zeros((size, size)), np.zeros(size)
    c, d = np.zeros(size), 1.0  # the section's input as c·x + d·e
    for k, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        cy, dy = b0 * c, b0 * d
        cy[2 * k] += 1.0  # y = b0·x_in + s0
        a[2 * k] = b1 * c - a1 * cy
        a[2 * k, 2 * k + 1] += 1.0  # s0⁺ = b1·x_in − a1·y + s1
        b[2 * k] = b1 * d - a1 * dy
        a[2 * k + 1] = b2 * c - a2 * cy  # s1⁺ = b2·x_in − a2·y
        b[2 * k + 1] = b2 * d - a2 * dy
        c, d = cy, dy
    return a, b, c, float(d)


@dataclass(frozen=True)
class Tracking:
    """The anti-windup gains and their recovery guarantee.

    Attributes
    ----------
    gains
        K per state, ``(2n,)`` in storage order (state units per output unit).
    contraction
        ρ = max(‖A‖_P, ‖A − KC‖_P) of the coefficients checked (< 1).
    spectral_radius
        r: the largest |z| of the controller's poles.
    metric
        P, ``(2n, 2n)``: the Lyapunov metric in which the state error contracts.
    output_gain
        ‖C‖_P* = √(C P⁻¹ Cᵀ): |u − ū| ≤ output_gain · ‖δ‖_P.
    """

    gains: np.ndarray
    contraction: float
    spectral_radius: float
    metric: np.ndarray
    output_gain: float

    def p_norm(self, delta: np.ndarray) -> float:
        """‖δ‖_P = √(δᵀ P δ) of a state difference ``(2n,)``."""
        delta = np.asarray(delta, dtype=float)
        return float(math.sqrt(max(0.0, float(delta @ self.metric @ delta))))

    def output_error_bound(self, delta0: np.ndarray, samples: np.ndarray) -> np.ndarray:
        """|u_k − ū_k| ≤ ‖C‖_P* ρᵏ ‖δ₀‖_P after ``samples`` k (while ū stays inside ±L)."""
        k = np.asarray(samples, dtype=float)
        return self.output_gain * self.contraction**k * self.p_norm(delta0)

    def samples_to_leave(self, delta0: np.ndarray, margin: float) -> int:
        """Samples after which |u − ū| < ``margin`` is guaranteed (the output is off the
        limit once ū stays ``margin`` inside it), from the state difference ``delta0``."""
        start = self.output_gain * self.p_norm(delta0)
        if start < margin:
            return 0
        return math.ceil(math.log(start / margin) / -math.log(self.contraction))

    def samples_per_decade(self) -> float:
        """Samples for the guaranteed output error to fall tenfold: ln 10 / ln(1/ρ)."""
        return math.log(10.0) / -math.log(self.contraction)


def _operator_norm(matrix: np.ndarray, factor: np.ndarray) -> float:
    """‖M‖_P with P = LLᵀ: the spectral norm of Lᵀ M L⁻ᵀ."""
    inner = factor.T @ matrix @ np.linalg.inv(factor.T)
    return float(np.linalg.norm(inner, 2))


def tracking_gains(sos: np.ndarray, stored_gains: np.ndarray | None = None) -> Tracking:
    """K, P and ρ of the tracking anti-windup of the cascade ``sos``.

    Parameters
    ----------
    sos
        ``(n, 6)`` sections as stored (the effective coefficients).
    stored_gains
        K as the target stores it (rounded to its precision): ρ is then checked with it.
        ``None`` checks the exact K.

    Returns
    -------
    Tracking

    Raises
    ------
    ValueError
        A controller pole on or outside the unit circle (no metric exists), or stored
        gains that lose the contraction.
    """
    from scipy.linalg import solve_discrete_lyapunov

    a, _, c, _ = cascade_state_space(sos)
    radius = float(np.max(np.abs(np.linalg.eigvals(a)))) if a.size else 0.0
    if not radius < 1.0:
        raise ValueError(
            f"the controller has a pole at |z| = {radius:.9g} (on or outside the unit circle): "
            "no anti-windup can bring its output back (export it without --saturation-v)"
        )
    gamma = max(radius, 1e-3) ** GAMMA_EXPONENT
    metric = solve_discrete_lyapunov((a / gamma).T, np.eye(a.shape[0]))
    metric = 0.5 * (metric + metric.T)
    factor = np.linalg.cholesky(metric)
    inverse_c = np.linalg.solve(metric, c)
    weight = float(c @ inverse_c)
    gains = a @ inverse_c / weight if weight > 0.0 else np.zeros_like(c)
    checked = gains if stored_gains is None else np.asarray(stored_gains, dtype=float)
    rho = max(_operator_norm(a, factor), _operator_norm(a - np.outer(checked, c), factor))
    if not rho < 1.0:
        raise ValueError(
            f"the anti-windup gains as stored do not contract (ρ = {rho:.9g}): export in a "
            "wider precision"
        )
    return Tracking(gains, rho, radius, metric, math.sqrt(max(weight, 0.0)))
