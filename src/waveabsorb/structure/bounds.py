"""The bounds a structure description is validated against, and the value checks that
name the field (see ``docs/limits.md``)."""

from __future__ import annotations

import math

MAX_ELEMENTS_PER_MEMBER = 2000
MAX_MEMBERS = 5000
MAX_COORDINATE_M = 1e6
"""|x_m|, |y_m|, |z_m| at most (m): a member's length keeps ≥ 10 digits of its 1e-6-m minimum."""
LENGTH_RANGE_M = (1e-6, 1e4)
"""A member's length and its finite elements' (m): the beam's element range."""
MAX_ELEMENT_RATIO = 1000.0
"""Longest over shortest finite element of a structure (the beam's bound: stiffness entries
scale as h⁻³, a ratio of 1000 already spans 1e9)."""
FLEXURAL_RIGIDITY_RANGE_N_M2 = (1e-15, 1e15)
"""EI, as for a beam: a silicon fibre is ~1e-9, a bridge girder ~1e12."""
AXIAL_RIGIDITY_RANGE_N = (1e-15, 1e15)
"""EA: a steel section of 1 m² is 2e11."""
LINEAR_DENSITY_RANGE_KG_M = (1e-15, 1e6)
"""ρA, as for a beam: down to a "massless" member carrying a point mass, up to 1000 t/m."""
MAX_LUMPED = 1e12
"""A lumped mass (kg) or rotary inertia (kg·m²) at most, as for a beam."""
MAX_FREE_BODIES = 1500
"""Parts of a structure free to move against each other at pinned joints (members joined
by rigid joints are one part; a part held by a clamp or by pinned supports in two places
is not free) at most, in the check for mechanisms
(:attr:`~waveabsorb.structure.description.Structure.zero_frequency_modes`): its rank is a
dense SVD of 3 columns a part. Each free part has a rotation DOF of its own, so a structure
with more has more joint DOFs than the exact model takes (1,500, ``exact.MAX_DOFS``) and
every structure command refuses it anyway."""


def _positive(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{what} must be a number (got {value!r})")
    try:
        number = float(value)
    except OverflowError:
        raise ValueError(
            f"{what} must be positive and finite (got an integer of {_digits(value)})"
        ) from None
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{what} must be positive and finite (got {value!r})")
    return number


def _digits(value: int) -> str:
    return f"{len(str(abs(value))):,} digits"


def _finite(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{what} must be a number (got {value!r})")
    try:
        number = float(value)  # an integer beyond double range overflows here
    except OverflowError:
        raise ValueError(f"{what} must be finite (got an integer of {_digits(value)})") from None
    if not math.isfinite(number):
        raise ValueError(f"{what} must be finite (got {value!r})")
    return number


def _in_range(value: float, bounds: tuple[float, float], what: str, unit: str) -> None:
    low, high = bounds
    if not low <= value <= high:
        raise ValueError(f"{what} = {value:.4g} {unit} must be in {low:g} … {high:g} {unit}")


def _identifier(value: object, what: str, longest: int = 100) -> str:
    if not isinstance(value, str) or not value or len(value) > longest or not value.isprintable():
        raise ValueError(f"{what} must be 1–{longest} printable characters (got {value!r})")
    return value


def split_elements(elements: int, fraction: float) -> tuple[int, int]:
    """Elements of the two pieces of a member of ``elements`` split at ``fraction`` of its
    length from its start: shared in proportion, at least one each."""
    near = min(max(1, round(elements * fraction)), max(1, elements - 1))
    return near, max(1, elements - near)
