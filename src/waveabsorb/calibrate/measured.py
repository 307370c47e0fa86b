"""Measured modes: the small file a calibration is fitted to.

CSV with a header row ``mode,frequency_hz[,damping_ratio][,weight]``::

    mode,frequency_hz,damping_ratio
    1,0.95,3.7e-3
    2,17.0,3.9e-3

or the same as TOML, an array of tables ``[[modes]]`` with those keys. ``mode`` is the
elastic mode number (1 = the lowest non-rigid mode); ``weight`` (default 1) multiplies the
squared relative residual of that frequency, e.g. 1/σ² for a relative uncertainty σ.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from waveabsorb._checks import read_input_text

COLUMNS = ("mode", "frequency_hz", "damping_ratio", "weight")
REQUIRED = ("mode", "frequency_hz")
MAX_BYTES = 1 << 20
MAX_MODE = 50
"""Highest mode number accepted (the exact model's mode bound, docs/limits.md)."""


@dataclass(frozen=True)
class MeasuredMode:
    """One measured mode: number, natural frequency (Hz), damping ratio (or None), weight."""

    mode: int
    frequency_hz: float
    damping_ratio: float | None
    weight: float


def check_modes(rows: list[dict[str, object]], source: str) -> tuple[MeasuredMode, ...]:
    """Validate rows of ``{column: value}`` (see the module docstring) into measured modes.

    Raises
    ------
    ValueError
        Unknown or missing columns, a mode number that is not 1..50 or repeats, a
        frequency that is not positive, a damping ratio outside [0, 1), a weight ≤ 0.
    """
    if not rows:
        raise ValueError(f"{source}: no measured modes")
    found = []
    for number, row in enumerate(rows, start=1):
        unknown = [key for key in row if key not in COLUMNS]
        if unknown:
            raise ValueError(
                f"{source}: unknown column {unknown[0]!r} (columns: {', '.join(COLUMNS)})"
            )
        for key in REQUIRED:
            if row.get(key) is None:
                raise ValueError(f"{source}: row {number} has no {key}")
        try:
            values = {k: None if v is None else float(v) for k, v in row.items()}  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ValueError(f"{source}: row {number} is not numbers ({row})") from None
        mode = values["mode"]
        if not (float(mode).is_integer() and 1 <= mode <= MAX_MODE):
            raise ValueError(
                f"{source}: row {number}: mode must be an integer 1..{MAX_MODE} (got {row['mode']})"
            )
        frequency = values["frequency_hz"]
        if not (math.isfinite(frequency) and frequency > 0.0):
            raise ValueError(
                f"{source}: mode {int(mode)}: a natural frequency must be positive "
                f"(got {frequency:g} Hz)"
            )
        zeta = values.get("damping_ratio")
        if zeta is not None and not (math.isfinite(zeta) and 0.0 <= zeta < 1.0):
            raise ValueError(
                f"{source}: mode {int(mode)}: damping_ratio must be in [0, 1) (got {zeta:g})"
            )
        weight = values.get("weight")
        weight = 1.0 if weight is None else weight
        if not (math.isfinite(weight) and weight > 0.0):
            raise ValueError(
                f"{source}: mode {int(mode)}: weight must be positive (got {weight:g})"
            )
        found.append(MeasuredMode(int(mode), frequency, zeta, weight))
    numbers = [m.mode for m in found]
    if len(set(numbers)) != len(numbers):
        twice = next(n for n in numbers if numbers.count(n) > 1)
        raise ValueError(f"{source}: mode {twice} is listed twice")
    return tuple(sorted(found, key=lambda m: m.mode))


def parse_measured(text: str, source: str) -> tuple[MeasuredMode, ...]:
    """Measured modes from CSV or TOML text (TOML if it has a ``[[modes]]`` table)."""
    if "[[modes]]" in text:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{source}: malformed TOML: {exc}") from None
        extra = [key for key in data if key != "modes"]
        if extra:
            raise ValueError(f"{source}: unknown table {extra[0]!r} (only [[modes]])")
        rows = data["modes"]
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise ValueError(f"{source}: modes must be an array of tables [[modes]]")
        return check_modes(rows, source)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    lines = [line for line in lines if not line.startswith("#")]
    if not lines:
        raise ValueError(f"{source}: the file is empty")
    header = [cell.strip() for cell in lines[0].split(",")]
    if len(set(header)) != len(header):
        raise ValueError(f"{source}: a column is named twice in the header {lines[0]!r}")
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        cells = [cell.strip() for cell in line.split(",")]
        if len(cells) != len(header):
            raise ValueError(
                f"{source}: line {number} has {len(cells)} cells for {len(header)} columns"
            )
        rows.append({k: (v if v != "" else None) for k, v in zip(header, cells, strict=True)})
    if not rows:  # an empty table still names its columns: check those first
        check_modes([dict.fromkeys(header, "1")], source)
    return check_modes(rows, source)


def read_measured(path: str | Path) -> tuple[MeasuredMode, ...]:
    """Read a measured-modes file (CSV or TOML, module docstring), ``-`` for stdin."""
    text, source = read_input_text(path, MAX_BYTES, "measured file")
    return parse_measured(text, source)


MEASURED_PRESETS = ("fss-table3",)


def measured_preset(name: str) -> str:
    """A built-in measured file, as CSV text: ``fss-table3`` is the thesis' Table 3 (the FSS
    beam's free decays: 0.95 Hz, ζ 3.7e-3; 17.0 Hz, ζ 3.9e-3), from
    :data:`waveabsorb.experiment.published.PUBLISHED`."""
    from waveabsorb.experiment.published import PUBLISHED

    if name not in MEASURED_PRESETS:
        raise ValueError(
            f"unknown measured preset {name!r} (available: {', '.join(MEASURED_PRESETS)})"
        )
    rows = [f"{r.mode},{r.frequency_hz!r},{r.damping_ratio!r}" for r in PUBLISHED.free_decay]
    return "\n".join(["mode,frequency_hz,damping_ratio", *rows]) + "\n"


def load_measured(spec: str | Path) -> tuple[MeasuredMode, ...]:
    """A measured file (:func:`read_measured`) or ``preset:NAME`` (:func:`measured_preset`)."""
    text = str(spec)
    if text.startswith("preset:"):
        return parse_measured(measured_preset(text.removeprefix("preset:")), text)
    return read_measured(spec)
