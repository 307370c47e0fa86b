"""Element matrices and assembly, checked against independent constructions."""

from __future__ import annotations

import numpy as np
import pytest

from tests.references.beams import textbook_element
from waveabsorb.beam.description import Beam, LumpedMass
from waveabsorb.beam.fe import (
    assemble,
    banded_matvec,
    banded_to_dense,
    element_mass,
    element_stiffness,
    stiffness_factor,
)


def test_element_matrices_match_textbook_and_physics():
    lengths = np.array([0.3, 1.7])
    ke = element_stiffness(2.5, lengths)
    me = element_mass(0.8, lengths)
    for e, h in enumerate(lengths):
        k_ref, m_ref = textbook_element(2.5, 0.8, h)
        np.testing.assert_allclose(ke[e], k_ref, rtol=1e-14)
        np.testing.assert_allclose(me[e], m_ref, rtol=1e-14)
        translation = np.array([1.0, 0.0, 1.0, 0.0])
        rotation = np.array([0.0, 1.0, h, 1.0])
        np.testing.assert_allclose(ke[e] @ translation, 0.0, atol=1e-12)
        np.testing.assert_allclose(ke[e] @ rotation, 0.0, atol=1e-12)
        # Kinetic energy of a rigid translation: the element's whole mass.
        assert translation @ me[e] @ translation == pytest.approx(0.8 * h, rel=1e-14)


def naive_dense_assembly(beam: Beam) -> tuple[np.ndarray, np.ndarray, list[int]]:
    n = beam.n_elements
    size = 2 * (n + 1)
    k = np.zeros((size, size))
    m = np.zeros((size, size))
    for e, h in enumerate(beam.lengths_m):
        k_e, m_e = textbook_element(beam.flexural_rigidity_n_m2, beam.linear_density_kg_m, h)
        k[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += k_e
        m[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += m_e
    for lumped in beam.lumped_masses:
        m[2 * lumped.node, 2 * lumped.node] += lumped.mass_kg
        m[2 * lumped.node + 1, 2 * lumped.node + 1] += lumped.rotary_inertia_kg_m2
    removed = {"clamped": [0, 1], "pinned": [0], "guided": [1], "free": []}
    drop = removed[beam.root] + [2 * n + c for c in removed[beam.tip]]
    keep = [i for i in range(size) if i not in drop]
    return k[np.ix_(keep, keep)], m[np.ix_(keep, keep)], keep


@pytest.mark.parametrize(
    ("root", "tip"),
    [("clamped", "free"), ("pinned", "pinned"), ("free", "free"), ("guided", "clamped")],
)
def test_banded_assembly_equals_dense_assembly(root, tip):
    beam = Beam(
        youngs_modulus_pa=3.0,
        second_moment_m4=2.0,
        mass_per_length_kg_m=1.5,
        element_lengths_m=(0.2, 0.5, 0.3, 0.7, 0.1),
        root=root,
        tip=tip,
        lumped_masses=(LumpedMass(node=3, mass_kg=0.4, rotary_inertia_kg_m2=0.01),),
    )
    fe = assemble(beam)
    k_ref, m_ref, keep = naive_dense_assembly(beam)
    np.testing.assert_allclose(fe.stiffness_dense(), k_ref, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(fe.mass_dense(), m_ref, rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(fe.free_dofs, keep)
    sparse_k, sparse_m = fe.to_sparse()
    np.testing.assert_allclose(sparse_k.toarray(), k_ref, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(sparse_m.toarray(), m_ref, rtol=1e-13, atol=1e-15)
    x = np.random.default_rng(1).standard_normal((fe.n_dof, 3))
    np.testing.assert_allclose(banded_matvec(fe.stiffness_banded, x), k_ref @ x, atol=1e-10)
    g = stiffness_factor(fe, np.eye(fe.n_dof))
    np.testing.assert_allclose(g.T @ g, k_ref, rtol=1e-12, atol=1e-10)


def test_banded_to_dense_is_symmetric_expansion():
    ab = np.arange(16, dtype=float).reshape(4, 4)
    dense = banded_to_dense(ab)
    assert np.allclose(dense, dense.T)
    assert dense[3, 0] == ab[3, 0] and dense[0, 3] == ab[3, 0]
    assert dense[2, 1] == ab[1, 1]


def test_dof_lookup_and_loads():
    fe = assemble(
        Beam(
            youngs_modulus_pa=1, second_moment_m4=1, mass_per_length_kg_m=1, length_m=1, elements=4
        )
    )
    assert fe.dof(0, "w") is None and fe.dof(0, "theta") is None
    assert fe.dof(1, "w") == 0 and fe.dof(1, "theta") == 1
    assert fe.load_vector({(0, "theta"): 5.0, (2, "theta"): 2.0})[3] == 2.0
    with pytest.raises(ValueError, match="node"):
        fe.dof(9, "w")
    with pytest.raises(ValueError, match="kind"):
        fe.dof(1, "slope")
