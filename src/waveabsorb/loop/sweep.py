"""Closed-loop damping against the controller gain factor."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.laws import MAX_GAIN
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.poles import LoopAnalysis, analyse
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import DiscreteModalPlant

TRADE_OFF_GAINS = (0.0, 40.0, 81)
"""The gain trade-off of the main job and the lab's gain limits: 0 to 40 in 81 steps
(every stability limit of the FSS laws lies inside, each refined by bisection)."""


@dataclass(frozen=True)
class SweepResult:
    """Damping of every mode against the controller gain factor.

    Attributes
    ----------
    gains
        The gain factors, shape ``(n_gains,)``.
    damping_ratios
        ``(n_gains, n_modes)``.
    stable
        ``(n_gains,)`` verdicts.
    max_stable_gain
        Largest gain with every pole stable (bisection-refined between the last stable and
        first unstable grid gains; the top of the grid if all are stable; 0 if none).
    max_stable_mode1_damping
        Largest damping ratio of the first elastic mode ("mode 1" of a clamped beam; the
        mode after the rigid rotation of a free hub) over the stable gains of the grid (and
        at ``max_stable_gain``).
    first_elastic_mode
        Its mode number.
    """

    gains: np.ndarray
    damping_ratios: np.ndarray
    stable: np.ndarray
    max_stable_gain: float
    max_stable_mode1_damping: float
    all_stable: bool
    first_elastic_mode: int = 1


def gain_sweep(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, gains: np.ndarray
) -> SweepResult:
    """Analyse the loop at each gain factor g (closed by g·``controller``).

    Parameters
    ----------
    plant, controller
        The loop at gain factor 1 (e.g. ``setup.plant`` and ``setup.unit_controller``).
    gains
        Gain factors ``(n_gains,)``, finite and ≥ 0 (sorted here).

    Returns
    -------
    SweepResult

    Examples
    --------
    >>> import numpy as np, waveabsorb as wa
    >>> setup = wa.build_loop(wa.fss(), wa.LoopSettings())
    >>> sweep = wa.gain_sweep(setup.plant, setup.unit_controller, np.linspace(0, 20, 5))
    >>> round(sweep.max_stable_gain, 2)
    10.86
    """
    gains = np.asarray(gains, dtype=float)
    if (
        gains.ndim != 1
        or gains.size == 0
        or np.any(~np.isfinite(gains))
        or np.any(gains < 0)
        or np.any(gains > MAX_GAIN)
    ):
        raise ValueError(
            f"gains must be a non-empty list of values in [0, {MAX_GAIN:g}] (got {gains})"
        )
    gains = np.sort(gains)

    def at(g: float) -> LoopAnalysis:
        return analyse(plant, controller, g)  # one realization of C, scaled

    results = [at(g) for g in gains]
    damping = np.array([[m.damping_ratio for m in r.modes] for r in results])
    stable = np.array([r.stable for r in results])
    if stable.all():
        max_gain = float(gains[-1])
    elif not stable[0]:
        max_gain = 0.0
    else:
        first_bad = int(np.argmin(stable))
        lo, hi = float(gains[first_bad - 1]), float(gains[first_bad])
        for _ in range(200):  # to a relative tolerance, whatever the grid's span
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if at(mid).stable else (lo, mid)
            if hi - lo <= 1e-9 * hi:
                break
        max_gain = lo
    first = results[0].first_elastic_mode - 1
    stable_damping = damping[stable, first] if stable.any() else np.array([np.nan])
    best = float(np.nanmax(stable_damping))
    if 0 < max_gain and not stable.all():
        edge = at(max_gain)
        if edge.stable:
            best = max(best, edge.modes[first].damping_ratio)
    return SweepResult(gains, damping, stable, max_gain, best, bool(stable.all()), first + 1)
