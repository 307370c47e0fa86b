"""Zero-pole-gain controllers, √s approximations, discretization, the two gain conventions."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from waveabsorb.config import default_beam
from waveabsorb.controllers import fractional
from waveabsorb.controllers.discretize import matched, tustin
from waveabsorb.controllers.laws import BEAM_M_KH, beam_m_law, low_pass, make_law
from waveabsorb.controllers.zpk import Zpk


def realization_response(tf: Zpk, x: np.ndarray) -> np.ndarray:
    a, b, c, d = tf.state_space()
    eye = np.eye(a.shape[0])
    return np.array([(c @ np.linalg.solve(xi * eye - a, b) + d)[0, 0] for xi in x])


@pytest.mark.parametrize(
    ("zeros", "poles"),
    [
        ([-1.0, -3.0], [-2.0, -5.0, -0.1 + 4j, -0.1 - 4j]),
        ([-1 + 2j, -1 - 2j], [-4.0, -7.0]),
        ([-1 + 2j, -1 - 2j, -0.5 + 1j, -0.5 - 1j], [-4.0, -7.0, -2 + 3j, -2 - 3j]),
        ([], [-1.0, -2 + 1j, -2 - 1j]),
        ([0.0], [-0.3, -8.0]),
    ],
)
def test_cascade_realization_equals_product_form(zeros, poles):
    tf = Zpk(zeros, poles, 2.5)
    s = 1j * np.logspace(-2, 2, 25)
    np.testing.assert_allclose(realization_response(tf, s), tf.evaluate(s), rtol=1e-11)
    assert tf.state_space()[0].shape == (len(poles), len(poles))


def test_bad_zpk():
    with pytest.raises(ValueError, match="improper"):
        Zpk([0.0, 1.0], [2.0], 1.0)
    with pytest.raises(ValueError, match="conjugate"):
        Zpk([], [1 + 1j], 1.0)
    with pytest.raises(ValueError, match="dt"):
        Zpk([], [0.5], 1.0, dt=-1.0)


def test_matched_reproduces_eq_3_18():
    # Strong (1994) eq. 3.18, printed with garbled signs: factors (z − r) with
    # r = 1.000000, .99995, .995012, .606531 (zeros) and .999995, .999500, .951229,
    # .006738 (poles). These are e^{-aT} of eq. 2.67 for T = 0.005 s.
    printed_zeros = [1.000000, 0.99995, 0.995012, 0.606531]
    printed_poles = [0.999995, 0.999500, 0.951229, 0.006738]
    discrete = matched(fractional.thesis_sqrt(), 0.005)
    np.testing.assert_allclose(np.sort(discrete.zeros.real)[::-1], printed_zeros, atol=5e-7)
    np.testing.assert_allclose(np.sort(discrete.poles.real)[::-1], printed_poles, atol=5e-7)
    # DC gain matched: H(z = 1) = H(s = 0) = Π(−z)/Π(−p) = 1e-4.
    assert discrete.evaluate(1.0).real == pytest.approx(1e-4, rel=1e-12)


def test_matched_handles_integrators_and_differentiators():
    for roots, m in (((), (0.0, -2.0)), ((0.0,), (-3.0, -5.0))):
        zeros, poles = roots, m
        tf = Zpk(zeros, poles, 7.0)
        dt = 1e-3
        d = matched(tf, dt)
        omega = 1e-4
        # Low-frequency behaviour preserved: ratio → 1 as ω → 0.
        ratio = d.frequency_response(omega) / tf.frequency_response(omega)
        assert abs(ratio - 1) < 1e-3


def test_tustin_matches_python_control_and_prewarp():
    tf = low_pass(30.0) * Zpk([-2.0], [-1.0], 1.0)
    dt = 0.01
    ours = tustin(tf, dt)
    theirs = control.sample_system(control.zpk(tf.zeros, tf.poles, tf.gain), dt, "tustin")
    omega = np.logspace(-1, np.log10(300), 40)
    np.testing.assert_allclose(
        ours.frequency_response(omega), np.ravel(theirs(np.exp(1j * omega * dt))), rtol=1e-9
    )
    warped = tustin(tf, dt, prewarp_rad_s=30.0)
    assert warped.frequency_response(30.0) == pytest.approx(tf.frequency_response(30.0), rel=1e-12)
    with pytest.raises(ValueError, match="prewarp"):
        tustin(tf, dt, prewarp_rad_s=400.0)


def _error_against_power(tf: Zpk, alpha: float, low: float, high: float):
    """Worst |dB| and |deg| error of tf against s^α on a grid, from the roots directly."""
    w = np.logspace(np.log10(low), np.log10(high), 400)
    s = 1j * w
    value = (
        tf.gain * np.prod(s[:, None] - tf.zeros, axis=1) / np.prod(s[:, None] - tf.poles, axis=1)
    )
    ratio = value / s**alpha
    return np.max(np.abs(20 * np.log10(np.abs(ratio)))), np.max(np.abs(np.degrees(np.angle(ratio))))


def test_oustaloup_accuracy_and_scaling():
    band = (0.1, 1000.0)
    centre = math.sqrt(band[0] * band[1])
    errors = []
    for order in (3, 6, 10):
        tf = fractional.oustaloup(0.5, band, order)
        assert abs(tf.frequency_response(centre)) == pytest.approx(centre**0.5, rel=1e-12)
        errors.append(_error_against_power(tf, 0.5, 1.0, 100.0))
        reported = fractional.approximation_error(tf, 0.5, (1.0, 100.0))
        assert reported.max_magnitude_error_db == pytest.approx(errors[-1][0], rel=1e-6)
    # Magnitude ripple shrinks with order; n = 6 (one pair per ~0.7 decade) is within
    # 0.1 dB and 3° over the inner two decades (the phase error there is the finite band's
    # edge effect, ~2.5–2.8° whatever the order).
    assert errors[0][0] > errors[1][0] > errors[2][0]
    assert errors[1][0] < 0.1 and errors[1][1] < 3.0
    refined = fractional.oustaloup(0.5, band, 6, refined=True)
    edge_plain = _error_against_power(fractional.oustaloup(0.5, band, 6), 0.5, *band)
    edge_refined = _error_against_power(refined, 0.5, *band)
    assert edge_refined[1] < edge_plain[1]
    other_alpha = fractional.oustaloup(0.3, band, 8)
    assert _error_against_power(other_alpha, 0.3, 1, 100)[1] < 2


def test_thesis_form_is_unscaled_and_far_below_sqrt():
    tf = fractional.thesis_sqrt()
    # Eq. 2.67 at mode 1 (6.37 rad/s), from the printed factors: (s + a) over (s + b).
    w = 6.37
    s = 1j * w
    printed = np.prod([s + a for a in (1e-4, 1e-2, 1.0, 1e2)]) / np.prod(
        [s + b for b in (1e-3, 1e-1, 1e1, 1e3)]
    )
    assert tf.frequency_response(w) == pytest.approx(printed, rel=1e-13)
    # About 1/46 of √ω there (DESIGN.md: "far below √s"): BEAM.M's gain factor absorbs it.
    assert abs(printed) / math.sqrt(w) < 0.05


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.2, float("nan")])
def test_alpha_outside_unit_interval(bad):
    with pytest.raises(ValueError, match="alpha"):
        fractional.oustaloup(bad)


@pytest.mark.parametrize("band", [(10.0, 10.0), (10.0, 1.0), (0.0, 5.0)])
def test_empty_band(band):
    with pytest.raises(ValueError, match="band"):
        fractional.oustaloup(0.5, band)


def test_gain_one_is_the_wave_absorbing_design():
    beam = default_beam()
    ei, rho_a = 71e9 * 8.46825e-12, 0.112014
    kappa = math.sqrt(2) / 3 * ei**0.75 * rho_a**0.25  # eq. 2.66
    law = make_law(beam, "sqrt")
    assert law.kappa_nm_s05_per_rad == pytest.approx(kappa, rel=1e-12)
    centre = math.sqrt(0.1 * 1000.0)
    assert abs(law.rational.frequency_response(centre)) == pytest.approx(
        kappa * math.sqrt(centre), rel=1e-12
    )
    assert law.ideal(2j) == pytest.approx(kappa * np.sqrt(2j), rel=1e-14)
    with pytest.raises(ValueError, match="branch cut"):
        law.ideal(-3.0)
    # Non-√s laws match |κ√(jω₁)| at the first natural frequency.
    w1 = 2 * math.pi * 1.01324976094
    for name in ("derivative-filter", "integral"):
        other = make_law(beam, name, cutoff_rad_s=1e6, reference_rad_s=w1)
        assert abs(other.rational.frequency_response(w1)) == pytest.approx(
            kappa * math.sqrt(w1), rel=1e-6
        )
        with pytest.raises(ValueError, match="reference_rad_s"):
            make_law(beam, name)


def test_beam_m_convention_is_the_literal_program():
    dt = 0.01
    # Independent matched mapping of eq. 2.67: s + a → z − e^{−aT}, gain for equal DC.
    a_zeros, a_poles = [1e-4, 1e-2, 1.0, 1e2], [1e-3, 1e-1, 1e1, 1e3]
    zd = np.exp(-np.array(a_zeros) * dt)
    pd = np.exp(-np.array(a_poles) * dt)
    dc_continuous = np.prod(a_zeros) / np.prod(a_poles)
    k = dc_continuous * np.prod(1 - pd) / np.prod(1 - zd)
    gain = 3.0
    ours = beam_m_law("sqrt", dt) * gain
    np.testing.assert_allclose(np.sort(ours.zeros.real), np.sort(zd), rtol=1e-15)
    np.testing.assert_allclose(np.sort(ours.poles.real), np.sort(pd), rtol=1e-15)
    assert ours.gain == pytest.approx(gain * BEAM_M_KH * k, rel=1e-10)
    # Derivative & filter: (z − 1)/(Tz) × Tustin(wc²/(s² + 1.414 wc s + wc²)).
    wc = 30.0
    d = beam_m_law("derivative-filter", dt, cutoff_rad_s=wc)
    z = np.exp(1j * 2.0 * dt)
    s_t = 2 / dt * (z - 1) / (z + 1)
    expected = (z - 1) / (dt * z) * wc**2 / (s_t**2 + 2 * 0.707 * wc * s_t + wc**2)
    assert d.evaluate(z) == pytest.approx(expected, rel=1e-12)
    integral = beam_m_law("integral", dt) * 2.0
    assert integral.evaluate(z) == pytest.approx(2.0 * dt * z / (z - 1), rel=1e-12)
    with pytest.raises(ValueError, match="Nyquist"):
        beam_m_law("sqrt-filter", dt, cutoff_rad_s=400.0)
