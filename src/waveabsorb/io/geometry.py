"""Grids and rectangular coordinate systems: GRID, GRDSET and CORD2R (chained by RID).

Every position and direction leaves here in the basic system (CID 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.io.bulk import Card, integer, real, text

DEGENERATE = 1e-9
"""A CORD2R whose points A, B, C are closer to one line than this fraction of their spread
defines no axes (rounding in the 8-character fields leaves ~1e-7 of a well-spread system)."""


@dataclass(frozen=True)
class Frame:
    """A rectangular system: its origin and axes (rows x, y, z) in basic."""

    origin: np.ndarray
    axes: np.ndarray

    def point(self, local) -> np.ndarray:
        return self.origin + np.asarray(local, dtype=float) @ self.axes

    def vector(self, local) -> np.ndarray:
        return np.asarray(local, dtype=float) @ self.axes


BASIC = Frame(np.zeros(3), np.eye(3))


@dataclass(frozen=True)
class Grid:
    """A grid point: its basic position (m), displacement system and permanent constraints."""

    id: int
    position: np.ndarray
    cd: int
    ps: frozenset[int]
    card: Card


def components(card: Card, index: int, name: str, default: str = "") -> frozenset[int]:
    """A component list such as ``123456`` (digits 1–6) as a set."""
    value = card.raw(index) or default
    if value and not (value.isdigit() and set(value) <= set("123456")):
        raise card.fail(index, name, f"{value!r} is not a component list (digits 1–6)")
    return frozenset(int(c) for c in value)


def frames(cards: list[Card]) -> dict[int, Frame]:
    """The CORD2R systems by id, each resolved through its RID chain into basic."""
    defined: dict[int, Card] = {}
    for card in cards:
        cid = integer(card, 1, "CID", low=1)
        if cid in defined:
            raise ValueError(
                f"{card.where}: CID {cid} is defined twice (also line {defined[cid].line})"
            )
        defined[cid] = card
    resolved: dict[int, Frame] = {0: BASIC}

    def resolve(cid: int, trail: tuple[int, ...]) -> Frame:
        if cid in resolved:
            return resolved[cid]
        card = defined[cid]
        rid = integer(card, 2, "RID", 0, low=0)
        if rid in trail:
            raise ValueError(
                f"{card.where}: RID {rid} makes a loop of coordinate systems "
                f"({' → '.join(map(str, (*trail, rid)))})"
            )
        if rid not in defined and rid != 0:
            raise ValueError(
                f"{card.where} RID: coordinate system {rid} is not defined by a CORD2R"
            )
        parent = resolve(rid, (*trail, cid))
        names = ("A1", "A2", "A3", "B1", "B2", "B3", "C1", "C2", "C3")
        values = [real(card, 3 + k, n, 0.0) for k, n in enumerate(names)]
        a, b, c = (parent.point(values[k : k + 3]) for k in (0, 3, 6))
        spread = max(np.linalg.norm(b - a), np.linalg.norm(c - a))
        z = b - a
        y = np.cross(z, c - a)
        if spread == 0.0 or np.linalg.norm(y) <= DEGENERATE * spread**2:
            raise ValueError(f"{card.where}: A, B and C lie on one line (they define no axes)")
        z /= np.linalg.norm(z)
        y /= np.linalg.norm(y)
        resolved[cid] = Frame(a, np.array([np.cross(y, z), y, z]))
        return resolved[cid]

    for cid in defined:
        resolve(cid, ())
    return resolved


def frame_of(systems: dict[int, Frame], cid: int, card: Card, name: str, index: int) -> Frame:
    """The system ``cid`` a card refers to; a ValueError naming the card if undefined."""
    if cid not in systems:
        raise card.fail(
            index,
            name,
            f"coordinate system {cid} is not defined by a CORD2R "
            "(CORD1R, CORD2C, CORD2S and the other systems are not supported)",
        )
    return systems[cid]


def grids(cards: list[Card], grdset: list[Card], systems: dict[int, Frame]) -> dict[int, Grid]:
    """The GRID points by id, GRDSET's CP, CD and PS filling their blank fields."""
    if len(grdset) > 1:
        raise ValueError(f"{grdset[1].where}: GRDSET is given twice (also line {grdset[0].line})")
    cp0 = cd0 = 0
    ps0 = ""
    if grdset:
        card = grdset[0]
        cp0 = integer(card, 2, "CP", 0, low=0)
        cd0 = integer(card, 6, "CD", 0, low=-1)
        ps0 = "".join(map(str, sorted(components(card, 7, "PS"))))
        if integer(card, 8, "SEID", 0) != 0:
            raise card.fail(8, "SEID", "superelements are not supported")
        frame_of(systems, cp0, card, "CP", 2)
    found: dict[int, Grid] = {}
    for card in cards:
        gid = integer(card, 1, "ID", low=1)
        if gid in found:
            raise ValueError(
                f"{card.where}: GRID {gid} is given twice (also line {found[gid].card.line})"
            )
        cp = integer(card, 2, "CP", cp0, low=0)
        local = [real(card, 3 + k, f"X{k + 1}", 0.0) for k in range(3)]
        cd = integer(card, 6, "CD", cd0, low=-1)
        if cd == -1:
            raise card.fail(6, "CD", "-1 (a fluid grid) is not supported")
        frame_of(systems, cd, card, "CD", 6)
        ps = components(card, 7, "PS", ps0)
        if integer(card, 8, "SEID", 0) != 0:
            raise card.fail(8, "SEID", "superelements are not supported")
        position = frame_of(systems, cp, card, "CP", 2).point(local)
        found[gid] = Grid(gid, position, cd, ps, card)
    return found


def offt(card: Card, index: int) -> str:
    """CBAR/CBEAM OFFT: how the orientation vector and the offsets are given."""
    value = text(card, index, "OFFT", "GGG")
    if len(value) != 3 or value[0] not in "GB" or value[1] not in "GO" or value[2] not in "GO":
        raise card.fail(
            index, "OFFT", f"{value!r} is not one of GGG, BGG, GGO, BGO, GOG, BOG, GOO, BOO"
        )
    return value
