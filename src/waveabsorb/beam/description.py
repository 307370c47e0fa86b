"""The beam description: geometry, material, end conditions, lumped masses, the piezo patch.

These are validated, immutable data objects. The same schema is the TOML config format
(``[beam]`` table), so a preset file and a Python construction read the same.
All quantities are SI; the unit is part of every field name.

Validation errors are :class:`pydantic.ValidationError`, which is a ``ValueError`` whose
message names the offending field and value.
"""

from __future__ import annotations

from functools import cached_property
from typing import Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeFloat,
    PositiveFloat,
    model_validator,
)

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

    node: int = Field(ge=0, description="node index, 0 = root")
    mass_kg: float = Field(ge=0.0)
    rotary_inertia_kg_m2: float = Field(0.0, ge=0.0)


class Patch(BaseModel):
    """A collocated piezo sensor/actuator pair spanning the elements between two nodes.

    The actuator applies equal and opposite moments at the patch's end nodes (+M at
    ``end_node``, −M at ``start_node``); the sensor reads the rotation difference
    θ(end) − θ(start) across the patch (thesis eq. 2.72). With the patch on element 1 of a
    clamped beam this is BEAM.M's ``f(2) = 1`` and ``theta_1``.
    """

    model_config = _STRICT

    start_node: int = Field(0, ge=0)
    end_node: int = Field(1, ge=1)
    sensor_gain_rad_per_v: float = Field(-1.378e-4, description="rad of θ per sensor volt")
    actuator_gain_nm_per_v: float = Field(0.01675, description="N·m per actuator volt")

    @model_validator(mode="after")
    def _ordered(self) -> Patch:
        if self.end_node <= self.start_node:
            raise ValueError(
                f"patch.end_node ({self.end_node}) must be greater than "
                f"patch.start_node ({self.start_node})"
            )
        for name in ("sensor_gain_rad_per_v", "actuator_gain_nm_per_v"):
            if getattr(self, name) == 0.0:
                raise ValueError(f"patch.{name} must be nonzero")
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
    damping_ratio
        Modal damping ratio ζ: one value for every mode, or a list per mode (mode 1 first).
    patch
        The sensor/actuator pair, or ``None`` for a beam without one.
    """

    model_config = _STRICT

    name: str = "beam"
    youngs_modulus_pa: PositiveFloat
    second_moment_m4: PositiveFloat
    mass_per_length_kg_m: PositiveFloat | None = None
    density_kg_m3: PositiveFloat | None = None
    area_m2: PositiveFloat | None = None
    element_lengths_m: tuple[PositiveFloat, ...] | None = Field(None, min_length=1)
    length_m: PositiveFloat | None = None
    elements: int | None = Field(None, ge=1, le=10_000_000)
    root: RootBoundary = "clamped"
    tip: Boundary = "free"
    hub_inertia_kg_m2: PositiveFloat | None = None
    hub_radius_m: NonNegativeFloat | None = None
    lumped_masses: tuple[LumpedMass, ...] = ()
    damping_ratio: float | tuple[float, ...] = 0.0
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
