"""Time responses: the lifted recursion against the plain one and against the frequency
response."""

from __future__ import annotations

import numpy as np
import pytest

from tests.references.recursion import plain_recursion
from waveabsorb.config import default_beam
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.report.serialize import forced_csv
from waveabsorb.simulate.lifted import lifted_response
from waveabsorb.simulate.responses import (
    forced_response,
    initial_condition_response,
    modal_initial_state,
    simulate_loop,
)


@pytest.fixture(scope="module")
def setup():
    return build_loop(default_beam(), LoopSettings(dt=0.01))


@pytest.mark.parametrize("block", [1, 7, 128, 5000])
def test_lifted_simulation_equals_the_plain_recursion(setup, block):
    loop = close_loop(setup.plant, setup.controller)
    system = (loop.a, loop.b, loop.c, loop.d)
    rng = np.random.default_rng(7)
    u = rng.standard_normal(1500)  # 1500 is no multiple of 7 or 128: a partial last block
    x0 = rng.standard_normal(loop.a.shape[0]) * 1e-3
    fast = lifted_response(system, u, x0, block=block)
    plain = plain_recursion(system, u, x0)
    np.testing.assert_allclose(fast, plain, rtol=1e-9, atol=1e-12 * np.abs(plain).max())


def test_lifted_simulation_of_a_defective_system():
    # A Jordan block: no eigenvector basis, where an eigen-coordinate route would fail.
    a = np.array([[0.9, 1.0, 0.0], [0.0, 0.9, 1.0], [0.0, 0.0, 0.9]])
    system = (a, np.array([[0.0], [0.0], [1.0]]), np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 1)))
    u = np.random.default_rng(1).standard_normal(300)
    x0 = np.array([1.0, -1.0, 0.5])
    reference = plain_recursion(system, u, x0)
    np.testing.assert_allclose(lifted_response(system, u, x0), reference, rtol=1e-11, atol=1e-11)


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
    reference = plain_recursion((loop.a, loop.b, loop.c, loop.d), d, x0_loop)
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
    lines = forced_csv(short).splitlines()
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
