"""Element, mass and constraint cards: CBAR, CBEAM, CONM2, SPC1 and SPC.

Positions and orientation vectors come out in the basic system (:mod:`geometry`); a field
the waveabsorb description cannot carry (offsets, pin flags, an anisotropic or offset
lumped mass, an enforced displacement) is refused with the card and the field named.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.io.bulk import Card, integer, integer_or_real, real
from waveabsorb.io.geometry import Frame, Grid, components, frame_of, offt

PARALLEL = 1e-6
"""|x × v| at most this fraction of |v| is "parallel": the bound of
:meth:`waveabsorb.structure.description.Structure.local_axes`, refused here by name."""
ISOTROPIC = 1e-9
"""I11, I22, I33 of a CONM2 that agree to this fraction are one rotary inertia (the deck's
8-character fields round them alike; a real difference is far larger)."""


@dataclass(frozen=True)
class Bar:
    """A CBAR or CBEAM: its grids, property id and orientation vector v in basic."""

    id: int
    start: int
    end: int
    property: int
    orientation: np.ndarray
    card: Card


def bar(card: Card, grids: dict[int, Grid], systems: dict[int, Frame]) -> Bar:
    """CBAR or CBEAM (they share fields 1–16; CBEAM field 8 may be BIT, 17–18 SA, SB)."""
    eid = integer(card, 1, "EID", low=1)
    pid = integer(card, 2, "PID", eid, low=1)
    ga, gb = integer(card, 3, "GA", low=1), integer(card, 4, "GB", low=1)
    for index, name, gid in ((3, "GA", ga), (4, "GB", gb)):
        if gid not in grids:
            raise card.fail(index, name, f"grid {gid} is not defined")
    if ga == gb:
        raise card.fail(4, "GB", f"the bar starts and ends at grid {ga}")
    if card.name == "CBEAM" and card.raw(8) and not card.raw(8).isalpha():
        if real(card, 8, "BIT") != 0.0:  # a number in field 9 is BIT, a word OFFT
            raise card.fail(8, "BIT", "a built-in twist is not supported")
        how = "GGG"
    else:
        how = offt(card, 8)
    first = integer_or_real(card, 5, "X1/G0")
    if isinstance(first, int):
        if card.raw(6) or card.raw(7):
            raise card.fail(6, "X2", "given with G0 in field 6 (G0 or X1, X2, X3)")
        if first not in grids:
            raise card.fail(5, "G0", f"grid {first} is not defined")
        if first in (ga, gb):
            raise card.fail(5, "G0", f"grid {first} is an end of the bar")
        v = grids[first].position - grids[ga].position
    elif first is None and not (card.raw(6) or card.raw(7)):
        raise card.fail(
            5,
            "X1/G0",
            "no orientation vector (BAROR and BEAMOR defaults are not "
            "supported: give X1, X2, X3 or G0)",
        )
    else:
        local = [
            0.0 if first is None else first,
            real(card, 6, "X2", 0.0),
            real(card, 7, "X3", 0.0),
        ]
        cd = grids[ga].cd
        system = systems[0] if how[0] == "B" else frame_of(systems, cd, card, "CD of GA", 3)
        v = system.vector(local)
    axis = grids[gb].position - grids[ga].position
    length = np.linalg.norm(axis)
    if length == 0.0:
        raise card.fail(4, "GB", f"grids {ga} and {gb} coincide (a bar of zero length)")
    if np.linalg.norm(np.cross(axis / length, v)) <= PARALLEL * np.linalg.norm(v):
        raise ValueError(
            f"{card.where}: the orientation vector {[round(float(c), 12) for c in v]} (basic) "
            f"is parallel to the bar from grid {ga} to grid {gb} (it must lie off its axis)"
        )
    for index, name in ((9, "PA"), (10, "PB")):
        if integer(card, index, name, 0) != 0:
            raise card.fail(index, name, "pin flags (released end DOFs) are not supported")
    for index, name in enumerate(("W1A", "W2A", "W3A", "W1B", "W2B", "W3B"), start=11):
        if real(card, index, name, 0.0) != 0.0:
            raise card.fail(index, name, "end offsets are not supported")
    last = 16
    if card.name == "CBEAM":
        for index, name in ((17, "SA"), (18, "SB")):
            if integer(card, index, name, 0) != 0:
                raise card.fail(index, name, "warping scalar points are not supported")
        last = 18
    extra = next((k for k in range(last + 1, len(card.fields) + 1) if card.raw(k)), None)
    if extra is not None:
        raise card.fail(extra, "field", f"{card.raw(extra)!r} after the last {card.name} field")
    return Bar(eid, ga, gb, pid, v, card)


@dataclass(frozen=True)
class Mass:
    """A CONM2: mass (kg) and its one rotary inertia (kg·m²) at a grid."""

    grid: int
    mass_kg: float
    inertia_kg_m2: float
    card: Card


def conm2(card: Card, grids: dict[int, Grid], systems: dict[int, Frame]) -> Mass:
    """CONM2 without offset, with I11 = I22 = I33 and no products of inertia (or none)."""
    integer(card, 1, "EID", low=1)
    gid = integer(card, 2, "G", low=1)
    if gid not in grids:
        raise card.fail(2, "G", f"grid {gid} is not defined")
    cid = integer(card, 3, "CID", 0, low=-1)
    if cid != -1:
        frame_of(systems, cid, card, "CID", 3)
    mass = real(card, 4, "M", 0.0)
    if mass < 0.0:
        raise card.fail(4, "M", f"{mass:g} must be ≥ 0")
    x = np.array([real(card, 5 + k, f"X{k + 1}", 0.0) for k in range(3)])
    # CID = −1: X is the mass centre in basic; otherwise an offset from the grid.
    offset = x - grids[gid].position if cid == -1 else x
    scale = max(1.0, float(np.linalg.norm(grids[gid].position)))
    if np.linalg.norm(offset) > 1e-12 * scale:
        raise card.fail(
            5,
            "X1",
            "an offset mass centre is not supported (waveabsorb's lumped masses sit on their node)",
        )
    inertia = [real(card, k, n, 0.0) for k, n in zip(range(9, 15), _INERTIA, strict=True)]
    i11, i21, i22, i31, i32, i33 = inertia
    for index, name, value in ((10, "I21", i21), (12, "I31", i31), (13, "I32", i32)):
        if value != 0.0:
            raise card.fail(index, name, f"{value:g}: products of inertia are not supported")
    spread = max(abs(i11 - i22), abs(i11 - i33))
    if spread > ISOTROPIC * max(abs(i11), abs(i22), abs(i33)):
        raise card.fail(
            9,
            "I11",
            f"I11, I22, I33 = {i11:g}, {i22:g}, {i33:g}: waveabsorb's "
            "lumped mass has one rotary inertia about every axis (give them equal)",
        )
    extra = next((k for k in range(15, len(card.fields) + 1) if card.raw(k)), None)
    if extra is not None:
        raise card.fail(extra, "field", f"{card.raw(extra)!r} after I33")
    return Mass(gid, mass, i11, card)


_INERTIA = ("I11", "I21", "I22", "I31", "I32", "I33")


@dataclass(frozen=True)
class Constraint:
    """Components of grids fixed by one SPC or SPC1 card of set ``sid``."""

    sid: int
    fixed: tuple[tuple[int, frozenset[int]], ...]
    card: Card


def spc1(card: Card, grids: dict[int, Grid]) -> Constraint:
    """SPC1: SID, C, then grids, or ``G1 THRU G2`` (grids of the range that exist)."""
    sid = integer(card, 1, "SID", low=1)
    fixed = components(card, 2, "C")
    if not fixed:
        raise card.fail(2, "C", "required, but blank")
    if card.raw(4) == "THRU":
        low, high = integer(card, 3, "G1", low=1), integer(card, 5, "G2", low=1)
        if high < low:
            raise card.fail(5, "G2", f"{high} is below G1 = {low}")
        extra = next((k for k in range(6, len(card.fields) + 1) if card.raw(k)), None)
        if extra is not None:
            raise card.fail(extra, "field", f"{card.raw(extra)!r} after G1 THRU G2")
        ids = [g for g in grids if low <= g <= high]
    else:
        ids = [
            integer(card, k, f"G{k - 2}", low=1)
            for k in range(3, len(card.fields) + 1)
            if card.raw(k)
        ]
        if not ids:
            raise card.fail(3, "G1", "required, but blank")
        for k, gid in enumerate(ids):
            if gid not in grids:
                raise card.fail(3 + k, f"G{k + 1}", f"grid {gid} is not defined")
    return Constraint(sid, tuple((g, fixed) for g in ids), card)


def spc(card: Card, grids: dict[int, Grid]) -> Constraint:
    """SPC: SID, then (G, C, D) triples with D = 0 (no enforced displacement)."""
    sid = integer(card, 1, "SID", low=1)
    fixed = []
    for base in range(2, max(len(card.fields), 2) + 1, 3):
        if not (card.raw(base) or card.raw(base + 1) or card.raw(base + 2)):
            continue
        n = (base + 1) // 3
        gid = integer(card, base, f"G{n}", low=1)
        if gid not in grids:
            raise card.fail(base, f"G{n}", f"grid {gid} is not defined")
        which = components(card, base + 1, f"C{n}")
        if not which:
            raise card.fail(base + 1, f"C{n}", "required, but blank")
        if real(card, base + 2, f"D{n}", 0.0) != 0.0:
            raise card.fail(base + 2, f"D{n}", "an enforced displacement is not supported")
        fixed.append((gid, which))
    if not fixed:
        raise card.fail(2, "G1", "required, but blank")
    return Constraint(sid, tuple(fixed), card)
