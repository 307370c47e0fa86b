"""How a result object prints: a few lines in a console, a small table in a notebook.

A result class (a frozen dataclass, declared with ``repr=False``) inherits :class:`Summary`
and says what matters in one method, ``_summary()``: a headline and a few
``(label, value)`` rows, numbers with their units. ``repr()`` lays these out as text,
``_repr_html_()`` (what Jupyter shows) as an HTML table, every text escaped. The arrays
stay one attribute away; the summary says where (``.modes``, ``.time_s``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from html import escape

MAX_ROWS = 10
"""Rows a summary shows; longer lists end with a "… n more" row (a repr stays one glance)."""
MAX_LISTED = 4
"""Values of an array listed inline by :func:`listing` before the last one is given."""

Rows = list[tuple[str, str]]


class Summary:
    """Mixin: ``__repr__`` and ``_repr_html_`` from ``self._summary()``."""

    __slots__ = ()

    def _summary(self) -> tuple[str, Rows]:
        # Every class that inherits this defines it; a class that forgot fails loudly.
        raise TypeError(f"{type(self).__name__} defines no _summary()")

    def __repr__(self) -> str:
        head, rows = _bounded(*self._summary())
        return "\n".join(
            [head, *(f"  {label}: {value}" if label else f"  {value}" for label, value in rows)]
        )

    def _repr_html_(self) -> str:
        head, rows = _bounded(*self._summary())
        body = "".join(
            f'<tr><th style="text-align:left">{escape(label)}</th>'
            f'<td style="text-align:left">{escape(value)}</td></tr>'
            for label, value in rows
        )
        return (
            '<table class="waveabsorb-summary">'
            f'<caption style="text-align:left"><b>{escape(head)}</b></caption>'
            f"<tbody>{body}</tbody></table>"
        )


def _bounded(head: str, rows: Sequence[tuple[str, str]]) -> tuple[str, Rows]:
    rows = [(_line(label), _line(value)) for label, value in rows]
    if len(rows) > MAX_ROWS:
        rows = [*rows[: MAX_ROWS - 1], ("", f"… {len(rows) - MAX_ROWS + 1} more rows")]
    return _line(head), rows


def _line(text: str) -> str:
    """One printable line: control characters (a newline in a name) shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def num(value: float | None, digits: int = 4) -> str:
    """A number at ``digits`` significant digits; ``—`` for None, ``∞`` for infinity."""
    if value is None:
        return "—"
    value = float(value)
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    return f"{value:.{digits}g}"


def listing(values: Iterable[float], unit: str = "", digits: int = 4) -> str:
    """``a, b, c, … z unit`` (the first :data:`MAX_LISTED` and the last of an array)."""
    values = [float(v) for v in values]
    if not values:
        return "none"
    shown = [num(v, digits) for v in values[:MAX_LISTED]]
    if len(values) > MAX_LISTED + 1:
        shown.append("…")
    if len(values) > MAX_LISTED:
        shown.append(num(values[-1], digits))
    return ", ".join(shown) + (f" {unit}" if unit else "")


def count(n: int, noun: str) -> str:
    """``1 mode``, ``16 modes``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def roots(values, digits: int = 4) -> str:
    """Roots as ``a, b ± cj, …``: one entry per real root or conjugate pair."""
    import numpy as np

    values = np.asarray(values, dtype=complex).ravel()
    shown = []
    for v in values:
        tol = 1e-12 * max(1.0, abs(v))
        if abs(v.imag) <= tol:
            shown.append(num(v.real, digits))
        elif v.imag > 0:
            shown.append(f"{num(v.real, digits)} ± {num(v.imag, digits)}j")
    if not shown:
        return "none"
    if len(shown) > MAX_LISTED:
        shown = [*shown[:MAX_LISTED], f"… ({len(values)} in all)"]
    return ", ".join(shown)
