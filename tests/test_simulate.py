"""Time responses: eigen-coordinate simulation against the plain recursion and against the
frequency response."""

from __future__ import annotations

import numpy as np
import pytest

from waveabsorb.config import default_beam
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.simulate.responses import (
    forced_response,
    initial_condition_response,
    modal_initial_state,
    simulate_discrete,
    simulate_loop,
)


@pytest.fixture(scope="module")
def setup():
    return build_loop(default_beam(), LoopSettings(dt=0.01))


def test_eigen_simulation_equals_recursion(setup):
    loop = close_loop(setup.plant, setup.controller)
    system = (loop.a, loop.b, loop.c, loop.d)
    rng = np.random.default_rng(7)
    u = rng.standard_normal(1500)
    x0 = rng.standard_normal(loop.a.shape[0]) * 1e-3
    fast = simulate_discrete(system, u, x0, method="eigen")
    plain = simulate_discrete(system, u, x0, method="recursion")
    np.testing.assert_allclose(fast, plain, rtol=1e-9, atol=1e-12 * np.abs(plain).max())


@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_structured_loop_simulation_equals_the_closed_loop_matrices(method):
    # Tustin gives the plant a feedthrough, so the algebraic loop is exercised too.
    setup = build_loop(default_beam(), LoopSettings(dt=0.01, plant_discretization=method))
    loop = close_loop(setup.plant, setup.controller)
    rng = np.random.default_rng(3)
    d = rng.standard_normal(800)
    x0 = rng.standard_normal(2 * setup.plant.n_modes) * 1e-3
    theta, moment = simulate_loop(setup.plant, setup.controller, d, x0)
    x0_loop = np.concatenate([x0, np.zeros(loop.a.shape[0] - x0.size)])
    reference = simulate_discrete((loop.a, loop.b, loop.c, loop.d), d, x0_loop, method="recursion")
    scale = np.abs(reference).max(axis=0)
    np.testing.assert_allclose(theta, reference[:, 0], rtol=0, atol=1e-12 * scale[0])
    np.testing.assert_allclose(moment, reference[:, -1], rtol=0, atol=1e-12 * scale[-1])


def test_forced_response_settles_to_the_frequency_response_amplitude(setup):
    # Long enough for mode 1 (ζ ≈ 0.007 closed loop) to settle: compare the last periods'
    # peak with the exact steady amplitude the report quotes.
    response = forced_response(setup.plant, setup.controller, 1.0, duration_s=600.0)
    tail = np.abs(response.theta_closed_rad[-500:]).max()
    assert tail == pytest.approx(response.amplitude_closed_rad, rel=2e-3)
    short = forced_response(setup.plant, setup.controller, 1.0)
    assert short.time_s[-1] == pytest.approx(20.0)  # BEAM.M's t_max = 20/f
    assert short.reduction_db > 0
    assert short.disturbance_nm.max() == pytest.approx(0.05, rel=1e-3)
    lines = short.csv_text().splitlines()
    assert lines[0].startswith("time_s,") and len(lines) == short.time_s.size + 1


def test_initial_condition_decays_faster_with_control(setup):
    plant = setup.plant
    x0 = modal_initial_state(
        plant.n_modes, np.eye(plant.n_modes)[0] * 0.01, plant.continuous.natural_frequencies_rad_s
    )
    # Closed-loop ζ₁ ≈ 0.0071 against 0.0036 open: after 60 s the envelopes differ by
    # exp(−Δ(ζω)·60) ≈ 0.26.
    response = initial_condition_response(plant, setup.controller, x0, 60.0)
    assert response.theta_open_rad[0] == pytest.approx(response.theta_closed_rad[0])
    late = slice(-300, None)
    assert (
        np.abs(response.theta_closed_rad[late]).max()
        < 0.4 * np.abs(response.theta_open_rad[late]).max()
    )


def test_bad_simulation_requests(setup):
    with pytest.raises(ValueError, match="Nyquist"):
        forced_response(setup.plant, setup.controller, 60.0)
    with pytest.raises(ValueError, match="frequency_hz"):
        forced_response(setup.plant, setup.controller, -1.0)
    with pytest.raises(ValueError, match="initial_state"):
        initial_condition_response(setup.plant, setup.controller, np.zeros(3), 1.0)
