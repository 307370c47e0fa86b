"""Argument checks shared by the public functions (each raises ValueError naming the
argument), small array utilities, and numbers in messages as plain numbers."""

from __future__ import annotations

import re
from collections.abc import Iterable

import numpy as np

MAX_SHOWN_ITEMS = 6
"""Items of an array or list a message shows (then ``…``): the culprit is among the first."""


def shown(value) -> str:
    """A value as a message shows it: plain Python text, never a NumPy repr.

    ``np.float64(0.99)`` is ``0.99``, ``array([inf])`` is ``[inf]``, a complex number
    ``(1+2j)``; strings keep their quotes (``'abc'``), so an empty or blank one is visible.

    Examples
    --------
    >>> import numpy as np
    >>> shown(np.float64(0.99)), shown(np.array([np.inf, 1.0])), shown((np.int64(3), None))
    ('0.99', '[inf, 1.0]', '(3, None)')
    """
    if isinstance(value, np.ndarray) and value.ndim:
        flat = value.ravel()
        return _listed([shown(v) for v in flat[:MAX_SHOWN_ITEMS].tolist()], flat.size, "[]")
    if isinstance(value, np.ndarray | np.generic):
        value = value.item()
    if isinstance(value, list | tuple):
        items = [shown(v) for v in value[:MAX_SHOWN_ITEMS]]
        if isinstance(value, tuple):
            return _listed(items, len(value), "()") if len(value) != 1 else f"({items[0]},)"
        return _listed(items, len(value), "[]")
    return repr(value)


def _listed(items: list[str], size: int, brackets: str) -> str:
    if size > len(items):
        items.append(f"… {size} in all")
    return brackets[0] + ", ".join(items) + brackets[1]


def describe_validation_error(error) -> str:
    """One line naming the first offending field of a ``pydantic.ValidationError``, its
    problem and the value given (config files and measured files alike)."""
    # An unknown key usually explains the "missing" ones (a typo), so name it first.
    errors = sorted(error.errors(include_url=False), key=lambda e: e["type"] != "extra_forbidden")
    first = errors[0]
    location = ".".join(str(part) for part in first["loc"])
    message = first["msg"].removeprefix("Value error, ")
    given = first.get("input")
    text = f"{location}: {message}" if location else message
    if first["type"] not in ("value_error", "missing") and not isinstance(given, dict):
        text += f" (got {shown(given)})"
    more = error.error_count() - 1
    return text + (f" (and {more} more problem{'s' * (more > 1)})" if more else "")


def check_positive(value: float, name: str, unit: str = "") -> float:
    """A finite number > 0."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a number (got {shown(value)})")
    if not (np.isfinite(value) and value > 0):
        suffix = f" ({unit.removeprefix('in ')})" if unit else ""
        raise ValueError(f"{name} must be a finite positive number{suffix} (got {shown(value)})")
    return float(value)


def check_dt(dt: float) -> float:
    """A sampling period: finite and > 0 (s)."""
    return check_positive(dt, "dt (sampling period)", "in s")


def check_count(value: int, name: str, low: int = 1, high: int | None = None) -> int:
    """An integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be an integer (got {shown(value)})")
    if value < low or (high is not None and value > high):
        span = f"in {low}..{high}" if high is not None else f"at least {low}"
        raise ValueError(f"{name} must be an integer {span} (got {value})")
    return int(value)


def read_only(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Mark arrays read-only, so a cached realization can be shared without copies."""
    for array in arrays:
        array.setflags(write=False)
    return arrays


def bilinear_constant(dt: float, prewarp_rad_s: float | None) -> float:
    """c in s = (1/c)(z − 1)/(z + 1): T/2, or tan(ω₀T/2)/ω₀ prewarped to match at ω₀."""
    if prewarp_rad_s is None:
        return dt / 2.0
    w0 = float(prewarp_rad_s)
    if not (np.isfinite(w0) and 0 < w0 < np.pi / dt):
        raise ValueError(
            f"prewarp_rad_s must lie in (0, Nyquist = {np.pi / dt:g} rad/s) (got {shown(w0)})"
        )
    return float(np.tan(w0 * dt / 2.0) / w0)


def read_input_text(path, limit_bytes: int, what: str) -> tuple[str, str]:
    """The UTF-8 text of a user's input file and the name to call it by in messages.

    ``path`` is a file, a pipe such as ``/dev/stdin``, or ``-`` for standard input; at most
    ``limit_bytes`` are read. Every failure is a ``ValueError`` naming ``what`` (e.g.
    ``"config file"``) and the path.
    """
    return decode_input(*read_input_bytes(path, limit_bytes, what))


def read_input_bytes(path, limit_bytes: int, what: str) -> tuple[bytes, str]:
    """The bytes of a user's input file and the name to call it by in messages (as
    :func:`read_input_text`, undecoded: what a hash of the file is taken of)."""
    import sys
    from pathlib import Path

    text = str(path)
    if text.strip() == "":
        raise ValueError(f"the {what} must be named (got an empty path)")
    source = "standard input" if text == "-" else text
    try:
        if text == "-":
            data = sys.stdin.buffer.read(limit_bytes + 1)
        else:
            file = Path(path)
            if file.is_dir():
                raise ValueError(f"{what} {file} is a folder, not a file")
            if not file.exists():
                raise ValueError(f"{what} not found: {file}")
            with file.open("rb") as stream:  # a regular file or a pipe
                data = stream.read(limit_bytes + 1)
    except OSError as exc:
        raise ValueError(f"cannot read {what} {source}: {exc.strerror or exc}") from None
    if len(data) > limit_bytes:
        size = f"{limit_bytes >> 20} MiB" if limit_bytes >= 1 << 20 else f"{limit_bytes} bytes"
        raise ValueError(f"{source}: larger than {size}")
    return data, source


def decode_input(data: bytes, source: str) -> tuple[str, str]:
    """``data`` as UTF-8 text (a byte-order mark dropped), and ``source``; a ``ValueError``
    naming ``source`` if it is not UTF-8."""
    try:
        return data.decode("utf-8-sig"), source  # a byte-order mark is not content
    except UnicodeDecodeError as exc:
        raise ValueError(f"{source}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def check_unique(names: Iterable[str], option: str) -> None:
    """Refuse a parameter named twice (the later spec would silently replace the earlier).

    Raises
    ------
    ValueError
        Naming the parameter; the message begins with ``option``.
    """
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise ValueError(f"{option}: {name} is given twice: give each parameter once")
        seen.add(name)


def _plain(value: float) -> str:
    """A number as text a reader expects: ``0.99``, never ``np.float64(0.99)``."""
    return f"{float(value):.6g}"


_NUMPY_SCALAR = re.compile(r"np\.(?:float|int|uint|complex|bool_?)\d*\(([^()]*)\)")
_NUMPY_ARRAY = re.compile(r"array\((\[[^()]*\])(?:, dtype=\w+)?\)")


def plain_numbers(message: str) -> str:
    """``message`` with NumPy's reprs as plain numbers: ``np.float64(0.99)`` → ``0.99``,
    ``array([inf])`` → ``[inf]`` (a library message may format a value with ``!r``; the
    robust campaign reports every message it passes on in this form)."""
    return _NUMPY_ARRAY.sub(r"\1", _NUMPY_SCALAR.sub(r"\1", message))
