"""A computation delay τ in the sampled loop, exact at any fraction of a period (issue 27).

References, made here and not by the code under test:

* the continuous modal plant (A, B) stepped through the delayed held input by
  ``scipy.linalg.expm`` of the block [[A h, B h], [0, 0]] over each part h of every period
  (from kT to kT + τ′ the hold still has u_{k−d−1}, then u_{k−d});
* the closed loop assembled from those expm-derived Φ, Γ₀, Γ₁ with the test's own delay
  states (u_{k−1} … u_{k−q}) and the controller's realization.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg as sl

import waveabsorb as wa
from waveabsorb.controllers.designed import load_controller
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.plant.sampled import discretize_plant

T = 0.01
RATIOS = (0.0, 0.1, 0.5, 0.9, 1.0, 1.3, 2.0)
DESIGNED = "docs/controllers/fss_order10_max_damping.json"


def hold_step(a: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """e^{Ah} and ∫₀ʰ e^{As} ds b by one matrix exponential of the augmented block."""
    n = a.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n] = a * h, b * h
    e = sl.expm(block)
    return e[:n, :n], e[:n, n]


def split(tau: float) -> tuple[int, float]:
    """d and τ′ of τ = dT + τ′, the whole periods read off τ/T to 1e-9."""
    periods = tau / T
    if abs(periods - round(periods)) < 1e-9:
        return round(periods), 0.0
    return math.floor(periods), tau - math.floor(periods) * T


def reference_parts(a, b, tau):
    """Φ, Γ₀ (the hold after its switch), Γ₁ (before it) of the test's own expm."""
    d, frac = split(tau)
    phi, gamma = hold_step(a, b, T)
    if frac == 0.0:
        return phi, gamma, np.zeros_like(gamma), d, frac
    phi_after, gamma0 = hold_step(a, b, T - frac)
    _, before = hold_step(a, b, frac)
    return phi, gamma0, phi_after @ before, d, frac


def continuous_plant(beam, modes=6):
    setup = wa.build_loop(beam, wa.LoopSettings(modes=modes))
    return setup.continuous_plant


def hub_beam():
    data = wa.fss().model_dump(exclude_none=True)
    data.update(root="hub", hub_inertia_kg_m2=10.0, hub_radius_m=0.3)
    return type(wa.fss()).model_validate(data)


@pytest.mark.parametrize("ratio", RATIOS)
@pytest.mark.parametrize("beam", ["clamped", "hub"])
def test_state_sequence_matches_a_fine_step_simulation(ratio, beam):
    plant = continuous_plant(wa.fss() if beam == "clamped" else hub_beam())
    a, b, _, _ = plant.state_space()
    b = b[:, 0]
    tau = ratio * T
    d, frac = split(tau)
    u = np.random.default_rng(7).standard_normal(40)

    def held(k):
        return u[k] if k >= 0 else 0.0

    x, expected = np.zeros(a.shape[0]), []
    parts = [(frac, 1), (T - frac, 0)] if frac else [(T, 0)]
    for k in range(u.size):
        for h, late in parts:  # the hold: u_{k−d−1} until τ′, then u_{k−d}
            e, g = hold_step(a, b, h)
            x = e @ x + g * held(k - d - late)
        expected.append(x)
    expected = np.array(expected)
    sampled = discretize_plant(plant, T, "zoh", delay_s=tau)
    ad, bd, _, _ = sampled.state_space()
    assert ad.shape[0] == a.shape[0] + d + (frac > 0)
    xi, got = np.zeros(ad.shape[0]), []
    for k in range(u.size):
        xi = ad @ xi + bd[:, 0] * u[k]
        got.append(xi[: a.shape[0]])
    error = np.max(np.abs(np.array(got) - expected)) / np.max(np.abs(expected))
    assert error < 1e-11


@pytest.mark.parametrize("ratio", RATIOS)
def test_frequency_response_is_that_of_the_augmented_realization(ratio):
    plant = discretize_plant(continuous_plant(wa.fss()), T, delay_s=ratio * T)
    a, b, c, d = plant.state_space()
    omega = np.array([2.0, 60.0, 250.0])
    z = np.exp(1j * omega * T)
    direct = [c[0] @ np.linalg.solve(zz * np.eye(a.shape[0]) - a, b[:, 0]) + d[0, 0] for zz in z]
    np.testing.assert_allclose(plant.frequency_response(omega)[:, 0, 0], direct, rtol=1e-12)


def designed_settings():
    designed = load_controller(DESIGNED)
    return wa.LoopSettings(law="designed", zeros_rad_s=designed.zeros_rad_s,
                           poles_rad_s=designed.poles_rad_s, rational_gain=designed.gain,
                           dt=designed.ts_s or T)  # fmt: skip


def reference_poles(setup, tau):
    """Closed-loop poles of the test's own delayed loop: states x, u_{k−1} … u_{k−q}, x_c."""
    plant = setup.continuous_plant
    a, b, c, dp = plant.state_space()
    assert not np.any(dp[0])
    dt = setup.settings.dt
    assert dt == T
    phi, gamma0, gamma1, d, frac = reference_parts(a, b[:, 0], tau)
    q = d + (frac > 0)
    ac, bc, cc, dc = setup.controller.state_space()
    n, m = a.shape[0], ac.shape[0]
    # u_k = −(C_c x_c + D_c θ_k), θ_k = c x_k; the moment applied: Γ₀ u_{k−d} + Γ₁ u_{k−d−1}.
    size = n + q + m
    k_x = np.zeros(size)
    k_x[:n] = -dc[0, 0] * c[0]
    k_x[n + q :] = -cc[0]
    big = np.zeros((size, size))
    big[:n, :n] = phi

    def feed(lag, column):  # the state's share of u_{k−lag}
        if lag == 0:
            big[:n] += np.outer(column, k_x)
        else:
            big[:n, n + lag - 1] += column

    feed(d, gamma0)
    if frac:
        feed(d + 1, gamma1)
    if q:
        big[n] = k_x
        for i in range(1, q):
            big[n + i, n + i - 1] = 1.0
    big[n + q :, :n] = bc @ c[:1]
    big[n + q :, n + q :] = ac
    return np.linalg.eigvals(big)


@pytest.mark.parametrize("ratio", RATIOS)
@pytest.mark.parametrize("law", ["sqrt-filter", "designed"])
def test_closed_loop_poles_match_an_independent_loop(ratio, law):
    beam = wa.fss()
    settings = wa.LoopSettings() if law == "sqrt-filter" else designed_settings()
    tau = ratio * T
    setup = wa.build_loop(beam, settings.with_(delay_s=tau))
    poles = wa.analyse(setup.plant, setup.controller).poles
    expected = reference_poles(setup, tau)
    assert poles.size == expected.size
    np.testing.assert_allclose(np.sort(np.abs(poles)), np.sort(np.abs(expected)), atol=1e-9)


def test_no_delay_is_todays_loop_exactly():
    beam = wa.fss()
    plant = continuous_plant(beam, modes=16)
    today = discretize_plant(plant, T)
    zero = discretize_plant(plant, T, "zoh", delay_s=0.0)
    assert zero.split_input_blocks is None and zero.delay_states == 0
    for x, y in zip(today.state_space(), zero.state_space(), strict=True):
        assert np.array_equal(x, y)
    assert zero.siso_sections is not None
    base = wa.build_loop(beam, wa.LoopSettings())
    delayed = wa.build_loop(beam, wa.LoopSettings(delay_s=0.0))
    a = wa.analyse(base.plant, base.controller)
    b = wa.analyse(delayed.plant, delayed.controller)
    assert np.array_equal(a.poles, b.poles)
    assert a.spectral_radius == 0.9995441556430164  # measured before the delay existed


def test_one_period_is_the_whole_sample_delay():
    beam = wa.fss()
    base = wa.build_loop(beam, wa.LoopSettings())
    late = wa.build_loop(beam, wa.LoopSettings(delay_s=T))
    assert late.plant.delay_samples == 1 and late.plant.delay_fraction_s == 0.0
    assert late.plant.delay_states == 1  # z^-1 exactly: no state for a fraction
    shifted = base.controller * Zpk([], [0.0], 1.0, T)
    old = wa.analyse(base.plant, shifted)
    new = wa.analyse(late.plant, late.controller)
    np.testing.assert_allclose(np.sort(np.abs(new.poles)), np.sort(np.abs(old.poles)), atol=1e-12)
    for m_old, m_new in zip(old.modes, new.modes, strict=True):
        assert m_new.damping_ratio == pytest.approx(m_old.damping_ratio, rel=1e-9, abs=1e-12)
    omega = np.array([3.0, 100.0])
    z = np.exp(1j * omega * T)
    undelayed = base.plant.frequency_response(omega)[:, 0, 0]
    np.testing.assert_allclose(late.plant.frequency_response(omega)[:, 0, 0], undelayed / z,
                               rtol=1e-13)  # fmt: skip


def test_siso_sections_give_way_to_the_delay():
    plant = discretize_plant(continuous_plant(wa.fss()), T, delay_s=0.3 * T)
    assert plant.siso_sections is None  # the compiled kernels then take the modal sum
    from waveabsorb.loop.frequency import loop_gain
    from waveabsorb.robust.kernels import loop_gain_function

    setup = wa.build_loop(wa.fss(), wa.LoopSettings(delay_s=0.3 * T))
    omega = np.linspace(1.0, 300.0, 7)
    compiled = loop_gain_function(setup.plant, setup.controller)(omega)
    np.testing.assert_allclose(compiled, loop_gain(setup.plant, setup.controller, omega),
                               rtol=1e-12)  # fmt: skip


@pytest.mark.parametrize("tau", [0.0, 0.3 * T, T, 1.7 * T])
def test_simulated_loop_holds_the_delayed_moment(tau):
    """simulate_loop against the test's own recursion: structure stepped by expm through the
    delayed held command, the disturbance held from each sample."""
    from waveabsorb.simulate.responses import simulate_loop

    setup = wa.build_loop(wa.fss(), wa.LoopSettings(modes=6, gain=3.0, delay_s=tau))
    a, b, c, _ = setup.continuous_plant.state_space()
    d_samples, frac = split(tau)
    ac, bc, cc, dc = setup.controller.state_space()
    steps = 300
    w = 0.05 * np.sin(2 * np.pi * 1.0 * np.arange(steps) * T)
    x, xc, history, theta = np.zeros(a.shape[0]), np.zeros(ac.shape[0]), {}, []
    for k in range(steps):
        y = c[0] @ x
        theta.append(y)
        history[k] = -(cc[0] @ xc + dc[0, 0] * y)
        xc = ac @ xc + bc[:, 0] * y
        parts = [(frac, 1), (T - frac, 0)] if frac else [(T, 0)]
        for h, late in parts:
            e, g = hold_step(a, b[:, 0], h)
            x = e @ x + g * (history.get(k - d_samples - late, 0.0) + w[k])
    got, _ = simulate_loop(setup.plant, setup.controller, w)
    np.testing.assert_allclose(got, theta, rtol=0, atol=1e-11 * np.max(np.abs(theta)))


@pytest.mark.parametrize("tau", [0.0, 0.4 * T, 1.6 * T])
def test_emulator_switches_the_held_moment_at_the_delay(tau):
    """The lab emulator (compiled kernel and the stepped path), linear hardware, against the
    library's delayed closed loop with the disturbance at the actuator."""
    from waveabsorb.controllers.realtime import DiscreteController
    from waveabsorb.experiment.hardware import Hardware
    from waveabsorb.simulate.responses import simulate_loop

    beam = wa.fss()
    setup = wa.build_loop(beam, wa.LoopSettings(gain=3.0, delay_s=tau))
    steps = 400
    w = 0.05 * np.sin(2 * np.pi * np.arange(steps) * T)[:, None]
    gains = {"sensor_gain_rad_per_v": beam.patch.sensor_gain_rad_per_v,
             "actuator_gain_nm_per_v": beam.patch.actuator_gain_nm_per_v}  # fmt: skip
    theta, _ = simulate_loop(setup.plant, setup.controller, w[:, 0])
    scale = np.max(np.abs(theta))

    class Stepper:  # only step/reset: the emulator's path for a compiled C controller
        dt = T

        def __init__(self):
            self.inner = DiscreteController.from_zpk(setup.controller)

        def reset(self):
            self.inner = DiscreteController.from_zpk(setup.controller)

        def step(self, e):
            return self.inner.step(e)

    for controller in (DiscreteController.from_zpk(setup.controller), Stepper()):
        run = wa.emulate(setup.plant, controller, Hardware().linear(), steps, disturbance=w,
                         **gains)  # fmt: skip
        np.testing.assert_allclose(run.theta_rad, theta, rtol=0, atol=1e-12 * scale)


def test_robust_delay_is_no_longer_rounded_away(run_cli, tmp_path):
    status, out, err = run_cli("robust", "--controller", DESIGNED, "--vary", "delay_s=0:0.002",
                               "--samples", "40", "--scheduler", "serial",
                               "--out", str(tmp_path / "out"), "--json")  # fmt: skip
    assert status == 0, err
    import pyarrow.parquet as pq

    table = pq.read_table(tmp_path / "out" / "samples.parquet").to_pydict()
    delay = np.array(table["delay_s"])
    stable = np.array(table["stable"])
    columns = [k for k in table if k.startswith("damping_ratio_mode_")]
    first = next(k for k in columns if np.any(np.array(table[k]) != 0.0))  # first elastic
    zeta = np.array(table[first])
    assert len(set(zeta.round(12))) > 30  # before: every sample 0.08508, the delay rounded
    assert zeta.max() - zeta.min() > 5e-4
    assert np.all(stable[delay < 1e-3])  # short delays: stable
    assert not np.any(stable[delay > 1.9e-3])  # the 2 ms end: unstable
    assert json.loads(out)["probability_unstable"] > 0.1


HUB_TOML = """
[beam]
name = "fss-hub"
youngs_modulus_pa = 71e9
second_moment_m4 = 8.46825e-12
mass_per_length_kg_m = 0.112014
element_lengths_m = [0.0635, 0.0635, 0.0635, 0.0635, 0.0635, 0.0635, 0.0635, 0.14478]
root = "hub"
hub_inertia_kg_m2 = 10.0
hub_radius_m = 0.3
tip = "free"
damping_ratio = 0.0036

[[beam.lumped_masses]]
node = 7
mass_kg = 0.4672
rotary_inertia_kg_m2 = 2.0436e-4

[beam.patch]
start_node = 0
end_node = 1
sensor_gain_rad_per_v = -1.378e-4
actuator_gain_nm_per_v = 0.01675
"""


@pytest.mark.parametrize("delay_s, unstable", [("0", 0), ("0.001", 5)])
def test_one_millisecond_destabilizes_the_box_edge(run_cli, tmp_path, delay_s, unstable):
    """The issue's table on the hub beam, E × [0.85, 1.05] × tip mass × [0.9, 1.1], as a
    5 × 5 map: 1 ms of computation delay makes the stiff edge (E × 1.05) unstable, where
    the loop without it is stable everywhere (63 of 441 on the issue's 21 × 21 map)."""
    config = tmp_path / "hub.toml"
    config.write_text(HUB_TOML)
    status, _, err = run_cli("robust", str(config), "--controller", DESIGNED, "--delay-s",
                               delay_s, "--grid", "youngs_modulus_pa=60.35e9:74.55e9:5",
                               "--grid", "lumped_masses[0].mass_kg=0.42048:0.51392:5",
                               "--scheduler", "serial", "--out", str(tmp_path / "out"),
                               "--json")  # fmt: skip
    assert status == 0, err
    import pyarrow.parquet as pq

    table = pq.read_table(tmp_path / "out" / "samples.parquet").to_pydict()
    stable = np.array(table["stable"])
    assert np.all(np.array(table["delay_s"]) == float(delay_s))
    assert int(np.sum(~stable)) == unstable
    if unstable:
        stiff = np.array(table["youngs_modulus_pa"]) > 74e9
        assert not np.any(stable[stiff]) and np.all(stable[~stiff])


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "1.5", "-0.001"])
@pytest.mark.parametrize("command", ["loop", "simulate", "robust"])
def test_bad_delays_are_one_line_naming_the_option(run_cli, tmp_path, value, command):
    extra = ("--vary", "gain=1:2", "--samples", "2", "--out", str(tmp_path / "o"))
    args = (command, "--delay-s", value, *(extra if command == "robust" else ()))
    status, _, err = run_cli(*args)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--delay-s" in lines[0], err
    assert "Traceback" not in err


def test_a_delay_needs_the_sampled_zoh_loop():
    with pytest.raises(ValueError, match="delay_s"):
        wa.LoopSettings(dt=None, delay_s=0.001)
    with pytest.raises(ValueError, match="ZOH"):
        wa.LoopSettings(plant_discretization="tustin", delay_s=0.001)
    with pytest.raises(ValueError, match="ZOH"):
        discretize_plant(continuous_plant(wa.fss()), T, "tustin", delay_s=0.001)
    with pytest.raises(ValueError, match="100 periods"):
        wa.LoopSettings(delay_s=100.5 * T)
    assert wa.LoopSettings(delay_s=100 * T).delay_s == pytest.approx(1.0)
