"""Frequency-domain analysis of the loop: plant, loop-gain and closed-loop responses, and the
classical stability margins."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import DiscreteModalPlant


def plant_response(plant: ModalPlant | DiscreteModalPlant, omega_rad_s: np.ndarray) -> np.ndarray:
    """Sensor response θ/M at ω (first output, the actuator input), complex ``(nfreq,)``."""
    return plant.frequency_response(omega_rad_s)[:, 0, 0]


def loop_gain(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, omega_rad_s: np.ndarray
) -> np.ndarray:
    """L(jω) = C·G (negative feedback), complex ``(nfreq,)``."""
    return controller.frequency_response(omega_rad_s) * plant_response(plant, omega_rad_s)


def closed_loop_response(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, omega_rad_s: np.ndarray
) -> np.ndarray:
    """θ/d from a disturbance moment at the actuator: G/(1 + CG), complex ``(nfreq,)``."""
    g = plant_response(plant, omega_rad_s)
    return g / (1.0 + controller.frequency_response(omega_rad_s) * g)


@dataclass(frozen=True)
class Margins:
    """Classical stability margins of L = C·G over (0, Nyquist) or (0, ω_max).

    ``gain_margin_db`` is the smallest −20 log10|L| where L crosses the negative real axis
    (``inf`` if it never does); ``phase_margin_deg`` the smallest 180° − |∠L| (∠L in
    (−180°, 180°]) where |L| = 1 (``inf`` if |L| never crosses 1). Frequencies in rad/s,
    NaN when absent. Stability itself is decided from the poles, not from these.
    """

    gain_margin_db: float
    phase_margin_deg: float
    phase_crossover_rad_s: float
    gain_crossover_rad_s: float


BISECTION_STEPS = 44
"""Bisection steps on a bracket of adjacent grid points (a ratio of ~1.002 at 6000 points
over six decades): 44 halvings leave ~1e-16 of it, the precision of ω itself."""


def _refine(f, lo: np.ndarray, hi: np.ndarray, iterations: int = BISECTION_STEPS) -> np.ndarray:
    """Vectorized bisection on brackets with a sign change of the real function f."""
    f_lo = f(lo)
    for _ in range(iterations):
        mid = np.sqrt(lo * hi)
        f_mid = f(mid)
        left = np.sign(f_mid) == np.sign(f_lo)
        lo = np.where(left, mid, lo)
        f_lo = np.where(left, f_mid, f_lo)
        hi = np.where(left, hi, mid)
    return np.sqrt(lo * hi)


def margins(
    plant: ModalPlant | DiscreteModalPlant,
    controller: Zpk,
    *,
    omega_max_rad_s: float | None = None,
    points: int = 6000,
) -> Margins:
    """Gain and phase margins, crossings located on a log grid and refined by bisection.

    Parameters
    ----------
    plant, controller
        The loop L = C·G (negative feedback), both continuous or both discrete.
    omega_max_rad_s
        Top of the search for a continuous loop (default 10× the highest mode); a discrete
        loop is searched up to its Nyquist frequency π/T.
    points
        Grid points (log-spaced over six decades below the top).

    Returns
    -------
    Margins

    Examples
    --------
    >>> import waveabsorb as wa
    >>> setup = wa.build_loop(wa.fss(), wa.LoopSettings())
    >>> m = wa.margins(setup.plant, setup.controller)
    >>> round(m.gain_margin_db, 1), round(m.phase_margin_deg, 1)
    (20.7, 48.8)
    """
    discrete = isinstance(plant, DiscreteModalPlant)
    if discrete:
        top = np.pi / plant.dt * (1 - 1e-9)
    else:
        omega_n = plant.natural_frequencies_rad_s
        top = omega_max_rad_s or 10.0 * float(omega_n.max())
    bottom = top * 1e-6
    grid = np.logspace(np.log10(bottom), np.log10(top), points)

    def gain(w):
        return loop_gain(plant, controller, w)

    values = gain(grid)
    imag, mag = values.imag, np.abs(values) - 1.0
    phase_brackets = np.flatnonzero(np.sign(imag[:-1]) != np.sign(imag[1:]))
    gain_brackets = np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))
    n_phase = phase_brackets.size
    both = np.concatenate([phase_brackets, gain_brackets])

    def crossing(x):
        # Both kinds of crossing refined together: one evaluation of L per bisection step.
        value = gain(x)
        return np.concatenate([value[:n_phase].imag, np.abs(value[n_phase:]) - 1.0])

    w_all = _refine(crossing, grid[both], grid[both + 1]) if both.size else np.empty(0)
    at_all = gain(w_all) if both.size else np.empty(0, complex)
    gm, wgm = np.inf, np.nan
    if n_phase:
        w, at = w_all[:n_phase], at_all[:n_phase]
        negative = at.real < 0
        if np.any(negative):
            magnitudes = np.abs(at[negative])
            k = int(np.argmax(magnitudes))
            gm, wgm = float(-20 * np.log10(magnitudes[k])), float(w[negative][k])
    pm, wpm = np.inf, np.nan
    if gain_brackets.size:
        w, at = w_all[n_phase:], at_all[n_phase:]
        # Distance of the phase (in (−180°, 180°]) from ±180°, the nearest instability.
        candidate = 180.0 - np.abs(np.degrees(np.angle(at)))
        k = int(np.argmin(candidate))
        pm, wpm = float(candidate[k]), float(w[k])
    return Margins(gm, pm, wgm, wpm)
