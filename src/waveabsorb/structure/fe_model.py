"""The assembled FE model of a structure (planar or 3-D), shared by both assemblies."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_FE_ELEMENTS = 200_000
"""Finite elements of a structure at most (600,000 DOFs; assembly and ARPACK in seconds)."""


def check_element_count(structure) -> None:
    """Refuse (before any assembly) more than :data:`MAX_FE_ELEMENTS` finite elements."""
    total = sum(m.elements for m in structure.members)
    if total > MAX_FE_ELEMENTS:
        raise ValueError(
            f"structure {structure.name!r} has {total} finite elements in all "
            f"(at most {MAX_FE_ELEMENTS})"
        )


@dataclass(frozen=True)
class FrameFE:
    """Assembled FE model of a structure.

    Attributes
    ----------
    structure
        The description it was built from.
    stiffness, mass
        K and M of the free DOFs, SciPy CSC sparse arrays ``(n_dof, n_dof)``.
    joints
        The joint DOF numbering (the first ``joints.n_dof`` FE DOFs):
        :class:`~waveabsorb.structure.dofs.JointDofs`, or for a 3-D structure
        :class:`~waveabsorb.structure.space.SpaceDofs`.
    member_nodes
        For each member, ``(elements + 1, 3)`` FE DOF numbers of its nodes from start to
        end in global ``[U, V, Θ]`` (−1: fixed); 3-D: ``(elements + 1, 6)``, the interior
        nodes' in the member's local axes (the end rows −1: the joints').
    """

    structure: object
    stiffness: object
    mass: object
    joints: object
    member_nodes: tuple[np.ndarray, ...]

    @property
    def n_dof(self) -> int:
        return int(self.stiffness.shape[0])

    def joint_vector(self, joint_vector: np.ndarray) -> np.ndarray:
        """A load/selection vector over the joint DOFs, padded to all FE DOFs."""
        joint_vector = np.asarray(joint_vector, dtype=float)
        out = np.zeros((self.n_dof, *joint_vector.shape[1:]))
        out[: self.joints.n_dof] = joint_vector
        return out
