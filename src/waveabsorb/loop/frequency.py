"""Frequency-domain analysis of the loop: plant, loop-gain and closed-loop responses, and the
classical stability margins."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._display import Rows, Summary, num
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


@dataclass(frozen=True, repr=False)
class Margins(Summary):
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

    def _summary(self) -> tuple[str, Rows]:
        def at(frequency: float, crossing: str) -> str:
            if np.isnan(frequency):
                return f" ({crossing} never crossed)"
            return f" at {num(frequency)} rad/s ({num(frequency / (2 * np.pi))} Hz)"

        head = f"Margins: gain {num(self.gain_margin_db)} dB, phase {num(self.phase_margin_deg)}°"
        return head, [
            (
                "gain margin",
                f"{num(self.gain_margin_db)} dB"
                + at(self.phase_crossover_rad_s, "the negative real axis"),
            ),
            (
                "phase margin",
                f"{num(self.phase_margin_deg)}°" + at(self.gain_crossover_rad_s, "|L| = 1"),
            ),
        ]


REFINEMENT_STEPS = 16
"""Illinois (modified regula falsi) steps on a bracket of adjacent grid points: it keeps the
bracket like bisection but converges superlinearly, to rounding within about ten steps for
a crossing that is smooth on the bracket; 16 leave a margin."""


def _refine(f, lo: np.ndarray, hi: np.ndarray, iterations: int = REFINEMENT_STEPS) -> np.ndarray:
    """Vectorized Illinois refinement (in log ω) of brackets where the real f changes sign."""
    a, b = np.log(lo), np.log(hi)
    fa, fb = f(lo), f(hi)
    side = np.zeros(a.size, dtype=int)  # which end was kept last: −1 a, +1 b
    for _ in range(iterations):
        denominator = fb - fa
        x = np.where(denominator != 0, b - fb * (b - a) / np.where(denominator != 0,
                     denominator, 1.0), 0.5 * (a + b))  # fmt: skip
        x = np.clip(x, np.minimum(a, b), np.maximum(a, b))
        fx = f(np.exp(x))
        same_as_a = np.sign(fx) == np.sign(fa)
        # Replace the end whose sign fx shares; halve the other end's value if that end
        # was kept the previous step as well (the Illinois rule against one-sided stalls).
        fb = np.where(same_as_a & (side == 1), 0.5 * fb, fb)
        fa = np.where(~same_as_a & (side == -1), 0.5 * fa, fa)
        a, fa = np.where(same_as_a, x, a), np.where(same_as_a, fx, fa)
        b, fb = np.where(same_as_a, b, x), np.where(same_as_a, fb, fx)
        side = np.where(same_as_a, 1, -1)
        if np.all(np.abs(b - a) <= 1e-15 * np.maximum(1.0, np.abs(a))):
            break
    return np.exp(np.where(np.abs(fa) < np.abs(fb), a, b))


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
        Grid points (log-spaced over six decades below the top); each crossing between two
        of them is then refined by :func:`_refine`.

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

    def gain(w):
        return loop_gain(plant, controller, w)

    return margins_of(gain, search_grid(plant, omega_max_rad_s, points))


def search_grid(
    plant: ModalPlant | DiscreteModalPlant, omega_max_rad_s: float | None = None, points: int = 6000
) -> np.ndarray:
    """The log grid :func:`margins` searches, rad/s ``(points,)``: six decades below the top
    (π/T for a discrete plant, else ``omega_max_rad_s`` or 10× the highest mode)."""
    if isinstance(plant, DiscreteModalPlant):
        top = np.pi / plant.dt * (1 - 1e-9)
    else:
        omega_n = plant.natural_frequencies_rad_s
        top = omega_max_rad_s or 10.0 * float(omega_n.max())
    return np.logspace(np.log10(top * 1e-6), np.log10(top), points)


def phase_crossings(gain, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (rad/s) where the loop gain crosses the real axis, bracketed by ``grid``
    and refined as in :func:`margins_of`, and the gain there: ``(w, L(w))``."""
    values = gain(grid)
    brackets = np.flatnonzero(np.sign(values.imag[:-1]) != np.sign(values.imag[1:]))
    if not brackets.size:
        return np.empty(0), np.empty(0, complex)
    w = _refine(lambda x: gain(x).imag, grid[brackets], grid[brackets + 1])
    return w, gain(w)


def margins_of(gain, grid: np.ndarray) -> Margins:
    """Margins of a loop given by its response: the core of :func:`margins`.

    Parameters
    ----------
    gain
        ``gain(omega_rad_s) -> L`` for a 1-D array of frequencies, complex, same shape.
    grid
        Increasing frequencies (rad/s) whose neighbours bracket the crossings.

    Returns
    -------
    Margins
    """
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
