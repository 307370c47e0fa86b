"""Closed-loop scattering and the numerical H∞ wave-absorbing design (thesis eqs. 2.44–2.66).

With the controller ``u = K y`` the loop closes to ``u = H T a`` with ``H = K(I − GK)⁻¹``
(eq. 2.47) and ``b = (S + B H T) a = S_cl a`` (eq. 2.49); conversely ``K = H(I + GH)⁻¹``
(eq. 2.48).

The part of ``S_cl`` orthogonal to the range of ``B`` equals that of ``S`` whatever the
controller (for the thesis junction: the row ``b1 = −a1``, which the thesis drops after eq.
2.55). The design therefore minimizes ``σ̄(Qᴴ S_cl)`` with ``Q`` an orthonormal basis of
``range B``, which is exactly the thesis' reduced problem for its junction and the same rule
for any other. Because each frequency's ``H(jω)`` is free, ``sup_ω σ̄`` (eq. 2.58) is minimized
by minimizing at every grid frequency; each of those problems is convex in ``H``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.waves.basis import WaveMedium
from waveabsorb.waves.junction import FourBlock, Junction, four_block


def check_omega(omega: float | np.ndarray, name: str = "omega_rad_s") -> np.ndarray:
    """A non-empty 1-D array of positive finite angular frequencies (rad/s)."""
    values = np.atleast_1d(np.asarray(omega, dtype=float))
    if values.ndim != 1:
        raise ValueError(f"{name} must be a scalar or 1-D array (got shape {values.shape})")
    if values.size == 0:
        raise ValueError(f"{name} is empty: give at least one frequency")
    if not np.all(np.isfinite(values)) or np.any(values <= 0.0):
        bad = values[~(np.isfinite(values) & (values > 0.0))][0]
        raise ValueError(f"{name} must be positive and finite (got {bad})")
    return values


def loop_h_from_k(blocks: FourBlock, k: np.ndarray) -> np.ndarray:
    """``H = K(I − GK)⁻¹`` (eq. 2.47), shape ``(n, m, r)``."""
    k = np.broadcast_to(np.asarray(k, dtype=complex), blocks.G.shape[:1] + blocks.G.shape[:0:-1])
    eye = np.eye(blocks.G.shape[1])
    # H = K (I − GK)^{-1}  ⇔  Hᵀ = (I − GK)^{-ᵀ} Kᵀ, solved rather than inverted.
    lhs = np.swapaxes(eye - blocks.G @ k, 1, 2)
    return np.swapaxes(np.linalg.solve(lhs, np.swapaxes(k, 1, 2)), 1, 2)


def loop_k_from_h(blocks: FourBlock, h: np.ndarray) -> np.ndarray:
    """``K = H(I + GH)⁻¹`` (eq. 2.48), shape ``(n, m, r)``."""
    eye = np.eye(blocks.G.shape[1])
    lhs = np.swapaxes(eye + blocks.G @ h, 1, 2)
    return np.swapaxes(np.linalg.solve(lhs, np.swapaxes(h, 1, 2)), 1, 2)


def closed_loop_scattering(blocks: FourBlock, h: np.ndarray) -> np.ndarray:
    """``S_cl = S + B H T`` (eq. 2.49), shape ``(n, 2, 2)``."""
    return blocks.S + blocks.B @ h @ blocks.T


def controllable_basis(blocks: FourBlock) -> np.ndarray:
    """Orthonormal basis ``Q`` of ``range B`` at each ``s``, shape ``(n, 2, rank)``."""
    u, sv, _ = np.linalg.svd(blocks.B)
    rank = int(np.max(np.sum(sv > 1e-12 * sv[:, :1], axis=1)))
    return u[:, :, :rank]


def largest_singular_value(matrices: np.ndarray) -> np.ndarray:
    """``σ̄`` of each matrix in a stack ``(n, p, q)`` (eq. 2.59)."""
    return np.linalg.svd(matrices, compute_uv=False)[:, 0]


@dataclass(frozen=True)
class HinfDesign:
    """Result of :func:`hinf_design`; arrays have the frequency grid on the first axis.

    Attributes
    ----------
    omega_rad_s
        The design grid (rad/s), ``(n,)``.
    blocks
        The junction's four-block form on the grid.
    h, k
        Optimal ``H`` and the compensator ``K = H(I + GH)⁻¹`` (normalized input per sensor
        unit), ``(n, m, r)``.
    loop_gain
        ``X = −H T B``, ``(n, m, m)``; for the thesis junction this is eq. (2.57) corrected,
        ``X = √2 H p^(1/2)``.
    sigma, sigma_open
        ``σ̄(Qᴴ S_cl)`` at the optimum and with no control, ``(n,)``.
    controller
        The physical controller ``C(jω)`` with ``f_applied = −C y_d``, ``y_d`` the sensors'
        displacement-type signals (w in m, θ in rad) and f the applied moments (N·m) and
        forces (N), ``(n, m, r)``.
    exponent, coefficient
        Fit of each entry of ``controller`` as ``κ s^α``: α and κ (``(m, r)``; real parts,
        NaN with a single frequency). For the thesis junction α = ½ and κ is eq. (2.66).
    fit_relative_error
        Largest ``|C − κ s^α| / |C|`` over the grid, per entry.
    """

    junction: Junction
    medium: WaveMedium
    omega_rad_s: np.ndarray
    blocks: FourBlock
    h: np.ndarray
    k: np.ndarray
    loop_gain: np.ndarray
    sigma: np.ndarray
    sigma_open: np.ndarray
    controller: np.ndarray
    exponent: np.ndarray
    coefficient: np.ndarray
    fit_relative_error: np.ndarray

    @property
    def sigma_max(self) -> float:
        """``sup_ω σ̄`` over the grid (eq. 2.58)."""
        return float(np.max(self.sigma))


def normalized_to_physical(
    junction: Junction, medium: WaveMedium, s: np.ndarray, k: np.ndarray
) -> np.ndarray:
    """``C = −(EI/a)·D·K·Λ`` from the normalized compensator K (see :class:`HinfDesign`).

    ``D`` holds :attr:`Junction.applied_signs`; ``Λ = diag(s)`` for rate sensors (θ̇ = sθ) and 1
    for displacement-type ones.
    """
    rates = np.where(np.asarray(junction.integrated, dtype=bool)[None, :], 1.0, s[:, None])
    return -medium.moment_scale * junction.applied_signs[None, :, None] * k * rates[:, None, :]


def physical_to_normalized(
    junction: Junction, medium: WaveMedium, s: np.ndarray, c: np.ndarray
) -> np.ndarray:
    """Inverse of :func:`normalized_to_physical`: ``K = −(a/EI)·D·C·Λ⁻¹``."""
    rates = np.where(np.asarray(junction.integrated, dtype=bool)[None, :], 1.0, s[:, None])
    return -junction.applied_signs[None, :, None] * c / rates[:, None, :] / medium.moment_scale


def _minimize_one(
    a0: np.ndarray, bq: np.ndarray, t: np.ndarray, start: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Minimize ``σ̄(a0 + bq H t)`` over complex ``H`` (m × r) by Nelder–Mead.

    ``start`` and the second return value are the rescaled ``H`` (see below), so that the
    optimum at one frequency can start the next; the first return value is ``H`` itself.

    Nelder–Mead because the optimum may sit where singular values coincide (σ̄ is then not
    differentiable); the problem is convex, so the simplex search converges to the optimum.
    ``H`` is rescaled by the column/row norms of ``bq``/``t`` so that it is of order one at
    every frequency.
    """
    from scipy.optimize import minimize

    m, r = bq.shape[1], t.shape[0]
    scale = np.linalg.norm(bq, axis=0)[:, None] * np.linalg.norm(t, axis=1)[None, :]

    def unpack(x: np.ndarray) -> np.ndarray:
        return (x[: m * r] + 1j * x[m * r :]).reshape(m, r) / scale

    def objective(x: np.ndarray) -> float:
        return float(np.linalg.norm(a0 + bq @ unpack(x) @ t, 2))

    # A zero σ̄ (total absorption) is reached only linearly by the simplex: stop at rounding.
    floor = 1e-13 * max(1.0, float(np.linalg.norm(a0, 2)))

    def stop_at_zero(intermediate_result) -> None:
        if intermediate_result.fun <= floor:
            raise StopIteration

    x0 = np.concatenate([start.real.ravel(), start.imag.ravel()])
    step = 0.5
    best = None
    for _ in range(4):  # restart on a shrunken simplex until the optimum stops moving
        result = minimize(
            objective,
            x0,
            method="Nelder-Mead",
            callback=stop_at_zero,
            options={
                "initial_simplex": np.vstack([x0, x0 + step * np.eye(x0.size)]),
                "xatol": 1e-13,
                "fatol": 1e-16,
                "maxiter": 40_000,
                "maxfev": 40_000,
                "adaptive": x0.size > 4,
            },
        )
        improved = best is None or result.fun < best.fun - 1e-15
        if best is None or result.fun < best.fun:
            best = result
        if not improved or best.fun <= floor:
            break
        x0, step = best.x, 1e-3
    return unpack(best.x), (best.x[: m * r] + 1j * best.x[m * r :]).reshape(m, r)


def _fit_power_law(
    omega: np.ndarray, values: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fit each entry of ``values (n, m, r)`` as ``κ (jω)^α``; returns α, κ, relative error."""
    _, m, r = values.shape
    alpha = np.full((m, r), np.nan)
    kappa = np.full((m, r), np.nan)
    error = np.full((m, r), np.nan)
    if omega.size < 2:
        return alpha, kappa, error
    for i in range(m):
        for j in range(r):
            entry = values[:, i, j]
            if np.all(np.abs(entry) == 0.0):
                alpha[i, j], kappa[i, j], error[i, j] = 0.0, 0.0, 0.0
                continue
            slope = np.polyfit(np.log(omega), np.log(np.abs(entry)), 1)[0]
            coefficient = np.median(entry / (1j * omega) ** slope)
            alpha[i, j], kappa[i, j] = slope, coefficient.real
            fitted = coefficient * (1j * omega) ** slope
            error[i, j] = np.max(np.abs(entry - fitted) / np.abs(entry))
    return alpha, kappa, error


def hinf_design(
    junction: Junction,
    medium: WaveMedium,
    omega_rad_s: float | np.ndarray,
    start: np.ndarray | complex | None = None,
    continuation: bool = True,
) -> HinfDesign:
    """Minimize ``sup_ω σ̄(Qᴴ S_cl(jω))`` over ``H`` on a frequency grid.

    Parameters
    ----------
    junction
        Any junction with at least one actuator and one sensor.
    medium
        EI and ρA of the beam.
    omega_rad_s
        Positive design frequencies (rad/s), ``(n,)``.
    start
        Starting ``H`` (broadcast to ``(m, r)``, the same at every frequency, in the rescaled
        units of the search); default 0, the open loop.
    continuation
        Start each frequency from the (rescaled) optimum of the previous one. ``False`` starts
        every frequency from ``start``. The optimum does not depend on it; the run time does.

    Returns
    -------
    HinfDesign
        ``H``, ``K``, ``X``, ``σ̄`` and the physical controller with its power-law fit.
    """
    omega = check_omega(omega_rad_s)
    if junction.n_inputs == 0 or junction.n_outputs == 0:
        raise ValueError(
            f"junction {junction.name!r} needs at least one actuator and one sensor for a design"
        )
    blocks = four_block(junction, 1j * omega, medium)
    if np.any(np.linalg.norm(blocks.T, axis=2) == 0.0):
        raise ValueError(f"a sensor of junction {junction.name!r} sees no incoming wave")
    q = controllable_basis(blocks)
    qh = np.conj(np.swapaxes(q, 1, 2))
    a0, bq = qh @ blocks.S, qh @ blocks.B
    m, r = junction.n_inputs, junction.n_outputs
    h0 = np.broadcast_to(np.asarray(0.0 if start is None else start, dtype=complex), (m, r))
    h = np.empty((omega.size, m, r), dtype=complex)
    guess = h0
    for i in range(omega.size):
        h[i], scaled = _minimize_one(a0[i], bq[i], blocks.T[i], guess)
        guess = scaled if continuation else h0
    k = loop_k_from_h(blocks, h)
    controller = normalized_to_physical(junction, medium, blocks.s, k)
    exponent, coefficient, error = _fit_power_law(omega, controller)
    return HinfDesign(
        junction=junction,
        medium=medium,
        omega_rad_s=omega,
        blocks=blocks,
        h=h,
        k=k,
        loop_gain=-h @ blocks.T @ blocks.B,
        sigma=largest_singular_value(a0 + bq @ h @ blocks.T),
        sigma_open=largest_singular_value(a0),
        controller=controller,
        exponent=exponent,
        coefficient=coefficient,
        fit_relative_error=error,
    )
