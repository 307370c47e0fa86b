"""PBARL cross sections (GROUP MSCBML0: BAR, TUBE, ROD, BOX) → A, I1, I2, J.

Axes as the MSC Nastran Quick Reference Guide's PBARL figure draws them: the element y axis
along DIM2 (up), z along DIM1, so I1 = ∫y² dA (bending in plane 1, the element x–y plane)
and I2 = ∫z² dA (pyNastran's ``bar_section`` and ``box_section`` give the same). The
bending and axial values are exact; J:

* ROD, TUBE: the exact St-Venant constants πr⁴/2 and π(r_o⁴ − r_i⁴)/2;
* BAR: the exact St-Venant constant of a solid rectangle, the series of Timoshenko &
  Goodier, *Theory of Elasticity* (3rd ed., 1970), §109 (summed in closed form below);
* BOX: Bredt's thin-wall formula on the wall midlines, J = 4A_m²/∮ds/t — the "original
  beam equations" of MSC Nastran (``MDLPRM,TWBRBML,1``); an approximation that is the
  better the thinner the walls. (Current MSC Nastran by default computes PBARL properties
  from a finite-element model of the section, and gives its bars shear flexibility — a
  Timoshenko beam; waveabsorb's members are Euler–Bernoulli.)
"""

from __future__ import annotations

import math

DIMENSIONS = {"BAR": 2, "TUBE": 2, "ROD": 1, "BOX": 4}
"""The PBARL types read and the DIM fields of each."""
ZETA_5 = 1.0369277551433699263
"""ζ(5): Σ over odd n of 1/n⁵ is (1 − 2⁻⁵)·ζ(5)."""


def rectangle_torsion(long: float, short: float) -> float:
    """St-Venant torsion constant (m⁴) of a solid ``long`` × ``short`` rectangle.

    J = a b³ [1/3 − (64/π⁵)(b/a) Σ_{n odd} tanh(nπa/2b)/n⁵], a ≥ b (Timoshenko & Goodier
    §109). The sum is (31/32)ζ(5) less Σ (1 − tanh(nπa/2b))/n⁵, whose terms fall as
    e^(−nπa/b) ≤ e^(−nπ): twenty of them reach machine precision.
    """
    a, b = max(long, short), min(long, short)
    tail = sum((1.0 - math.tanh(n * math.pi * a / (2.0 * b))) / n**5 for n in range(1, 40, 2))
    series = (31.0 / 32.0) * ZETA_5 - tail
    return a * b**3 * (1.0 / 3.0 - 64.0 / math.pi**5 * (b / a) * series)


def box_torsion(width: float, height: float, t_flange: float, t_web: float) -> float:
    """Bredt's J = 4A_m²/∮ds/t of a hollow rectangle (m⁴): midline width ``width −
    t_web``, height ``height − t_flange``; the flanges (the walls across the height) are
    ``t_flange`` thick, the webs ``t_web``."""
    bm, hm = width - t_web, height - t_flange
    return 4.0 * (bm * hm) ** 2 / (2.0 * bm / t_flange + 2.0 * hm / t_web)


def pbarl_section(kind: str, dims: list[float]) -> tuple[float, float, float, float]:
    """A (m²), I1, I2, J (m⁴) of a PBARL section (module docstring for the axes).

    Raises
    ------
    ValueError
        A dimension ≤ 0, a TUBE whose inner radius is not below its outer one, a BOX whose
        walls meet (the message names the DIM fields).
    """
    for k, value in enumerate(dims):
        if not value > 0.0:
            raise ValueError(f"DIM{k + 1} = {value:g} must be > 0")
    if kind == "ROD":
        (r,) = dims
        area, second = math.pi * r**2, math.pi * r**4 / 4.0
        return area, second, second, 2.0 * second
    if kind == "TUBE":
        outer, inner = dims
        if not inner < outer:
            raise ValueError(f"DIM2 (inner radius {inner:g}) must be below DIM1 ({outer:g})")
        area = math.pi * (outer**2 - inner**2)
        second = math.pi * (outer**4 - inner**4) / 4.0
        return area, second, second, 2.0 * second
    if kind == "BAR":
        width, height = dims  # DIM1 along z, DIM2 along y
        return (
            width * height,
            width * height**3 / 12.0,
            height * width**3 / 12.0,
            rectangle_torsion(width, height),
        )
    width, height, t_flange, t_web = dims  # DIM3: the walls across y, DIM4: across z
    if not (2.0 * t_web < width and 2.0 * t_flange < height):
        raise ValueError(
            f"the walls meet: 2 × DIM4 ({t_web:g}) must be below DIM1 ({width:g}) and "
            f"2 × DIM3 ({t_flange:g}) below DIM2 ({height:g})"
        )
    inner_w, inner_h = width - 2.0 * t_web, height - 2.0 * t_flange
    return (
        width * height - inner_w * inner_h,
        (width * height**3 - inner_w * inner_h**3) / 12.0,
        (height * width**3 - inner_h * inner_w**3) / 12.0,
        box_torsion(width, height, t_flange, t_web),
    )
