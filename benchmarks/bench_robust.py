"""A robustness campaign at scale: 10,000 perturbed designs of the 16-mode FSS loop at
100 Hz, each with its own modal analysis, closed-loop poles and gain margin, end to end
(points, Dask local cluster, Parquet, summary) — against the same campaign run serially in
one process, the strongest baseline without a distributed engine.

Run: ``python benchmarks/bench_robust.py [--samples N]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from waveabsorb.config import default_beam
from waveabsorb.loop.setup import LoopSettings
from waveabsorb.robust.campaign import run_campaign
from waveabsorb.robust.uncertainty import parse_uncertain

LOOP = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": 0.01, "delay_s": 0.0}
SPECS = ("youngs_modulus_pa=±7%", "lumped_masses[0].mass_kg=±10%",
         "damping_ratio=normal(0.0036,0.0004)", "gain=0.5:12")  # fmt: skip


def campaign(samples: int, scheduler: str) -> tuple[float, object]:
    beam = default_beam()
    uncertain = tuple(parse_uncertain(s, beam, LOOP) for s in SPECS)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        summary = run_campaign(
            beam, LoopSettings(), uncertain, samples=samples, scheduler=scheduler,
            folder=folder, chunk_size=250, refine=False,
        )  # fmt: skip
        return time.perf_counter() - start, summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=10_000)
    args = parser.parse_args()
    serial_n = max(200, args.samples // 20)
    campaign(50, "serial")  # warm: Numba's cached kernels and the imports, once per process
    t_serial, _ = campaign(serial_n, "serial")
    per_design = t_serial / serial_n
    t_cluster, summary = campaign(args.samples, "processes")
    print(f"{args.samples} designs ({len(SPECS)} uncertain parameters), 16 modes, 100 Hz")
    print(f"serial, one process: {per_design * 1e3:.2f} ms per design "
          f"(→ {per_design * args.samples:.1f} s for {args.samples})")  # fmt: skip
    print(f"Dask local cluster, end to end: {t_cluster:.1f} s "
          f"({t_cluster / args.samples * 1e3:.2f} ms per design)")  # fmt: skip
    print(f"ratio serial / cluster: {per_design * args.samples / t_cluster:.2f}x")
    print(f"P(unstable) = {summary.probability_unstable:.4f} "
          f"(95 %: {summary.probability_unstable_ci[0]:.4f}–"
          f"{summary.probability_unstable_ci[1]:.4f})")  # fmt: skip


if __name__ == "__main__":
    main()
