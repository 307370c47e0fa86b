"""Euler–Bernoulli finite elements: Hermite-cubic stiffness, consistent mass, assembly.

Degrees of freedom are ordered node by node, ``[w_0, θ_0, w_1, θ_1, …]`` (w in m, θ in
rad). Constrained DOFs (end conditions) are removed. The global matrices are symmetric
with half-bandwidth 3 and are stored in LAPACK lower banded form (``ab[k, j] = A[j + k,
j]``, shape ``(4, n)``), so a 10,000-element beam costs kilobytes, not gigabytes.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from waveabsorb.beam.description import Beam

HALF_BANDWIDTH = 3
DOF_KINDS = ("w", "theta")

_CONSTRAINED: dict[str, tuple[int, ...]] = {
    # which local DOFs (0 = w, 1 = θ) an end condition removes
    "clamped": (0, 1),
    "pinned": (0,),
    "guided": (1,),
    "free": (),
}


def element_stiffness(flexural_rigidity_n_m2: float, lengths_m: np.ndarray) -> np.ndarray:
    """Hermite-cubic bending stiffness matrices, shape ``(n, 4, 4)`` (N/m, N, N·m)."""
    h = np.asarray(lengths_m, dtype=float)[:, None, None]
    pattern = np.array(
        [[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], dtype=float
    )
    powers = np.array([[0, 1, 0, 1], [1, 2, 1, 2], [0, 1, 0, 1], [1, 2, 1, 2]])
    return flexural_rigidity_n_m2 * pattern * h**powers / h**3


def element_mass(linear_density_kg_m: float, lengths_m: np.ndarray) -> np.ndarray:
    """Consistent mass matrices of Hermite-cubic elements, shape ``(n, 4, 4)`` (kg, kg·m, kg·m²)."""
    h = np.asarray(lengths_m, dtype=float)[:, None, None]
    pattern = np.array(
        [[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]],
        dtype=float,
    )
    powers = np.array([[0, 1, 0, 1], [1, 2, 1, 2], [0, 1, 0, 1], [1, 2, 1, 2]])
    return linear_density_kg_m * h * pattern * h**powers / 420.0


def _banded_lower(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, n: int) -> np.ndarray:
    """Sum triplets of a symmetric matrix into lower banded storage (upper triplets dropped)."""
    keep = rows >= cols
    ab = np.zeros((HALF_BANDWIDTH + 1, n))
    np.add.at(ab, (rows[keep] - cols[keep], cols[keep]), vals[keep])
    return ab


def banded_to_dense(ab: np.ndarray) -> np.ndarray:
    """Expand lower banded storage to a full symmetric dense matrix."""
    n = ab.shape[1]
    dense = np.zeros((n, n))
    for k in range(ab.shape[0]):
        idx = np.arange(n - k)
        dense[idx + k, idx] = ab[k, : n - k]
        dense[idx, idx + k] = ab[k, : n - k]
    return dense


def banded_matvec(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Product of a symmetric lower-banded matrix with ``x`` (vector or columns)."""
    n = ab.shape[1]
    y = ab[0][:, None] * x if x.ndim == 2 else ab[0] * x
    for k in range(1, ab.shape[0]):
        band = ab[k, : n - k]
        if x.ndim == 2:
            band = band[:, None]
        y[k:] += band * x[: n - k]
        y[: n - k] += band * x[k:]
    return y


@dataclass(frozen=True)
class FEModel:
    """Assembled finite-element model of a beam.

    Attributes
    ----------
    beam
        The description it was built from.
    stiffness_banded, mass_banded
        K (N/m …) and M (kg …) of the free DOFs, lower banded storage ``(4, n_dof)``.
    free_dofs
        For each free DOF, its index in the full node-by-node DOF vector (length
        ``2 * n_nodes``).
    """

    beam: Beam
    stiffness_banded: np.ndarray
    mass_banded: np.ndarray
    free_dofs: np.ndarray

    @property
    def n_dof(self) -> int:
        return int(self.free_dofs.size)

    @cached_property
    def _full_to_free(self) -> np.ndarray:
        lookup = np.full(2 * (self.beam.n_elements + 1), -1, dtype=np.intp)
        lookup[self.free_dofs] = np.arange(self.n_dof)
        return lookup

    def dof(self, node: int, kind: str) -> int | None:
        """Index of a node's DOF (``kind`` is ``"w"`` or ``"theta"``); ``None`` if constrained."""
        if kind not in DOF_KINDS:
            raise ValueError(f"kind must be one of {DOF_KINDS} (got {kind!r})")
        n_nodes = self.beam.n_elements + 1
        if not 0 <= node < n_nodes:
            raise ValueError(f"node must be in 0..{n_nodes - 1} (got {node})")
        index = int(self._full_to_free[2 * node + DOF_KINDS.index(kind)])
        return None if index < 0 else index

    def load_vector(self, loads: dict[tuple[int, str], float]) -> np.ndarray:
        """Nodal load vector from ``{(node, kind): value}``; loads on constrained DOFs vanish."""
        f = np.zeros(self.n_dof)
        for (node, kind), value in loads.items():
            index = self.dof(node, kind)
            if index is not None:
                f[index] += value
        return f

    def stiffness_dense(self) -> np.ndarray:
        return banded_to_dense(self.stiffness_banded)

    def mass_dense(self) -> np.ndarray:
        return banded_to_dense(self.mass_banded)

    def to_sparse(self) -> tuple[object, object]:
        """K and M as SciPy CSC sparse arrays (imports SciPy on first use)."""
        from scipy.sparse import dia_array

        def expand(ab: np.ndarray):
            n = ab.shape[1]
            # Upper diagonals in DIA storage are indexed by column: shift each lower band.
            upper = np.zeros((HALF_BANDWIDTH, n))
            for k in range(1, HALF_BANDWIDTH + 1):
                upper[HALF_BANDWIDTH - k, k:] = ab[k, : n - k]
            data = np.vstack([upper, ab])
            offsets = np.concatenate(
                [np.arange(HALF_BANDWIDTH, 0, -1), -np.arange(HALF_BANDWIDTH + 1)]
            )
            return dia_array((data, offsets), shape=(n, n)).tocsc()

        return expand(self.stiffness_banded), expand(self.mass_banded)


def full_dof_vectors(fe: FEModel, vectors: np.ndarray) -> np.ndarray:
    """Scatter free-DOF vectors ``(n_dof, k)`` into node-by-node vectors ``(2 n_nodes, k)``."""
    full = np.zeros((2 * (fe.beam.n_elements + 1), vectors.shape[1]))
    full[fe.free_dofs] = vectors
    return full


def stiffness_factor(fe: FEModel, vectors: np.ndarray) -> np.ndarray:
    """G·x for free-DOF vectors x ``(n_dof, k)``, where K = GᵀG; shape ``(2 n_elements, k)``.

    Each element's strain energy is written in its two natural deformations, the end
    rotations relative to the chord, d = (θ₁ − ψ, θ₂ − ψ) with ψ = (w₂ − w₁)/h, and the
    natural stiffness (EI/h)[[4, 2], [2, 4]] = RᵀR. Evaluating the energy this way, from
    differences, keeps the rigid-body null space exact; the assembled K of a fine mesh has
    entries ~EI/h³ whose rounding alone perturbs the lowest eigenvalue by O(1) at 10,000
    elements.
    """
    full = full_dof_vectors(fe, vectors)
    w, theta = full[0::2], full[1::2]
    h = fe.beam.lengths_m[:, None]
    chord = (w[1:] - w[:-1]) / h
    d_start = theta[:-1] - chord
    d_end = theta[1:] - chord
    scale = np.sqrt(fe.beam.flexural_rigidity_n_m2 / h)
    return np.vstack([scale * (2.0 * d_start + d_end), scale * np.sqrt(3.0) * d_end])


def assemble(beam: Beam) -> FEModel:
    """Assemble the beam's stiffness and consistent mass matrices with its end conditions.

    Lumped masses add to the translational and rotational diagonal of their node.
    """
    n_el = beam.n_elements
    n_full = 2 * (n_el + 1)
    ke = element_stiffness(beam.flexural_rigidity_n_m2, beam.lengths_m)
    me = element_mass(beam.linear_density_kg_m, beam.lengths_m)

    local = np.arange(4)
    dofs = 2 * np.arange(n_el)[:, None] + local[None, :]  # (n_el, 4)
    rows = np.broadcast_to(dofs[:, :, None], (n_el, 4, 4)).ravel()
    cols = np.broadcast_to(dofs[:, None, :], (n_el, 4, 4)).ravel()
    k_vals = ke.ravel()
    m_vals = me.ravel()

    lumped_dofs = []
    lumped_vals = []
    for lumped in beam.lumped_masses:
        lumped_dofs += [2 * lumped.node, 2 * lumped.node + 1]
        lumped_vals += [lumped.mass_kg, lumped.rotary_inertia_kg_m2]

    constrained = list(_CONSTRAINED[beam.root])
    constrained += [2 * n_el + c for c in _CONSTRAINED[beam.tip]]
    free = np.setdiff1d(np.arange(n_full), constrained)
    full_to_free = np.full(n_full, -1, dtype=np.intp)
    full_to_free[free] = np.arange(free.size)
    if free.size == 0:
        raise ValueError("beam has no free degrees of freedom")

    def reduce(r, c, v):
        r, c = full_to_free[r], full_to_free[c]
        keep = (r >= 0) & (c >= 0)
        return r[keep], c[keep], np.asarray(v)[keep]

    stiffness = _banded_lower(*reduce(rows, cols, k_vals), free.size)
    ld = np.asarray(lumped_dofs, dtype=np.intp)
    mass = _banded_lower(
        *reduce(
            np.concatenate([rows, ld]),
            np.concatenate([cols, ld]),
            np.concatenate([m_vals, np.asarray(lumped_vals, dtype=float)]),
        ),
        free.size,
    )
    return FEModel(beam=beam, stiffness_banded=stiffness, mass_banded=mass, free_dofs=free)
