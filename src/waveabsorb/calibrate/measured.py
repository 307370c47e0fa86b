"""Measured modes: the small file a calibration is fitted to.

CSV with a header row ``mode,frequency_hz[,damping_ratio][,weight]``::

    mode,frequency_hz,damping_ratio
    1,0.95,3.7e-3
    2,17.0,3.9e-3

or the same as TOML, an array of tables ``[[modes]]`` with those keys. ``mode`` is the
elastic mode number (1 = the lowest non-rigid mode); ``weight`` (default 1) multiplies the
squared relative residual of that frequency, e.g. 1/σ² for a relative uncertainty σ.

Measured mode shapes (TOML only) pair the modes by MAC instead of by number: a top-level
``shape_dofs = ["w:7", "w:8", ...]`` names where the shape was measured (``w:N``,
``theta:N`` at beam node N, ``tip``) and each mode gives ``shape = [...]`` there (any
scale, any sign). ``mode`` is then only a label.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from waveabsorb._checks import read_input_text

COLUMNS = ("mode", "frequency_hz", "damping_ratio", "weight")
SHAPE = "shape"
MAX_SHAPE_DOFS = 1000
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
    shape: tuple[float, ...] | None = None
    shape_dofs: tuple[str, ...] = ()


def check_modes(
    rows: list[dict[str, object]], source: str, shape_dofs: tuple[str, ...] = ()
) -> tuple[MeasuredMode, ...]:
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
        unknown = [key for key in row if key not in (*COLUMNS, SHAPE)]
        if unknown:
            raise ValueError(
                f"{source}: unknown column {unknown[0]!r} (columns: {', '.join(COLUMNS)})"
            )
        for key in REQUIRED:
            if row.get(key) is None:
                raise ValueError(f"{source}: row {number} has no {key}")
        try:
            values = {
                k: None if v is None else float(v)  # type: ignore[arg-type]
                for k, v in row.items()
                if k != SHAPE
            }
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
        shape = _check_shape(row.get(SHAPE), shape_dofs, f"{source}: mode {int(mode)}")
        found.append(MeasuredMode(int(mode), frequency, zeta, weight, shape, shape_dofs))
    numbers = [m.mode for m in found]
    if len(set(numbers)) != len(numbers):
        twice = next(n for n in numbers if numbers.count(n) > 1)
        raise ValueError(f"{source}: mode {twice} is listed twice")
    return tuple(sorted(found, key=lambda m: m.mode))


def _check_shape(shape, dofs: tuple[str, ...], where: str) -> tuple[float, ...] | None:
    """A measured shape: one finite number per shape DOF, not all zero; ``None`` if absent."""
    if shape is None:
        if dofs:
            raise ValueError(f"{where}: shape_dofs is given, so every mode needs a shape")
        return None
    if not dofs:
        raise ValueError(f"{where}: a shape needs shape_dofs (where it was measured)")
    if not isinstance(shape, list) or len(shape) != len(dofs):
        raise ValueError(f"{where}: shape must list {len(dofs)} numbers, one per shape_dofs")
    if any(isinstance(v, bool) or not isinstance(v, int | float) for v in shape):
        raise ValueError(f"{where}: shape must be numbers")
    values = tuple(float(v) for v in shape)
    if not all(math.isfinite(v) for v in values) or not any(values):
        raise ValueError(f"{where}: shape must be finite and not all zero")
    return values


def parse_measured(text: str, source: str) -> tuple[MeasuredMode, ...]:
    """Measured modes from CSV or TOML text (TOML if it has a ``[[modes]]`` table)."""
    if "[[modes]]" in text:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{source}: malformed TOML: {exc}") from None
        extra = [key for key in data if key not in ("modes", "shape_dofs")]
        if extra:
            raise ValueError(f"{source}: unknown key {extra[0]!r} (only [[modes]], shape_dofs)")
        rows = data["modes"]
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise ValueError(f"{source}: modes must be an array of tables [[modes]]")
        dofs = data.get("shape_dofs", [])
        if not isinstance(dofs, list) or not all(isinstance(d, str) for d in dofs):
            raise ValueError(f"{source}: shape_dofs must be a list of names such as 'w:7'")
        if len(dofs) > MAX_SHAPE_DOFS or len(set(dofs)) != len(dofs):
            raise ValueError(
                f"{source}: shape_dofs must be at most {MAX_SHAPE_DOFS} distinct names"
            )
        return check_modes(rows, source, tuple(dofs))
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
