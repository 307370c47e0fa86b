"""Gain sweeps: the per-gain route (``analyse`` at every gain) against the batched core.

Loop: FSS beam, 16 modes, zero-order hold at 100 Hz, sqrt-filter law; 1,000 gains from 0
to 40 (the stability limit, about 10.86, is refined by bisection in both routes). The
per-gain route is the previous ``gain_sweep``, kept below as the baseline: it closes the
loop, recomputes the open-loop poles and the rigid-mode check and matches poles to modes in
Python at every gain. The batched route is today's ``gain_sweep``: the gain-independent
work once, then, for a sweep of ``TRACK_MIN_GAINS`` gains or more, the poles tracked from
gain to gain (:mod:`waveabsorb.loop.tracking`, O(n²) per gain), else the closed-loop
matrices of all gains as one stack and one ``numpy.linalg.eigvals`` call. Prints µs per
gain for both, their ratio, the floor of the stacked route (``eigvals`` alone on the
stack), and checks that both routes give identical verdicts, the same largest stable gain
and the same damping (to 1e-9: a light mode's damping amplifies rounding in |z| by
1/(ζωT), and two eigenvalue algorithms round differently), here and for the thesis
convention (8 modes, Tustin plant with feedthrough; 81 gains from 0 to 400).

Run: ``python benchmarks/bench_sweep.py``.
"""

from __future__ import annotations

import time

import numpy as np

from _timing import best_of
from waveabsorb.config import default_beam
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.loop.sweep import SweepResult, gain_sweep
from waveabsorb.loop.sweep_core import TRACK_LOAD_GAINS, TRACK_MIN_GAINS

GAINS = np.linspace(0.0, 40.0, 1000)
THESIS_GAINS = np.linspace(0.0, 400.0, 81)
THESIS_MAX_STABLE_GAIN = 317.658996
REPEAT = 5


def _relative(new: np.ndarray, old: np.ndarray) -> float:
    return float(np.max(np.abs(new - old) / np.maximum(np.abs(old), 1e-3)))


def _same(new: SweepResult, old: SweepResult) -> bool:
    return (
        np.array_equal(new.stable, old.stable)
        and new.max_stable_gain == old.max_stable_gain
        and abs(new.max_stable_mode1_damping - old.max_stable_mode1_damping)
        <= 1e-9 * abs(old.max_stable_mode1_damping)
        and _relative(new.damping_ratios, old.damping_ratios) <= 1e-9
    )


def main() -> None:
    # The repository root is on the path once _timing is imported (above).
    from tests.references.per_gain_sweep import per_gain_sweep

    start = time.perf_counter()
    import waveabsorb.loop.tracking  # noqa: F401  (the steady state of a working session)

    load = time.perf_counter() - start
    beam = default_beam()
    setup = build_loop(beam, LoopSettings())
    plant, controller = setup.plant, setup.unit_controller
    t_old, old = best_of(lambda: per_gain_sweep(plant, controller, GAINS), REPEAT)
    t_new, new = best_of(lambda: gain_sweep(plant, controller, GAINS), REPEAT)
    stack = np.stack([close_loop(plant, controller, g).a for g in GAINS])
    t_eig, _ = best_of(lambda: np.linalg.eigvals(stack), REPEAT)
    n = GAINS.size
    print(
        f"FSS loop: {plant.n_modes} modes, controller order {controller.order}, "
        f"{stack.shape[1]} states; {n} gains from {GAINS[0]:g} to {GAINS[-1]:g}"
    )
    print(f"{'route':40s} {'µs per gain':>12s}")
    print(f"{'per gain (analyse at every gain)':40s} {t_old / n * 1e6:12.1f}")
    print(f"{'batched gain_sweep':40s} {t_new / n * 1e6:12.1f}")
    print(f"{'stacked route floor: eigvals on the stack':40s} {t_eig / n * 1e6:12.1f}")
    print(f"ratio per gain / batched: {t_old / t_new:.1f}x (target ≥ 5x)")
    print(f"(once per process: loading the compiled tracker {load:.2f} s; a sweep in a fresh "
          f"process tracks from {TRACK_LOAD_GAINS} gains, after the load from "
          f"{TRACK_MIN_GAINS})")  # fmt: skip
    print(
        f"identical verdicts: {np.array_equal(new.stable, old.stable)}; largest stable gain "
        f"{new.max_stable_gain:.9f} (per gain {old.max_stable_gain:.9f}); max relative "
        f"damping difference {_relative(new.damping_ratios, old.damping_ratios):.1e}"
    )
    thesis = build_loop(beam, LoopSettings(convention="thesis", law="sqrt-filter", modes=8))
    old_t = per_gain_sweep(thesis.plant, thesis.unit_controller, THESIS_GAINS)
    new_t = gain_sweep(thesis.plant, thesis.unit_controller, THESIS_GAINS)
    print(
        f"thesis convention, 8 modes: largest stable gain {new_t.max_stable_gain:.9f} "
        f"(per gain {old_t.max_stable_gain:.9f}); identical verdicts: "
        f"{np.array_equal(new_t.stable, old_t.stable)}"
    )
    expected = abs(new_t.max_stable_gain / THESIS_MAX_STABLE_GAIN - 1) <= 1e-6
    if not (_same(new, old) and _same(new_t, old_t) and expected):
        raise SystemExit("the batched sweep differs from the per-gain route")


if __name__ == "__main__":
    main()
