"""Modal (pole-residue) fit of a measured frequency response by vector fitting.

The model is the modal sum of ``n`` complex-conjugate pole pairs plus two residual terms
for the modes outside the band (a constant: modes above; ``g/s²``: modes below, the mass
line)::

    H(s) ≈ Σₖ [rₖ/(s − pₖ) + r̄ₖ/(s − p̄ₖ)] + d + g/s²

never a ratio of polynomials in s. Vector fitting (Gustavsen & Semlyen, IEEE Trans. Power
Delivery 14(3), 1999) finds the poles: with poles aₖ fixed, σ(s)H(s) and σ(s) =
1 + Σ c̃ₖ/(s − aₖ) are both linear in their residues, so one weighted linear least-squares
problem gives c̃, and the zeros of σ — the eigenvalues of A − b c̃ᵀ, a real
block-diagonal matrix — are the relocated poles. A few iterations converge; the
residues then come from one more linear least-squares fit with the poles fixed (LSFD).
Frequencies are scaled by the band's top, so every basis function is of order one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import shown

ITERATIONS = 30
"""Pole relocations (converged poles move by < 1e-10 relative; the loop stops early then)."""
START_DAMPING = 0.01
"""Damping ratio of the starting poles (spread over the band); light, like the modes sought."""


@dataclass(frozen=True)
class PoleResidueFit:
    """A fitted modal model; frequencies in rad/s.

    Attributes
    ----------
    poles_rad_s
        pₖ with Im pₖ > 0, ``(n,)``, ascending in |pₖ|.
    residues
        rₖ, ``(n,)`` (the response's unit × rad/s).
    constant, mass_line
        d (the response's unit) and g (unit × rad²/s²) of the residual terms.
    """

    poles_rad_s: np.ndarray
    residues: np.ndarray
    constant: float
    mass_line: float

    def evaluate(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """H(jω), ``(nfreq,)``."""
        s = 1j * np.asarray(omega_rad_s, dtype=float)
        p, r = self.poles_rad_s, self.residues
        modal = r / (s[:, None] - p) + np.conj(r) / (s[:, None] - np.conj(p))
        return modal.sum(axis=1) + self.constant + self.mass_line / s**2


def _pair_basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Real-coefficient basis of each conjugate pair: 1/(s−a) + 1/(s−ā), j/(s−a) − j/(s−ā)."""
    first = 1.0 / (s[:, None] - poles)
    second = 1.0 / (s[:, None] - np.conj(poles))
    basis = np.empty((s.size, 2 * poles.size), dtype=complex)
    basis[:, 0::2] = first + second
    basis[:, 1::2] = 1j * first - 1j * second
    return basis


def _real_lstsq(columns: np.ndarray, target: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Real x minimizing ‖w·(columns x − target)‖ over real and imaginary parts; columns are
    scaled to unit norm first (their sizes differ by orders near a light pole)."""
    a = weights[:, None] * columns
    b = weights * target
    stacked = np.vstack([a.real, a.imag])
    norms = np.linalg.norm(stacked, axis=0)
    norms[norms == 0.0] = 1.0
    x, *_ = np.linalg.lstsq(stacked / norms, np.concatenate([b.real, b.imag]), rcond=None)
    return x / norms


def _residual_terms(s: np.ndarray) -> np.ndarray:
    return np.column_stack([np.ones_like(s), 1.0 / s**2])


def vector_fit(
    omega_rad_s: np.ndarray,
    response: np.ndarray,
    pairs: int,
    weights: np.ndarray | None = None,
) -> PoleResidueFit:
    """Fit ``pairs`` conjugate pole pairs and the residual terms to ``response`` at ``omega``.

    Parameters
    ----------
    omega_rad_s
        Positive frequencies (rad/s), ``(n,)``, with ``n ≥ 4·pairs + 2``.
    response
        Complex H(jω), ``(n,)``.
    pairs
        Number of modes (pole pairs) to fit.
    weights
        Non-negative weight per frequency (e.g. the coherence); ``None``: equal.

    Returns
    -------
    PoleResidueFit
    """
    omega = np.asarray(omega_rad_s, dtype=float)
    h = np.asarray(response, dtype=complex)
    if isinstance(pairs, bool) or not isinstance(pairs, int | np.integer) or pairs < 1:
        raise ValueError(f"modes must be a positive integer (got {shown(pairs)})")
    if omega.ndim != 1 or omega.shape != h.shape or not np.all(omega > 0.0):
        raise ValueError("omega_rad_s must be positive and match the response's shape")
    # LAPACK's least squares and eigensolvers print diagnostics on stdout for NaN or inf.
    if not (np.all(np.isfinite(omega)) and np.all(np.isfinite(h))):
        raise ValueError("response and omega_rad_s must be finite")
    if weights is not None and not np.all(np.isfinite(weights)):
        raise ValueError("weights must be finite")
    if omega.size < 4 * pairs + 2:
        raise ValueError(
            f"modes = {pairs} needs at least {4 * pairs + 2} frequencies in the band "
            f"(got {omega.size}): widen --band-hz or lengthen --segment-s"
        )
    w = np.ones_like(omega) if weights is None else np.sqrt(np.clip(weights, 0.0, None))
    scale = float(omega.max())
    s = 1j * omega / scale
    beta = np.linspace(omega.min(), omega.max(), pairs + 2)[1:-1] / scale
    poles = -START_DAMPING * beta + 1j * beta
    for _ in range(ITERATIONS):
        basis = _pair_basis(s, poles)
        columns = np.hstack([basis, _residual_terms(s), -h[:, None] * basis])
        x = _real_lstsq(columns, h, w)
        c_sigma = x[2 * pairs + 2 :]
        a = np.zeros((2 * pairs, 2 * pairs))
        b = np.zeros(2 * pairs)
        for k, pole in enumerate(poles):
            a[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = [
                [pole.real, pole.imag],
                [-pole.imag, pole.real],
            ]
            b[2 * k] = 2.0
        zeros = np.linalg.eigvals(a - np.outer(b, c_sigma))
        upper = zeros[zeros.imag > 0.0]
        if upper.size != pairs:  # a pair went real: keep the previous poles, stop relocating
            break
        upper = np.where(upper.real > 0.0, -upper.real + 1j * upper.imag, upper)  # flip unstable
        upper = upper[np.argsort(np.abs(upper))]
        moved = np.max(np.abs(upper - poles) / np.abs(poles))
        poles = upper
        if moved < 1e-10:
            break
    basis = _pair_basis(s, poles)
    x = _real_lstsq(np.hstack([basis, _residual_terms(s)]), h, w)
    coefficients = x[0::2][:pairs] + 1j * x[1::2][:pairs]
    # Back from the real basis: c′(φ₁) + c″(φ₂) = (c′ + jc″)/(s − a) + conjugate.
    residues = coefficients * scale
    constant, mass_line = x[2 * pairs], x[2 * pairs + 1] * scale**2
    return PoleResidueFit(poles * scale, residues, float(constant), float(mass_line))
