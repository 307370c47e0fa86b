"""Measured records: time,signal CSV files and the checks every record passes (increasing,
evenly sampled, finite, long enough)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

MIN_SAMPLES = 32
"""Shortest record accepted."""


def check_record(time_s, signal) -> tuple[np.ndarray, np.ndarray]:
    """Validate a record: 1-D, equal lengths, finite, strictly increasing uniform time."""
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or x.ndim != 1 or t.size != x.size:
        raise ValueError(f"time and signal must be 1-D of equal length (got {t.shape}, {x.shape})")
    if t.size < MIN_SAMPLES:
        raise ValueError(f"record too short: {t.size} samples (need at least {MIN_SAMPLES})")
    for name, values in (("time", t), ("signal", x)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{name} has NaN or infinite values (first at row {bad[0]})")
    steps = np.diff(t)
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ValueError(f"time is not strictly increasing (at row {row}: {t[row]!r})")
    if np.max(np.abs(steps - steps.mean())) > 1e-3 * steps.mean():
        raise ValueError("time is not uniformly sampled (steps differ by more than 0.1 %)")
    if np.ptp(x) == 0:
        raise ValueError("no decay: the signal is constant")
    return t, x


def read_record(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a ``time,signal`` CSV (comma-separated, one header line optional).

    Extra columns are ignored; the first two are time (s) and the signal (any unit).
    """
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"record file not found: {file}")
    try:
        lines = [ln.strip() for ln in file.read_text("utf-8").splitlines() if ln.strip()]
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot read {file}: {exc}") from None
    if not lines:
        raise ValueError(f"{file}: the file is empty")
    rows = [ln.split(",") for ln in lines]
    if _is_header(rows[0]):
        rows = rows[1:]
    if not rows:
        raise ValueError(f"{file}: no data rows after the header")
    if any(len(r) < 2 for r in rows):
        row = next(i for i, r in enumerate(rows) if len(r) < 2)
        raise ValueError(f"{file}: need two columns time,signal (row {row + 1} has one)")
    try:
        data = np.array([[float(r[0]), float(r[1])] for r in rows])
    except ValueError as exc:
        raise ValueError(f"{file}: not a number: {exc}") from None
    try:
        return check_record(data[:, 0], data[:, 1])
    except ValueError as exc:
        raise ValueError(f"{file}: {exc}") from None


def _is_header(cells: list[str]) -> bool:
    try:
        [float(c) for c in cells[:2]]
    except ValueError:
        return True
    return False
