"""Measured records: time,signal CSV files and the checks every record passes (increasing,
evenly sampled, finite, long enough)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from waveabsorb._checks import read_input_text, shown

MIN_SAMPLES = 32
"""Shortest record accepted."""


def check_record(time_s, signal) -> tuple[np.ndarray, np.ndarray]:
    """Validate a record: 1-D, equal lengths, finite, strictly increasing uniform time."""
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or x.ndim != 1 or t.size != x.size:
        raise ValueError(
            f"time and signal must be 1-D of equal length (got shapes {shown(t.shape)} and "
            f"{shown(x.shape)})"
        )
    if t.size < MIN_SAMPLES:
        raise ValueError(f"record too short: {t.size} samples (need at least {MIN_SAMPLES})")
    for name, values in (("time", t), ("signal", x)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{name} has NaN or infinite values (first at row {bad[0]})")
    steps = np.diff(t)
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ValueError(f"time is not strictly increasing (at row {row}: {shown(t[row])})")
    if np.max(np.abs(steps - steps.mean())) > 1e-3 * steps.mean():
        raise ValueError("time is not uniformly sampled (steps differ by more than 0.1 %)")
    if np.ptp(x) == 0:
        raise ValueError("no decay: the signal is constant")
    return t, x


MAX_RECORD_BYTES = 128 << 20
"""Largest record file read (128 MiB)."""
MAX_LINE_CHARACTERS = 1000
MAX_RECORD_ROWS = 2_000_000
"""Longest record identified: two million samples take about 4 s and 600 MB."""


def read_record(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a ``time,signal`` CSV (comma-separated, one header line optional).

    Parameters
    ----------
    path
        The file (a pipe such as ``/dev/stdin`` too), or ``-`` for standard input. Extra
        columns are ignored; the first two are time (s) and the signal (any unit).

    Returns
    -------
    time_s, signal
        The checked record (see :func:`check_record`), ``(n,)`` each.
    """
    text, name = read_input_text(path, MAX_RECORD_BYTES, "record file")
    lines = text.splitlines()
    longest = max((len(line) for line in lines), default=0)
    if longest > MAX_LINE_CHARACTERS:
        raise ValueError(
            f"{name}: a line of {longest} characters (at most {MAX_LINE_CHARACTERS}: a record "
            "has a few numbers per line)"
        )
    first = next((line for line in lines if line.strip()), None)
    if first is None:
        raise ValueError(f"{name}: the file is empty")
    header = _is_header(first.split(","))
    import warnings

    try:
        # NumPy's C parser (a quarter of a second for two million rows); the row-by-row
        # reader below only runs to say which row is wrong.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data": said below
            data = np.loadtxt(
                lines, delimiter=",", usecols=(0, 1), ndmin=2, comments=None,
                skiprows=lines.index(first) + 1 if header else 0,
            )  # fmt: skip
    except ValueError:
        data = _rows(lines, header, name)
    if data.shape[0] == 0:
        raise ValueError(f"{name}: no data rows after the header")
    if data.shape[0] > MAX_RECORD_ROWS:
        raise ValueError(
            f"{name}: {data.shape[0]} rows is more than {MAX_RECORD_ROWS} (decimate the record)"
        )
    try:
        return check_record(data[:, 0], data[:, 1])
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def _rows(lines: list[str], header: bool, name: str) -> np.ndarray:
    """Row by row, naming the first bad row (1-based line number in the file)."""
    values = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        if header:
            header = False
            continue
        cells = line.split(",")
        if len(cells) < 2:
            raise ValueError(f"{name}: need two columns time,signal (line {number} has one)")
        try:
            values.append((float(cells[0]), float(cells[1])))
        except ValueError:
            raise ValueError(
                f"{name}: line {number} is not two numbers ({line.strip()[:40]!r})"
            ) from None
    return np.array(values, dtype=float).reshape(-1, 2)


def _is_header(cells: list[str]) -> bool:
    try:
        [float(c) for c in cells[:2]]
    except ValueError:
        return True
    return False
