"""A modal model as the plant (issue 22): the box check of one design, and a campaign.

Plant: the FSS beam's first 12 modes as a modal model (``modes --modal-out``), actuator →
sensor, √s+filter at 100 Hz. Six uncertain parameters: the first three modes' frequencies
±20 % and damping ratios in [0.0002, 0.02] (each mode its own).

1. **Box check of one design**: the design's check grid, 4 points a parameter (4⁶ = 4,096
   loops; :func:`waveabsorb.robust.models.box_check`), and the controller closed on every
   loop (:func:`~waveabsorb.robust.models.evaluate_on_set`: stability, the damping of modes
   1–3, with and without the coarse gain-margin search the design runs). Baseline, the
   strongest a user could write: the 4,096 closed-loop state matrices stacked and one
   batched ``numpy.linalg.eigvals`` (no margins, no mode matching: a floor).
2. **Two pairs**: the same members with a second collocated pair (2 inputs, 2 outputs),
   closed decentralized: stability and the least damping in the band of modes 1–3, against
   the stacked ``eigvals`` of the same MIMO loops.
3. **Campaign**: 10,000 Sobol samples of the same box through ``run_campaign``, one process
   (``serial``) and a local Dask cluster of two (``processes``).

Run: ``python benchmarks/bench_modal_plant.py [--samples N]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

import waveabsorb as wa
from _timing import best_of
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.plant.described import beam_description
from waveabsorb.robust.campaign import run_campaign
from waveabsorb.robust.modal_parameters import expand_per_mode
from waveabsorb.robust.models import box_check, discrete_controller, evaluate_on_set
from waveabsorb.robust.uncertainty import parse_uncertain

VARY = ("frequency_hz[1]=±20%", "frequency_hz[2]=±20%", "frequency_hz[3]=±20%",
        "damping_ratio[1]=0.0002:0.02", "damping_ratio[2]=0.0002:0.02",
        "damping_ratio[3]=0.0002:0.02")  # fmt: skip
DT = 0.01


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000)
    args = parser.parse_args()
    model = beam_description(wa.fss(), None, 12)
    settings = LoopSettings(dt=DT)
    controller = build_loop(model, settings.with_(dt=None)).controller  # continuous C(s)
    print(f"plant: {model.n_modes} modes of the FSS beam, T = {DT} s; {len(VARY)} parameters")
    print(f"cpus: {os.cpu_count()}")

    start = time.perf_counter()
    box = box_check(model, VARY, DT, 4)
    build_s = time.perf_counter() - start
    grid = box.grid
    check_s, coarse = best_of(lambda: evaluate_on_set(grid, controller, 3, margins="coarse"), 3)
    plain_s, plain = best_of(lambda: evaluate_on_set(grid, controller, 3, margins=False), 3)
    zd = discrete_controller(controller, DT)

    def stacked():
        matrices = np.stack([close_loop(p, zd).a for p in grid.plants])
        return np.linalg.eigvals(matrices)

    stack_s, poles = best_of(stacked, 3)
    radius = np.abs(poles).max(axis=1)
    assert np.array_equal(radius < 1.0, plain.stable), "the baseline's verdicts differ"
    print(f"\nbox check, {grid.n_models} loops ({len(VARY)} parameters × 4 points):")
    print(f"  build the grid's sampled plants          {build_s:8.3f} s")
    print(f"  waveabsorb, stability + ζ1..3 + margins  {check_s:8.3f} s")
    print(f"  waveabsorb, stability + ζ1..3            {plain_s:8.3f} s")
    print(f"  batched numpy eigvals (floor, no ζ)      {stack_s:8.3f} s   "
          f"ratio {plain_s / stack_s:.2f}")  # fmt: skip
    print(f"  all stable: {bool(coarse.all_stable)}; worst ζ1..3 "
          f"{np.nanmin(coarse.damping_ratios, axis=0).round(5).tolist()}; least gain margin "
          f"{coarse.min_gain_margin_db:.2f} dB")  # fmt: skip

    _two_pairs(grid, controller)

    loop = {"gain": 1.0, "cutoff_rad_s": settings.cutoff_rad_s, "ts_s": DT, "delay_s": 0.0}
    uncertain = tuple(parse_uncertain(t, model, loop) for v in VARY
                      for t in expand_per_mode(v, model))  # fmt: skip
    print(f"\ncampaign, {args.samples:,} Sobol samples:")
    for scheduler in ("serial", "processes"):
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            summary = run_campaign(model, settings, uncertain, samples=args.samples,
                                   method="sobol", scheduler=scheduler, folder=folder,
                                   refine=False)  # fmt: skip
            elapsed = time.perf_counter() - start
        print(f"  {scheduler:9s} {elapsed:8.2f} s  ({1e3 * elapsed / args.samples:.2f} ms a "
              f"sample; P(unstable) {summary.probability_unstable:.4g})")  # fmt: skip


def _two_pairs(grid, controller) -> None:
    """The issue's two-input plant: the box's 4,096 members as two collocated pairs (the
    patch and a second pair at the tip, gains made here from the modes' own shapes), closed
    decentralized (:mod:`waveabsorb.loop.pairs`), stability and the least damping in the band
    of modes 1–3, against the stacked numpy floor of the same MIMO loops."""
    from waveabsorb.loop.pairs import closed_matrix, decentralized
    from waveabsorb.plant.modal import ModalPlant
    from waveabsorb.plant.sampled import discretize_plant
    from waveabsorb.robust.pairs_design import band_damping

    zd = discrete_controller(controller, DT)
    blocks = decentralized(zd, [1.0, 0.5])
    tip = np.cos(np.arange(12) * 1.3)  # a second pair's shapes, the same at its input and output

    def mimo(member):
        p = member.continuous
        b = np.column_stack([p.modal_input[:, 0], tip * 0.05])
        c = np.vstack([p.modal_output[0], tip * 0.05])
        both = ModalPlant(p.natural_frequencies_rad_s, p.damping_ratios, b, c,
                          np.zeros_like(c), ("a", "b"), ("s", "t"))  # fmt: skip
        return discretize_plant(both, DT).state_space()

    start = time.perf_counter()
    plants = [mimo(p) for p in grid.plants]
    build_s = time.perf_counter() - start
    omega = [p.continuous.natural_frequencies_rad_s for p in grid.plants]
    edges = [float(np.sqrt(w[2] * w[3])) for w in omega]

    def ours():
        return [band_damping(np.linalg.eigvals(closed_matrix(ss, blocks)), DT, edge)
                for ss, edge in zip(plants, edges, strict=True)]  # fmt: skip

    def floor():
        return np.linalg.eigvals(np.stack([closed_matrix(ss, blocks) for ss in plants]))

    ours_s, found = best_of(ours, 3)
    floor_s, _ = best_of(floor, 3)
    stable = [f is not None for f in found]
    least = min(float(f.min()) for f in found if f is not None and f.size)
    print(f"\ntwo pairs (2 inputs, 2 outputs), the same {len(plants)} members:")
    print(f"  build the MIMO sampled plants            {build_s:8.3f} s")
    print(f"  waveabsorb, stability + least ζ in band  {ours_s:8.3f} s")
    print(f"  stacked numpy eigvals (floor)            {floor_s:8.3f} s   "
          f"ratio {ours_s / floor_s:.2f}")  # fmt: skip
    print(f"  stable {sum(stable)} of {len(stable)}; least ζ in the band {least:.5f}")


if __name__ == "__main__":
    main()
