"""A NASTRAN bulk data deck → a validated :class:`~waveabsorb.structure.description.Structure`.

waveabsorb reads the cards itself (:mod:`waveabsorb.io.bulk` for the formats) rather than
through pyNastran: pyNastran 1.4 pins ``numpy<2``, and installing it would downgrade the
numpy of every environment waveabsorb is installed in, for a reader of a dozen cards.
pyNastran stays the independent peer of the tests, which write their decks with its writer.

Cards read: GRID, GRDSET, CORD2R, CBAR, CBEAM, PBAR, PBARL (BAR, TUBE, ROD, BOX), PBEAM
(constant section), MAT1, CONM2, SPC1, SPC. Any other card is named in one line and refused,
or, with ``ignore_unsupported``, listed as ignored. The deck must be in SI units (m, kg, s,
N, Pa): NASTRAN has none of its own, and a ``PARAM,WTMASS`` other than 1 is refused.

Grid ``G`` becomes node ``"G"`` (``clamped`` for components 123456, ``pinned`` for 123,
``free`` for none; every joint rigid); a bar ``E`` member ``"E"`` (GA → GB, I1 → I_z,
I2 → I_y, v → orientation, in basic). A chain of bars through grids that join exactly two
bars, carry no constraint, mass or actuator, and continue the bar straight on, with the
same length, section, material and plane 1, becomes one member ``"FIRST..LAST"`` of as many
elements: the same FE mesh, and fewer joints for the exact model.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from waveabsorb.io.bulk import Card, Deck, integer, read_bulk, real, text
from waveabsorb.io.cards import Material, Section, material, pbar, pbarl, pbeam
from waveabsorb.io.elements import Bar, Mass, bar, conm2, spc, spc1
from waveabsorb.io.geometry import frames, grids
from waveabsorb.structure.bounds import MAX_ELEMENTS_PER_MEMBER
from waveabsorb.structure.description import Actuator, Member, Node, NodeMass, Structure

MAX_DECK_BYTES = 16 << 20
"""Largest deck read (16 MiB): 5,000 members in large field with their grids are ~3 MB."""
SUPPORTED = (
    "GRID",
    "GRDSET",
    "CORD2R",
    "CBAR",
    "CBEAM",
    "PBAR",
    "PBARL",
    "PBEAM",
    "MAT1",
    "CONM2",
    "SPC1",
    "SPC",
)
NOT_YET = {
    name: "not supported yet: waveabsorb members carry bending, a rod has none"
    for name in ("CROD", "CONROD", "PROD")
}
STRAIGHT = 1e-9
"""Two bars continue one another where their directions (and planes 1) agree to this and
their lengths to this fraction: coordinates written to 8 significant digits may leave the
bars apart, one member each — the same FE mesh and the same exact model either way."""
_PROPERTIES = {"PBAR": pbar, "PBARL": pbarl, "PBEAM": pbeam}
_TAKES = {"CBAR": ("PBAR", "PBARL"), "CBEAM": ("PBEAM",)}


@dataclass(frozen=True)
class NastranImport:
    """A deck read: its structure, the bars it had and the unsupported cards ignored
    (name, count), in the order they first appear."""

    structure: Structure
    bars: int
    ignored: tuple[tuple[str, int], ...]


def load_nastran(
    path, *, ignore_unsupported: bool = False, actuators: tuple[Actuator, ...] = ()
) -> NastranImport:
    """Read a deck file (at most :data:`MAX_DECK_BYTES`) as :func:`read_nastran` does; the
    structure is named after the file."""
    from waveabsorb._checks import read_input_text

    text_, source = read_input_text(path, MAX_DECK_BYTES, "NASTRAN deck")
    name = Path(str(path)).stem if str(path) != "-" else "structure"
    name = name if name and name.isprintable() and len(name) <= 200 else "structure"
    return read_nastran(
        text_, source, name=name, ignore_unsupported=ignore_unsupported, actuators=actuators
    )


def read_nastran(
    text_: str,
    source: str = "<deck>",
    *,
    name: str = "structure",
    ignore_unsupported: bool = False,
    actuators: tuple[Actuator, ...] = (),
) -> NastranImport:
    """The structure a NASTRAN bulk data deck describes (module docstring).

    Parameters
    ----------
    text_
        The deck's text (small, large or free field; executive and case control optional).
    source
        Its name in messages.
    name
        The structure's name.
    ignore_unsupported
        Skip the cards waveabsorb does not read (they are listed in ``ignored``) instead of
        refusing the deck.
    actuators
        Controlled joints layered on the deck (the TOML ``[[structure.actuators]]`` keys):
        their nodes end bar chains, and they are validated with the structure.

    Returns
    -------
    NastranImport

    Raises
    ------
    ValueError
        One line naming the file, the line, the card and the field (or the grid, the
        element): an unsupported card, a malformed number, a missing grid, property or
        material, a field waveabsorb's members cannot carry, a bar along its orientation
        vector, a constraint other than 123456 or 123.
    """
    deck = read_bulk(text_, source)
    ignored = _unsupported(deck, source, ignore_unsupported)
    cards: dict[str, list[Card]] = defaultdict(list)
    for card in deck.cards:
        cards[card.name].append(card)
    systems = frames(cards["CORD2R"])
    points = grids(cards["GRID"], cards["GRDSET"], systems)
    materials = _unique(cards["MAT1"], "MAT1", material)
    sections = _unique(
        [c for n in _PROPERTIES for c in cards[n]], "property", lambda c: _PROPERTIES[c.name](c)
    )
    bars = [bar(c, points, systems) for c in deck.cards if c.name in _TAKES]
    if not bars:
        raise ValueError(f"{source}: no CBAR or CBEAM (waveabsorb imports frames of bars)")
    _unique([b.card for b in bars] + cards["CONM2"], "element", lambda c: None)
    keys = {b.id: _member_values(b, sections, materials) for b in bars}
    masses = _masses([conm2(c, points, systems) for c in cards["CONM2"]])
    ends = {g for b in bars for g in (b.start, b.end)}
    support = _supports(deck, cards, points, {g: p for g, p in points.items() if g in ends})
    joints = {int(a.node) for a in actuators if a.node.isdigit()}
    breaks = set(masses) | {g for g, s in support.items() if s != "free"} | joints
    chains = _chains(bars, keys, points, breaks)
    on_bars = {g for chain in chains for g in (chain.head, chain.tail)}
    for lumped in masses.values():
        if lumped.grid not in on_bars:
            raise ValueError(f"{lumped.card.where}: grid {lumped.grid} is on no CBAR or CBEAM")
    nodes = tuple(
        Node(
            str(g),
            *map(float, points[g].position[:2]),
            support.get(g, "free"),
            z_m=float(points[g].position[2]),
        )
        for g in points
        if g in on_bars
    )
    members = tuple(chain.member(keys) for chain in chains)
    lumped = tuple(NodeMass(str(m.grid), m.mass_kg, m.inertia_kg_m2) for m in masses.values())
    try:
        structure = Structure(name, nodes, members, lumped, tuple(actuators))
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    return NastranImport(structure, len(bars), ignored)


def _unsupported(deck: Deck, source: str, ignore: bool) -> tuple[tuple[str, int], ...]:
    for card in deck.cards:
        if card.name == "PARAM" and text(card, 1, "N", "") == "WTMASS":
            if real(card, 2, "V1", 1.0) != 1.0:  # it scales every mass: refused even ignored
                raise card.fail(2, "V1", "WTMASS must be 1.0: the deck must be in SI units")
    other = [card for card in deck.cards if card.name not in SUPPORTED]
    counts = Counter(card.name for card in other)
    if other and not ignore:
        first = {}
        for card in other:
            first.setdefault(card.name, card.line)
        named = ", ".join(
            f"{n} ({'line' if counts[n] == 1 else f'{counts[n]} cards, first line'} "
            f"{first[n]}{'; ' + NOT_YET[n] if n in NOT_YET else ''})"
            for n in first
        )
        raise ValueError(
            f"{source}: unsupported cards: {named}; --ignore-unsupported lists "
            "them as ignored and reads the rest"
        )
    return tuple(counts.items())


def _unique(cards: list[Card], what: str, read) -> dict[int, object]:
    """Each card read by ``read``, by its id; an id given twice is refused."""
    found: dict[int, tuple[Card, object]] = {}
    for card in cards:
        key = integer(card, 1, "ID", low=1)
        if key in found:
            raise ValueError(
                f"{card.where}: {what} id {key} is given twice (also "
                f"{found[key][0].name} line {found[key][0].line})"
            )
        found[key] = (card, read(card))
    return {key: value for key, (_, value) in found.items()}


def _member_values(b: Bar, sections: dict, materials: dict) -> tuple[float, ...]:
    """E, G, ρ, A, I1, I2, J of a bar, its property and material resolved."""
    section: Section | None = sections.get(b.property)
    if section is None:
        raise b.card.fail(
            2,
            "PID",
            f"property {b.property} is not defined (as {' or '.join(_TAKES[b.card.name])})",
        )
    if section.card.name not in _TAKES[b.card.name]:
        raise b.card.fail(
            2,
            "PID",
            f"property {b.property} is a {section.card.name} (a "
            f"{b.card.name} takes {' or '.join(_TAKES[b.card.name])})",
        )
    mat: Material | None = materials.get(section.material)
    if mat is None:
        raise section.card.fail(2, "MID", f"material {section.material} is not defined by a MAT1")
    return (
        mat.youngs_modulus_pa,
        mat.shear_modulus_pa,
        mat.density_kg_m3,
        section.area_m2,
        section.i1_m4,
        section.i2_m4,
        section.torsion_m4,
    )


def _masses(found: list[Mass]) -> dict[int, Mass]:
    """The CONM2s by grid, those at one grid summed (a sum of isotropic bodies is one)."""
    total: dict[int, Mass] = {}
    for m in found:
        if m.grid in total:
            t = total[m.grid]
            m = Mass(m.grid, t.mass_kg + m.mass_kg, t.inertia_kg_m2 + m.inertia_kg_m2, t.card)
        total[m.grid] = m
    return total


def _supports(deck: Deck, cards: dict[str, list[Card]], points, grids_: dict) -> dict[int, str]:
    """The support of each grid on a bar (``grids_``) from its PS and the SPC/SPC1 cards of
    the selected set; a constraint on a grid on no bar constrains nothing and is passed by."""
    constraints = [spc1(c, points) for c in cards["SPC1"]] + [spc(c, points) for c in cards["SPC"]]
    sets = sorted({c.sid for c in constraints})
    chosen = sorted(set(deck.case_spc))
    source = deck.cards[0].source if deck.cards else "deck"
    if len(chosen) > 1:
        raise ValueError(
            f"{source}: the case control selects SPC sets {chosen}: waveabsorb "
            "takes one set of constraints"
        )
    if chosen and constraints and chosen[0] not in sets:
        raise ValueError(
            f"{source}: the case control selects SPC = {chosen[0]}, but the SPC "
            f"and SPC1 cards have set ids {sets}"
        )
    if not chosen and len(sets) > 1:
        raise ValueError(
            f"{source}: SPC sets {sets}: waveabsorb cannot tell which one the "
            "case control selects (keep one, or add SPC = n above BEGIN BULK)"
        )
    sid = chosen[0] if chosen else (sets[0] if sets else None)
    fixed: dict[int, set[int]] = {g: set(p.ps) for g, p in grids_.items()}
    where: dict[int, str] = {g: p.card.where for g, p in grids_.items() if p.ps}
    for constraint in constraints:
        if constraint.sid != sid:
            continue
        for g, which in constraint.fixed:
            if g not in fixed:
                continue
            fixed[g] |= which
            where.setdefault(g, constraint.card.where)
    kinds = {frozenset(): "free", frozenset({1, 2, 3}): "pinned", frozenset(range(1, 7)): "clamped"}
    support = {}
    for g, which in fixed.items():
        kind = kinds.get(frozenset(which))
        if kind is None:
            raise ValueError(
                f"{where[g]}: grid {g} is constrained in components "
                f"{''.join(map(str, sorted(which)))}: waveabsorb supports 123456 (clamped), "
                "123 (pinned) or none per grid"
            )
        support[g] = kind
    return support


@dataclass
class _Chain:
    bars: list[Bar]
    head: int
    tail: int

    def member(self, keys: dict[int, tuple[float, ...]]) -> Member:
        e, g, rho, area, i1, i2, j = keys[self.bars[0].id]
        ids = [b.id for b in self.bars]
        return Member(
            str(self.head),
            str(self.tail),
            youngs_modulus_pa=e,
            second_moment_m4=None,
            area_m2=area,
            density_kg_m3=rho,
            elements=len(ids),
            id=str(ids[0]) if len(ids) == 1 else f"{ids[0]}..{ids[-1]}",
            shear_modulus_pa=g,
            second_moment_y_m4=i2,
            second_moment_z_m4=i1,
            torsion_constant_m4=j,
            orientation=tuple(float(c) for c in self.bars[0].orientation),
        )


def _chains(bars: list[Bar], keys: dict, points, breaks: set[int]) -> list[_Chain]:
    """The members: each bar on its own, or chained through the grids it continues at."""
    at: dict[int, list[Bar]] = defaultdict(list)
    for b in bars:
        at[b.start].append(b)
        at[b.end].append(b)

    def far(b: Bar, grid: int) -> int:
        return b.end if b.start == grid else b.start

    def plane(b: Bar) -> np.ndarray:
        x = points[b.end].position - points[b.start].position
        z = np.cross(x, b.orientation)
        y = np.cross(z, x)
        return y / np.linalg.norm(y)

    def passes(grid: int) -> bool:
        if grid in breaks or len(at[grid]) != 2:
            return False
        one, two = at[grid]
        if keys[one.id] != keys[two.id]:
            return False
        here = points[grid].position
        d1, d2 = (points[far(b, grid)].position - here for b in (one, two))
        l1, l2 = np.linalg.norm(d1), np.linalg.norm(d2)
        return (
            np.linalg.norm(d1 / l1 + d2 / l2) <= STRAIGHT
            and abs(l1 - l2) <= STRAIGHT * max(l1, l2)
            and np.linalg.norm(np.cross(plane(one), plane(two))) <= STRAIGHT
        )

    used: set[int] = set()
    chains = []
    for first in bars:
        if first.id in used:
            continue
        chain = _Chain([first], first.start, first.end)
        used.add(first.id)
        for forward in (True, False):
            while len(chain.bars) < MAX_ELEMENTS_PER_MEMBER:
                grid = chain.tail if forward else chain.head
                if not passes(grid):
                    break
                last = chain.bars[-1] if forward else chain.bars[0]
                step = next(b for b in at[grid] if b is not last)
                if step.id in used:  # a closed ring of bars
                    break
                used.add(step.id)
                if forward:
                    chain.bars.append(step)
                    chain.tail = far(step, grid)
                else:
                    chain.bars.insert(0, step)
                    chain.head = far(step, grid)
        chains.append(chain)
    return chains
