"""NASTRAN bulk data as text: lines → cards → typed fields.

The three field formats of the MSC Nastran Quick Reference Guide ("Format of Bulk Data
Entries"), line by line, so that one card may mix them:

* small field: columns 1–8 the name, 9–72 eight fields of 8 characters, 73–80 the
  continuation marker;
* large field: a name ending in ``*``, four fields of 16 characters; a continuation line
  starting with ``*`` holds four more (two physical lines make one logical line);
* free field: a line with a comma, fields separated by commas (a name ending in ``*`` takes
  four fields a line).

A line whose first field is blank, ``+…`` or ``*…`` continues the card before it (the
implicit and the explicit continuation); where both the line before and the continuation
carry a marker they must agree (continuations out of order are refused, not re-sorted).
``$`` starts a comment, tabs stop every 8 columns, columns past 80 are ignored. Lines
before ``BEGIN BULK`` are the executive and case control (only ``SPC = n`` is read there);
a file without ``BEGIN BULK`` is all bulk data; ``ENDDATA`` ends it. ``INCLUDE`` is refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

SMALL, LARGE, LINE_FIELDS = 8, 16, 8
"""Field widths (characters) and data fields per logical line."""
REQUIRED = object()
"""The default of a field that must be given."""
_INTEGER = re.compile(r"[+-]?\d+\Z")
# A NASTRAN real: 1.5, 1., .5, 1.5E+3, 1.5D3 and the exponent without its letter (1.-3,
# 7.+10). Like pyNastran, a mantissa without a point is taken with an exponent (1E3, 1+3).
_REAL = re.compile(r"([+-]?(?:\d+\.\d*|\.\d+|\d+))(?:[ED]([+-]?\d+)|([+-]\d+))?\Z")
_TEXT = re.compile(r"[A-Z][A-Z0-9_]*\Z")
_CASE_SPC = re.compile(r"\s*SPC\s*=\s*(\S+)\s*\Z", re.IGNORECASE)


@dataclass(frozen=True)
class Card:
    """One bulk data entry: its name and data fields, where it starts in the file.

    ``fields[k - 1]`` is data field ``k`` (pyNastran's ``card.field(k)``): field ``k + 1``
    of the first line for ``k`` ≤ 8, then eight a continuation line.
    """

    name: str
    fields: tuple[str, ...]
    line: int
    source: str

    @property
    def label(self) -> str:
        """The card as a message names it: ``CBAR 12``."""
        first = self.fields[0] if self.fields else ""
        return f"{self.name} {first}" if first else self.name

    @property
    def where(self) -> str:
        return f"{self.source} line {self.line}: {self.label}"

    def raw(self, index: int) -> str:
        return self.fields[index - 1] if index <= len(self.fields) else ""

    def position(self, index: int) -> str:
        """Where data field ``index`` is written: ``field 4`` or ``continuation 2 field 3``."""
        line, column = divmod(index - 1, LINE_FIELDS)
        return f"field {column + 2}" if line == 0 else f"continuation {line} field {column + 2}"

    def fail(self, index: int, name: str, problem: str) -> ValueError:
        return ValueError(f"{self.where} {name} ({self.position(index)}): {problem}")


def _number(text: str):
    """``int``, ``float`` or ``None`` (not a number) for one upper-case field."""
    if _INTEGER.match(text):
        return int(text)
    match = _REAL.match(text)
    if match is None:
        return None
    mantissa, exponent, bare = match.groups()
    value = float(mantissa + ("E" + (exponent or bare) if exponent or bare else ""))
    return value if value == value and abs(value) != float("inf") else None


def integer(card: Card, index: int, name: str, default=REQUIRED, *, low: int | None = None):
    """Data field ``index`` as an integer (``default`` if blank)."""
    text = card.raw(index)
    if text == "":
        if default is REQUIRED:
            raise card.fail(index, name, "required, but blank")
        return default
    if not _INTEGER.match(text):
        raise card.fail(index, name, f"{text!r} is not an integer")
    value = int(text)
    if low is not None and value < low:
        raise card.fail(index, name, f"{value} must be ≥ {low}")
    return value


def real(card: Card, index: int, name: str, default=REQUIRED) -> float:
    """Data field ``index`` as a real (``default`` if blank). An integer is refused, as
    NASTRAN refuses it: ``5`` where a real belongs is a typing error, not ``5.0``."""
    text = card.raw(index)
    if text == "":
        if default is REQUIRED:
            raise card.fail(index, name, "required, but blank")
        return default
    value = _number(text)
    if isinstance(value, int):
        raise card.fail(index, name, f"{text!r} is an integer where a real belongs (write {text}.)")
    if value is None:
        raise card.fail(index, name, f"{text!r} is not a real number")
    return value


def integer_or_real(card: Card, index: int, name: str):
    """An integer, a real or ``None`` (blank): the fields whose type chooses their meaning
    (CBAR field 6: the grid G0 or the vector component X1)."""
    text = card.raw(index)
    if text == "":
        return None
    value = _number(text)
    if value is None:
        raise card.fail(index, name, f"{text!r} is not a number")
    return value


def text(card: Card, index: int, name: str, default=REQUIRED) -> str:
    """Data field ``index`` as a word (``default`` if blank)."""
    value = card.raw(index)
    if value == "":
        if default is REQUIRED:
            raise card.fail(index, name, "required, but blank")
        return default
    if not _TEXT.match(value):
        raise card.fail(index, name, f"{value!r} is not a word")
    return value


@dataclass(frozen=True)
class Deck:
    """The bulk data cards of a file and the ``SPC = n`` selections of its case control."""

    cards: tuple[Card, ...]
    case_spc: tuple[int, ...]


def read_bulk(text_: str, source: str) -> Deck:
    """Split a file's text into its bulk data cards (module docstring).

    Raises
    ------
    ValueError
        ``INCLUDE``, a continuation with no card before it or out of order, a free-field
        line of more than ten fields, a control line in the bulk data; the message names the
        file and the line.
    """
    lines = text_.splitlines()
    start, case_spc = _bulk_start(lines, source)
    cards: list[list] = []  # [name, fields, line]
    marker = ""  # the continuation field of the line before
    for number in range(start + 2, len(lines) + 1):  # 1-based, after BEGIN BULK
        line = lines[number - 1].split("$", 1)[0].expandtabs(SMALL).rstrip()
        if not line.strip():
            continue
        upper = line.upper()
        if upper.strip() == "ENDDATA":
            break
        where = f"{source} line {number}"
        if upper.lstrip().startswith("INCLUDE"):
            raise ValueError(
                f"{where}: INCLUDE is not supported (merge the included file into the deck)"
            )
        if upper.lstrip().startswith(("BEGIN", "CEND")):
            raise ValueError(f"{where}: {upper.strip()!r} inside the bulk data")
        first, data, cont = _split(upper, where)
        if first == "" or first[0] in "+*":
            if not cards:
                raise ValueError(f"{where}: a continuation line with no card before it")
            if first[1:].strip() and marker[1:].strip() and first[1:] != marker[1:]:
                raise ValueError(
                    f"{where}: continuation {first!r} does not follow the card whose marker is "
                    f"{marker!r} (continuations out of order are not supported)"
                )
            fields = cards[-1][1]
            if len(data) == LINE_FIELDS and len(fields) % LINE_FIELDS:
                fields.extend([""] * (-len(fields) % LINE_FIELDS))  # a small line: a new row
            fields.extend(data)
        else:
            name = first.rstrip("*")
            if not name:
                raise ValueError(f"{where}: a card without a name")
            cards.append([name, list(data), number])
        marker = cont
    return Deck(
        tuple(Card(name, tuple(fields), line, source) for name, fields, line in cards),
        case_spc,
    )


def _split(line: str, where: str) -> tuple[str, list[str], str]:
    """Field 1, the data fields and the continuation field of one line."""
    if "," in line:
        parts = [p.strip() for p in line.split(",")]
        first = parts[0]
        width = 4 if first.endswith("*") or first.startswith("*") else LINE_FIELDS
        data = parts[1:]
        if len(data) > width + 1:
            raise ValueError(
                f"{where}: a free-field line holds at most {width + 2} fields (name, {width} "
                f"data fields, continuation); this one has {len(parts)}"
            )
        cont = data[width] if len(data) > width else ""
        data = (data[:width] + [""] * width)[:width]
        return first, data, cont
    first = line[:SMALL].strip()
    large = first.endswith("*") or first.startswith("*")
    size, count = (LARGE, 4) if large else (SMALL, LINE_FIELDS)
    data = [line[SMALL + k * size : SMALL + (k + 1) * size].strip() for k in range(count)]
    return first, data, line[72:80].strip()


def _bulk_start(lines: list[str], source: str) -> tuple[int, tuple[int, ...]]:
    """The index of the ``BEGIN BULK`` line (-1: none) and the case control's SPC ids."""
    for k, raw in enumerate(lines):
        line = raw.split("$", 1)[0].strip().upper()
        words = line.replace("=", " ").split()
        if words[:1] == ["BEGIN"]:
            if words[1:] != ["BULK"]:
                raise ValueError(
                    f"{source} line {k + 1}: {line!r}: only BEGIN BULK is "
                    "supported (no superelements or auxiliary models)"
                )
            return k, _case_spc(lines[:k], source)
    for k, raw in enumerate(lines):
        if raw.split("$", 1)[0].strip().upper() == "CEND":
            raise ValueError(f"{source} line {k + 1}: CEND but no BEGIN BULK")
    return -1, ()


def _case_spc(lines: list[str], source: str) -> tuple[int, ...]:
    found = []
    for k, raw in enumerate(lines):
        line = raw.split("$", 1)[0]
        if line.strip().upper().startswith("INCLUDE"):
            raise ValueError(f"{source} line {k + 1}: INCLUDE is not supported")
        match = _CASE_SPC.match(line)
        if match:
            if not _INTEGER.match(match.group(1)):
                raise ValueError(f"{source} line {k + 1}: SPC = {match.group(1)!r} is not a set id")
            found.append(int(match.group(1)))
    return tuple(found)
