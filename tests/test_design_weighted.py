"""The weighted, fixed-part-aware wave design and the stable, minimum-phase rational fit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from waveabsorb.config import default_beam
from waveabsorb.controllers.discretize import matched
from waveabsorb.controllers.fit import fit_rational, parameter_bounds, sections_zpk
from waveabsorb.controllers.laws import FILTER_DAMPING, low_pass
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.waves import WaveMedium, kappa_hinf, thesis_junction
from waveabsorb.waves.weighted import (
    SENSOR_FILTER_DAMPING,
    FixedPart,
    Weight,
    weighted_design,
    weighted_sigma,
)

BEAM = default_beam()
MEDIUM = WaveMedium.from_beam(BEAM)
KAPPA = kappa_hinf(BEAM)
OMEGA = 2 * np.pi * np.geomspace(0.3, 40.0, 9)
JUNCTION = thesis_junction("angle")


@pytest.fixture(scope="module")
def unit_design():
    return weighted_design(JUNCTION, MEDIUM, OMEGA)


def test_unit_weights_no_fixed_part_is_kappa_sqrt_s(unit_design):
    # eq. 2.66: C = κ√s with κ = (√2/3)(EI)^¾(ρA)^¼, X = ½, σ̄ = 1/√2 (thesis eqs. 2.57–2.66)
    s = 1j * OMEGA
    np.testing.assert_allclose(unit_design.total[:, 0, 0], KAPPA * np.sqrt(s), rtol=1e-6)
    np.testing.assert_allclose(unit_design.loop_gain[:, 0, 0], 0.5, atol=1e-6)
    np.testing.assert_allclose(unit_design.sigma, 1 / math.sqrt(2), atol=1e-9)
    # no fixed part: the designed part is the whole controller
    np.testing.assert_array_equal(unit_design.designed, unit_design.total)


def test_weighted_optimum_is_a_minimum_against_random_perturbations():
    effort = Weight(0.3, zero_rad_s=5.0, pole_rad_s=200.0)
    design = weighted_design(JUNCTION, MEDIUM, OMEGA[1:3], reflected=Weight(2.0), effort=effort)
    # weighting the effort cannot lower the optimum: σ̄ ≥ W_r/√2, and the effort is bought
    assert np.all(design.sigma >= 2.0 / math.sqrt(2) - 1e-9)
    rng = np.random.default_rng(3)
    c = design.total[:, 0, 0]
    for _ in range(25):  # convex per frequency: no nearby controller value does better
        trial = c * (1 + 0.05 * (rng.standard_normal(c.size) + 1j * rng.standard_normal(c.size)))
        assert np.all(weighted_sigma(design, trial) >= design.sigma - 1e-9)
    np.testing.assert_allclose(weighted_sigma(design, c), design.sigma, rtol=1e-12)


def test_fixed_part_keeps_the_bound_and_moves_the_designed_part():
    fixed = FixedPart(30.0, ts_s=0.01, delay_s=0.002, actuator_pole_rad_s=500.0)
    design = weighted_design(JUNCTION, MEDIUM, OMEGA[:5], fixed=fixed)
    s = 1j * OMEGA[:5]
    np.testing.assert_allclose(design.sigma, 1 / math.sqrt(2), atol=1e-9)
    np.testing.assert_allclose(design.designed[:, 0, 0] * design.fixed, KAPPA * np.sqrt(s),
                               rtol=1e-6)  # fmt: skip
    # the fixed part, closed forms: ZOH = e^{−jωT/2} sin(ωT/2)/(ωT/2), filter, delay, pole
    w, t = OMEGA[:5], 0.01
    zoh = np.exp(-1j * w * t / 2) * np.sin(w * t / 2) / (w * t / 2)
    wc, z = 30.0, 0.707
    expected = wc**2 / (s**2 + 2 * z * wc * s + wc**2) * zoh * np.exp(-s * 0.002) / (1 + s / 500.0)
    np.testing.assert_allclose(design.fixed, expected, rtol=1e-12)


def test_digital_filter_is_the_matched_low_pass():
    fixed = FixedPart(30.0, ts_s=0.01, digital_filter=True)
    w = 2 * np.pi * np.geomspace(0.1, 45.0, 30)
    reference = matched(low_pass(30.0), 0.01).frequency_response(w)
    np.testing.assert_allclose(fixed.filter_response(1j * w), reference, rtol=1e-12)
    assert SENSOR_FILTER_DAMPING == FILTER_DAMPING


@pytest.mark.parametrize(
    "kwargs",
    [
        {"filter_cutoff_rad_s": -1.0},
        {"filter_cutoff_rad_s": 400.0, "ts_s": 0.01},  # above Nyquist
        {"ts_s": 0.0},
        {"delay_s": -1e-3},
        {"digital_filter": True, "filter_cutoff_rad_s": 30.0},  # no ts
    ],
)
def test_bad_fixed_parts(kwargs):
    with pytest.raises(ValueError):
        FixedPart(**kwargs)


@pytest.mark.parametrize("args", [(0.0,), (-1.0,), (1.0, 0.0), (1.0, None, -2.0), (math.inf,)])
def test_non_positive_weights_are_refused(args):
    with pytest.raises(ValueError, match="weight"):
        Weight(*args)


# The fit -------------------------------------------------------------------------------------
W = 2 * np.pi * np.geomspace(0.3, 20.0, 50)
EXACT = Zpk([-3.0, -20 + 10j, -20 - 10j], [-60.0, -100.0, -150.0], 2.5)


def test_fit_recovers_an_exact_rational_function():
    fit = fit_rational(W, EXACT.frequency_response(W), 3)
    assert fit.max_relative_error < 1e-9
    np.testing.assert_allclose(np.sort_complex(fit.zpk.zeros), np.sort_complex(EXACT.zeros),
                               rtol=1e-7)  # fmt: skip
    assert fit.poles_in_lhp and fit.zeros_in_lhp


def test_fit_for_a_sampled_loop_recovers_the_matched_controller():
    target = matched(EXACT, 0.01).frequency_response(W)
    fit = fit_rational(W, target, 3, dt=0.01)
    assert fit.max_relative_error < 1e-9
    np.testing.assert_allclose(matched(fit.zpk, 0.01).frequency_response(W), target, rtol=1e-9)


def test_fit_of_sqrt_s_converges_with_order():
    errors = [fit_rational(W, KAPPA * np.sqrt(1j * W), n).max_relative_error for n in (2, 4, 6)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.01


def test_sections_are_hurwitz_for_any_parameters_in_the_box():
    rng = np.random.default_rng(0)
    lower, upper = parameter_bounds(5, 0.1, 300.0)
    lower[0], upper[0] = -5.0, 5.0
    for _ in range(200):
        zpk = sections_zpk(lower + rng.random(lower.size) * (upper - lower), 5)
        assert np.all(zpk.poles.real < 0) and np.all(zpk.zeros.real < 0)
        assert zpk.order == 5 and zpk.zeros.size == 5


@pytest.mark.parametrize(
    ("order", "values", "match"),
    [(0, None, "order"), (33, None, "order"), (30, None, "frequencies"), (2, 0.0, "nonzero")],
)
def test_bad_fits(order, values, match):
    target = np.sqrt(1j * W) if values is None else np.full(W.size, values, dtype=complex)
    with pytest.raises(ValueError, match=match):
        fit_rational(W, target, order)
