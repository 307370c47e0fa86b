"""Record the JSON output of every command on the built-in beam (the behaviour reference).

Run from the repository root with the package installed: ``python
tests/references/record_cli_golden.py``. The recorded file, ``cli_golden.json``, was made on
main at commit 63c3485 (before the package was reshaped into one folder per layer); the
test ``tests/test_cli_golden.py`` checks that every command still prints the same numbers.
"""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
from pathlib import Path

from waveabsorb.cli import main

HERE = Path(__file__).parent

#: (name, argv); ``{out}`` is replaced by a fresh temporary folder, ``{csv}`` by the record.
COMMANDS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("modes", ("modes", "--json")),
    ("modes_shapes", ("modes", "--count", "3", "--shapes", "--json")),
    ("loop", ("loop", "--json")),
    ("loop_sweep", ("loop", "--law", "derivative-filter", "--gain-sweep", "0:2:5", "--json")),
    (
        "loop_sqrt_refined",
        (
            "loop",
            "--law",
            "sqrt",
            "--approximation",
            "refined-oustaloup",
            "--order",
            "4",
            "--band",
            "0.5:500",
            "--gain",
            "2",
            "--json",
        ),
    ),
    ("loop_tustin", ("loop", "--plant-discretization", "tustin", "--modes", "6", "--json")),
    ("loop_integral", ("loop", "--law", "integral", "--gain", "0.3", "--json")),
    (
        "loop_rational",
        (
            "loop",
            "--law",
            "rational",
            "--zeros",
            "-1",
            "--poles",
            "-10,-20",
            "--gain",
            "50",
            "--json",
        ),
    ),
    ("loop_thesis", ("loop", "--convention", "thesis", "--law", "sqrt-filter", "--json")),
    (
        "loop_thesis_derivative",
        ("loop", "--convention", "thesis", "--law", "derivative-filter", "--json"),
    ),
    ("loop_continuous", ("loop", "--continuous", "--json")),
    ("simulate", ("simulate", "--json")),
    (
        "simulate_derivative",
        (
            "simulate",
            "--law",
            "derivative-filter",
            "--gain",
            "0.5",
            "--disturbance-hz",
            "2",
            "--json",
        ),
    ),
    ("approximation", ("approximation", "--json")),
    ("approximation_alpha", ("approximation", "--alpha", "0.3", "--order", "4", "--json")),
    ("design", ("design", "--json")),
    ("exact", ("exact", "--count", "5", "--json")),
    ("exact_gain", ("exact", "--count", "4", "--gain", "2", "--law", "sqrt-filter", "--json")),
    ("run", ("run", "--out", "{out}", "--json")),
    ("experiment", ("experiment", "--json")),
    ("identify", ("identify", "{csv}", "--json")),
    (
        "identify_highpass",
        ("identify", "{csv}", "--mode-hz", "17", "--highpass-hz", "14", "--json"),
    ),
    ("preset", ("preset", "fss", "--json")),
)


def decay_record(path: Path) -> None:
    """Two decaying modes (1 Hz, ζ = 0.004; 17 Hz, ζ = 0.006) sampled at 200 Hz, 40 s."""
    import numpy as np

    t = np.arange(8000) / 200.0
    x = np.exp(-0.004 * 2 * np.pi * t) * np.cos(2 * np.pi * t)
    x += 0.3 * np.exp(-0.006 * 2 * np.pi * 17 * t) * np.cos(2 * np.pi * 17 * t)
    rows = "".join(f"{a:.9f},{b:.12g}\n" for a, b in zip(t, x, strict=True))
    path.write_text("time_s,signal\n" + rows)


def run_command(argv: tuple[str, ...], folder: Path) -> dict:
    out = folder / "out"
    csv = folder / "decay.csv"
    if not csv.exists():
        decay_record(csv)
    args = [a.replace("{out}", str(out)).replace("{csv}", str(csv)) for a in argv]
    stream = io.StringIO()
    with contextlib.redirect_stdout(stream):
        status = main(args)
    if status != 0:
        raise RuntimeError(f"{argv} exited {status}")
    return json.loads(stream.getvalue())


def record() -> dict:
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, argv in COMMANDS:
            folder = Path(tmp) / name
            folder.mkdir()
            results[name] = {"argv": list(argv), "output": run_command(argv, folder)}
    return results


if __name__ == "__main__":
    (HERE / "cli_golden.json").write_text(json.dumps(record(), indent=1) + "\n")
