"""Property and material cards → the numbers of a waveabsorb member: MAT1, PBAR, PBARL and
PBEAM (constant section).

A waveabsorb member is a uniform Euler–Bernoulli beam with St-Venant torsion, no offsets,
no non-structural mass and no structural damping; a field that would make the NASTRAN bar
anything else is refused with a message naming the card and the field, not dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

from waveabsorb.io.bulk import Card, integer, real, text
from waveabsorb.io.sections import DIMENSIONS, pbarl_section


@dataclass(frozen=True)
class Material:
    """MAT1: E, G (Pa) and ρ (kg/m³)."""

    youngs_modulus_pa: float
    shear_modulus_pa: float
    density_kg_m3: float


@dataclass(frozen=True)
class Section:
    """A bar property: A (m²), I1, I2, J (m⁴) and its material's id."""

    area_m2: float
    i1_m4: float
    i2_m4: float
    torsion_m4: float
    material: int
    card: Card


def material(card: Card) -> Material:
    """MAT1: the missing one of E, G and ν from G = E/(2(1 + ν)) (MSC's rule)."""
    e = real(card, 2, "E", None)
    g = real(card, 3, "G", None)
    nu = real(card, 4, "NU", None)
    if nu is not None and not -1.0 < nu <= 0.5:
        raise card.fail(4, "NU", f"{nu:g} must be in (−1, 0.5]")
    if e is None and g is None:
        raise card.fail(2, "E", "E and G are both blank")
    if g is None:
        if nu is None:
            raise card.fail(
                3,
                "G",
                "G and NU are both blank, so NASTRAN takes G = 0 (no "
                "torsional stiffness): give G or NU",
            )
        g = e / (2.0 * (1.0 + nu))
    if e is None:
        if nu is None:
            raise card.fail(2, "E", "E and NU are both blank, so NASTRAN takes E = 0: give E or NU")
        e = 2.0 * (1.0 + nu) * g
    for index, name, value in ((2, "E", e), (3, "G", g)):
        if not value > 0.0:
            raise card.fail(index, name, f"{value:g} must be > 0")
    rho = real(card, 5, "RHO", 0.0)
    if not rho > 0.0:
        raise card.fail(5, "RHO", f"{rho:g}: a member needs a density > 0 (its mass)")
    if real(card, 8, "GE", 0.0) != 0.0:
        raise card.fail(
            8,
            "GE",
            "structural damping is not modelled (waveabsorb's members are undamped): remove GE",
        )
    # A (thermal expansion), TREF, ST, SC, SS (stress limits) and MCSID do not enter a
    # vibration model: they are read past.
    return Material(e, g, rho)


def _zero(card: Card, index: int, name: str, why: str) -> None:
    value = real(card, index, name, 0.0)
    if value != 0.0:
        raise card.fail(index, name, f"{value:g}: {why}")


NSM_WHY = (
    "non-structural mass is not supported (it has no rotary inertia of its own, so it "
    "cannot be folded into the density): give it as CONM2 masses or in RHO"
)
SHEAR_WHY = (
    "a finite shear stiffness K·A·G makes a Timoshenko beam; waveabsorb's members are "
    "Euler–Bernoulli"
)


def _section(card: Card, values: tuple[float, float, float, float], mid: int) -> Section:
    for index, name, value in zip((3, 4, 5, 6), ("A", "I1", "I2", "J"), values, strict=True):
        if not value > 0.0:
            what = "blank (0)" if not card.raw(index) else f"{value:g}"
            raise card.fail(index, name, f"{what}: a 3-D member needs A, I1, I2 and J > 0")
    return Section(*values, mid, card)


def pbar(card: Card) -> Section:
    """PBAR: A, I1, I2, J; K1, K2 blank or 0 (no shear flexibility), I12 = 0, NSM = 0."""
    mid = integer(card, 2, "MID", low=1)
    values = tuple(real(card, k, n, 0.0) for k, n in ((3, "A"), (4, "I1"), (5, "I2"), (6, "J")))
    _zero(card, 7, "NSM", NSM_WHY)
    for index, name in ((17, "K1"), (18, "K2")):
        _zero(card, index, name, SHEAR_WHY + " (blank or 0.0: no shear flexibility)")
    _zero(card, 19, "I12", "a product of inertia (unsymmetric bending) is not supported")
    return _section(card, values, mid)


def pbarl(card: Card) -> Section:
    """PBARL: BAR, TUBE, ROD or BOX of GROUP MSCBML0 (:mod:`waveabsorb.io.sections`)."""
    mid = integer(card, 2, "MID", low=1)
    group = card.raw(3) or "MSCBML0"
    if group != "MSCBML0":
        raise card.fail(3, "GROUP", f"{group!r}: only the MSCBML0 sections are supported")
    kind = text(card, 4, "TYPE")
    if kind not in DIMENSIONS:
        raise card.fail(
            4, "TYPE", f"{kind!r} is not supported (supported: {', '.join(DIMENSIONS)})"
        )
    for index in range(5, 9):
        if card.raw(index):
            raise card.fail(index, "field", f"{card.raw(index)!r}: not supported (blank expected)")
    count = DIMENSIONS[kind]
    dims = [real(card, 9 + k, f"DIM{k + 1}") for k in range(count)]
    _zero(card, 9 + count, "NSM", NSM_WHY)
    if len(card.fields) > 9 + count and any(card.fields[9 + count :]):
        index = next(k for k in range(10 + count, len(card.fields) + 1) if card.raw(k))
        raise card.fail(
            index, "field", f"{card.raw(index)!r}: a {kind} has {count} DIM fields and NSM"
        )
    try:
        values = pbarl_section(kind, dims)
    except ValueError as exc:
        raise ValueError(f"{card.where} {kind}: {exc}") from None
    return Section(*values, mid, card)


_STATION = ("A", "I1", "I2", "I12", "J", "NSM")


def pbeam(card: Card) -> Section:
    """PBEAM of constant section: end A's values; every further station (SO, X/XB, …)
    must repeat them (or be blank); K1 = K2 = 0.0 (no shear flexibility); no warping,
    taper relief, non-structural inertia or offsets."""
    mid = integer(card, 2, "MID", low=1)
    end_a = [real(card, 3 + k, n, 0.0) for k, n in enumerate(_STATION)]
    index = 9
    if not card.raw(9).isalpha():  # C1 … F2 of end A (a word here is SO: no such line)
        index = 17
    while card.raw(index).isalpha():  # a station: SO, X/XB, A, I1, I2, I12, J, NSM
        so = text(card, index, "SO")
        if so not in ("YES", "YESA", "NO"):
            raise card.fail(index, "SO", f"{so!r} is not YES, YESA or NO")
        real(card, index + 1, "X/XB")
        for k, name in enumerate(_STATION):
            value = real(card, index + 2 + k, name, end_a[k])
            if value != end_a[k]:
                raise card.fail(
                    index + 2 + k,
                    name,
                    f"{value:g} differs from end A's "
                    f"{end_a[k]:g}: a tapered PBEAM is not supported",
                )
        index += 16 if so == "YES" else 8
    shear = SHEAR_WHY + ": NASTRAN's PBEAM default K = 1.0 is one; give K1 = K2 = 0.0"
    for k, name in enumerate(("K1", "K2")):
        value = real(card, index + k, name, 1.0)
        if value != 0.0:
            raise card.fail(
                index + k, name, f"{'blank' if not card.raw(index + k) else value}: {shear}"
            )
    footer = {
        "S1": "taper",
        "S2": "taper",
        "NSI(A)": "non-structural inertia",
        "NSI(B)": "non-structural inertia",
        "CW(A)": "warping",
        "CW(B)": "warping",
        "M1(A)": "offset",
        "M2(A)": "offset",
        "M1(B)": "offset",
        "M2(B)": "offset",
        "N1(A)": "offset",
        "N2(A)": "offset",
        "N1(B)": "offset",
        "N2(B)": "offset",
    }
    for k, (name, what) in enumerate(footer.items()):
        _zero(card, index + 2 + k, name, f"{what} is not supported")
    extra = next((k for k in range(index + 16, len(card.fields) + 1) if card.raw(k)), None)
    if extra is not None:
        raise card.fail(extra, "field", f"{card.raw(extra)!r} after the last PBEAM field")
    if end_a[3] != 0.0:
        raise card.fail(6, "I12", "a product of inertia (unsymmetric bending) is not supported")
    if end_a[5] != 0.0:
        raise card.fail(8, "NSM", NSM_WHY)
    values = (end_a[0], end_a[1], end_a[2], end_a[4])
    for k, (name, value) in enumerate(zip(("A", "I1", "I2", "J"), values, strict=True)):
        if not value > 0.0:
            raise card.fail(
                (3, 4, 5, 7)[k], name, f"{value:g}: a 3-D member needs A, I1, I2 and J > 0"
            )
    return Section(*values, mid, card)
