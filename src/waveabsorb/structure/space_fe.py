"""Finite-element model of a 3-D frame: 12-DOF Euler–Bernoulli frame elements, sparse.

Each member is divided into its ``elements`` equal elements with local DOFs
``[u, v, w, θx, θy, θz]`` at both nodes (local axes of the member):

* axial u and St-Venant torsion θx: linear shape functions, stiffness EA/h and GJ/h,
  consistent mass ρAh/6·[[2, 1], [1, 2]] and ρI_p·h/6·[[2, 1], [1, 2]] (I_p = I_y + I_z);
* bending in the local x–y plane (v, θz = v′, EI_z) and in the x–z plane (w, θy = −w′, EI_y):
  the beam's Hermite-cubic matrices (:func:`waveabsorb.beam.fe.element_stiffness`,
  :func:`~waveabsorb.beam.fe.element_mass`), the x–z plane's with its rotation signs
  flipped (a right-handed θy turns +z towards −x).

The member ends' DOFs are the joints' (:mod:`waveabsorb.structure.space`, 16 global entries
per member); interior nodes keep their six DOFs in the member's local axes, numbered after
the joints, member by member. Lumped masses add m to the three translations of their node
and their rotary inertia to each rotation the joint has.
"""

from __future__ import annotations

import numpy as np

from waveabsorb.beam.fe import element_mass, element_stiffness
from waveabsorb.structure.description import Structure
from waveabsorb.structure.fe_model import FrameFE, check_element_count
from waveabsorb.structure.space import END_GLOBAL, space_dofs, space_lumped

_AXIAL = (0, 6)
_TORSION = (3, 9)
_BEND_XY = (1, 5, 7, 11)  # v, θz: θz = +v′
_BEND_XZ = (2, 4, 8, 10)  # w, θy: θy = −w′
_FLIP = np.array([1.0, -1.0, 1.0, -1.0])


def _rod(k: np.ndarray, m: np.ndarray, dofs, stiffness, mass) -> None:
    for i, a in enumerate(dofs):
        for j, b in enumerate(dofs):
            k[:, a, b] = stiffness * (1.0 if i == j else -1.0)
            m[:, a, b] = mass * (2.0 if i == j else 1.0)


def space_element_matrices(member, lengths_m: np.ndarray, torsional_inertia: bool = True):
    """Local stiffness and consistent mass of 3-D frame elements, each ``(n, 12, 12)``.

    Parameters
    ----------
    member
        A 3-D :class:`~waveabsorb.structure.description.Member`.
    lengths_m
        Element lengths h (m), ``(n,)``.
    torsional_inertia
        Keep the torsional inertia ρI_p (``False``: leave it out, as a peer's element that
        lumps no rotary mass into its consistent matrix does; for comparisons only).
    """
    h = np.asarray(lengths_m, dtype=float)
    n = h.size
    k = np.zeros((n, 12, 12))
    m = np.zeros((n, 12, 12))
    rho_a = member.linear_density_kg_m
    _rod(k, m, _AXIAL, member.axial_rigidity_n / h, rho_a * h / 6.0)
    polar = member.density_kg_m3 * (member.second_moment_y_m4 + member.second_moment_z_m4)
    _rod(k, m, _TORSION, member.torsional_rigidity_n_m2 / h,
         (polar if torsional_inertia else 0.0) * h / 6.0)  # fmt: skip
    mb = element_mass(rho_a, h)
    for dofs, second, sign in (
        (_BEND_XY, member.second_moment_z_m4, np.ones(4)),
        (_BEND_XZ, member.second_moment_y_m4, _FLIP),
    ):
        index = np.ix_(range(n), dofs, dofs)
        flip = sign[:, None] * sign[None, :]
        k[index] = element_stiffness(member.youngs_modulus_pa * second, h) * flip
        m[index] = mb * flip
    return k, m


def assemble_space_frame(structure: Structure, torsional_inertia: bool = True) -> FrameFE:
    """Sparse K and M of a 3-D ``structure`` (see the module docstring).

    Returns a :class:`~waveabsorb.structure.fe.FrameFE` whose ``joints`` is the
    :class:`~waveabsorb.structure.space.SpaceDofs`.
    """
    from scipy.sparse import coo_array

    check_element_count(structure)
    joints = space_dofs(structure)
    counter = joints.n_dof
    weights, indices, k_local, m_local, member_nodes = [], [], [], [], []
    for m, member in enumerate(structure.members):
        n_el = member.elements
        # each FE node: 8 global entries and the (6, 8) map from them to its local DOFs
        node_index = np.full((n_el + 1, END_GLOBAL), -1, dtype=np.intp)
        node_weight = np.zeros((n_el + 1, 6, END_GLOBAL))
        for end, row in ((0, 0), (1, n_el)):
            g = END_GLOBAL * end
            node_index[row] = joints.member_dofs[m, g : g + END_GLOBAL]
            node_weight[row] = joints.transforms[m, 6 * end : 6 * end + 6, g : g + END_GLOBAL]
        interior = n_el - 1
        nodes = np.full((n_el + 1, 6), -1, dtype=np.intp)
        nodes[1:-1] = counter + np.arange(6 * interior).reshape(interior, 6)
        counter += 6 * interior
        node_index[1:-1, :6] = nodes[1:-1]
        node_weight[1:-1, :, :6] = np.eye(6)
        member_nodes.append(nodes)
        ke, me = space_element_matrices(member, np.full(n_el, joints.lengths_m[m] / n_el),
                                        torsional_inertia)  # fmt: skip
        w = np.zeros((n_el, 12, 2 * END_GLOBAL))
        w[:, :6, :END_GLOBAL] = node_weight[:-1]
        w[:, 6:, END_GLOBAL:] = node_weight[1:]
        weights.append(w)
        indices.append(np.concatenate([node_index[:-1], node_index[1:]], axis=1))
        k_local.append(ke)
        m_local.append(me)
    w = np.concatenate(weights)
    idx = np.concatenate(indices)
    wt = w.transpose(0, 2, 1)  # Wᵀ k W per element: batched matmul, 10× einsum's 3 operands
    kg = wt @ np.concatenate(k_local) @ w
    mg = wt @ np.concatenate(m_local) @ w
    rows = np.broadcast_to(idx[:, :, None], kg.shape).ravel()
    cols = np.broadcast_to(idx[:, None, :], kg.shape).ravel()
    keep = (rows >= 0) & (cols >= 0)
    diagonal = space_lumped(structure, joints)
    lumped_rows = np.flatnonzero(diagonal)
    lumped_vals = diagonal[lumped_rows]
    if counter == 0:
        raise ValueError(f"structure {structure.name!r} has no free degrees of freedom")
    r, c = rows[keep], cols[keep]
    stiffness = coo_array((kg.ravel()[keep], (r, c)), shape=(counter, counter)).tocsc()
    lr = np.asarray(lumped_rows, dtype=np.intp)
    mass = coo_array(
        (np.concatenate([mg.ravel()[keep], np.asarray(lumped_vals, dtype=float)]),
         (np.concatenate([r, lr]), np.concatenate([c, lr]))),
        shape=(counter, counter),
    ).tocsc()  # fmt: skip
    return FrameFE(structure, stiffness, mass, joints, tuple(member_nodes))
