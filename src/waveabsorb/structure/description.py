"""A planar structure: nodes, members (beams carrying bending and axial waves), supports,
joints, lumped masses and controlled joints.

Plain frozen dataclasses, validated once on construction; every error is a ``ValueError``
naming the node or member. SI units, the unit in every field name. A member's local x
axis runs from its ``start`` node to its ``end`` node; its DOFs at each end are the axial
displacement u, the transverse displacement w (local y) and the rotation θ (counter-
clockwise, the same in local and global axes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from waveabsorb.structure.bounds import (
    AXIAL_RIGIDITY_RANGE_N,
    FLEXURAL_RIGIDITY_RANGE_N_M2,
    LENGTH_RANGE_M,
    LINEAR_DENSITY_RANGE_KG_M,
    MAX_COORDINATE_M,
    MAX_ELEMENT_RATIO,
    MAX_ELEMENTS_PER_MEMBER,
    MAX_LUMPED,
    MAX_MEMBERS,
    _finite,
    _identifier,
    _in_range,
    _positive,
    split_elements,
)
from waveabsorb.structure.rigidity import rigid_body_modes, zero_frequency_modes

SUPPORTS = ("clamped", "pinned", "free")
"""``clamped``: u = v = θ = 0; ``pinned``: u = v = 0; ``free``: no constraint."""
JOINTS = ("rigid", "pinned")
"""``rigid``: the members at the node share one rotation; ``pinned``: each member end turns
on its own (a hinge); translations are shared either way."""
ACTUATOR_KINDS = ("moment", "force")
"""``moment``: a moment on the member end's rotation, sensing the rotation at the sensor
point; ``force``: a force along the member axis at its end, sensing the axial displacement
there (an active strut end)."""


@dataclass(frozen=True)
class Node:
    """A point of the structure at (x_m, y_m) (m) with its support and joint kind."""

    id: str
    x_m: float
    y_m: float
    support: str = "free"
    joint: str = "rigid"

    def __post_init__(self) -> None:
        _identifier(self.id, "node id")
        for name in ("x_m", "y_m"):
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
    """A uniform Euler–Bernoulli beam with axial rigidity between two nodes.

    Attributes
    ----------
    youngs_modulus_pa, second_moment_m4, area_m2, density_kg_m3
        E (Pa), I (m⁴), A (m²), ρ (kg/m³): EI (N·m²), EA (N), ρA (kg/m).
    elements
        Finite elements of this member in the FE model (the exact model needs none).
    id
        A name; ``"START-END"`` by default.
    """

    start: str
    end: str
    youngs_modulus_pa: float
    second_moment_m4: float
    area_m2: float
    density_kg_m3: float
    elements: int = 8
    id: str = ""

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            _identifier(getattr(self, name), f"member {name}")
        if not self.id:
            object.__setattr__(self, "id", f"{self.start}-{self.end}")
        _identifier(self.id, "member id", 201)
        for name in ("youngs_modulus_pa", "second_moment_m4", "area_m2", "density_kg_m3"):
            object.__setattr__(
                self, name, _positive(getattr(self, name), f"member {self.id!r} {name}")
            )
        what = f"member {self.id!r}:"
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

    @property
    def flexural_rigidity_n_m2(self) -> float:
        return self.youngs_modulus_pa * self.second_moment_m4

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
    """

    node: str
    member: str
    kind: str = "moment"
    sensor_offset_m: float = 0.0
    gain: float | None = None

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


@dataclass(frozen=True)
class Structure:
    """A validated planar frame or truss (see the module docstring).

    Raises
    ------
    ValueError
        Duplicate ids, a member to an unknown node, of zero length or outside
        :data:`LENGTH_RANGE_M` (its elements too), finite elements more than
        :data:`MAX_ELEMENT_RATIO` apart in length, a node on no member, a structure in
        several pieces, a lumped mass or actuator on an unknown node, an actuator on a node
        that is not an end of its member or given twice, an offset sensor that would split
        its member into elements outside those bounds; the message names them.
    """

    name: str
    nodes: tuple[Node, ...]
    members: tuple[Member, ...]
    lumped_masses: tuple[NodeMass, ...] = ()
    actuators: tuple[Actuator, ...] = ()
    _index: dict = field(init=False, compare=False, repr=False, hash=False)
    _members: dict = field(init=False, compare=False, repr=False, hash=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not 1 <= len(self.name) <= 200:
            raise ValueError(f"structure name must be 1–200 characters (got {self.name!r})")
        if not self.name.isprintable():
            raise ValueError(f"structure name must be printable characters (got {self.name!r})")
        for name in ("nodes", "members", "lumped_masses", "actuators"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if not self.nodes:
            raise ValueError(f"structure {self.name!r} has no nodes")
        if not self.members:
            raise ValueError(f"structure {self.name!r} has no members")
        if len(self.members) > MAX_MEMBERS:
            raise ValueError(f"structure has {len(self.members)} members (at most {MAX_MEMBERS})")
        index = {}
        for k, node in enumerate(self.nodes):
            if node.id in index:
                raise ValueError(f"node id {node.id!r} is given twice")
            index[node.id] = k
        object.__setattr__(self, "_index", index)  # own dict: replace() must not share it
        members: dict[str, int] = {}
        for k, member in enumerate(self.members):
            if member.id in members:
                raise ValueError(f"member id {member.id!r} is given twice")
            members[member.id] = k
            for end in (member.start, member.end):
                if end not in index:
                    raise ValueError(f"member {member.id!r} ends at unknown node {end!r}")
            if member.start == member.end or self.member_length_m(member) == 0.0:
                raise ValueError(f"member {member.id!r} has zero length")
        object.__setattr__(self, "_members", members)
        self._check_lengths()
        used = {n for m in self.members for n in (m.start, m.end)}
        for node in self.nodes:
            if node.id not in used:
                raise ValueError(f"node {node.id!r} is not connected to any member")
        self._check_connected()
        for lumped in self.lumped_masses:
            if lumped.node not in index:
                raise ValueError(f"lumped mass at unknown node {lumped.node!r}")
        placed = set()
        for actuator in self.actuators:
            if actuator.node not in index:
                raise ValueError(f"actuator at unknown node {actuator.node!r}")
            member = self.member(actuator.member)
            if actuator.node not in (member.start, member.end):
                raise ValueError(
                    f"actuator at node {actuator.node!r}: member {member.id!r} does not end "
                    f"there (it joins {member.start!r} and {member.end!r})"
                )
            where = (actuator.node, actuator.member, actuator.kind)
            if where in placed:
                raise ValueError(
                    f"actuator at node {actuator.node!r}: a {actuator.kind} actuator on member "
                    f"{member.id!r} is given twice (two controllers on one DOF)"
                )
            placed.add(where)
            length = self.member_length_m(member)
            if actuator.sensor_offset_m >= length:
                raise ValueError(
                    f"actuator at node {actuator.node!r}: sensor_offset_m "
                    f"{actuator.sensor_offset_m:g} m is not inside member {member.id!r}"
                )
            if actuator.sensor_offset_m > 0.0:
                self._check_sensor_split(actuator, member, length)

    def _element_lengths(self) -> tuple[float, float]:
        lengths = [self.member_length_m(m) / m.elements for m in self.members]
        return min(lengths), max(lengths)

    def _check_lengths(self) -> None:
        low, high = LENGTH_RANGE_M
        for member in self.members:
            length = self.member_length_m(member)
            if not low <= length <= high:
                raise ValueError(
                    f"member {member.id!r} is {length:.4g} m long (members must be "
                    f"{low:g} … {high:g} m)"
                )
            if length / member.elements < low:
                raise ValueError(
                    f"member {member.id!r}: its {member.elements} elements would be "
                    f"{length / member.elements:.4g} m long (at least {low:g} m)"
                )
        shortest, longest = self._element_lengths()
        if longest > MAX_ELEMENT_RATIO * shortest:
            raise ValueError(
                f"the longest finite element ({longest:.4g} m) is {longest / shortest:.4g} times "
                f"the shortest ({shortest:.4g} m): at most {MAX_ELEMENT_RATIO:g} (give the "
                "members elements in proportion to their lengths)"
            )

    def _check_sensor_split(self, actuator: Actuator, member: Member, length: float) -> None:
        """An offset sensor splits its member (:func:`with_sensor_nodes`): both pieces must
        be elements the FE model can take."""
        near, far = split_elements(member.elements, actuator.sensor_offset_m / length)
        pieces = (actuator.sensor_offset_m / near, (length - actuator.sensor_offset_m) / far)
        shortest, longest = self._element_lengths()
        shortest, longest = min(shortest, *pieces), max(longest, *pieces)
        if min(pieces) < LENGTH_RANGE_M[0] or longest > MAX_ELEMENT_RATIO * shortest:
            raise ValueError(
                f"actuator at node {actuator.node!r}: sensor_offset_m "
                f"{actuator.sensor_offset_m:.4g} m splits member {member.id!r} into elements "
                f"of {pieces[0]:.4g} m and {pieces[1]:.4g} m (each at least "
                f"{LENGTH_RANGE_M[0]:g} m, and at most {MAX_ELEMENT_RATIO:g}× apart from every "
                "other element): move the sensor or change the member's elements"
            )

    def _check_connected(self) -> None:
        neighbours: dict[str, set[str]] = {n.id: set() for n in self.nodes}
        for m in self.members:
            neighbours[m.start].add(m.end)
            neighbours[m.end].add(m.start)
        seen, todo = {self.nodes[0].id}, [self.nodes[0].id]
        while todo:
            for other in neighbours[todo.pop()] - seen:
                seen.add(other)
                todo.append(other)
        apart = [n.id for n in self.nodes if n.id not in seen]
        if apart:
            raise ValueError(
                f"node {apart[0]!r} is not connected to node {self.nodes[0].id!r} "
                f"(the structure is in pieces)"
            )

    # Look-ups -----------------------------------------------------------------------
    def node(self, node_id: str) -> Node:
        try:
            return self.nodes[self._index[node_id]]
        except KeyError:
            raise ValueError(f"unknown node {node_id!r}") from None

    def node_number(self, node_id: str) -> int:
        self.node(node_id)
        return self._index[node_id]

    def member(self, member_id: str) -> Member:
        try:
            return self.members[self._members[member_id]]
        except (KeyError, TypeError):
            raise ValueError(f"unknown member {member_id!r}") from None

    def member_number(self, member_id: str) -> int:
        self.member(member_id)
        return self._members[member_id]

    def member_length_m(self, member: Member) -> float:
        a, b = self.node(member.start), self.node(member.end)
        return math.hypot(b.x_m - a.x_m, b.y_m - a.y_m)

    def direction(self, member: Member) -> tuple[float, float]:
        """cos and sin of the angle of the member's local x axis."""
        a, b = self.node(member.start), self.node(member.end)
        length = self.member_length_m(member)
        return (b.x_m - a.x_m) / length, (b.y_m - a.y_m) / length

    @property
    def rigid_body_modes(self) -> int:
        """Rigid-body motions the supports leave free (0, 1, 2 or 3); a ``clamped`` support
        fixes the rotation of every member end at its node, at a pinned joint too
        (:func:`waveabsorb.structure.rigidity.rigid_body_modes`). Mechanisms of pinned
        joints are counted by :attr:`zero_frequency_modes`."""
        return rigid_body_modes(self.nodes)

    @property
    def zero_frequency_modes(self) -> int:
        """Independent motions that deform no member: the rigid-body motions the supports
        leave free and the mechanisms (pinned joints free to turn together: a hinged
        cantilever, a four-bar linkage) — the zero-frequency modes of the FE and the exact
        model alike, from the topology, geometry and supports alone
        (:func:`waveabsorb.structure.rigidity.zero_frequency_modes`). 0 when every mode
        is elastic."""
        return zero_frequency_modes(self.nodes, self.members, self.name)

    def require_supported(self) -> None:
        """Raise ValueError if the structure has a zero-frequency mode: a rigid-body motion
        its supports leave free, or a mechanism (:attr:`zero_frequency_modes`)."""
        free = self.rigid_body_modes
        if free:
            raise ValueError(
                f"structure {self.name!r} is not supported: its supports leave {free} "
                "rigid-body motion(s) free; give a node support = 'clamped' or two 'pinned'"
            )
        loose = self.zero_frequency_modes
        if loose:
            raise ValueError(
                f"structure {self.name!r} is not supported: it is a mechanism ({loose} "
                "motion(s) in which no member deforms: pinned joints free to turn "
                "together); make a joint rigid, or add a member or a support"
            )
