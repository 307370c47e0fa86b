"""Degrees of freedom of a 3-D structure's joints, shared by its FE and exact models.

Every node has the three translations U (global x, y, z). A rigid joint adds the three
rotations Θ about global x, y, z, which every member end there shares. A pinned joint (a
ball joint) leaves each member end its own two bending rotations (about its local y and z
axes) and ties the ends' twists to the joint: the joint keeps one rotation per direction
its members span (one for collinear members, three for members in space), so a member
between two pins cannot spin about its own axis and two collinear pinned members share one
twist. Supports remove DOFs (``pinned``: U; ``clamped``: U and every rotation at the node).

A member's twelve local end DOFs ``[u, v, w, θx, θy, θz]`` (start, then end; local axes of
:meth:`~waveabsorb.structure.description.Structure.local_axes`) are ``T · g`` with ``g`` the
sixteen global DOFs it touches: per end ``[U (3), Θ (3), β_y, β_z]`` (``β``: a pinned end's
own bending rotations, in local axes; −1 where absent). Reduced DOFs are numbered in node
order, so the exact model's global matrix stays narrow-banded along a truss.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.structure.description import Structure

END_GLOBAL = 8
"""Global DOF entries per member end: U (3), Θ (3), β_y, β_z."""
_SPAN = 1e-9
"""Singular values of a pinned joint's stacked member axes below this (relative to the
largest) are directions its members do not span: members within 1e-9 rad of collinear
are collinear to rounding of their coordinates."""


@dataclass(frozen=True)
class SpaceDofs:
    """DOF numbers of a 3-D structure's joints (module docstring).

    Attributes
    ----------
    member_dofs
        ``(n_members, 16)``: the reduced DOF of each global entry (−1: absent or removed).
    transforms
        ``(n_members, 12, 16)``: local end DOFs = ``transforms[m] @ g``.
    node_dofs
        ``(n_nodes, 3)``: the translations U of each node (−1: removed).
    node_rotations
        Per node, ``(dofs, basis)``: the reduced DOFs ``(r,)`` of the joint's rotation and
        the global directions ``(3, r)`` they turn about (orthonormal; r = 3 at a rigid
        joint, the span of the members at a pinned one, 0 where a support fixes them).
    n_dof
        Number of free joint DOFs.
    axes
        ``(n_members, 3, 3)``: each member's local axes (rows x, y, z, global components).
    lengths_m
        ``(n_members,)``.
    """

    member_dofs: np.ndarray
    transforms: np.ndarray
    node_dofs: np.ndarray
    node_rotations: tuple[tuple[np.ndarray, np.ndarray], ...]
    n_dof: int
    axes: np.ndarray
    lengths_m: np.ndarray

    def transformation(self) -> np.ndarray:
        """``(n_members, 12, 16)`` T (as the planar :class:`~waveabsorb.structure.dofs.JointDofs`
        has its own)."""
        return self.transforms


def _joint_basis(axes: list[np.ndarray]) -> np.ndarray:
    """Orthonormal basis ``(3, r)`` of the directions the member axes span."""
    _, values, vt = np.linalg.svd(np.array(axes), full_matrices=True)
    rank = int(np.sum(values > _SPAN * values[0]))
    return vt[:rank].T


def space_dofs(structure: Structure) -> SpaceDofs:
    """Number the joint DOFs of a 3-D ``structure`` (see the module docstring)."""
    members = structure.members
    axes = np.array([structure.local_axes(m) for m in members])
    lengths = np.array([structure.member_length_m(m) for m in members])
    ends_at: dict[str, list[tuple[int, int]]] = {n.id: [] for n in structure.nodes}
    for m, member in enumerate(members):
        ends_at[member.start].append((m, 0))
        ends_at[member.end].append((m, 1))
    member_dofs = np.full((len(members), 2 * END_GLOBAL), -1, dtype=np.intp)
    transforms = np.zeros((len(members), 12, 2 * END_GLOBAL))
    node_dofs = np.full((len(structure.nodes), 3), -1, dtype=np.intp)
    rotations = []
    counter = 0
    for k, node in enumerate(structure.nodes):
        if node.support == "free":
            node_dofs[k] = counter + np.arange(3)
            counter += 3
        ends = ends_at[node.id]
        fixed = node.support == "clamped"
        if node.joint == "rigid":
            basis = np.eye(3)
        else:
            basis = _joint_basis([axes[m, 0] for m, _ in ends])
        r = 0 if fixed else basis.shape[1]
        dofs = counter + np.arange(r)
        counter += r
        rotations.append((dofs, basis[:, :r] if r else np.zeros((3, 0))))
        for m, end in ends:
            g = END_GLOBAL * end
            local = 6 * end
            member_dofs[m, g : g + 3] = node_dofs[k]
            transforms[m, local : local + 3, g : g + 3] = axes[m]
            # the joint's rotation, expressed in its r DOFs: Θ = basis @ q
            member_dofs[m, g + 3 : g + 3 + r] = dofs
            turn = axes[m] @ basis[:, :r]  # local rotations per joint DOF, (3, r)
            if node.joint == "rigid":
                transforms[m, local + 3 : local + 6, g + 3 : g + 3 + r] = turn
            else:
                transforms[m, local + 3, g + 3 : g + 3 + r] = turn[0]  # the twist
                if not fixed:
                    member_dofs[m, g + 6 : g + 8] = counter + np.arange(2)
                    counter += 2
                    transforms[m, local + 4, g + 6] = transforms[m, local + 5, g + 7] = 1.0
    return SpaceDofs(member_dofs, transforms, node_dofs, tuple(rotations), counter, axes,
                     lengths)  # fmt: skip


def space_lumped(structure: Structure, dofs: SpaceDofs) -> np.ndarray:
    """Diagonal lumped mass and rotary inertia over the joint DOFs, ``(n_dof,)``: ``mass_kg``
    on the node's free translations, ``rotary_inertia_kg_m2`` on each rotation its joint has
    (isotropic, so any orthonormal basis of them takes it whole)."""
    out = np.zeros(dofs.n_dof)
    for lumped in structure.lumped_masses:
        k = structure.node_number(lumped.node)
        translations = dofs.node_dofs[k]
        out[translations[translations >= 0]] += lumped.mass_kg
        out[dofs.node_rotations[k][0]] += lumped.rotary_inertia_kg_m2
    return out


def space_actuator_vectors(
    structure: Structure, dofs: SpaceDofs, sensor_nodes
) -> tuple[np.ndarray, np.ndarray]:
    """Input and output vectors of a 3-D structure's actuators, ``(n_dof, n_act)`` each.

    Moment: a unit moment about the actuator's ``axis`` a on its member's end, the work
    conjugate of that end's rotation about a (Tᵀ·R a over the end's global entries: at a
    rigid joint the joint's Θ, at a ball joint the member end's own rotation); output the
    rotation about a at the sensor node (the same end when collocated, the sensor node's Θ
    otherwise). Force: a unit force along the member's local +x at its end; output the
    displacement along it.
    """
    b = np.zeros((dofs.n_dof, len(structure.actuators)))
    c = np.zeros_like(b)
    for k, actuator in enumerate(structure.actuators):
        m = structure.member_number(actuator.member)
        member = structure.members[m]
        end = 0 if member.start == actuator.node else 1
        entries = dofs.member_dofs[m, END_GLOBAL * end : END_GLOBAL * (end + 1)]
        rows = dofs.transforms[m, 6 * end : 6 * end + 6, END_GLOBAL * end : END_GLOBAL * (end + 1)]
        if actuator.kind == "moment":
            axis = np.asarray(actuator.axis, dtype=float)
            axis /= np.linalg.norm(axis)
            vector = rows[3:].T @ (dofs.axes[m] @ axis)  # over the end's 8 entries
        else:
            vector = rows[:3].T @ np.array([1.0, 0.0, 0.0])
        keep = entries >= 0
        np.add.at(b[:, k], entries[keep], vector[keep])
        sensor = sensor_nodes[k]
        if actuator.kind == "force" or sensor == actuator.node:
            c[:, k] = b[:, k]
        else:
            rotation, basis = dofs.node_rotations[structure.node_number(sensor)]
            c[rotation, k] = basis.T @ axis
    if np.any(~b.any(axis=0)):
        k = int(np.flatnonzero(~b.any(axis=0))[0])
        raise ValueError(
            f"actuator at node {structure.actuators[k].node!r} acts on a DOF its support removes"
        )
    return b, c
