"""The exact closed loop (ideal √s on the non-truncated beam) against independent computations."""

from __future__ import annotations

import itertools

import mpmath
import numpy as np
import pytest

from tests.references.beams import refined
from waveabsorb.beam.description import Beam, Patch
from waveabsorb.beam.exact import exact_beam, natural_frequencies
from waveabsorb.beam.fe import assemble
from waveabsorb.config import default_beam
from waveabsorb.controllers.laws import make_law
from waveabsorb.loop.exact import (
    closed_loop_poles,
    continuation_poles,
    exact_closed_loop_response,
    loop_residual,
    mode_poles,
    open_loop_poles,
)
from waveabsorb.loop.truncation import comparison_responses, truncation_report
from waveabsorb.plant.modal import input_vector
from waveabsorb.report.serialize import exact_document

GAIN_K = 0.2  # C(s) = K√s on the unit cantilever (EI = ρA = L = 1)


def unit_cantilever_with_full_patch(elements: int = 3) -> Beam:
    # Patch from the clamp to the tip: the actuator is a tip moment (the root one is
    # absorbed by the clamp) and the sensor the tip rotation.
    return Beam.uniform(
        elements,
        patch=Patch(
            start_node=0, end_node=elements, sensor_gain_rad_per_v=1.0, actuator_gain_nm_per_v=1.0
        ),
    )


def mp_characteristic(s):
    """det·(1 + K√s·θ(L)/M) of the undamped unit cantilever under a tip moment, in mpmath.

    w = A(cosh βx − cos βx) + B(sinh βx − sin βx) (clamped at 0), β⁴ = −s²;
    EI w''(1) = M, EI w'''(1) = 0 give [A, B]; θ(1) = w'(1) = num/det.
    """
    b = mpmath.sqrt(-1j * s)
    ch, sh, c, sn = mpmath.cosh(b), mpmath.sinh(b), mpmath.cos(b), mpmath.sin(b)
    a00, a01 = b**2 * (ch + c), b**2 * (sh + sn)
    a10, a11 = b**3 * (sh - sn), b**3 * (ch + c)
    det = a00 * a11 - a01 * a10
    num = a11 * b * (sh + sn) - a10 * b * (ch - c)
    return det + GAIN_K * mpmath.sqrt(s) * num


def test_ideal_sqrt_poles_of_a_cantilever_match_an_mpmath_root_of_the_analytic_equation():
    model = exact_beam(unit_cantilever_with_full_patch(), damping="none")
    omega = natural_frequencies(model, 4)
    poles, continued = mode_poles(model, lambda s: GAIN_K * np.sqrt(s), omega)
    assert not continued.any()
    mpmath.mp.dps = 40
    for w, pole in zip(omega, poles.poles, strict=True):
        seed = mpmath.mpc(-0.01 * w, 1.001 * w)  # off the open-loop pole, not from our result
        reference = complex(mpmath.findroot(mp_characteristic, (seed, seed * 1.001)))
        assert abs(pole / reference - 1) < 1e-12
    # The controller really damps these modes (ζ from 0 to a few per cent).
    assert np.all(poles.damping_ratios > 0.01)


def test_rational_poles_converge_to_the_ideal_poles_as_order_and_band_grow():
    beam = default_beam()
    model = exact_beam(beam)
    omega = natural_frequencies(model, 8)
    ideal, _ = mode_poles(model, make_law(beam, "sqrt").ideal, omega)
    errors = []
    for order, band in ((6, (1e-1, 1e3)), (12, (1e-2, 1e4)), (24, (1e-3, 1e5)), (48, (1e-4, 1e6))):
        law = make_law(beam, "sqrt", order=order, band_rad_s=band)
        rational, _ = mode_poles(model, law.rational.evaluate, omega, ideal.poles)
        assert rational.converged.all()
        errors.append(np.max(np.abs(rational.poles / ideal.poles - 1)))
    # Each step (one more decade on each side, twice the order) gains ~10x.
    assert all(later < 0.2 * earlier for earlier, later in itertools.pairwise(errors))
    assert errors[-1] < 2e-5


def test_poles_satisfy_the_characteristic_equation_on_an_independent_mesh():
    beam = default_beam()
    law = make_law(beam, "sqrt")

    def ideal(s):  # gain factor 5
        return 5.0 * law.ideal(s)

    model = exact_beam(beam)
    omega = natural_frequencies(model, 8)
    poles, _ = mode_poles(model, ideal, omega)
    # Residual through another model of the same beam: every element a segment.
    unmerged = exact_beam(beam, merge=False)
    residual = loop_residual(unmerged, ideal, poles.poles)
    assert np.all(residual < 1e-7)
    assert np.all(residual[[0, 1, 2, 4, 5]] < 1e-10)  # the well-controllable modes
    # ... and not at a nearby point: the check can fail.
    assert np.all(loop_residual(unmerged, ideal, poles.poles * (1 + 1e-6)) > 1e-5)
    # 1 + CG = 0 means the closed-loop response blows up there.
    near = exact_closed_loop_response(model, ideal, poles.poles * (1 + 1e-9))
    far = exact_closed_loop_response(model, ideal, poles.poles * (1 + 1e-3))
    assert np.all(np.abs(near) > 1e4 * np.abs(far))


def full_fe_closed_loop_poles(beam: Beam, alpha: float, tau: float, controller) -> np.ndarray:
    """Eigenvalues of the full-order FE loop (no modal truncation), Rayleigh damped."""
    fe = assemble(beam)
    k, m = fe.stiffness_dense(), fe.mass_dense()
    b = input_vector(fe, "actuator")[:, None]
    ac, bc, cc, dc = controller.state_space()
    n, nc = k.shape[0], ac.shape[0]
    minv = np.linalg.inv(m)
    a = np.zeros((2 * n + nc, 2 * n + nc))
    a[:n, n : 2 * n] = np.eye(n)
    a[n : 2 * n, :n] = -minv @ (k + dc[0, 0] * b @ b.T)
    a[n : 2 * n, n : 2 * n] = -minv @ (alpha * m + tau * k)
    a[n : 2 * n, 2 * n :] = -minv @ b @ cc
    a[2 * n :, :n] = bc @ b.T
    a[2 * n :, 2 * n :] = ac
    return np.linalg.eigvals(a)


def test_exact_plant_with_rational_law_is_the_limit_of_refined_fe_loops():
    beam = default_beam()
    law = make_law(beam, "sqrt")
    model = exact_beam(beam)
    ours, _ = mode_poles(model, law.rational.evaluate, natural_frequencies(model, 6))
    errors = []
    for k in (1, 8):
        poles = full_fe_closed_loop_poles(
            refined(beam, k), model.rayleigh_alpha_per_s, model.rayleigh_tau_s, law.rational
        )
        nearest = np.array([poles[np.argmin(np.abs(poles - p))] for p in ours.poles])
        errors.append(np.abs(nearest / ours.poles - 1))
    assert np.all(errors[1] < 3e-6)
    assert np.all(errors[1][1:] < 1e-3 * errors[0][1:])  # h⁴ convergence: 8⁴ ≈ 4096


def test_bad_seeds_fall_back_to_gain_continuation():
    beam = default_beam()
    law = make_law(beam, "sqrt")
    model = exact_beam(beam)
    omega = natural_frequencies(model, 5)
    good, _ = mode_poles(model, law.ideal, omega)
    # Every mode seeded at mode 1's pole: all converge to one root, so all but (at most)
    # one are recomputed by continuation.
    bad_seeds = np.full(omega.size, good.poles[0])
    poles, continued = mode_poles(model, law.ideal, omega, bad_seeds)
    assert continued.sum() >= omega.size - 1
    np.testing.assert_allclose(poles.poles, good.poles, rtol=1e-10)
    tracked = continuation_poles(model, law.ideal, open_loop_poles(model, omega))
    np.testing.assert_allclose(tracked.poles, good.poles, rtol=1e-10)


def test_fss_truncation_report():
    beam = default_beam()
    report = truncation_report(beam, 9, make_law(beam, "sqrt"))
    # The 8-element mesh has no counterpart of exact mode 8 (391.6 Hz); its mode 8 is the
    # exact mode 9 (shapes agree, MAC > 0.99).
    np.testing.assert_array_equal(report.fe_mode, [1, 2, 3, 4, 5, 6, 7, 0, 8])
    assert np.all(report.mac[~np.isnan(report.mac)] > 0.99)
    rows = exact_document(report)["closed_loop"]
    assert [r["mode"] for r in rows] == list(range(1, 10))
    assert np.isnan(rows[7]["damping_truncated"])  # no FE mode to pair with exact mode 8
    assert rows[7]["fe_mode"] is None and np.isfinite(rows[6]["damping_truncated"])
    for r in rows:
        assert r["damping_exact"] > r["open_loop_damping"]  # the loop adds damping
        assert r["residual_exact"] < 1e-7 and r["residual_rational"] < 1e-7
    # Truncation barely matters: FE and exact plants under the same rational law agree to
    # 0.2 % for modes 1–3.
    for r in rows[:3]:
        assert abs(r["damping_truncated"] / r["damping_rational"] - 1) < 2e-3
    # The rational √s does matter, increasingly with frequency: the damping it adds, relative
    # to the ideal √s's, is within 1 % at mode 1 (6.4 rad/s, mid-band) and falls mode by mode
    # towards the band edge (1000 rad/s) and beyond it (mode 6, 1430 rad/s: below 0.7×).
    added = np.array(
        [
            (r["damping_rational"] - r["open_loop_damping"])
            / (r["damping_exact"] - r["open_loop_damping"])
            for r in rows[:7]
        ]
    )
    assert abs(added[0] - 1) < 0.01
    assert np.all(np.diff(added) < 0)
    assert added[5] < 0.7


def test_comparison_responses_shapes_and_limits():
    beam = default_beam()
    omega = np.logspace(0, 3, 50)
    curves = comparison_responses(beam, omega, make_law(beam, "sqrt"))
    assert len(curves) == 4 and all(c.shape == (50,) for _, c in curves)
    exact_open, fe_open = curves[0][1], curves[1][1]
    # Far below mode 1 both tend to the static h₁/EI.
    static = beam.lengths_m[0] / beam.flexural_rigidity_n_m2
    low = comparison_responses(beam, [1e-4])
    assert abs(low[0][1][0] / static - 1) < 1e-6 and abs(low[1][1][0] / static - 1) < 1e-3
    assert np.all(np.isfinite(exact_open)) and np.all(np.isfinite(fe_open))


def test_bad_input_raises_clear_errors():
    beam = default_beam()
    law = make_law(beam, "sqrt")
    model = exact_beam(beam)
    with pytest.raises(ValueError, match="branch cut"):
        exact_closed_loop_response(model, law.ideal, [-3.0 + 0j])
    with pytest.raises(ValueError, match="finite"):
        exact_closed_loop_response(model, law.ideal, [np.nan])
    with pytest.raises(ValueError, match="branch cut"):
        closed_loop_poles(model, law.ideal, [-3.0 + 0j])
    with pytest.raises(ValueError, match="upper half-plane"):
        closed_loop_poles(model, law.ideal, [1.0 - 6.0j])
    with pytest.raises(ValueError, match="finite"):
        closed_loop_poles(model, law.ideal, [complex(np.inf, 1.0)])
    with pytest.raises(ValueError, match="natural_frequencies_rad_s"):
        mode_poles(model, law.ideal, [-1.0])
    with pytest.raises(ValueError, match="count"):
        truncation_report(beam, 0)
    with pytest.raises(ValueError, match="omega_rad_s"):
        comparison_responses(beam, [0.0])


def test_exact_beam_rejects_an_unsupported_root_condition():
    hub = default_beam().model_copy(update={"root": "hub"})
    with pytest.raises(ValueError, match="root = 'hub' is not supported"):
        exact_beam(hub)
