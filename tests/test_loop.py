"""Closed-loop analysis: extended precision, python-control, stability reporting, sweeps."""

from __future__ import annotations

import control
import numpy as np
import pytest

from tests.references.mp_loop import closed_loop_poles, matched_controller
from waveabsorb.config import default_beam
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.frequency import closed_loop_response, margins
from waveabsorb.loop.poles import analyse, continuous_loop
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.loop.sweep import gain_sweep
from waveabsorb.plant.modal import ModalPlant


@pytest.fixture(scope="module")
def beam():
    return default_beam()


def _max_relative_distance(ours: np.ndarray, reference: np.ndarray) -> float:
    return max(float(np.min(np.abs(reference - p)) / abs(p)) for p in ours)


def test_poles_match_extended_precision_16_modes_400_hz(beam):
    dt = 1 / 400
    setup = build_loop(beam, LoopSettings(dt=dt, modes=16))
    law = setup.law.rational
    reference = closed_loop_poles(
        setup.plant.continuous, matched_controller(law.zeros, law.poles, law.gain, dt), dt
    )
    ours = analyse(setup.plant, setup.controller).poles
    assert ours.size == reference.size == 32 + setup.controller.order
    assert _max_relative_distance(ours, reference) < 1e-8
    # And in s = ln(z)/T, which is what the damping ratios are made of.
    assert _max_relative_distance(np.log(ours) / dt, np.log(reference) / dt) < 1e-8


@pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning")
def test_polynomial_route_fails_where_state_space_does_not(beam):
    """BEAM.M's route — parallel() of 16 second-order transfer functions, Tustin, matched
    controller, feedback() — run through python-control's transfer functions, against the
    30-digit reference: it loses the poles (spurious |z| > 1); the project keeps them."""
    dt = 0.01
    setup = build_loop(beam, LoopSettings(dt=dt, modes=16, plant_discretization="tustin"))
    plant = setup.plant.continuous
    law = setup.law.rational
    reference = closed_loop_poles(
        plant, matched_controller(law.zeros, law.poles, law.gain, dt), dt, method="tustin"
    )
    assert np.max(np.abs(reference)) < 1.0  # the true loop is stable
    g = None
    for w, z, b, c in zip(
        plant.natural_frequencies_rad_s,
        plant.damping_ratios,
        plant.modal_input[:, 0],
        plant.modal_output[0],
        strict=True,
    ):
        section = control.tf([b * c], [1.0, 2 * z * w, w * w])
        g = section if g is None else control.parallel(g, section)
    with np.errstate(all="ignore"):
        gd = control.sample_system(g, dt, "tustin")
        cd = control.sample_system(control.zpk(law.zeros, law.poles, law.gain), dt, "matched")
        textbook = np.asarray(control.feedback(gd, cd).poles())
    assert _max_relative_distance(textbook, reference) > 1e-4
    ours = analyse(setup.plant, setup.controller)
    assert _max_relative_distance(ours.poles, reference) < 1e-8
    assert ours.stable and ours.spectral_radius < 1.0


def test_closed_loop_response_equals_python_control(beam):
    for dt in (None, 0.01):
        setup = build_loop(beam, LoopSettings(dt=dt, modes=4, order=3))
        a, b, c, d = setup.plant.state_space()
        plant = control.ss(a, b, c, d, dt if dt else 0)
        ca, cb, cc, cdd = setup.controller.state_space()
        controller = control.ss(ca, cb, cc, cdd, dt if dt else 0)
        reference = control.feedback(plant, controller)
        omega = np.logspace(-0.5, np.log10(250), 60)
        point = np.exp(1j * omega * dt) if dt else 1j * omega
        np.testing.assert_allclose(
            closed_loop_response(setup.plant, setup.controller, omega),
            np.ravel(reference(point)),
            rtol=1e-10,
        )
        np.testing.assert_allclose(
            np.sort_complex(close_loop(setup.plant, setup.controller).poles),
            np.sort_complex(reference.poles()),
            rtol=1e-9,
        )


def test_gain_zero_keeps_every_mode_including_aliased_ones(beam):
    setup = build_loop(beam, LoopSettings(dt=0.01, gain=0.0, modes=16))
    analysis = analyse(setup.plant, setup.controller)
    frequencies = [m.frequency_hz for m in analysis.modes]
    # 13 of the 16 modes lie above the 50 Hz Nyquist frequency; ZOH aliases them and the
    # analysis puts each back on its own branch.
    expected = setup.continuous_plant.natural_frequencies_rad_s / (2 * np.pi)
    assert (expected > 50).sum() == 13
    np.testing.assert_allclose(frequencies, expected, rtol=1e-9)
    np.testing.assert_allclose([m.damping_ratio for m in analysis.modes], 0.0036, rtol=1e-8)


def test_continuous_sqrt_loop_adds_damping_to_every_mode(beam):
    setup = build_loop(beam, LoopSettings(law="sqrt", dt=None, modes=8, band_rad_s=(1e-2, 1e5)))
    analysis = continuous_loop(setup.plant, setup.controller)
    assert analysis.stable
    # Collocated κ√s with 45° lead is passive: it can only add damping.
    for mode in analysis.modes:
        assert mode.damping_ratio > mode.open_loop_damping_ratio


def test_unstable_loop_is_reported_with_the_offending_mode(beam):
    setup = build_loop(beam, LoopSettings(law="derivative-filter", gain=3.0, dt=0.01))
    analysis = analyse(setup.plant, setup.controller)
    radius = np.max(np.abs(np.linalg.eigvals(close_loop(setup.plant, setup.controller).a)))
    assert radius > 1.0
    assert not analysis.stable
    assert "mode 2" in analysis.unstable


def test_sweep_largest_stable_gain_is_the_stability_boundary(beam):
    base = build_loop(beam, LoopSettings(dt=0.01))
    sweep = gain_sweep(base.plant, base.controller, np.linspace(0.0, 30.0, 16))
    g = sweep.max_stable_gain
    assert 0 < g < 30
    assert analyse(base.plant, base.controller * (g * 0.999)).stable
    assert not analyse(base.plant, base.controller * (g * 1.001)).stable
    assert sweep.max_stable_mode1_damping >= sweep.damping_ratios[sweep.stable, 0].max()
    assert sweep.damping_ratios.shape == (16, 16)


def test_margins_of_an_analytic_loop():
    """One mode ω = 1, ζ = 0.5, b·c = 1, controller K/(s + 1): L = K/(s³ + 2s² + 2s + 1).
    Phase crossover where Im D(jω) = 2ω − ω³ = 0, ω = √2, D = −3: GM = 3/K."""
    from scipy.optimize import brentq

    plant = ModalPlant(
        natural_frequencies_rad_s=np.array([1.0]),
        damping_ratios=np.array([0.5]),
        modal_input=np.array([[1.0]]),
        modal_output=np.array([[1.0]]),
        modal_output_rate=np.array([[0.0]]),
        input_names=("u",),
        output_names=("y",),
    )
    k = 1.5
    result = margins(plant, Zpk([], [-1.0], k))
    assert result.gain_margin_db == pytest.approx(20 * np.log10(3 / k), abs=1e-9)
    assert result.phase_crossover_rad_s == pytest.approx(np.sqrt(2), rel=1e-9)

    def d(w):
        return (1j * w) ** 3 + 2 * (1j * w) ** 2 + 2j * w + 1

    wc = brentq(lambda w: abs(d(w)) - k, 0.1, 1.4, xtol=1e-14)
    expected_pm = 180 - abs(np.degrees(np.angle(k / d(wc))))
    assert result.gain_crossover_rad_s == pytest.approx(wc, rel=1e-9)
    assert result.phase_margin_deg == pytest.approx(expected_pm, abs=1e-7)


def test_margins_on_the_fss_loop_against_a_dense_independent_grid(beam):
    """python-control's stability_margins (frd fallback) misses the sharp mode-2 crossing
    here (it reports ~20 dB); a 20,000-point evaluation of the state-space loop through
    python-control's own frequency response, around our crossover, confirms ours."""
    dt = 0.01
    setup = build_loop(beam, LoopSettings(dt=dt, modes=6, gain=2.0))
    ours = margins(setup.plant, setup.controller)
    loop = control.ss(*setup.plant.state_space(), dt) * control.ss(
        *setup.controller.state_space(), dt
    )
    w = np.linspace(0.998, 1.002, 20_001) * ours.phase_crossover_rad_s
    values = np.ravel(loop(np.exp(1j * w * dt)))
    crossing = np.flatnonzero(np.sign(values.imag[:-1]) != np.sign(values.imag[1:]))
    crossing = crossing[values.real[crossing] < 0]
    dense_gm = -20 * np.log10(np.abs(values[crossing]))
    assert np.min(np.abs(dense_gm - ours.gain_margin_db)) < 1e-3


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": -0.01}, "dt"),
        ({"dt": 0.01, "cutoff_rad_s": 400.0}, "Nyquist"),
        ({"convention": "matlab"}, "convention"),
        ({"law": "pid"}, "law"),
        ({"gain": True}, "gain"),
        ({"law": "sqrt", "zeros_rad_s": (-1.0,)}, "rational"),
        ({"convention": "thesis", "law": "derivative"}, "thesis"),
        ({"convention": "thesis", "dt": None}, "discrete"),
    ],
)
def test_bad_settings_are_refused_when_built(settings, match):
    with pytest.raises(ValueError, match=match):
        LoopSettings(**settings)


def test_more_modes_than_the_model_has_are_refused(beam):
    with pytest.raises(ValueError, match="modes"):
        build_loop(beam, LoopSettings(modes=17))


def test_free_hub_rigid_mode_is_reported_and_left_out_of_the_verdict(beam):
    """On a free hub the patch's internal moment pair neither moves nor sees the rigid
    rotation: its two poles stay at z = 1. The verdict is on the rest of the loop."""
    hub = beam.model_copy(update={"root": "hub", "hub_inertia_kg_m2": 10.0, "hub_radius_m": 0.3})
    setup = build_loop(hub, LoopSettings(dt=0.01))
    analysis = analyse(setup.plant, setup.controller)
    assert analysis.rigid_modes == (1,)
    assert analysis.modes[0].frequency_hz == 0.0
    assert analysis.stable and analysis.spectral_radius < 1.0
    # Independent check: the full closed-loop matrix has the elastic loop's poles plus a
    # double pole at z = 1 (a Jordan block, so computed only to ~sqrt(eps)).
    full = np.linalg.eigvals(close_loop(setup.plant, setup.controller).a)
    near_one = np.abs(full - 1.0) < 1e-6
    assert near_one.sum() == 2
    np.testing.assert_allclose(
        np.sort_complex(full[~near_one]), np.sort_complex(analysis.poles), rtol=1e-9, atol=1e-12
    )
    elastic = [m.frequency_hz for m in analysis.modes[1:4]]
    assert elastic[0] == pytest.approx(1.03, abs=0.02) and elastic[1] > 17
