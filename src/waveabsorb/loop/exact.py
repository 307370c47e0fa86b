"""The exact closed loop: the non-truncated beam under M = −C(s)·θ, its poles by root finding.

Closed-loop poles
-----------------
With the patch actuator load vector b and the collocated sensor θ = bᵀx, the exact beam
D(s)x = b(d − Cθ) closes to (D + C b bᵀ)x = b d. Its poles are the zeros of

    F(s) = det D₀(σ(s)) · (1 + C(s)·G(s)),      G = bᵀD⁻¹b   (matrix determinant lemma),

with D₀ the undamped dynamic stiffness at σ² = (s² + αs)/(1 + τs) (see
:mod:`waveabsorb.beam.exact_core`; the factor (1 + τs)ⁿ of D has no zero near a mode and
is left out). F is used rather than 1 + CG because 1 + CG has a pole at every open-loop
pole, and a lightly damped closed-loop pole sits only ~Δζ·ω from its open-loop pole: a
root finder started farther away than that is thrown off. F's only poles are the
clamped–clamped frequencies of the segments; the root finder subdivides the segments so
those lie far above every root sought (βh ≤ 3 < 4.73, the first clamped–clamped root).

Roots are found by the secant method on F held as a complex logarithm (log-determinant
plus log(1 + CG)), so that only ratios F(sₖ₋₁)/F(sₖ) = exp(Δlog F) enter and nothing
overflows. Structural poles are searched in the upper half-plane (their conjugates are
poles too): that keeps every iterate off the branch cut of √s (the negative real axis).
Seeds are the truncated model's closed-loop poles, matched to the exact modes by mode shape
and rescaled by the exact/FE frequency ratio; a mode whose seeded search fails (no
convergence, a poor residual, or a root claimed by another mode) is found instead by
continuation in the gain from its exact open-loop pole.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from waveabsorb.beam.exact import ExactBeam, check_s
from waveabsorb.beam.exact_core import block_pivots, blocks_to_dense
from waveabsorb.beam.exact_modes import subdivided

Controller = Callable[[np.ndarray], np.ndarray]
"""C(s) (N·m/rad) at an array of complex s (rad/s), e.g. ``law.ideal`` or ``zpk.evaluate``."""


ROOT_FINDING_WAVE_NUMBER_FACTOR = 4.0
"""Segments are subdivided for βh ≤ 6 at this multiple of the largest |s| (βh ≤ 3 at |s|)."""


DETERMINANT_DENSE_LIMIT = 240
"""Dense LU determinant up to this many DOFs, block elimination above."""


RELATIVE_STEP_LIMIT = 0.05
"""A secant step is capped at this fraction of |s| (keeps an iterate near its seed)."""


RESIDUAL_LIMIT = 1e-6
"""A root is accepted only when |1 + CG| / |CG| is below this at it (a guard against a
converged step at a pole of F). The residual is the relative gain change that would make s
an exact root; a barely controllable mode, whose closed-loop pole sits ~1e-6·ω from its
open-loop pole, shows ~1e-8 even when s is correct to 1e-15."""


CONTINUATION_STEPS = 16
"""Gain steps of the fallback continuation from the open-loop pole."""


STALL_TOLERANCE = 1e-10
"""Relative step below which a root counts as converged once the steps stop shrinking."""


_TOLERANCE = 1e-15


_MAX_ITERATIONS = 100


def _log_characteristic(model: ExactBeam, controller: Controller, s: np.ndarray) -> np.ndarray:
    """log F(s) (any branch; only differences are used), complex ``(len(s),)``.

    Up to :data:`DETERMINANT_DENSE_LIMIT` DOFs F = det(D₀ + C/(1 + τs)·b bᵀ) = det K/(1 + τs)ⁿ
    is formed directly (defined even where D₀ alone is singular, e.g. at an open-loop pole);
    above, block elimination gives det D₀ and the lemma adds log(1 + CG).
    """
    alpha, tau = model.rayleigh_alpha_per_s, model.rayleigh_tau_s
    factor = 1.0 + tau * s
    sigma2 = (s * s + alpha * s) / factor
    diag, upper = model.blocks(sigma2)
    c = np.asarray(controller(s), dtype=complex)
    if model.n_dof <= DETERMINANT_DENSE_LIMIT:
        b, _ = model.signal_vector("actuator")
        matrix = blocks_to_dense(diag, upper) + (c / factor)[:, None, None] * np.outer(b, b)
        sign, log_abs = np.linalg.slogdet(matrix)
        with np.errstate(divide="ignore"):
            return log_abs + np.log(sign)
    pivots, _ = block_pivots(diag, upper)
    signs, logs = np.linalg.slogdet(pivots)
    loop = 1.0 + c * model.evaluate(s)[:, 0, 0]
    with np.errstate(divide="ignore"):
        return logs.sum(axis=1) + np.log(signs.prod(axis=1)) + np.log(loop)


def loop_residual(model: ExactBeam, controller: Controller, s: np.ndarray) -> np.ndarray:
    """|1 + C(s)G(s)| / |C(s)G(s)| at s (dimensionless): how well s solves 1 + CG = 0."""
    s = check_s(s)
    try:
        loop = np.asarray(controller(s), dtype=complex) * model.evaluate(s)[:, 0, 0]
    except np.linalg.LinAlgError:  # s exactly at an open-loop pole: no finite G
        return np.full(s.size, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(1.0 + loop) / np.abs(loop)


def exact_closed_loop_response(
    model: ExactBeam, controller: Controller, s: np.ndarray
) -> np.ndarray:
    """θ/d = G/(1 + CG) of the exact beam from a disturbance moment at the actuator.

    Parameters
    ----------
    model
        The exact beam (must have a patch).
    controller
        C(s) in N·m/rad, applied as M = −C θ.
    s
        Complex frequencies (rad/s), e.g. ``1j * omega``; finite, and off the branch cut of
        an irrational controller (the controller raises ``ValueError`` there).

    Returns
    -------
    numpy.ndarray
        Complex ``(len(s),)`` in rad/(N·m).
    """
    s = check_s(s)
    c = np.asarray(controller(s), dtype=complex)
    g = model.evaluate(s)[:, 0, 0]
    return g / (1.0 + c * g)


@dataclass(frozen=True)
class ExactClosedLoopPoles:
    """Closed-loop poles of the exact beam, one per seed.

    Attributes
    ----------
    poles
        The roots s (rad/s) of 1 + C G = 0, upper half-plane (NaN where not converged).
    residuals
        |1 + CG| / |CG| at each root.
    iterations
        Secant iterations used.
    converged
        Whether the last step was below the tolerance and the residual below
        :data:`RESIDUAL_LIMIT`.
    """

    poles: np.ndarray
    residuals: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.abs(self.poles) / (2.0 * np.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        return -self.poles.real / np.abs(self.poles)


def _check_seeds(seeds) -> np.ndarray:
    seeds = check_s(seeds)
    bad = ~(seeds.imag > 0.0)
    if np.any(bad):
        raise ValueError(
            f"seeds must lie in the upper half-plane, off the real axis and the branch cut of "
            f"√s (got {seeds[bad][0]})"
        )
    return seeds


def _root_model(model: ExactBeam, s: np.ndarray) -> ExactBeam:
    return subdivided(model, ROOT_FINDING_WAVE_NUMBER_FACTOR * float(np.max(np.abs(s))))


def _secant(model: ExactBeam, controller: Controller, seeds: np.ndarray):
    """Batched secant iteration on log F from ``seeds``; returns roots, iterations, last steps."""
    s_prev = seeds * (1.0 + 1e-6j)
    s_now = seeds.copy()
    f_prev = _log_characteristic(model, controller, s_prev)
    f_now = _log_characteristic(model, controller, s_now)
    active = np.ones(seeds.size, dtype=bool)
    iterations = np.zeros(seeds.size, dtype=int)
    last_step = np.full(seeds.size, np.inf)
    for _ in range(_MAX_ITERATIONS):
        if not np.any(active):
            break
        idx = np.flatnonzero(active)
        with np.errstate(all="ignore"):
            ratio = np.exp(f_prev[idx] - f_now[idx])  # F(s_{k−1}) / F(s_k)
            step = -(s_now[idx] - s_prev[idx]) / (1.0 - ratio)
        step = np.where(np.isfinite(step), step, 0.0)  # F(s_k) = 0 exactly: done
        cap = RELATIVE_STEP_LIMIT * np.abs(s_now[idx])
        step = np.where(np.abs(step) > cap, step * cap / np.maximum(np.abs(step), 1e-300), step)
        new = s_now[idx] + step
        # Stay in the upper half-plane (and so off the branch cut): halve towards the axis.
        new = np.where(new.imag > 0.0, new, new.real + 0.5j * s_now[idx].imag)
        s_prev[idx], f_prev[idx] = s_now[idx], f_now[idx]
        s_now[idx] = new
        iterations[idx] += 1
        size = np.abs(step)
        # Done at the tolerance, or once rounding stalls the iteration near the root
        # (steps no longer shrink although already below STALL_TOLERANCE).
        done = (size <= _TOLERANCE * np.abs(new)) | (
            (size <= STALL_TOLERANCE * np.abs(new)) & (size >= 0.5 * last_step[idx])
        )
        last_step[idx] = size
        moving = idx[~done]
        if moving.size:
            f_now[moving] = _log_characteristic(model, controller, s_now[moving])
        active[idx[done]] = False
    return s_now, iterations, last_step


def closed_loop_poles(
    model: ExactBeam, controller: Controller, seeds: np.ndarray
) -> ExactClosedLoopPoles:
    """Roots of 1 + C(s)G(s) = 0 of the exact beam, one from each seed (secant method).

    Parameters
    ----------
    model
        The exact beam, with a patch (actuator and collocated sensor).
    controller
        C(s) (N·m/rad), analytic and conjugate-symmetric off the negative real axis
        (``law.ideal``, ``zpk.evaluate``, …); applied as M = −C θ.
    seeds
        Starting points (rad/s), one per pole sought, in the upper half-plane.

    Returns
    -------
    ExactClosedLoopPoles

    Raises
    ------
    ValueError
        For non-finite seeds or seeds on or below the real axis (the branch cut of √s).
    """
    seeds = _check_seeds(seeds)
    root_model = _root_model(model, seeds)
    poles, iterations, last_step = _secant(root_model, controller, seeds)
    residuals = loop_residual(model, controller, poles)
    converged = (
        (last_step <= STALL_TOLERANCE * np.abs(poles))
        & (residuals <= RESIDUAL_LIMIT)
        & (poles.imag > 0.0)
    )
    return ExactClosedLoopPoles(
        poles=np.where(converged, poles, np.nan + 0j),
        residuals=residuals,
        iterations=iterations,
        converged=converged,
    )


def open_loop_poles(model: ExactBeam, natural_frequencies_rad_s: np.ndarray) -> np.ndarray:
    """Upper open-loop pole of each mode: root of s² + (α + τω²)s + ω² = 0 (rad/s)."""
    omega = np.asarray(natural_frequencies_rad_s, dtype=float)
    half = 0.5 * (model.rayleigh_alpha_per_s + model.rayleigh_tau_s * omega**2)
    return -half + 1j * np.sqrt(np.maximum(omega**2 - half**2, 0.0))


def _distinct(poles: np.ndarray) -> np.ndarray:
    """True for poles that no other entry repeats (within 1e-8 relative)."""
    gap = np.abs(poles[:, None] - poles[None, :]) <= 1e-8 * np.abs(poles)[:, None]
    np.fill_diagonal(gap, False)
    return ~gap.any(axis=1)


def continuation_poles(
    model: ExactBeam,
    controller: Controller,
    open_poles: np.ndarray,
    steps: int = CONTINUATION_STEPS,
) -> ExactClosedLoopPoles:
    """Closed-loop poles followed from the open-loop poles as the gain grows 0 → 1.

    At each of ``steps`` equal steps of t the poles of t·C are found by the secant
    method, started from the previous step's roots extrapolated linearly in t.
    """
    current = _check_seeds(open_poles)
    previous = current
    root_model = _root_model(model, 2.0 * current)
    for k in range(1, steps + 1):
        t = k / steps

        def scaled(s, t=t):
            return t * np.asarray(controller(s), dtype=complex)

        guess = 2.0 * current - previous if k > 1 else current
        guess = np.where(guess.imag > 0.0, guess, current)
        roots, _, _ = _secant(root_model, scaled, guess)
        previous, current = current, roots
    return closed_loop_poles(model, controller, current)


def mode_poles(
    model: ExactBeam,
    controller: Controller,
    natural_frequencies_rad_s: np.ndarray,
    seeds: np.ndarray | None = None,
) -> tuple[ExactClosedLoopPoles, np.ndarray]:
    """The closed-loop pole of each elastic mode of the exact beam (the robust variant).

    Parameters
    ----------
    model, controller
        As for :func:`closed_loop_poles`.
    natural_frequencies_rad_s
        The exact undamped ωₙ (rad/s) of the modes, all positive.
    seeds
        A starting point per mode (e.g. the truncated model's closed-loop poles); NaN or
        ``None`` entries start from the open-loop pole.

    Returns
    -------
    poles, continued
        The poles, and for each mode whether it needed the gain continuation (its seeded
        search did not converge, or converged to a root another mode also reached).
    """
    omega = np.asarray(natural_frequencies_rad_s, dtype=float)
    if omega.ndim != 1 or omega.size == 0 or not np.all(np.isfinite(omega) & (omega > 0)):
        raise ValueError(
            "natural_frequencies_rad_s must be positive and finite "
            f"(got {natural_frequencies_rad_s})"
        )
    open_poles = open_loop_poles(model, omega)
    oscillating = open_poles.imag > 0.0
    if not np.all(oscillating):
        # An overdamped mode (ζ ≥ 1, e.g. a high mode under Rayleigh damping) has no
        # complex pole to follow: NaN for it, the others as usual.
        keep = np.flatnonzero(oscillating)
        poles = ExactClosedLoopPoles(
            np.full(omega.size, np.nan + 0j), np.full(omega.size, np.nan),
            np.zeros(omega.size, dtype=int), np.zeros(omega.size, dtype=bool),
        )  # fmt: skip
        retried = np.zeros(omega.size, dtype=bool)
        if keep.size:
            part_seeds = None if seeds is None else np.asarray(seeds, dtype=complex)[keep]
            inner, again = mode_poles(model, controller, omega[keep], part_seeds)
            for name in ("poles", "residuals", "iterations", "converged"):
                getattr(poles, name)[keep] = getattr(inner, name)
            retried[keep] = again
        return poles, retried
    start = open_poles.copy()
    if seeds is not None:
        seeds = np.asarray(seeds, dtype=complex)
        if seeds.shape != omega.shape:
            raise ValueError(f"seeds must have one entry per mode ({omega.size}, got {seeds.size})")
        given = np.isfinite(seeds)
        if np.any(given):
            start[given] = _check_seeds(seeds[given])
    first = closed_loop_poles(model, controller, start)
    retry = ~first.converged | ~_distinct(first.poles)
    if not np.any(retry):
        return first, retry
    second = continuation_poles(model, controller, open_poles[retry])
    merged = {
        name: getattr(first, name).copy()
        for name in ("poles", "residuals", "iterations", "converged")
    }
    for name in merged:
        merged[name][retry] = getattr(second, name)
    return ExactClosedLoopPoles(**merged), retry
