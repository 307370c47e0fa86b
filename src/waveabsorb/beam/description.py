"""The beam description: geometry, material, end conditions, lumped masses, the piezo patch.

These are validated, immutable data objects. The same schema is the TOML config format
(``[beam]`` table), so a preset file and a Python construction read the same.
All quantities are SI; the unit is part of every field name.

Validation errors are :class:`pydantic.ValidationError`, which is a ``ValueError`` whose
message names the offending field and value.
"""

from __future__ import annotations

import unicodedata
from functools import cached_property
from typing import Annotated, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    model_validator,
)


def _real_number(value: object) -> object:
    """Accept a real number (TOML integer or float), nothing that only converts to one: no
    ``true`` (Python's bool is an int) and no string such as ``"71e9"``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"must be a number, not {type(value).__name__} {value!r}")
    return value


def _label(value: str) -> str:
    """A printable one-line label: no control characters (newlines, terminal escapes)."""
    if any(unicodedata.category(c) == "Cc" for c in value):
        raise ValueError(f"must be printable text without control characters (got {value!r})")
    return value


Real = Annotated[float, BeforeValidator(_real_number)]
"""A float field that takes only numbers (TOML integers or floats)."""
Label = Annotated[str, Field(min_length=1, max_length=200), AfterValidator(_label)]
"""A name: 1–200 printable characters."""

# Ranges that keep the numerics meaningful (docs/limits.md): wide enough for any real
# structure from a MEMS cantilever to a bridge girder, narrow enough that EI/h³, ρA·h and
# their products stay far from overflow and underflow in double precision.
FLEXURAL_RIGIDITY_N_M2 = (1e-15, 1e15)
"""EI from a 10 µm silicon fibre (~1e-9 N·m²) to a bridge girder (~1e12 N·m²), with room."""
LINEAR_DENSITY_KG_M = (1e-15, 1e6)
"""ρA down to a nearly massless beam (a model of a point mass on a spring), up to 1000 t/m."""
ELEMENT_LENGTH_M = (1e-6, 1e4)
MAX_ELEMENT_LENGTH_RATIO = 1e3
"""Longest over shortest element: stiffness entries scale as h⁻³, so 1e3 spans 1e9."""
MAX_ELEMENTS = 20_000
"""Finite elements accepted: modal analysis of 20,000 elements takes about 1 s."""
MAX_LUMPED = 1e12
"""Largest lumped mass (kg), rotary inertia (kg·m²) or hub inertia accepted. Ratios to the
beam's own mass are not limited: a massless beam with a tip mass is well posed."""
MAX_ROOT_STIFFNESS = 1e18
"""Largest root spring (N/m or N·m/rad): 10¹⁸ is ≥ 10¹² times EI/L (or EI/L³) of every beam in
the ranges above, i.e. a clamp to within rounding; a stiffer spring only spoils conditioning."""
SPRING_CONSTRAINT = {
    "root_rotational_stiffness_nm_per_rad": ("clamped", "guided", "hub"),
    "root_translational_stiffness_n_per_m": ("clamped", "pinned", "hub"),
}
"""Root conditions whose constraint each root spring replaces (θ₀ = 0, w₀ = 0)."""
TRANSDUCER_GAIN = (1e-12, 1e6)
"""|sensor_gain_rad_per_v| and |actuator_gain_nm_per_v| (rad/V, N·m/V)."""


NonNegative = Annotated[Real, Field(ge=0.0)]
Positive = Annotated[Real, Field(gt=0.0)]
Lumped = Annotated[Real, Field(ge=0.0, le=MAX_LUMPED)]
Spring = Annotated[Real, Field(gt=0.0, le=MAX_ROOT_STIFFNESS)]

Boundary = Literal["clamped", "pinned", "free", "guided"]
"""End condition: ``clamped`` (w = θ = 0), ``pinned`` (w = 0), ``free``, ``guided`` (θ = 0)."""
RootBoundary = Literal["clamped", "pinned", "free", "guided", "hub"]
"""Root condition: an end condition, or ``hub``: clamped to the rim of a rigid hub of rotary
inertia ``hub_inertia_kg_m2`` and radius ``hub_radius_m`` that rotates freely about its axis
(w₀ = Rψ, θ₀ = ψ with ψ the hub angle). ``clamped`` is the limit of infinite hub inertia."""

_STRICT = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class LumpedMass(BaseModel):
    """A rigid lumped mass with rotary inertia attached at a node.

    Nodes are numbered from 0 at the root (x = 0) to ``elements`` at the tip.
    """

    model_config = _STRICT

    node: int = Field(ge=0, le=MAX_ELEMENTS, strict=True, description="node index, 0 = root")
    mass_kg: Lumped
    rotary_inertia_kg_m2: Lumped = 0.0


class Patch(BaseModel):
    """A collocated piezo sensor/actuator pair spanning the elements between two nodes.

    The actuator applies equal and opposite moments at the patch's end nodes (+M at
    ``end_node``, −M at ``start_node``); the sensor reads the rotation difference
    θ(end) − θ(start) across the patch (thesis eq. 2.72). With the patch on element 1 of a
    clamped beam this is BEAM.M's ``f(2) = 1`` and ``theta_1``.
    """

    model_config = _STRICT

    start_node: int = Field(0, ge=0, le=MAX_ELEMENTS, strict=True)
    end_node: int = Field(1, ge=1, le=MAX_ELEMENTS, strict=True)
    sensor_gain_rad_per_v: Real = Field(-1.378e-4, description="rad of θ per sensor volt")
    actuator_gain_nm_per_v: Real = Field(0.01675, description="N·m per actuator volt")

    @model_validator(mode="after")
    def _ordered(self) -> Patch:
        if self.end_node <= self.start_node:
            raise ValueError(
                f"patch.end_node ({self.end_node}) must be greater than "
                f"patch.start_node ({self.start_node})"
            )
        low, high = TRANSDUCER_GAIN
        for name in ("sensor_gain_rad_per_v", "actuator_gain_nm_per_v"):
            value = getattr(self, name)
            if not low <= abs(value) <= high:
                raise ValueError(
                    f"patch.{name} must have a magnitude in [{low:g}, {high:g}] (got {value!r})"
                )
        return self


class Beam(BaseModel):
    """A straight Euler–Bernoulli beam made of uniform-section elements.

    Give the mass per unit length either directly (``mass_per_length_kg_m``) or as
    ``density_kg_m3`` and ``area_m2``; give the mesh either as ``element_lengths_m`` or as
    ``length_m`` and ``elements`` (equal elements).

    Attributes
    ----------
    youngs_modulus_pa, second_moment_m4
        E (Pa) and I (m⁴); the flexural rigidity is EI (N·m²).
    root, tip
        End conditions at x = 0 and x = L; the root may also be a rigid ``hub``.
    hub_inertia_kg_m2, hub_radius_m
        Rotary inertia J (kg·m²) and rim radius R (m) of the hub; required iff
        ``root = "hub"``. The beam's own mR² terms come out of the assembly, so J is the
        hub alone.
    root_rotational_stiffness_nm_per_rad, root_translational_stiffness_n_per_m
        A compliant root: a rotational spring k_θ (N·m/rad) that replaces the root's θ₀ = 0
        (``clamped`` or ``guided`` root), a translational spring k_w (N/m) that replaces its
        w₀ = 0 (``clamped`` or ``pinned``). ``None``: the constraint is rigid. A clamped root
        with k_θ → ∞ is the clamp, with k_θ → 0 the pin. At a ``hub`` root they make the
        clamp to the hub's rim compliant (θ₀ − ψ and w₀ − Rψ instead of 0).
    damping_ratio
        Modal damping ratio ζ: one value for every mode, or a list per mode (mode 1 first).
    patch
        The sensor/actuator pair, or ``None`` for a beam without one.
    """

    model_config = _STRICT

    name: Label = "beam"
    youngs_modulus_pa: Positive
    second_moment_m4: Positive
    mass_per_length_kg_m: Positive | None = None
    density_kg_m3: Positive | None = None
    area_m2: Positive | None = None
    element_lengths_m: tuple[Positive, ...] | None = Field(
        None, min_length=1, max_length=MAX_ELEMENTS
    )
    length_m: Positive | None = None
    elements: int | None = Field(None, ge=1, le=MAX_ELEMENTS, strict=True)
    root: RootBoundary = "clamped"
    tip: Boundary = "free"
    hub_inertia_kg_m2: Annotated[Lumped, Field(gt=0.0)] | None = None
    hub_radius_m: NonNegative | None = None
    root_rotational_stiffness_nm_per_rad: Spring | None = None
    root_translational_stiffness_n_per_m: Spring | None = None
    lumped_masses: tuple[LumpedMass, ...] = Field((), max_length=MAX_ELEMENTS + 1)
    damping_ratio: Real | tuple[Real, ...] = Field(0.0)
    patch: Patch | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Beam:
        has_direct = self.mass_per_length_kg_m is not None
        has_parts = self.density_kg_m3 is not None or self.area_m2 is not None
        if has_direct == has_parts:
            raise ValueError("give either mass_per_length_kg_m or both density_kg_m3 and area_m2")
        if has_parts and (self.density_kg_m3 is None or self.area_m2 is None):
            raise ValueError("density_kg_m3 and area_m2 must be given together")
        has_list = self.element_lengths_m is not None
        has_uniform = self.length_m is not None or self.elements is not None
        if has_list == has_uniform:
            raise ValueError("give either element_lengths_m or both length_m and elements")
        if has_uniform and (self.length_m is None or self.elements is None):
            raise ValueError("length_m and elements must be given together")
        hub_fields = (self.hub_inertia_kg_m2, self.hub_radius_m)
        if self.root == "hub" and None in hub_fields:
            raise ValueError("root = 'hub' needs hub_inertia_kg_m2 and hub_radius_m")
        if self.root != "hub" and hub_fields != (None, None):
            raise ValueError(
                f"hub_inertia_kg_m2 and hub_radius_m apply only to root = 'hub' "
                f"(root is {self.root!r})"
            )
        for key, roots in SPRING_CONSTRAINT.items():
            if getattr(self, key) is not None and self.root not in roots:
                raise ValueError(
                    f"{key} replaces the {'θ₀' if 'rotational' in key else 'w₀'} = 0 of a "
                    f"{' or '.join(roots)} root (root is {self.root!r})"
                )
        self._check_scales()
        zetas = np.atleast_1d(np.asarray(self.damping_ratio, dtype=float))
        if zetas.size == 0 or np.any(zetas < 0.0) or np.any(zetas >= 1.0):
            raise ValueError(
                f"damping_ratio must be in [0, 1) for every mode (got {self.damping_ratio})"
            )
        n = self.n_elements
        for k, lumped in enumerate(self.lumped_masses):
            if lumped.node > n:
                raise ValueError(
                    f"lumped_masses.{k}.node = {lumped.node} does not exist (nodes are 0..{n})"
                )
        if self.patch is not None and self.patch.end_node > n:
            raise ValueError(
                f"patch.end_node = {self.patch.end_node} lies outside the beam (nodes are 0..{n})"
            )
        return self

    def _check_scales(self) -> None:
        """Mesh and masses within the ranges of docs/limits.md."""
        # Not the cached lengths_m: a cached value in __dict__ would break model equality.
        if self.element_lengths_m is not None:
            lengths = np.asarray(self.element_lengths_m, dtype=float)
        else:
            lengths = np.full(self.n_elements, self.length_m / self.elements)
        low, high = ELEMENT_LENGTH_M
        if not (low <= lengths.min() and lengths.max() <= high):
            raise ValueError(
                f"element lengths must lie in [{low:g}, {high:g}] m "
                f"(got {lengths.min():.3g} to {lengths.max():.3g} m)"
            )
        for name, value, (lo, hi), unit in (
            ("EI (youngs_modulus_pa × second_moment_m4)", self.flexural_rigidity_n_m2,
             FLEXURAL_RIGIDITY_N_M2, "N·m²"),
            ("ρA (mass per length)", self.linear_density_kg_m, LINEAR_DENSITY_KG_M, "kg/m"),
        ):  # fmt: skip
            if not lo <= value <= hi:
                raise ValueError(f"{name} = {value:.3g} {unit} lies outside [{lo:g}, {hi:g}]")
        ratio = lengths.max() / lengths.min()
        if ratio > MAX_ELEMENT_LENGTH_RATIO:
            raise ValueError(
                f"element_lengths_m: the longest element is {ratio:.3g} times the shortest "
                f"(at most {MAX_ELEMENT_LENGTH_RATIO:g}: stiffness entries scale as h⁻³)"
            )
        if self.root == "hub" and self.hub_radius_m > 1e3 * float(lengths.sum()):
            raise ValueError(
                f"hub_radius_m = {self.hub_radius_m:g} m is more than 1000 beam lengths"
            )

    @classmethod
    def uniform(
        cls,
        elements: int,
        *,
        length_m: float = 1.0,
        youngs_modulus_pa: float = 1.0,
        second_moment_m4: float = 1.0,
        mass_per_length_kg_m: float = 1.0,
        **fields,
    ) -> Beam:
        """A uniform beam of equal elements; unit properties by default (EI = ρA = L = 1,
        so ω = (βL)² rad/s), the usual check case."""
        return cls(
            youngs_modulus_pa=youngs_modulus_pa,
            second_moment_m4=second_moment_m4,
            mass_per_length_kg_m=mass_per_length_kg_m,
            length_m=length_m,
            elements=elements,
            **fields,
        )

    # Derived quantities -------------------------------------------------------------
    @property
    def flexural_rigidity_n_m2(self) -> float:
        """EI (N·m²)."""
        return self.youngs_modulus_pa * self.second_moment_m4

    @property
    def linear_density_kg_m(self) -> float:
        """ρA (kg/m), however it was given."""
        if self.mass_per_length_kg_m is not None:
            return self.mass_per_length_kg_m
        return self.density_kg_m3 * self.area_m2  # type: ignore[operator]

    @property
    def rigid_body_modes(self) -> int:
        """Number of rigid-body (ω = 0) modes, from the end conditions alone.

        A rigid motion of the beam is w = a + b·x (on a hub: the rotation ψ about its axis,
        w = (R + x)ψ); each end condition constrains it (clamped: w = θ = 0, pinned: w = 0,
        guided: θ = 0), and the modes are the dimension of what is left. This is exact,
        whatever the numbers: no frequency threshold can mistake a soft elastic mode for a
        rigid one.
        """
        length = float(self.node_positions_m[-1])
        rows: list[list[float]] = []
        ends = [] if self.root == "hub" else [(self.root, 0.0)]
        for end, x in (*ends, (self.tip, length)):
            if end in ("clamped", "pinned"):
                rows.append([1.0, x])
            if end in ("clamped", "guided"):
                rows.append([0.0, 1.0])
        if self.root == "hub":
            # The hub fixes a = R·b: one rigid motion, b = ψ, before the tip's constraints.
            radius = float(self.hub_radius_m)
            rows = [[r[0] * radius + r[1]] for r in rows]
            return 1 - int(np.linalg.matrix_rank(np.array(rows))) if rows else 1
        return 2 - (int(np.linalg.matrix_rank(np.array(rows))) if rows else 0)

    @property
    def root_springs(self) -> tuple[float, float]:
        """(k_w in N/m, k_θ in N·m/rad) of the root; 0.0 where the root has no spring."""
        return (
            float(self.root_translational_stiffness_n_per_m or 0.0),
            float(self.root_rotational_stiffness_nm_per_rad or 0.0),
        )

    @property
    def n_elements(self) -> int:
        if self.element_lengths_m is not None:
            return len(self.element_lengths_m)
        return int(self.elements)  # type: ignore[arg-type]

    @cached_property
    def lengths_m(self) -> np.ndarray:
        """Element lengths (m), shape ``(n_elements,)``."""
        if self.element_lengths_m is not None:
            return np.asarray(self.element_lengths_m, dtype=float)
        return np.full(self.n_elements, self.length_m / self.elements)  # type: ignore[operator]

    @cached_property
    def node_positions_m(self) -> np.ndarray:
        """Node coordinates x (m), shape ``(n_elements + 1,)``, root first."""
        return np.concatenate([[0.0], np.cumsum(self.lengths_m)])

    @property
    def total_length_m(self) -> float:
        return float(self.node_positions_m[-1])

    def damping_ratios(self, count: int) -> np.ndarray:
        """Modal damping ratios of the first ``count`` modes.

        Raises
        ------
        ValueError
            If a per-mode list is shorter than ``count``.
        """
        if isinstance(self.damping_ratio, float | int):
            return np.full(count, float(self.damping_ratio))
        if len(self.damping_ratio) < count:
            raise ValueError(
                f"damping_ratio lists {len(self.damping_ratio)} modes but {count} are needed"
            )
        return np.asarray(self.damping_ratio[:count], dtype=float)
