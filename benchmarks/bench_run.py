"""What ``waveabsorb run`` spends its time on, and what the forked workers save.

Each measurement is a fresh process (as a user runs it), median of N after one warm-up:

* ``python -c "import numpy"``: the floor no numeric Python tool starts below;
* ``run`` as shipped: two forked workers import matplotlib and draw the nine figures while
  the main process computes (the exact beam's modes for the report among it);
* ``run`` serial: the same code with forking disabled (every figure drawn in the main
  process, one after the other), the strongest baseline without a second core;

and, for one shipped run, the main process's timeline: the wall time at which each step
starts (imports and configuration, the main job's computations, the exact beam, the
report's loop, the wait for the figures, the HTML and JSON, the files).

Run: ``python benchmarks/bench_run.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time

TIMELINE = r"""
import sys, time
t0 = time.perf_counter()
marks = []
def mark(text):
    marks.append((time.perf_counter() - t0, text))
if SERIAL:
    import waveabsorb.report.parallel as parallel
    parallel.can_fork = lambda: False
from waveabsorb.cli import main
import waveabsorb.report.full_report as full_report
original = full_report.build_report
def build_report(*args, progress=None, **kwargs):
    mark("configuration read")
    return original(*args, progress=mark, **kwargs)
full_report.build_report = build_report
import waveabsorb.report.html as html
original_html = html.report_html
def report_html(built):
    mark("figures in; HTML")
    return original_html(built)
html.report_html = report_html
import waveabsorb.cli.run as run
run.report_html = report_html
run.build_report = build_report
status = main(["run", "--out", sys.argv[1], "--json"])
mark("files written")
for t, text in marks:
    sys.stderr.write(f"TIMELINE {t:7.3f} {text}\n")
"""


def timed(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, capture_output=True, check=True)
    return time.perf_counter() - start


def run_argv(serial: bool) -> list[str]:
    out = tempfile.mkdtemp(prefix="bench-run-") + "/out"
    code = TIMELINE.replace("SERIAL", repr(serial))
    return [sys.executable, "-c", code, out]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    runs = parser.parse_args().runs
    cases = {
        'python -c "import numpy"': lambda: [sys.executable, "-c", "import numpy"],
        "run (two forked workers)": lambda: run_argv(False),
        "run (serial, no fork)": lambda: run_argv(True),
    }
    times: dict[str, list[float]] = {name: [] for name in cases}
    for argv in cases.values():  # warm-up: page cache, Numba cache
        timed(argv())
    for _ in range(runs):  # interleaved, so that a slow spell of the machine hits all
        for name, argv in cases.items():
            times[name].append(timed(argv()))
    floor = statistics.median(times['python -c "import numpy"'])
    print(f"{'case':28s} {'median_s':>8s} {'min_s':>7s} {'x_numpy':>7s}")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"{name:28s} {median:8.3f} {min(values):7.3f} {median / floor:7.2f}")
    shipped = statistics.median(times["run (two forked workers)"])
    serial = statistics.median(times["run (serial, no fork)"])
    print(f"\nserial / shipped: {serial / shipped:.2f}x")
    result = subprocess.run(run_argv(False), capture_output=True, text=True, check=True)
    print("\nmain process timeline of one shipped run (s since start; steps as they begin):")
    previous = 0.0
    for line in result.stderr.splitlines():
        if line.startswith("TIMELINE"):
            _, t, text = line.split(maxsplit=2)
            print(f"  {float(t):6.3f}  (+{float(t) - previous:5.3f})  {text}")
            previous = float(t)


if __name__ == "__main__":
    main()
