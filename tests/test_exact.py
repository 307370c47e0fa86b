"""The exact (distributed-parameter) beam against independent high-precision computations."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest

from tests.references.beams import cantilever_roots, refined
from waveabsorb.beam.description import Beam, LumpedMass, Patch
from waveabsorb.beam.exact import (
    ExactBeam,
    exact_beam,
    exact_modes,
    mode_count,
    natural_frequencies,
    rayleigh_fit,
)
from waveabsorb.beam.exact_segment import SERIES_LIMIT, clamped_count, unit_segment_stiffness
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam


def uniform(elements=1, root="clamped", tip="free", lumped=(), patch=None) -> Beam:
    return Beam.uniform(elements, root=root, tip=tip, lumped_masses=lumped, patch=patch)


def mp_segment_stiffness(q) -> np.ndarray:
    """D̂ = F W⁻¹ of a unit segment in 60-digit arithmetic, cosh/sinh/cos/sin basis."""
    mpmath.mp.dps = 60
    z = mpmath.mpc(q) ** mpmath.mpf(0.25)
    basis = [
        lambda x: mpmath.cosh(z * x),
        lambda x: mpmath.sinh(z * x),
        lambda x: mpmath.cos(z * x),
        lambda x: mpmath.sin(z * x),
    ]

    def deriv(f, x, n):
        return mpmath.diff(f, x, n)

    w = mpmath.matrix(4, 4)
    f = mpmath.matrix(4, 4)
    for k, phi in enumerate(basis):
        w[0, k], w[1, k] = phi(0), deriv(phi, 0, 1)
        w[2, k], w[3, k] = phi(1), deriv(phi, 1, 1)
        f[0, k], f[1, k] = deriv(phi, 0, 3), -deriv(phi, 0, 2)
        f[2, k], f[3, k] = -deriv(phi, 1, 3), deriv(phi, 1, 2)
    d = f * mpmath.inverse(w)
    return np.array([[complex(d[i, j]) for j in range(4)] for i in range(4)])


@pytest.mark.parametrize(
    "q",
    [1e-6, 0.3**4, 1.2**4, (SERIES_LIMIT - 0.01) ** 4, (SERIES_LIMIT + 0.01) ** 4, 16.0,
     5.0**4, 12.0**4, 3.0 + 4.0j, -2.0 + 0.1j, (8.0 - 2.0j) ** 4],
)  # fmt: skip
def test_segment_stiffness_matches_high_precision(q):
    ours = unit_segment_stiffness(np.array([q]))[0]
    reference = mp_segment_stiffness(q)
    assert np.abs(ours - reference).max() <= 1e-13 * np.abs(reference).max()


def test_segment_stiffness_tends_to_hermite_stiffness_and_consistent_mass():
    # D̂(q) = K̂ − q M̂ + O(q²): the textbook Hermite-cubic matrices (e.g. Przemieniecki).
    k = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]])
    m = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]])
    q = 1e-4
    d = unit_segment_stiffness(np.array([q]))[0]
    assert np.abs(d - (k - q * m / 420)).max() < 1e-10
    assert np.abs(d - k).max() > 1e-6  # the mass term is really there


def test_segment_stiffness_stays_finite_at_huge_wave_numbers():
    d = unit_segment_stiffness(np.array([1e3**4, 1e4**4, (1e4 * (1 + 0.01j)) ** 4]))
    assert np.all(np.isfinite(d))
    # undamped: real and symmetric; with a lossy wave number the ends decouple (e^(−100))
    assert np.abs(d[:2].imag).max() < 1e-12 * np.abs(d[:2]).max()
    np.testing.assert_allclose(d, np.swapaxes(d, -1, -2), rtol=0, atol=1e-14 * np.abs(d).max())
    assert abs(d[2, 0, 2]) < 1e-30 * abs(d[2, 0, 0])


def test_clamped_count_counts_clamped_clamped_roots():
    mpmath.mp.dps = 30
    roots = [
        float(mpmath.findroot(lambda x: mpmath.cos(x) - 1 / mpmath.cosh(x), (k + 1.5) * mpmath.pi))
        for k in range(8)
    ]
    np.testing.assert_allclose(roots[:3], [4.730041, 7.853205, 10.995608], atol=1e-6)
    for k, root in enumerate(roots):
        below, above = clamped_count(np.array([root * (1 - 1e-9), root * (1 + 1e-9)]))
        assert (below, above) == (k, k + 1)


@pytest.mark.parametrize("elements, merge", [(1, True), (7, False), (30, False)])
def test_uniform_cantilever_matches_classical_beta_l_roots(elements, merge):
    # EI = ρA = L = 1, so ω = (βL)². 30 elements (62 DOF) use the block-tridiagonal path.
    model = exact_beam(uniform(elements), merge=merge, damping="none")
    omega = natural_frequencies(model, 20)
    np.testing.assert_allclose(np.sqrt(omega), cantilever_roots(20), rtol=1e-10, atol=0)


def tip_mass_reference(mass: float, inertia: float, count: int) -> np.ndarray:
    """Roots βL of the clamped beam with a tip mass and rotary inertia (EI = ρA = L = 1).

    Derived here: w = A(cosh βx − cos βx) + B(sinh βx − sin βx) satisfies the clamp; the tip
    conditions are EI w''(L) = ω²J w'(L) (moment) and EI w'''(L) = −ω²M w(L) (shear), with
    ω² = β⁴. The 2×2 determinant, divided by cosh²β to stay bounded, is scanned for sign
    changes on a fine grid and each root refined by bisection in 40 digits.
    """
    mpmath.mp.dps = 40

    def det(b):
        ch, sh, c, s = mpmath.cosh(b), mpmath.sinh(b), mpmath.cos(b), mpmath.sin(b)
        w = (ch - c, sh - s)
        dw = (b * (sh + s), b * (ch - c))
        d2 = (b**2 * (ch + c), b**2 * (sh + s))
        d3 = (b**3 * (sh - s), b**3 * (ch + c))
        om2 = b**4
        row1 = [d2[i] - om2 * inertia * dw[i] for i in range(2)]
        row2 = [d3[i] + om2 * mass * w[i] for i in range(2)]
        return (row1[0] * row2[1] - row1[1] * row2[0]) / ch**2 / (1 + b**7)

    grid = np.linspace(0.05, 3.2 * count, 40 * count)
    values = [det(mpmath.mpf(g)) for g in grid]
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if fa * fb < 0:
            roots.append(float(mpmath.findroot(det, (a, b), solver="bisect", tol=1e-35)))
    return np.array(roots[:count])


def test_cantilever_with_tip_mass_and_rotary_inertia_matches_frequency_equation():
    mass, inertia = 0.7, 0.05
    beam = uniform(3, lumped=(LumpedMass(node=3, mass_kg=mass, rotary_inertia_kg_m2=inertia),))
    reference = tip_mass_reference(mass, inertia, 10)
    assert reference.size == 10
    omega = natural_frequencies(exact_beam(beam, damping="none"), 10)
    np.testing.assert_allclose(np.sqrt(omega), reference, rtol=1e-10)


def test_fss_exact_frequencies_agree_with_refined_fe_and_show_beam_m_error():
    beam = default_beam()
    exact = natural_frequencies(exact_beam(beam, damping="none"), 8)
    fine = modal_analysis(assemble(refined(beam, 64)), 8).natural_frequencies_rad_s
    np.testing.assert_allclose(exact[:6], fine[:6], rtol=1e-7)
    coarse = modal_analysis(assemble(beam), 8).natural_frequencies_rad_s
    error = coarse / exact - 1
    assert abs(error[0]) < 1e-6  # BEAM.M's 8 elements are fine for mode 1 …
    assert np.all(error[4:8] > 1e-3)  # … and off by > 0.1 % from mode 5 on (stiffer)


def test_mode_count_is_monotone_and_brackets_each_mode():
    model = exact_beam(default_beam(), damping="none")
    omega = natural_frequencies(model, 20)
    assert np.all(np.diff(omega) > 0)
    below = mode_count(model, omega * (1 - 1e-9))
    above = mode_count(model, omega * (1 + 1e-9))
    np.testing.assert_array_equal(below, np.arange(20))
    np.testing.assert_array_equal(above, np.arange(1, 21))


def test_dense_and_block_tridiagonal_paths_agree():
    patch = Patch(start_node=0, end_node=1)
    beam = uniform(
        30, lumped=(LumpedMass(node=17, mass_kg=0.3, rotary_inertia_kg_m2=0.01),), patch=patch
    )
    block = exact_beam(beam, merge=False, damping="none")  # 62 DOF: block elimination
    dense = exact_beam(beam, merge=True, damping="none")  # 4 nodes: dense LU
    assert block.n_dof > 40 >= dense.n_dof
    s = np.array([0.3j, 5.0j, 1e3j, 2e4j, -1.0 + 40.0j])
    g_block, g_dense = block.evaluate(s), dense.evaluate(s)
    # 2e4 rad/s puts βh = 4.71 next to a segment pole (4.73): block elimination without
    # interchanges loses a few digits there, hence 1e-9 rather than 1e-12.
    np.testing.assert_allclose(g_block, g_dense, rtol=1e-9)
    np.testing.assert_allclose(
        natural_frequencies(block, 12), natural_frequencies(dense, 12), rtol=2e-10
    )


def test_other_end_conditions_and_rigid_modes():
    # Free-free: two rigid modes, then cos βL cosh βL = 1 (first root 4.730041);
    # pinned-pinned: βL = nπ.
    omega = natural_frequencies(exact_beam(uniform(2, "free", "free"), merge=False), 4)
    assert omega[0] == omega[1] == 0.0
    np.testing.assert_allclose(
        np.sqrt(omega[2:]), [4.730040744862704, 7.853204624095838], rtol=1e-10
    )
    omega = natural_frequencies(exact_beam(uniform(3, "pinned", "pinned"), merge=False), 5)
    np.testing.assert_allclose(np.sqrt(omega), np.pi * np.arange(1, 6), rtol=1e-10)


def test_static_limit_of_the_patch_transfer_function():
    # A moment pair across the first element of a cantilever: at s → 0 the rotation
    # difference is the rotation of a cantilever under an end moment, M h₁ / EI.
    beam = default_beam()
    g = exact_beam(beam).evaluate([1e-6j])[0, 0, 0]
    expected = beam.lengths_m[0] / beam.flexural_rigidity_n_m2
    assert abs(g - expected) < 1e-9 * expected


def mp_tip_rotation(omega: float) -> complex:
    """θ(L)/M of a uniform cantilever (EI = ρA = L = 1) under a tip moment, 200 digits."""
    mpmath.mp.dps = 200
    b = mpmath.sqrt(mpmath.mpf(omega))
    ch, sh, c, s = mpmath.cosh(b), mpmath.sinh(b), mpmath.cos(b), mpmath.sin(b)
    # w = A(cosh − cos) + B(sinh − sin); EI w''(L) = M, EI w'''(L) = 0.
    a = mpmath.matrix([[b**2 * (ch + c), b**2 * (sh + s)], [b**3 * (sh - s), b**3 * (ch + c)]])
    coef = mpmath.lu_solve(a, mpmath.matrix([1, 0]))
    return complex(coef[0] * b * (sh + s) + coef[1] * b * (ch - c))


def test_high_frequency_response_matches_200_digit_reference_up_to_1e5():
    model = exact_beam(uniform(1), damping="none")
    omega = np.array([0.7, 33.3, 1234.5, 54321.0, 1e5])
    ours = model.frequency_response(omega, inputs=("moment:1",), outputs=("theta:1",))[:, 0, 0]
    reference = np.array([mp_tip_rotation(w) for w in omega])
    np.testing.assert_allclose(ours, reference, rtol=1e-11)


def test_fss_response_is_finite_to_1e5():
    g = exact_beam(default_beam()).frequency_response(np.logspace(-2, 5, 2001))
    assert np.all(np.isfinite(g))


def test_rayleigh_damping_places_exact_poles():
    beam = default_beam()
    model = exact_beam(beam)  # ζ = 0.0036 matched at elastic modes 1 and 6
    omega = natural_frequencies(model, 6)
    zeta = model.damping_ratios(omega)
    np.testing.assert_allclose(zeta[[0, 5]], 0.0036, rtol=1e-12)
    assert np.all(zeta[1:5] < 0.0036)
    # 1/G vanishes at the damped pole pair of each mode (the characteristic polynomial).
    poles = -zeta * omega + 1j * omega * np.sqrt(1 - zeta**2)
    for pole, w in zip(poles, omega, strict=True):
        near = model.evaluate([pole * (1 + 1e-6)])[0, 0, 0]
        far = model.evaluate([pole + 0.3 * w])[0, 0, 0]
        assert abs(near) > 1e3 * abs(far)


def test_rayleigh_fit_solves_the_two_point_equations():
    alpha, tau = rayleigh_fit([2.0, 50.0], [0.01, 0.02])
    np.testing.assert_allclose([alpha / 4 + tau, alpha / 100 + 25 * tau], [0.01, 0.02])
    with pytest.raises(ValueError, match="Rayleigh"):
        rayleigh_fit([2.0, 50.0], [0.05, 0.0001])


def test_nodal_shapes_are_null_vectors_and_match_the_analytic_cantilever_mode():
    model = exact_beam(uniform(4), merge=False, damping="none")
    modes = exact_modes(model, 3)
    x = np.asarray(model.node_positions_m)
    for k, b in enumerate(cantilever_roots(3)):
        sigma = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
        w = np.cosh(b * x) - np.cos(b * x) - sigma * (np.sinh(b * x) - np.sin(b * x))
        theta = b * (np.sinh(b * x) + np.sin(b * x) - sigma * (np.cosh(b * x) - np.cos(b * x)))
        analytic = np.ravel(np.column_stack([w, theta]))
        analytic /= np.linalg.norm(analytic)
        shape = modes.nodal_shapes[:, k]
        assert min(np.abs(shape - analytic).max(), np.abs(shape + analytic).max()) < 1e-8


def test_bad_input_raises_clear_errors():
    model = exact_beam(default_beam())
    with pytest.raises(ValueError, match="finite"):
        model.evaluate([np.nan])
    with pytest.raises(ValueError, match="finite"):
        model.frequency_response([np.inf])
    with pytest.raises(ValueError, match="element_lengths_m"):
        Beam(
            youngs_modulus_pa=1,
            second_moment_m4=1,
            mass_per_length_kg_m=1,
            element_lengths_m=(0.5, 0.0),
        )
    with pytest.raises(ValueError, match="zero-length"):
        ExactBeam(
            node_positions_m=np.array([0.0, 0.5, 0.5]),
            beam_nodes=(0, 1, 2),
            flexural_rigidity_n_m2=1.0,
            linear_density_kg_m=1.0,
            node_mass_kg=np.zeros(3),
            node_inertia_kg_m2=np.zeros(3),
            root="clamped",
            tip="free",
            patch_nodes=None,
        )
    with pytest.raises(ValueError, match="count"):
        natural_frequencies(model, 0)
    with pytest.raises(ValueError, match="not a node"):
        model.evaluate([1j], outputs=("theta:4",))
    with pytest.raises(ValueError, match="unknown signal"):
        model.evaluate([1j], outputs=("bogus",))
