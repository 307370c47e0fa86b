"""Modal analysis against published numbers and analytic Euler–Bernoulli solutions."""

from __future__ import annotations

import numpy as np
import pytest

from tests.references.beams import cantilever_roots
from tests.references.published import APPENDIX_B_HZ
from waveabsorb.beam.description import Beam
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam

# Strong (1994), Appendix B, "Finite Element Model, Natural Frequencies", printed as
# 1.0e+003 * [...] Hz: the output of BEAM.M's 8-element model.


def uniform(elements: int, root: str = "clamped", tip: str = "free") -> Beam:
    return Beam.uniform(elements, root=root, tip=tip)


def test_cantilever_roots_reference_is_the_classical_table():
    # The transcendental-equation roots reproduce the classical βL values.
    expected = [1.875104, 4.694091, 7.854757, 10.995541, 14.137168]
    np.testing.assert_allclose(cantilever_roots(5), expected, atol=1e-6)


def test_fss_beam_reproduces_appendix_b():
    modal = modal_analysis(assemble(default_beam()))
    np.testing.assert_allclose(modal.frequencies_hz, APPENDIX_B_HZ, rtol=1e-9)


def test_cantilever_converges_with_mesh_refinement():
    exact = cantilever_roots(5) ** 2  # ω for EI = ρA = L = 1
    errors = []
    for elements in (25, 50, 100):
        omega = modal_analysis(assemble(uniform(elements)), 5).natural_frequencies_rad_s
        errors.append(np.abs(omega / exact - 1.0))
    assert np.all(errors[-1] < 1e-6)
    # Hermite cubics converge as h^4 in frequency: halving h gains ~16x.
    assert np.all(errors[1] / errors[2] > 12.0)


def test_ten_thousand_elements_lowest_modes_accurate():
    exact = cantilever_roots(20) ** 2
    modal = modal_analysis(assemble(uniform(10_000)), 20)
    relative = np.abs(modal.natural_frequencies_rad_s / exact - 1.0)
    assert relative[0] < 1e-8
    assert np.all(relative < 1e-8)


def test_assembled_matrix_route_loses_the_first_mode_on_a_fine_mesh():
    """Why the factored Rayleigh–Ritz step exists: shift-invert on the assembled K alone
    misses mode 1 of a 10,000-element cantilever by far more than 1e-8."""
    from scipy.sparse.linalg import eigsh

    fe = assemble(uniform(10_000))
    k, m = fe.to_sparse()
    plain = np.sqrt(np.sort(eigsh(k, k=3, M=m, sigma=-1.0, which="LM")[0]))
    assert abs(plain[0] / cantilever_roots(1)[0] ** 2 - 1.0) > 1e-6


@pytest.mark.parametrize("method", ["dense", "shift-invert"])
def test_pinned_pinned_and_free_free(method):
    elements = 400
    pinned = modal_analysis(assemble(uniform(elements, "pinned", "pinned")), 6, method=method)
    np.testing.assert_allclose(
        pinned.natural_frequencies_rad_s, (np.pi * np.arange(1, 7)) ** 2, rtol=1e-8
    )
    free = modal_analysis(assemble(uniform(elements, "free", "free")), 4, method=method)
    # Two rigid-body modes, then cos βL cosh βL = +1 (βL = 4.730041, 7.853205).
    assert np.all(np.abs(free.natural_frequencies_rad_s[:2]) < 1e-3)
    np.testing.assert_allclose(
        free.natural_frequencies_rad_s[2:], np.array([4.730040745, 7.853204624]) ** 2, rtol=1e-8
    )


def test_modes_are_mass_normalized_and_stiffness_orthogonal():
    fe = assemble(default_beam())
    modal = modal_analysis(fe)
    phi = modal.mode_shapes
    np.testing.assert_allclose(phi.T @ fe.mass_dense() @ phi, np.eye(fe.n_dof), atol=1e-10)
    np.testing.assert_allclose(
        phi.T @ fe.stiffness_dense() @ phi,
        np.diag(modal.natural_frequencies_rad_s**2),
        rtol=1e-9,
        atol=1e-6 * modal.natural_frequencies_rad_s[-1] ** 2,
    )


def test_dense_and_shift_invert_agree():
    fe = assemble(uniform(300))
    dense = modal_analysis(fe, 8, method="dense")
    sparse = modal_analysis(fe, 8, method="shift-invert")
    np.testing.assert_allclose(
        dense.natural_frequencies_rad_s, sparse.natural_frequencies_rad_s, rtol=1e-10
    )
    # Same shapes up to the sign convention, which both apply.
    np.testing.assert_allclose(dense.mode_shapes, sparse.mode_shapes, atol=1e-6)


@pytest.mark.parametrize("count", [0, -1, 17, 2.5, True])
def test_bad_mode_count(count):
    with pytest.raises(ValueError, match="count"):
        modal_analysis(assemble(default_beam()), count)
