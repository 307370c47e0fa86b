"""Measured modes: the small file a calibration is fitted to.

CSV with a header row ``mode,frequency_hz[,damping_ratio][,weight]``::

    mode,frequency_hz,damping_ratio
    1,0.95,3.7e-3
    2,17.0,3.9e-3

or the same as TOML, an array of tables ``[[modes]]`` with those keys. ``mode`` is the
elastic mode number (1 = the lowest non-rigid mode); ``weight`` (default 1) multiplies the
squared relative residual of that frequency, e.g. 1/σ² for a relative uncertainty σ.

Values follow a config's number rules (:data:`waveabsorb.beam.description.Real`): a number
is a TOML integer or float — never ``true`` or a string such as ``"0.95"`` — and finite;
``mode`` is an integer (``1``, not ``1.0``). A CSV cell is read as the decimal it spells
(``2``, ``0.95``, ``.5``, ``1e-3``), so the same rules apply to it. A refusal names the
file, the row (``modes.0`` in TOML, ``line 3`` in CSV) and the key.

Measured mode shapes (TOML only) pair the modes by MAC instead of by number: a top-level
``shape_dofs = ["w:7", "w:8", ...]`` names where the shape was measured (``w:N``,
``theta:N`` at beam node N, ``tip``) and each mode gives ``shape = [...]`` there (any
scale, any sign). ``mode`` is then only a label.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from waveabsorb._checks import describe_validation_error, read_input_text, shown
from waveabsorb.beam.description import Real

COLUMNS = ("mode", "frequency_hz", "damping_ratio", "weight")
SHAPE = "shape"
MAX_SHAPE_DOFS = 1000
REQUIRED = ("mode", "frequency_hz")
MAX_BYTES = 1 << 20
MAX_MODE = 50
MAX_FREQUENCY_HZ = 1e9
"""Highest measured frequency (Hz): the design grid's bound, above any structure's modes
(a MEMS cantilever's are MHz); 1e308 Hz had been fitted as a residual of −100 %, exit 0."""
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


class _Row(BaseModel):
    """A row's values under the config's number rules (:data:`~waveabsorb.beam.description.Real`
    and its strict integers): a number is a TOML integer or float, never ``true`` or a
    string such as ``"0.95"``; NaN and infinity are refused; ``mode`` is an integer."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    mode: int = Field(strict=True)
    frequency_hz: Real
    damping_ratio: Real | None = None
    weight: Real | None = None
    shape: list[Real] | None = None


def _check_count(count: int, source: str) -> None:
    if count > MAX_MODE:
        raise ValueError(
            f"{source}: {count} measured modes; at most {MAX_MODE} (modes 1..{MAX_MODE}, each "
            "listed once)"
        )


def _check_columns(row: dict[str, object], source: str, place: str) -> None:
    """Every key a known column, and the required ones given (an empty cell is ``None``)."""
    unknown = [key for key in row if key not in (*COLUMNS, SHAPE)]
    if unknown:
        raise ValueError(f"{source}: unknown column {unknown[0]!r} (columns: {', '.join(COLUMNS)})")
    for key in REQUIRED:
        if row.get(key) is None:
            raise ValueError(f"{source}: {place} has no {key}")


def _typed(row: dict[str, object], where: str) -> _Row:
    try:
        return _Row.model_validate(row)
    except ValidationError as exc:
        raise ValueError(f"{where}{describe_validation_error(exc)}") from None


def check_modes(
    rows: list[dict[str, object]],
    source: str,
    shape_dofs: tuple[str, ...] = (),
    places: list[str] | None = None,
) -> tuple[MeasuredMode, ...]:
    """Validate rows of ``{column: value}`` (see the module docstring) into measured modes.

    ``places`` names each row in messages (``modes.0`` for a TOML table, ``line 3`` for a
    CSV line; default ``row 1``, ``row 2``, …).

    Raises
    ------
    ValueError
        Unknown or missing columns, a value that is not a number (a boolean, a string,
        NaN or infinity; a mode that is not an integer), a mode number that is not 1..50
        or repeats, a frequency that is not positive, a damping ratio outside [0, 1), a
        weight ≤ 0. The message names the file, the row and the key.
    """
    if not rows:
        raise ValueError(f"{source}: no measured modes")
    _check_count(len(rows), source)
    places = places or [f"row {number}" for number in range(1, len(rows) + 1)]
    found = []
    for row, place in zip(rows, places, strict=True):
        _check_columns(row, source, place)
        separator = "." if place.startswith("modes.") else ": "
        values = _typed({k: v for k, v in row.items() if v is not None}, source + ": " + place
                        + separator)  # fmt: skip
        mode = values.mode
        if not 1 <= mode <= MAX_MODE:
            raise ValueError(
                f"{source}: {place}: mode must be an integer 1..{MAX_MODE} (got {mode})"
            )
        frequency = values.frequency_hz
        if not frequency > 0.0:
            raise ValueError(
                f"{source}: mode {mode}: a natural frequency must be positive "
                f"(got frequency_hz = {shown(frequency)})"
            )
        if frequency > MAX_FREQUENCY_HZ:
            raise ValueError(
                f"{source}: mode {mode}: frequency_hz must be at most {MAX_FREQUENCY_HZ:g} Hz "
                f"(got {shown(frequency)})"
            )
        zeta = values.damping_ratio
        if zeta is not None and not 0.0 <= zeta < 1.0:
            raise ValueError(
                f"{source}: mode {mode}: damping_ratio must be in [0, 1) (got {shown(zeta)})"
            )
        weight = 1.0 if values.weight is None else values.weight
        if not weight > 0.0:
            raise ValueError(
                f"{source}: mode {mode}: weight must be positive (got {shown(weight)})"
            )
        shape = _check_shape(values.shape, shape_dofs, f"{source}: mode {mode}")
        found.append(MeasuredMode(mode, frequency, zeta, weight, shape, shape_dofs))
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
    """Measured modes from CSV or TOML text (TOML if it has a ``[[modes]]`` table or is a
    TOML document with keys, such as ``modes = [{mode = 1, frequency_hz = 0.95}]``)."""
    data = _toml(text, source)
    if data:
        extra = [key for key in data if key not in ("modes", "shape_dofs")]
        if extra:
            raise ValueError(f"{source}: unknown key {extra[0]!r} (only [[modes]], shape_dofs)")
        rows = data.get("modes")
        if rows is None:
            raise ValueError(f"{source}: no [[modes]] table")
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise ValueError(f"{source}: modes must be an array of tables [[modes]]")
        dofs = data.get("shape_dofs", [])
        if not isinstance(dofs, list) or not all(isinstance(d, str) for d in dofs):
            raise ValueError(f"{source}: shape_dofs must be a list of names such as 'w:7'")
        if len(dofs) > MAX_SHAPE_DOFS or len(set(dofs)) != len(dofs):
            raise ValueError(
                f"{source}: shape_dofs must be at most {MAX_SHAPE_DOFS} distinct names"
            )
        return check_modes(rows, source, tuple(dofs), [f"modes.{k}" for k in range(len(rows))])
    lines = [(number, line.strip()) for number, line in enumerate(text.splitlines(), start=1)]
    lines = [(number, line) for number, line in lines if line and not line.startswith("#")]
    if not lines:
        raise ValueError(f"{source}: the file is empty")
    header = [cell.strip() for cell in lines[0][1].split(",")]
    if len(set(header)) != len(header):
        raise ValueError(f"{source}: a column is named twice in the header {lines[0][1]!r}")
    _check_count(len(lines) - 1, source)  # before reading them
    rows, places = [], []
    for number, line in lines[1:]:
        cells = [cell.strip() for cell in line.split(",")]
        if len(cells) != len(header):
            raise ValueError(
                f"{source}: line {number} has {len(cells)} cells for {len(header)} columns"
            )
        rows.append({k: _cell(v) for k, v in zip(header, cells, strict=True)})
        places.append(f"line {number}")
    if not rows:  # an empty table still names its columns: check those first
        _check_columns(dict.fromkeys(header, ""), source, "the header")
    return check_modes(rows, source, (), places)


# ASCII digits only: Python's \d and float() also read "١" or "１" as 1.
_INTEGER = re.compile(r"[+-]?\d{1,18}", re.A)  # a 64-bit integer; longer ones are floats
_DECIMAL = re.compile(
    r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:nan|inf|infinity)", re.I | re.A
)


def _cell(text: str) -> object:
    """A CSV cell as the value it spells: an integer (``2``), a float (``0.95``, ``.5``,
    ``1e-3``; ``nan`` and ``inf`` too, which the number rules then refuse), ``None`` for an
    empty cell, else the text itself (``true`` is not a number)."""
    if text == "":
        return None
    if _INTEGER.fullmatch(text):
        return int(text)
    if _DECIMAL.fullmatch(text):
        return float(text)
    return text


def _toml(text: str, source: str) -> dict | None:
    """The TOML document of a measured file, or ``None`` for CSV text (which is no TOML)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        if "[[modes]]" in text:
            raise ValueError(f"{source}: malformed TOML: {exc}") from None
        return None
    except RecursionError:  # tomllib recurses once per nesting level
        raise ValueError(f"{source}: arrays or tables nested too deeply") from None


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
