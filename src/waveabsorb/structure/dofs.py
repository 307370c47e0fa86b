"""Degrees of freedom of a structure's joints, shared by the FE and the exact model.

Each node has two translations (U, V along global x, y); a rigid joint has one rotation Θ,
a pinned joint one rotation per member end. Supports remove DOFs; the rest are numbered
0..n−1 in node order, so the exact model's global matrix is narrow-banded for a structure
whose nodes are listed along its length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.structure.description import Structure
from waveabsorb.structure.space import SpaceDofs, space_actuator_vectors, space_dofs


@dataclass(frozen=True)
class JointDofs:
    """DOF numbers of the structure's joints.

    Attributes
    ----------
    member_dofs
        ``(n_members, 6)``: for each member, the reduced DOF of ``[U, V, Θ]`` at its start
        and end (−1: removed by a support).
    node_dofs
        ``(n_nodes, 3)``: ``[U, V, Θ]`` of each node (Θ: the first member end's rotation at
        a pinned joint); −1 where removed.
    n_dof
        Number of free joint DOFs.
    rotations
        ``(n_members, 2, 2)`` ``[[c, s], [−s, c]]``-style direction cosines: row 0 the local
        x axis, row 1 the local y axis, both in global components.
    lengths_m
        ``(n_members,)``.
    """

    member_dofs: np.ndarray
    node_dofs: np.ndarray
    n_dof: int
    rotations: np.ndarray
    lengths_m: np.ndarray

    def transformation(self) -> np.ndarray:
        """``(n_members, 6, 6)`` T with local end DOFs [u, w, θ]×2 = T · global [U, V, Θ]×2."""
        t = np.zeros((self.rotations.shape[0], 6, 6))
        for block in (0, 3):
            t[:, block : block + 2, block : block + 2] = self.rotations
            t[:, block + 2, block + 2] = 1.0
        return t


def joint_dofs(structure: Structure) -> JointDofs | SpaceDofs:
    """Number the joint DOFs of ``structure`` (see the module docstring; a 3-D structure's
    are :func:`~waveabsorb.structure.space.space_dofs`)."""
    if structure.is_spatial:
        return space_dofs(structure)
    counter = 0
    node_dofs = np.full((len(structure.nodes), 3), -1, dtype=np.intp)
    member_dofs = np.full((len(structure.members), 6), -1, dtype=np.intp)
    first_end: dict[str, bool] = {}
    ends_at: dict[str, list[tuple[int, int]]] = {n.id: [] for n in structure.nodes}
    for m, member in enumerate(structure.members):
        ends_at[member.start].append((m, 0))
        ends_at[member.end].append((m, 1))
    for k, node in enumerate(structure.nodes):
        fixed_translation = node.support in ("clamped", "pinned")
        for axis in (0, 1):
            if not fixed_translation:
                node_dofs[k, axis] = counter
                counter += 1
        fixed_rotation = node.support == "clamped"
        if node.joint == "rigid":
            if not fixed_rotation:
                node_dofs[k, 2] = counter
                counter += 1
            for m, end in ends_at[node.id]:
                member_dofs[m, 3 * end : 3 * end + 3] = node_dofs[k]
        else:
            for m, end in ends_at[node.id]:
                member_dofs[m, 3 * end : 3 * end + 2] = node_dofs[k, :2]
                if not fixed_rotation:
                    member_dofs[m, 3 * end + 2] = counter
                    if not first_end.get(node.id):
                        node_dofs[k, 2] = counter
                        first_end[node.id] = True
                    counter += 1
    rotations = np.zeros((len(structure.members), 2, 2))
    lengths = np.zeros(len(structure.members))
    for m, member in enumerate(structure.members):
        c, s = structure.direction(member)
        rotations[m] = [[c, s], [-s, c]]
        lengths[m] = structure.member_length_m(member)
    return JointDofs(member_dofs, node_dofs, counter, rotations, lengths)


def end_dof(structure: Structure, dofs: JointDofs, node_id: str, member_id: str) -> np.ndarray:
    """``[U, V, Θ]`` reduced DOFs of ``member_id``'s end at ``node_id`` (−1: removed)."""
    m = structure.member_number(member_id)
    member = structure.members[m]
    end = 0 if member.start == node_id else 1
    return dofs.member_dofs[m, 3 * end : 3 * end + 3]


def actuator_vectors(
    structure: Structure, dofs: JointDofs, sensor_nodes
) -> tuple[np.ndarray, np.ndarray]:
    """Input and output vectors of the actuators over the joint DOFs, ``(n_dof, n_act)`` each.

    Moment: a unit moment on the member end's rotation; output the rotation at the sensor
    node (a rigid joint's or the sensor's own node). Force: a unit force along the member
    axis (local +x) at its end; output the axial displacement there.
    """
    if structure.is_spatial:
        return space_actuator_vectors(structure, dofs, sensor_nodes)
    b = np.zeros((dofs.n_dof, len(structure.actuators)))
    c = np.zeros_like(b)
    for k, actuator in enumerate(structure.actuators):
        at = end_dof(structure, dofs, actuator.node, actuator.member)
        if actuator.kind == "moment":
            if at[2] >= 0:
                b[at[2], k] = 1.0
            sensor = sensor_nodes[k]
            if sensor == actuator.node:
                out = at[2]
            else:
                out = dofs.node_dofs[structure.node_number(sensor), 2]
            if out >= 0:
                c[out, k] = 1.0
        else:
            m = structure.member_number(actuator.member)
            axis = dofs.rotations[m, 0]
            for i in range(2):
                if at[i] >= 0:
                    b[at[i], k] = axis[i]
                    c[at[i], k] = axis[i]
    if np.any(~b.any(axis=0)):
        k = int(np.flatnonzero(~b.any(axis=0))[0])
        raise ValueError(
            f"actuator at node {structure.actuators[k].node!r} acts on a DOF its support removes"
        )
    return b, c
