"""Whole-process start-up and run times of the ``waveabsorb`` command line, as a user sees them.

Each command is a fresh process (``subprocess.run``, output captured) started from a
temporary working directory: one warm-up run (so Numba's on-disk cache and the OS page
cache are warm), then N timed runs; the table gives the min and the median wall time.
The floor is ``python -c "import numpy"``, below which no Python numeric tool can start;
it is printed first, and every median is also given as a ratio to it. Beside the times:
the acceptance budget where there is one, and the heavy packages the command loads, from
one more run under ``PYTHONPROFILEIMPORTTIME=1`` (with their cumulative import times,
which the profiling inflates). ``waveabsorb`` is the console script next to this Python
(else on PATH, else ``python -m waveabsorb``); ``run`` writes into a new folder each time.

Run: ``python benchmarks/bench_startup.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from _timing import best_of

HEAVY = ("numba", "matplotlib", "control", "scipy.optimize", "scipy.signal", "pydantic", "rich")
OUT = "DIR"  # placeholder in an argv for a fresh output folder per run
TIMEOUT_S = 600.0


@dataclass(frozen=True)
class Command:
    label: str
    argv: tuple[str, ...]  # after the executable; OUT is replaced by a fresh folder
    python: bool = False  # run with this Python instead of the waveabsorb executable
    budget_s: float | None = None
    budget_x_numpy: float | None = None  # a budget as a multiple of the `import numpy` floor


COMMANDS = (
    Command('python -c "import numpy"', ("-c", "import numpy"), python=True),
    Command('python -c "import waveabsorb"', ("-c", "import waveabsorb"), True, 0.15),
    Command("waveabsorb --help", ("--help",)),
    Command("waveabsorb preset fss", ("preset", "fss")),
    Command("waveabsorb modes --json", ("modes", "--json")),
    Command("waveabsorb loop --json", ("loop", "--json"), budget_s=0.6),
    Command("waveabsorb design --json", ("design", "--json"), budget_s=0.6),
    Command("waveabsorb simulate --json", ("simulate", "--json")),
    Command("waveabsorb exact --json", ("exact", "--json")),
    Command(
        "waveabsorb run --out DIR --json",
        ("run", "--out", OUT, "--json"),
        budget_s=2.0,
        budget_x_numpy=21.0,
    ),
    Command("waveabsorb experiment --json", ("experiment", "--json")),
)


def waveabsorb_executable() -> tuple[list[str], str]:
    """The console script of this Python's environment, else on PATH, else ``-m``."""
    script = shutil.which("waveabsorb", path=str(Path(sys.executable).parent))
    script = script or shutil.which("waveabsorb")
    if script:
        return [script], f"{script} (console script)"
    return [sys.executable, "-m", "waveabsorb"], f"{sys.executable} -m waveabsorb"


def full_argv(command: Command, exe: list[str], tmp: Path, force: bool) -> list[str]:
    args = list(command.argv)
    if OUT in args:
        args[args.index(OUT)] = tempfile.mkdtemp(prefix="out-", dir=tmp)
        if force:
            args.insert(args.index("--out") + 2, "--force")
    return [sys.executable, *args] if command.python else [*exe, *args]


def launch(argv: list[str], cwd: Path, env: dict[str, str] | None = None):
    """One process; a CompletedProcess, or the reason it could not run to the end."""
    try:
        return subprocess.run(argv, cwd=cwd, env=env, capture_output=True, timeout=TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{type(exc).__name__}: {exc}".splitlines()[0]


def failure(proc) -> str | None:
    """None if the process succeeded, else its stderr's first line (a traceback's last)."""
    if isinstance(proc, str):
        return proc
    if proc.returncode == 0:
        return None
    lines = proc.stderr.decode(errors="replace").strip().splitlines()
    if not lines:
        return f"exit status {proc.returncode}, stderr empty"
    if lines[0].startswith("Traceback"):  # not a one-line CLI error: its last line says more
        return f"exit status {proc.returncode}, traceback: {lines[-1]}"
    return lines[0]


def time_command(argv_for_run, cwd: Path, runs: int) -> tuple[list[float], str | None]:
    """Wall times (s) of ``runs`` fresh processes after one warm-up, or the first failure."""
    problem = failure(launch(argv_for_run(), cwd))  # warm-up, not timed
    times: list[float] = []
    for _ in range(runs if problem is None else 0):
        argv = argv_for_run()
        elapsed, proc = best_of(lambda argv=argv: launch(argv, cwd), 1)
        problem = failure(proc)
        if problem is not None:
            break
        times.append(elapsed)
    return times, problem


def in_package(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def heavy_imports(argv: list[str], cwd: Path) -> str:
    """The heavy packages the process imports, each with the time its imports took.

    A package's time sums the cumulative times of its modules that are not imported from
    within the package itself (``matplotlib`` and, later, ``matplotlib.pyplot`` both
    count), so it includes what they pull in that was not loaded yet.
    """
    proc = launch(argv, cwd, {**os.environ, "PYTHONPROFILEIMPORTTIME": "1"})
    if isinstance(proc, str):
        return f"? ({proc})"
    entries = []  # (depth, module, cumulative µs), children before their parent
    for line in proc.stderr.decode(errors="replace").splitlines():
        fields = line.removeprefix("import time:").split("|")
        if line.startswith("import time:") and len(fields) == 3 and fields[1].strip().isdigit():
            name = fields[2].rstrip()
            depth = (len(name) - len(name.lstrip()) - 1) // 2  # "| top", "|   child"
            entries.append((depth, name.strip(), int(fields[1])))
    total_us = dict.fromkeys(HEAVY, 0)
    seen: set[str] = set()
    ancestors: list[str] = []
    for depth, module, cumulative in reversed(entries):  # parents before their children
        del ancestors[depth:]
        for package in HEAVY:
            if in_package(module, package):
                seen.add(package)
                if not any(in_package(parent, package) for parent in ancestors):
                    total_us[package] += cumulative
        ancestors.append(module)
    found = [f"{package} {total_us[package] / 1e3:.0f}ms" for package in HEAVY if package in seen]
    return ", ".join(found) or "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs per command (default 5)")
    runs = parser.parse_args().runs
    if runs < 1:
        parser.error("--runs must be at least 1")
    exe, exe_text = waveabsorb_executable()
    with tempfile.TemporaryDirectory(prefix="waveabsorb-startup-") as tmp_name:
        tmp = Path(tmp_name)
        run_help = launch([*exe, "run", "--help"], tmp)
        force = not isinstance(run_help, str) and b"--force" in run_help.stdout
        print(f"python     : {sys.executable} ({sys.version.split()[0]}), {os.cpu_count()} CPUs")
        print(f"waveabsorb : {exe_text}")
        print(
            f"method     : each command a fresh process from a temporary working directory; "
            f"1 warm-up run (Numba's on-disk cache and the OS page cache warm), then {runs} "
            f"timed; `run --out DIR`: a new empty DIR each run{' with --force' if force else ''}"
        )
        print(
            "heavy      : packages imported, with the time their imports took under "
            "-X importtime (inflated by the profiling; nested packages counted in both)"
        )
        print(
            f"\n{'command':34s} {'min_s':>7s} {'median_s':>8s} {'x_numpy':>7s} "
            f"{'budget_s':>8s} {'meets':>5s}  heavy modules loaded"
        )
        floor = None
        for command in COMMANDS:

            def argv_for_run(command=command):
                return full_argv(command, exe, tmp, force)

            times, problem = time_command(argv_for_run, tmp, runs)
            heavy = heavy_imports(argv_for_run(), tmp)
            budget = f"{command.budget_s:8.2f}" if command.budget_s is not None else f"{'-':>8s}"
            if problem is not None:
                print(f"{command.label:34s} FAILED: {problem}  [{heavy}]")
                continue
            median = statistics.median(times)
            floor = median if command is COMMANDS[0] else floor
            ratio = f"{median / floor:7.2f}" if floor else f"{'n/a':>7s}"
            meets = "-"
            checks = []
            if command.budget_s is not None:
                checks.append(median <= command.budget_s)
            if command.budget_x_numpy is not None and floor:
                checks.append(median / floor <= command.budget_x_numpy)
            if checks:
                meets = "yes" if all(checks) else "NO"
            print(
                f"{command.label:34s} {min(times):7.3f} {median:8.3f} {ratio} {budget} "
                f"{meets:>5s}  {heavy}"
            )
    print(
        '\nx_numpy: median / median of `python -c "import numpy"`; meets: median <= budget_s '
        "and, for run, x_numpy <= 21."
        "\nWall times of single runs vary by tens of percent (about ±30 % on a 2-core machine)."
    )


if __name__ == "__main__":
    main()
