"""Euler–Bernoulli finite elements: Hermite-cubic stiffness, consistent mass, assembly.

Degrees of freedom are ordered node by node, ``[w_0, θ_0, w_1, θ_1, …]`` (w in m, θ in
rad). Constrained DOFs (end conditions) are removed. The global matrices are symmetric
with half-bandwidth 3 and are stored in LAPACK lower banded form (``ab[k, j] = A[j + k,
j]``, shape ``(4, n)``), so a 10,000-element beam costs kilobytes, not gigabytes.

A rigid-hub root is a constraint transformation q_full = T q: the root node's two DOFs
follow the hub angle ψ (w₀ = Rψ, θ₀ = ψ), and ψ takes θ₀'s place as the first reduced DOF,
so K = TᵀK_fT and M = TᵀM_fT + Jψ̈ keep half-bandwidth 3. Each full DOF follows at most one
reduced DOF with one coefficient, stored as ``reduced_index``/``reduced_coefficient``.

A compliant root keeps the DOF its spring restrains (θ₀ for k_θ, w₀ for k_w) and adds the
spring to K's diagonal there (energy ½k_θθ₀², ½k_w w₀²) instead of deleting the DOF.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._display import Rows, Summary, count, num

if TYPE_CHECKING:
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
    for k in range(1, min(ab.shape[0], n)):  # a model smaller than the band has fewer diagonals
        band = ab[k, : n - k]
        if x.ndim == 2:
            band = band[:, None]
        y[k:] += band * x[: n - k]
        y[: n - k] += band * x[k:]
    return y


@dataclass(frozen=True, repr=False)
class FEModel(Summary):
    """Assembled finite-element model of a beam.

    Attributes
    ----------
    beam
        The description it was built from.
    stiffness_banded, mass_banded
        K (N/m …) and M (kg …) of the free DOFs, lower banded storage ``(4, n_dof)``.
    free_dofs
        For each free DOF, its index in the full node-by-node DOF vector (length
        ``2 * n_nodes``); for a hub root the hub angle ψ is listed as θ₀ (which equals it).
    reduced_index, reduced_coefficient
        For each full DOF, the reduced DOF it follows (−1: fixed) and the factor
        (full = factor · reduced); ``None`` means the identity on ``free_dofs``.
    """

    beam: Beam
    stiffness_banded: np.ndarray
    mass_banded: np.ndarray
    free_dofs: np.ndarray
    reduced_index: np.ndarray | None = None
    reduced_coefficient: np.ndarray | None = None

    @property
    def n_dof(self) -> int:
        return int(self.free_dofs.size)

    def _summary(self) -> tuple[str, Rows]:
        b = self.beam
        head = (
            f"FEModel of {b.name}: {count(b.n_elements, 'element')}, {self.n_dof} free DOFs, "
            f"{b.root} root, {b.tip} tip"
        )
        rows = [
            (
                "beam",
                f"L = {num(b.total_length_m)} m, EI = {num(b.flexural_rigidity_n_m2)} N·m², "
                f"ρA = {num(b.linear_density_kg_m)} kg/m",
            )
        ]
        if b.lumped_masses:
            total = sum(m.mass_kg for m in b.lumped_masses)
            rows.append(("lumped masses", f"{len(b.lumped_masses)}, {num(total)} kg in all"))
        return head, rows

    @cached_property
    def _full_to_free(self) -> np.ndarray:
        if self.reduced_index is not None:
            return self.reduced_index
        lookup = np.full(2 * (self.beam.n_elements + 1), -1, dtype=np.intp)
        lookup[self.free_dofs] = np.arange(self.n_dof)
        return lookup

    @cached_property
    def _full_coefficient(self) -> np.ndarray:
        if self.reduced_coefficient is not None:
            return self.reduced_coefficient
        return (self._full_to_free >= 0).astype(float)

    def dof(self, node: int, kind: str) -> int | None:
        """Index of a node's DOF (``kind`` is ``"w"`` or ``"theta"``); ``None`` if constrained
        or, at a hub root, if it is not itself a DOF (w₀ = Rψ; θ₀ is ψ, index 0)."""
        if kind not in DOF_KINDS:
            raise ValueError(f"kind must be one of {DOF_KINDS} (got {kind!r})")
        n_nodes = self.beam.n_elements + 1
        if not 0 <= node < n_nodes:
            raise ValueError(f"node must be in 0..{n_nodes - 1} (got {node})")
        full = 2 * node + DOF_KINDS.index(kind)
        index = int(self._full_to_free[full])
        return None if index < 0 or self._full_coefficient[full] != 1.0 else index

    def load_vector(self, loads: dict[tuple[int, str], float]) -> np.ndarray:
        """Generalized load vector Tᵀf from nodal loads ``{(node, kind): value}``.

        Loads on constrained DOFs vanish; at a hub root a root force F becomes the hub
        moment RF. The same vector selects a nodal displacement as an output (y = Tᵀs · q).
        """
        f = np.zeros(self.n_dof)
        for (node, kind), value in loads.items():
            self.dof(node, kind)  # validates node and kind
            full = 2 * node + DOF_KINDS.index(kind)
            index = int(self._full_to_free[full])
            if index >= 0:
                f[index] += self._full_coefficient[full] * value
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
    index = fe._full_to_free
    kept = index >= 0
    full = np.zeros((index.size, vectors.shape[1]))
    full[kept] = fe._full_coefficient[kept, None] * vectors[index[kept]]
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
    rows = [scale * (2.0 * d_start + d_end), scale * np.sqrt(3.0) * d_end]
    # Root springs: their energy ½k q² is the square of √k q, one row each.
    anchors = _support(fe.beam)  # ψ is reduced DOF 0 at a hub root
    rows += [
        np.sqrt(k) * (full[dof] - anchors[dof] * vectors[0])[None]
        for dof, k in _root_springs(fe.beam)
        if k > 0.0
    ]
    return np.vstack(rows)


def _root_springs(beam: Beam) -> tuple[tuple[int, float], ...]:
    """(full DOF, stiffness) of the root springs: w₀ (N/m) and θ₀ (N·m/rad); 0.0 = none."""
    translational, rotational = beam.root_springs
    return ((0, translational), (1, rotational))


def _support(beam: Beam) -> tuple[float, float]:
    """Where each root spring is anchored, per unit reduced DOF 0: the hub rim (w = Rψ,
    θ = ψ) for a hub root, the ground (0, 0) otherwise."""
    return (float(beam.hub_radius_m), 1.0) if beam.root == "hub" else (0.0, 0.0)


def _dof_map(beam: Beam) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced index and factor of every full DOF, and the free DOFs (module docstring).

    At a hub root ψ is reduced DOF 0; w₀ = Rψ and θ₀ = ψ unless a spring frees them (then
    they are DOFs of their own). ψ is listed in ``free_dofs`` as θ₀."""
    n_full = 2 * (beam.n_elements + 1)
    sprung = {dof for dof, k in _root_springs(beam) if k > 0.0}
    hub = beam.root == "hub"
    root = (0, 1) if hub else tuple(_CONSTRAINED[beam.root])
    constrained = [*(set(root) - sprung), *(n_full - 2 + c for c in _CONSTRAINED[beam.tip])]
    free = np.setdiff1d(np.arange(n_full), constrained)
    if hub:
        free = np.concatenate([[1], free])  # ψ first, listed as θ₀
    index = np.full(n_full, -1, dtype=np.intp)
    coefficient = np.zeros(n_full)
    own = free[1:] if hub else free
    index[own] = np.arange(free.size - own.size, free.size)
    coefficient[own] = 1.0
    if hub:
        for dof, factor in zip((0, 1), _support(beam), strict=True):
            if dof not in sprung:  # rigidly on the hub: follows ψ
                index[dof], coefficient[dof] = 0, factor
    return index, coefficient, free


def _spring_triplets(beam: Beam, index: np.ndarray) -> tuple[list, list, list]:
    """Reduced (row, col, value) of the springs' energy ½k(q − aψ)², a the anchor factor."""
    rows, cols, vals = [], [], []
    anchors = _support(beam)
    for dof, k in _root_springs(beam):
        if k <= 0.0:
            continue
        q, a = int(index[dof]), anchors[dof]
        rows += [q]
        cols += [q]
        vals += [k]
        if a != 0.0:  # the hub end of the spring: +k a² on ψ, −k a coupling
            rows += [0, q]
            cols += [0, 0]
            vals += [k * a * a, -k * a]
    return rows, cols, vals


def assemble(beam: Beam) -> FEModel:
    """Assemble the beam's stiffness and consistent mass matrices with its end conditions.

    Lumped masses add to the translational and rotational diagonal of their node. A hub
    root adds the hub inertia J to ψ; the beam's mR² terms come from the transformation.
    Root springs add ½k(q − anchor)² (anchor 0, or the hub rim).
    """
    n_el = beam.n_elements
    ke = element_stiffness(beam.flexural_rigidity_n_m2, beam.lengths_m)
    me = element_mass(beam.linear_density_kg_m, beam.lengths_m)

    local = np.arange(4)
    dofs = 2 * np.arange(n_el)[:, None] + local[None, :]  # (n_el, 4)
    rows = np.broadcast_to(dofs[:, :, None], (n_el, 4, 4)).ravel()
    cols = np.broadcast_to(dofs[:, None, :], (n_el, 4, 4)).ravel()

    lumped_dofs = []
    lumped_vals = []
    for lumped in beam.lumped_masses:
        lumped_dofs += [2 * lumped.node, 2 * lumped.node + 1]
        lumped_vals += [lumped.mass_kg, lumped.rotary_inertia_kg_m2]

    full_to_free, coefficient, free = _dof_map(beam)
    if free.size == 0:
        raise ValueError("beam has no free degrees of freedom")

    def reduce(r, c, v):
        factor = coefficient[r] * coefficient[c]
        r, c = full_to_free[r], full_to_free[c]
        keep = (r >= 0) & (c >= 0)
        return r[keep], c[keep], (factor * np.asarray(v))[keep]

    def joined(parts, extra):
        r, c, v = (np.concatenate([p, np.asarray(e)]) for p, e in zip(parts, extra, strict=True))
        return r.astype(np.intp), c.astype(np.intp), v

    springs = _spring_triplets(beam, full_to_free)
    stiffness = _banded_lower(*joined(reduce(rows, cols, ke.ravel()), springs), free.size)
    ld = np.asarray(lumped_dofs, dtype=np.intp)
    hub_inertia = ([0], [0], [beam.hub_inertia_kg_m2]) if beam.root == "hub" else ([], [], [])
    element_and_lumped = reduce(
        np.concatenate([rows, ld]),
        np.concatenate([cols, ld]),
        np.concatenate([me.ravel(), np.asarray(lumped_vals, dtype=float)]),
    )
    mass = _banded_lower(*joined(element_and_lumped, hub_inertia), free.size)
    hub = beam.root == "hub"
    return FEModel(
        beam=beam,
        stiffness_banded=stiffness,
        mass_banded=mass,
        free_dofs=free,
        reduced_index=full_to_free if hub else None,
        reduced_coefficient=coefficient if hub else None,
    )
