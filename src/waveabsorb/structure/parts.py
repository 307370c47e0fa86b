"""The parts of a structure: nodes, members, lumped masses and actuators, each validated on
construction (:mod:`waveabsorb.structure.description` has the conventions and the whole)."""

from __future__ import annotations

from dataclasses import dataclass

from waveabsorb.structure.bounds import (
    AXIAL_RIGIDITY_RANGE_N,
    FLEXURAL_RIGIDITY_RANGE_N_M2,
    LINEAR_DENSITY_RANGE_KG_M,
    MAX_COORDINATE_M,
    MAX_ELEMENTS_PER_MEMBER,
    MAX_LUMPED,
    _finite,
    _identifier,
    _in_range,
    _positive,
)

SUPPORTS = ("clamped", "pinned", "free")
"""``clamped``: every translation and rotation fixed; ``pinned``: the translations fixed;
``free``: no constraint."""
JOINTS = ("rigid", "pinned")
"""``rigid``: the members at the node share its rotation; ``pinned``: each member end turns
on its own (a hinge; in 3-D a ball joint whose member ends bend freely and twist with the
joint, so a member between two pins cannot spin about its own axis); translations are
shared either way."""
SPATIAL_KEYS = ("shear_modulus_pa", "second_moment_y_m4", "second_moment_z_m4",
                "torsion_constant_m4")  # fmt: skip
"""The keys a 3-D member needs (``orientation`` is optional)."""
STEEP = 0.9
"""A member with |x·ẑ| above this takes the global x axis as its default orientation (the
global z axis otherwise), so that x × v is never small."""
ACTUATOR_KINDS = ("moment", "force")
"""``moment``: a moment on the member end's rotation, sensing the rotation at the sensor
point; ``force``: a force along the member axis at its end, sensing the axial displacement
there (an active strut end)."""


@dataclass(frozen=True)
class Node:
    """A point of the structure at (x_m, y_m, z_m) (m) with its support and joint kind."""

    id: str
    x_m: float
    y_m: float
    support: str = "free"
    joint: str = "rigid"
    z_m: float = 0.0

    def __post_init__(self) -> None:
        _identifier(self.id, "node id")
        for name in ("x_m", "y_m", "z_m"):
            value = _finite(getattr(self, name), f"node {self.id!r} {name}")
            if abs(value) > MAX_COORDINATE_M:
                raise ValueError(
                    f"node {self.id!r} {name} = {value:g} m must be within ±{MAX_COORDINATE_M:g} m"
                )
            object.__setattr__(self, name, value)
        if self.support not in SUPPORTS:
            raise ValueError(f"node {self.id!r}: support must be one of {SUPPORTS}")
        if self.joint not in JOINTS:
            raise ValueError(f"node {self.id!r}: joint must be one of {JOINTS}")


@dataclass(frozen=True)
class Member:
    """A uniform Euler–Bernoulli beam with axial (and, in 3-D, torsional) rigidity between
    two nodes.

    Attributes
    ----------
    youngs_modulus_pa, second_moment_m4, area_m2, density_kg_m3
        E (Pa), I (m⁴), A (m²), ρ (kg/m³): EI (N·m²), EA (N), ρA (kg/m). A 3-D member gives
        ``second_moment_m4 = None`` and its two second moments instead.
    elements
        Finite elements of this member in the FE model (the exact model needs none).
    id
        A name; ``"START-END"`` by default.
    shear_modulus_pa, second_moment_y_m4, second_moment_z_m4, torsion_constant_m4
        3-D only (all four or none): G (Pa), I_y and I_z (m⁴; bending in the local x–z and
        x–y planes), the St-Venant torsion constant J (m⁴): GJ (N·m²).
    orientation
        3-D only: a vector ``(vx, vy, vz)`` in the local x–y plane (NASTRAN CBAR); default
        the global z axis, or the global x axis for a member steeper than :data:`STEEP`.
    """

    start: str
    end: str
    youngs_modulus_pa: float
    second_moment_m4: float | None
    area_m2: float
    density_kg_m3: float
    elements: int = 8
    id: str = ""
    shear_modulus_pa: float | None = None
    second_moment_y_m4: float | None = None
    second_moment_z_m4: float | None = None
    torsion_constant_m4: float | None = None
    orientation: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            _identifier(getattr(self, name), f"member {name}")
        if not self.id:
            object.__setattr__(self, "id", f"{self.start}-{self.end}")
        _identifier(self.id, "member id", 201)
        spatial = self._check_spatial()
        sections = ("second_moment_y_m4", "second_moment_z_m4") if spatial else (
            "second_moment_m4",)  # fmt: skip
        for name in ("youngs_modulus_pa", *sections, "area_m2", "density_kg_m3"):
            object.__setattr__(
                self, name, _positive(getattr(self, name), f"member {self.id!r} {name}")
            )
        what = f"member {self.id!r}:"
        if spatial:
            for axis in "yz":
                _in_range(self.youngs_modulus_pa * getattr(self, f"second_moment_{axis}_m4"),
                          FLEXURAL_RIGIDITY_RANGE_N_M2,
                          f"{what} EI_{axis} = youngs_modulus_pa × second_moment_{axis}_m4",
                          "N·m²")  # fmt: skip
            _in_range(self.torsional_rigidity_n_m2, FLEXURAL_RIGIDITY_RANGE_N_M2,
                      f"{what} GJ = shear_modulus_pa × torsion_constant_m4", "N·m²")  # fmt: skip
        else:
            _in_range(self.flexural_rigidity_n_m2, FLEXURAL_RIGIDITY_RANGE_N_M2,
                      f"{what} EI = youngs_modulus_pa × second_moment_m4", "N·m²")  # fmt: skip
        _in_range(self.axial_rigidity_n, AXIAL_RIGIDITY_RANGE_N,
                  f"{what} EA = youngs_modulus_pa × area_m2", "N")  # fmt: skip
        _in_range(self.linear_density_kg_m, LINEAR_DENSITY_RANGE_KG_M,
                  f"{what} ρA = density_kg_m3 × area_m2", "kg/m")  # fmt: skip
        if isinstance(self.elements, bool) or not isinstance(self.elements, int):
            raise ValueError(f"member {self.id!r} elements must be an integer")
        if not 1 <= self.elements <= MAX_ELEMENTS_PER_MEMBER:
            raise ValueError(
                f"member {self.id!r} elements must be in 1..{MAX_ELEMENTS_PER_MEMBER} "
                f"(got {self.elements})"
            )

    def _check_spatial(self) -> bool:
        """Validate the 3-D keys: all four or none (and then ``second_moment_m4``)."""
        given = [k for k in SPATIAL_KEYS if getattr(self, k) is not None]
        if not given and self.orientation is None:
            if self.second_moment_m4 is None:
                raise ValueError(
                    f"member {self.id!r}: missing second_moment_m4 (or, for a 3-D member, "
                    f"{', '.join(SPATIAL_KEYS)})"
                )
            return False
        missing = [k for k in SPATIAL_KEYS if getattr(self, k) is None]
        if missing:
            raise ValueError(
                f"member {self.id!r}: a 3-D member needs {', '.join(SPATIAL_KEYS)} "
                f"(missing: {', '.join(missing)})"
            )
        if self.second_moment_m4 is not None:
            raise ValueError(
                f"member {self.id!r}: a 3-D member gives second_moment_y_m4 and "
                "second_moment_z_m4, not second_moment_m4"
            )
        for name in ("shear_modulus_pa", "torsion_constant_m4"):
            object.__setattr__(
                self, name, _positive(getattr(self, name), f"member {self.id!r} {name}")
            )
        if self.orientation is not None:
            v = self.orientation
            if isinstance(v, str) or not hasattr(v, "__len__") or len(v) != 3:
                raise ValueError(
                    f"member {self.id!r} orientation must be 3 numbers [vx, vy, vz] (got {v!r})"
                )
            v = tuple(_finite(c, f"member {self.id!r} orientation") for c in v)
            if not any(v):
                raise ValueError(f"member {self.id!r} orientation must not be zero")
            object.__setattr__(self, "orientation", v)
        return True

    @property
    def is_spatial(self) -> bool:
        """Whether the member carries the 3-D keys."""
        return self.shear_modulus_pa is not None

    @property
    def flexural_rigidity_n_m2(self) -> float:
        """EI (N·m²); a 3-D member's in its local x–y plane (EI_z)."""
        second = self.second_moment_m4
        return self.youngs_modulus_pa * (self.second_moment_z_m4 if second is None else second)

    @property
    def torsional_rigidity_n_m2(self) -> float:
        """GJ (N·m²), 3-D only (0 for a planar member)."""
        if not self.is_spatial:
            return 0.0
        return self.shear_modulus_pa * self.torsion_constant_m4

    @property
    def axial_rigidity_n(self) -> float:
        return self.youngs_modulus_pa * self.area_m2

    @property
    def linear_density_kg_m(self) -> float:
        return self.density_kg_m3 * self.area_m2


@dataclass(frozen=True)
class NodeMass:
    """A rigid lumped mass (kg) with rotary inertia (kg·m²) at a node."""

    node: str
    mass_kg: float
    rotary_inertia_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        _identifier(self.node, "lumped mass node")
        for name in ("mass_kg", "rotary_inertia_kg_m2"):
            value = _finite(getattr(self, name), f"lumped mass at {self.node!r} {name}")
            if not 0.0 <= value <= MAX_LUMPED:
                raise ValueError(
                    f"lumped mass at {self.node!r} {name} must be in 0 … {MAX_LUMPED:g} "
                    f"(got {value:g})"
                )
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class Actuator:
    """A controlled joint: an actuator on ``member``'s end at ``node``.

    ``sensor_offset_m`` = 0 is a collocated sensor; > 0 puts it on the member that far from
    the node (a noncollocated sensor). ``gain`` is the controller gain κ (N·m·s^½/rad for a
    moment, N·s/m for a force); ``None``: designed from the joint's scattering problem.
    ``axis`` (3-D moment actuators only, and required there): the global direction
    ``(ax, ay, az)`` of the moment and of the sensed rotation.
    """

    node: str
    member: str
    kind: str = "moment"
    sensor_offset_m: float = 0.0
    gain: float | None = None
    axis: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        _identifier(self.node, "actuator node")
        _identifier(self.member, f"actuator at node {self.node!r}: member")
        if self.kind not in ACTUATOR_KINDS:
            raise ValueError(
                f"actuator at node {self.node!r}: kind must be one of {ACTUATOR_KINDS}"
            )
        offset = _finite(self.sensor_offset_m, f"actuator at node {self.node!r} sensor_offset_m")
        if offset < 0.0:
            raise ValueError(f"actuator at node {self.node!r}: sensor_offset_m must be ≥ 0")
        if offset > 0.0 and self.kind == "force":
            raise ValueError(
                f"actuator at node {self.node!r}: sensor_offset_m applies to a moment "
                "actuator (a force actuator senses the axial displacement at its joint)"
            )
        object.__setattr__(self, "sensor_offset_m", offset)
        if self.gain is not None:
            object.__setattr__(
                self, "gain", _positive(self.gain, f"actuator at {self.node!r} gain")
            )
        if self.axis is not None:
            where = f"actuator at node {self.node!r} axis"
            a = self.axis
            if isinstance(a, str) or not hasattr(a, "__len__") or len(a) != 3:
                raise ValueError(f"{where} must be 3 numbers [ax, ay, az] (got {a!r})")
            a = tuple(_finite(c, where) for c in a)
            if not any(a):
                raise ValueError(f"{where} must not be zero")
            if self.kind == "force":
                raise ValueError(f"{where} applies to a moment actuator (a force acts along "
                                 "its member)")  # fmt: skip
            object.__setattr__(self, "axis", a)
