"""Finite-element model of a planar frame: axial + Euler–Bernoulli frame elements, sparse.

Each member is divided into its ``elements`` equal elements. An element has the local DOFs
``[u₁, w₁, θ₁, u₂, w₂, θ₂]``: linear axial shape functions (EA/h stiffness, ρAh/6·[[2, 1],
[1, 2]] consistent mass) and the beam's Hermite-cubic bending matrices
(:func:`waveabsorb.beam.fe.element_stiffness`, :func:`~waveabsorb.beam.fe.element_mass`),
rotated to global axes by the member's direction cosines and summed into SciPy sparse
matrices. Joint DOFs come first (numbered by :mod:`waveabsorb.structure.dofs`), then the
interior nodes of each member in member order, three DOFs each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.beam.fe import element_mass, element_stiffness
from waveabsorb.structure.description import Structure
from waveabsorb.structure.dofs import joint_dofs
from waveabsorb.structure.fe_model import MAX_FE_ELEMENTS, FrameFE, check_element_count  # noqa: F401
from waveabsorb.structure.space_fe import assemble_space_frame

_AXIAL = (0, 3)
_BENDING = (1, 2, 4, 5)


def frame_element_matrices(member, lengths_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and consistent mass of frame elements, each ``(n, 6, 6)``."""
    h = np.asarray(lengths_m, dtype=float)
    n = h.size
    k = np.zeros((n, 6, 6))
    m = np.zeros((n, 6, 6))
    axial_k = member.axial_rigidity_n / h
    axial_m = member.linear_density_kg_m * h / 6.0
    for i, a in enumerate(_AXIAL):
        for j, b in enumerate(_AXIAL):
            k[:, a, b] = axial_k * (1.0 if i == j else -1.0)
            m[:, a, b] = axial_m * (2.0 if i == j else 1.0)
    kb = element_stiffness(member.flexural_rigidity_n_m2, h)
    mb = element_mass(member.linear_density_kg_m, h)
    index = np.ix_(range(n), _BENDING, _BENDING)
    k[index] = kb
    m[index] = mb
    return k, m


def assemble_frame(structure: Structure) -> FrameFE:
    """Sparse K and M of ``structure`` (see the module docstring).

    Lumped masses add m to U and V and the rotary inertia to Θ of their node (at a pinned
    joint: to the first member end's rotation). A 3-D structure is assembled by
    :func:`~waveabsorb.structure.space_fe.assemble_space_frame`.
    """
    from scipy.sparse import coo_array

    if structure.is_spatial:
        return assemble_space_frame(structure)
    check_element_count(structure)
    joints = joint_dofs(structure)
    counter = joints.n_dof
    rows, cols, k_vals, m_vals = [], [], [], []
    member_nodes = []
    for m, member in enumerate(structure.members):
        n_el = member.elements
        nodes = np.empty((n_el + 1, 3), dtype=np.intp)
        nodes[0] = joints.member_dofs[m, :3]
        nodes[-1] = joints.member_dofs[m, 3:]
        interior = n_el - 1
        nodes[1:-1] = counter + np.arange(3 * interior).reshape(interior, 3)
        counter += 3 * interior
        member_nodes.append(nodes)
        h = np.full(n_el, joints.lengths_m[m] / n_el)
        ke, me = frame_element_matrices(member, h)
        c, s = joints.rotations[m, 0]
        t = np.zeros((6, 6))
        for block in (0, 3):
            t[block : block + 2, block : block + 2] = [[c, s], [-s, c]]
            t[block + 2, block + 2] = 1.0
        kg = t.T @ ke @ t
        mg = t.T @ me @ t
        dofs = np.concatenate([nodes[:-1], nodes[1:]], axis=1)  # (n_el, 6)
        r = np.broadcast_to(dofs[:, :, None], (n_el, 6, 6)).ravel()
        cc = np.broadcast_to(dofs[:, None, :], (n_el, 6, 6)).ravel()
        keep = (r >= 0) & (cc >= 0)
        rows.append(r[keep])
        cols.append(cc[keep])
        k_vals.append(kg.ravel()[keep])
        m_vals.append(mg.ravel()[keep])
    lumped_rows, lumped_vals = [], []
    for lumped in structure.lumped_masses:
        dof = joints.node_dofs[structure.node_number(lumped.node)]
        for d, value in zip(
            dof, (lumped.mass_kg, lumped.mass_kg, lumped.rotary_inertia_kg_m2), strict=True
        ):
            if d >= 0 and value > 0.0:
                lumped_rows.append(d)
                lumped_vals.append(value)
    if counter == 0:
        raise ValueError(f"structure {structure.name!r} has no free degrees of freedom")
    r = np.concatenate(rows)
    cc = np.concatenate(cols)
    stiffness = coo_array((np.concatenate(k_vals), (r, cc)), shape=(counter, counter)).tocsc()
    lr = np.asarray(lumped_rows, dtype=np.intp)
    mass = coo_array(
        (
            np.concatenate([*m_vals, np.asarray(lumped_vals, dtype=float)]),
            (np.concatenate([r, lr]), np.concatenate([cc, lr])),
        ),
        shape=(counter, counter),
    ).tocsc()
    return FrameFE(structure, stiffness, mass, joints, tuple(member_nodes))


@dataclass(frozen=True)
class FrameModes:
    """Undamped modes of the FE model.

    Attributes
    ----------
    natural_frequencies_rad_s
        ωₙ (rad/s), ascending, ``(k,)``.
    shapes
        Mass-normalized mode shapes ``(n_dof, k)`` (ΦᵀMΦ = I), in m/√kg and rad/√kg.
    """

    fe: FrameFE
    natural_frequencies_rad_s: np.ndarray
    shapes: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.natural_frequencies_rad_s / (2.0 * np.pi)


DENSE_EIGEN_LIMIT = 800
"""Up to this many DOFs the generalized eigenproblem is solved densely (LAPACK)."""
MAX_ALL_MODES_DOFS = 1500
"""FE DOFs at most of a model whose every mode is wanted (the FE and sampled closed loops
keep them all): dense LAPACK beyond ARPACK's reach, and a closed-loop state matrix of twice
that size. Measured (one core): eigh at 1,500 DOFs 1.0 processor s, the eigenvalues of the
3,016-state loop 13.6 s; at 2,400 DOFs 4.4 s and 49 s."""


def fe_dof_count(structure: Structure) -> int:
    """The FE model's DOFs, without assembling it."""
    interior = sum(m.elements - 1 for m in structure.members)
    per_node = 6 if structure.is_spatial else 3
    return joint_dofs(structure).n_dof + per_node * interior


def check_all_modes(structure: Structure) -> None:
    """Refuse (before any work) a structure whose FE model is too large to keep every mode
    (more than :data:`MAX_ALL_MODES_DOFS` DOFs); the message says how to get fewer."""
    n_dof = fe_dof_count(structure)
    if n_dof > MAX_ALL_MODES_DOFS:
        raise ValueError(
            f"structure {structure.name!r}: its FE model has {n_dof:,} DOFs; the FE "
            f"closed loop keeps every mode and takes at most {MAX_ALL_MODES_DOFS:,} (a dense "
            "state matrix of twice that): give the members fewer elements (the exact loop "
            "does not depend on them)"
        )


def all_modes(fe: FrameFE) -> FrameModes:
    """Every mode of the FE model (for a closed loop that keeps them all).

    Raises
    ------
    ValueError
        More than :data:`MAX_ALL_MODES_DOFS` DOFs (:func:`check_all_modes`), or an
        unsupported structure.
    """
    check_all_modes(fe.structure)
    return frame_modes(fe, fe.n_dof)


def _shift_invert(fe: FrameFE, sigma: float):
    """(K − σM)⁻¹ as a linear operator, for ARPACK. K − σM is symmetric positive definite
    (σ < 0), so it is factored with diagonal pivots on a symmetric ordering: SuperLU's
    default partial pivoting fills in a frame's LU thirty-fold (6 s instead of 0.08 s for
    1,770 members meeting at 60 joints)."""
    from scipy.sparse.linalg import LinearOperator, splu

    shifted = (fe.stiffness - sigma * fe.mass).tocsc()
    lu = splu(
        shifted,
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )
    return LinearOperator(shifted.shape, matvec=lu.solve, dtype=float)


def frame_modes(fe: FrameFE, count: int) -> FrameModes:
    """The lowest ``count`` modes: dense ``eigh`` for small models, else ARPACK ``eigsh`` in
    shift-invert mode about σ slightly below zero (so that K − σM is positive definite).

    A zero-frequency mode (a rigid-body motion or a mechanism) is found from the
    structure's topology and supports
    (:meth:`~waveabsorb.structure.description.Structure.require_supported`), not from the
    size of ω₁² against the model's stiffest element: an elastic frame's first mode may lie
    any distance below that (1e-12 of it for an L-frame with a soft arm).

    Raises
    ------
    ValueError
        If ``count`` is not in 1..n_dof − 1 (ARPACK) or 1..n_dof, if the structure is not
        supported (a rigid-body motion its supports leave free, or a mechanism), or if its
        stiffness is singular to rounding (not positive definite as computed).
    """
    import scipy.linalg
    import scipy.sparse.linalg

    if (
        isinstance(count, bool)
        or not isinstance(count, int | np.integer)
        or not 1 <= count <= fe.n_dof
    ):
        raise ValueError(f"count must be an integer in 1..{fe.n_dof} (got {count!r})")
    fe.structure.require_supported()
    if count >= fe.n_dof - 1 and fe.n_dof > MAX_ALL_MODES_DOFS:
        raise ValueError(
            f"count must be below {fe.n_dof - 1} for a model this large ({fe.n_dof:,} DOFs)"
        )
    if fe.n_dof <= DENSE_EIGEN_LIMIT or count >= fe.n_dof - 1:
        # Solve Mx = μKx (μ = 1/ω², largest first): Cholesky of K makes the low modes
        # accurate relative to themselves, where K x = ω²Mx would be accurate only
        # relative to the stiffest (axial) entries — 1e-8 off for the FSS beam's mode 1.
        stiffness = fe.stiffness.toarray()
        try:
            mu, vectors = scipy.linalg.eigh(
                fe.mass.toarray(), stiffness, subset_by_index=(fe.n_dof - count, fe.n_dof - 1)
            )
        except np.linalg.LinAlgError:
            raise ValueError(
                f"structure {fe.structure.name!r} is not supported: its FE stiffness is "
                "singular to rounding (members whose stiffnesses span more than 16 orders "
                "of magnitude)"
            ) from None
        values = 1.0 / mu[::-1]
        vectors = vectors[:, ::-1]
        vectors /= np.sqrt(np.einsum("ik,ik->k", vectors, fe.mass @ vectors))
    else:
        scale = abs(fe.stiffness.diagonal()).max() / abs(fe.mass.diagonal()).max()
        sigma = -1e-9 * scale
        values, vectors = scipy.sparse.linalg.eigsh(
            fe.stiffness, k=count, M=fe.mass, sigma=sigma, which="LM",
            OPinv=_shift_invert(fe, sigma),
        )  # fmt: skip
        order = np.argsort(values)
        values, vectors = values[order], vectors[:, order]
    if not (np.all(np.isfinite(values)) and values[0] > 0.0):
        # No mechanism (checked above), so K is positive definite: a value ≤ 0 is rounding.
        raise ValueError(
            f"structure {fe.structure.name!r} is not supported: its FE stiffness is "
            f"singular to rounding (lowest eigenvalue ω² = {values[0]:.3g} rad²/s²)"
        )
    return FrameModes(fe, np.sqrt(values), vectors)
