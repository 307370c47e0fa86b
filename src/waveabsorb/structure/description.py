"""A structure: nodes, members (beams carrying bending, axial and, in 3-D, torsional
waves), supports, joints, lumped masses and controlled joints.

Plain frozen dataclasses, validated once on construction; every error is a ``ValueError``
naming the node or member. SI units, the unit in every field name. A member's local x
axis runs from its ``start`` node to its ``end`` node.

*Planar* (every node at z = 0, no member with the 3-D keys): the DOFs at each member end are
the axial displacement u, the transverse displacement w (local y) and the rotation θ
(counter-clockwise, the same in local and global axes).

*3-D* (a node off z = 0 or a member with the 3-D keys; then every member needs them): the
NASTRAN CBAR convention. A member's ``orientation`` v lies in its local x–y plane: local
z = unit(x × v), y = z × x. ``second_moment_z_m4`` is bending in the local x–y plane (about
local z), ``second_moment_y_m4`` in the local x–z plane (about local y); St-Venant torsion
G·J with torsional inertia ρ(I_y + I_z) per length. Each node has the translations and
rotations about global x, y, z (:mod:`waveabsorb.structure.space`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from waveabsorb.structure.bounds import (
    LENGTH_RANGE_M,
    MAX_ELEMENT_RATIO,
    MAX_MEMBERS,
    split_elements,
)
from waveabsorb.structure.parts import (  # noqa: F401  (re-exported)
    ACTUATOR_KINDS,
    JOINTS,
    SPATIAL_KEYS,
    STEEP,
    SUPPORTS,
    Actuator,
    Member,
    Node,
    NodeMass,
)
from waveabsorb.structure.rigidity import rigid_body_modes, zero_frequency_modes


def _direction(axis) -> tuple[float, ...] | None:
    """A 3-D moment axis as a unit vector of positive leading sign, to 9 digits: two
    actuators about one axis on one member end are one DOF; about two axes, two."""
    if axis is None:
        return None
    a = [float(c) for c in axis]
    norm = math.sqrt(sum(c * c for c in a))
    lead = next(c for c in a if abs(c) > 1e-12 * norm)
    return tuple(round(c / norm * math.copysign(1.0, lead), 9) for c in a)


@dataclass(frozen=True)
class Structure:
    """A validated planar or 3-D frame or truss (see the module docstring).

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
    _spatial: bool = field(init=False, compare=False, repr=False, hash=False, default=False)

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
        self._check_spatial()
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
            where = (actuator.node, actuator.member, actuator.kind, _direction(actuator.axis))
            if where in placed:
                raise ValueError(
                    f"actuator at node {actuator.node!r}: a {actuator.kind} actuator on member "
                    f"{member.id!r} is given twice (two controllers on one DOF)"
                )
            placed.add(where)
            if self.is_spatial and actuator.kind == "moment" and actuator.axis is None:
                raise ValueError(
                    f"actuator at node {actuator.node!r}: a moment actuator of a 3-D "
                    "structure needs its axis = [ax, ay, az]"
                )
            if not self.is_spatial and actuator.axis is not None:
                raise ValueError(
                    f"actuator at node {actuator.node!r}: axis applies to a 3-D structure "
                    "(a planar one's moments are about z)"
                )
            length = self.member_length_m(member)
            if actuator.sensor_offset_m >= length:
                raise ValueError(
                    f"actuator at node {actuator.node!r}: sensor_offset_m "
                    f"{actuator.sensor_offset_m:g} m is not inside member {member.id!r}"
                )
            if actuator.sensor_offset_m > 0.0:
                self._check_sensor_split(actuator, member, length)

    @property
    def is_spatial(self) -> bool:
        """A 3-D structure: a node off z = 0 or a member with the 3-D keys."""
        return self._spatial

    def _check_spatial(self) -> None:
        spatial = any(m.is_spatial for m in self.members) or any(n.z_m for n in self.nodes)
        object.__setattr__(self, "_spatial", spatial)
        if not spatial:
            return
        reason = next(
            (f"member {m.id!r} has them" for m in self.members if m.is_spatial),
            next((f"node {n.id!r} has z_m = {n.z_m:g} m" for n in self.nodes if n.z_m), ""),
        )
        for member in self.members:
            if not member.is_spatial:
                raise ValueError(
                    f"member {member.id!r} lacks the 3-D keys {', '.join(SPATIAL_KEYS)}: the "
                    f"structure is 3-D ({reason}), so every member needs them"
                )
            self.local_axes(member)  # refuses a member along its orientation vector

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
        return math.hypot(b.x_m - a.x_m, b.y_m - a.y_m, b.z_m - a.z_m)

    def local_axes(self, member: Member):
        """A 3-D member's local axes ``(3, 3)``: rows x, y, z in global components
        (module docstring; the default orientation is :data:`STEEP`'s)."""
        import numpy as np

        a, b = self.node(member.start), self.node(member.end)
        x = np.array([b.x_m - a.x_m, b.y_m - a.y_m, b.z_m - a.z_m])
        x /= np.linalg.norm(x)
        if member.orientation is None:
            v = np.array([1.0, 0.0, 0.0] if abs(x[2]) > STEEP else [0.0, 0.0, 1.0])
        else:
            v = np.asarray(member.orientation, dtype=float)
        z = np.cross(x, v)
        norm = np.linalg.norm(z)
        # 1e-6 of |v|: within 0.06° of the axis the local y, z axes are set by rounding
        if norm <= 1e-6 * np.linalg.norm(v):
            raise ValueError(
                f"member {member.id!r} is parallel to its orientation vector "
                f"{list(map(float, v))} (it must lie off the member's axis)"
            )
        z /= norm
        return np.array([x, np.cross(z, x), z])

    def direction(self, member: Member) -> tuple[float, float]:
        """cos and sin of the angle of the member's local x axis."""
        a, b = self.node(member.start), self.node(member.end)
        length = self.member_length_m(member)
        return (b.x_m - a.x_m) / length, (b.y_m - a.y_m) / length

    @property
    def rigid_body_modes(self) -> int:
        """Rigid-body motions the supports leave free (0 … 3 planar, 0 … 6 in 3-D); a
        ``clamped`` support fixes the rotation of every member end at its node, at a pinned
        joint too (:func:`waveabsorb.structure.rigidity.rigid_body_modes`; 3-D:
        :meth:`_spatial_rigid_body_modes`). Mechanisms of pinned joints are counted by
        :attr:`zero_frequency_modes`."""
        if self.is_spatial:
            return self._spatial_rigid_body_modes()
        return rigid_body_modes(self.nodes)

    def _spatial_rigid_body_modes(self) -> int:
        """6 less the rank of the supports' constraints on one 3-D rigid motion u = a + c × r,
        on coordinates from the nodes' centre over their radius (as the planar count)."""
        import numpy as np

        points = np.array([[n.x_m, n.y_m, n.z_m] for n in self.nodes])
        points -= points.mean(axis=0)
        points /= np.linalg.norm(points, axis=1).max()
        rows = []
        for node, r in zip(self.nodes, points, strict=True):
            if node.support in ("clamped", "pinned"):
                for e in np.eye(3):
                    rows.append(np.concatenate([e, np.cross(r, e)]))  # (c × r)·e = c·(r × e)
            if node.support == "clamped":
                rows += [np.concatenate([np.zeros(3), e]) for e in np.eye(3)]
        return 6 - (int(np.linalg.matrix_rank(np.array(rows))) if rows else 0)

    @property
    def zero_frequency_modes(self) -> int:
        """Independent motions that deform no member: the rigid-body motions the supports
        leave free and the mechanisms (pinned joints free to turn together: a hinged
        cantilever, a four-bar linkage) — the zero-frequency modes of the FE and the exact
        model alike, from the topology, geometry and supports alone
        (:func:`waveabsorb.structure.rigidity.zero_frequency_modes`). 0 when every mode
        is elastic. A 3-D structure's count is its rigid-body motions only: its mechanisms
        are found by the static stiffness (singular to rounding) and the FE factorization."""
        if self.is_spatial:
            return self.rigid_body_modes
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
