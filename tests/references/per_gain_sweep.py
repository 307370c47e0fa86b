"""The gain sweep as it was before the batched core: :func:`analyse` at every gain. The
reference the batched sweep must reproduce (tests) and the baseline it is timed against
(benchmarks)."""

from __future__ import annotations

import numpy as np

from waveabsorb.loop.poles import analyse
from waveabsorb.loop.sweep import SweepResult


def per_gain_sweep(plant, controller, gains) -> SweepResult:
    """The previous ``gain_sweep``: :func:`analyse` at every gain."""
    gains = np.sort(np.asarray(gains, dtype=float))
    results = [analyse(plant, controller, g) for g in gains]
    damping = np.array([[m.damping_ratio for m in r.modes] for r in results])
    stable = np.array([r.stable for r in results])
    if stable.all():
        max_gain = float(gains[-1])
    elif not stable[0]:
        max_gain = 0.0
    else:
        first_bad = int(np.argmin(stable))
        lo, hi = float(gains[first_bad - 1]), float(gains[first_bad])
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if analyse(plant, controller, mid).stable else (lo, mid)
            if hi - lo <= 1e-9 * hi:
                break
        max_gain = lo
    first = results[0].first_elastic_mode - 1
    stable_damping = damping[stable, first] if stable.any() else np.array([np.nan])
    best = float(np.nanmax(stable_damping))
    if 0 < max_gain and not stable.all():
        edge = analyse(plant, controller, max_gain)
        if edge.stable:
            best = max(best, edge.modes[first].damping_ratio)
    return SweepResult(gains, damping, stable, max_gain, best, bool(stable.all()), first + 1)
