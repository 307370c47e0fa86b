"""The lab emulator, the thesis runs and the experiment/identify commands.

References: the linear discrete closed loop of the pipeline (``close_loop`` +
``simulate_discrete``), a plain-Python per-sample loop written here from the hardware
chain's description (independent of the compiled kernel), and a copy of the compiled
kernel as it was before its structure-of-arrays rework (records equal to 1e-13).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pydantic import ValidationError

from tests.references.previous_emulator import previous_kernel
from tests.references.recursion import plain_recursion
from waveabsorb.config import default_beam, parse_study
from waveabsorb.controllers.realtime import DiscreteController
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.experiment.hardware import Hardware, Wheel
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.setup import LoopSettings, build_loop

SG, AG = -1.378e-4, 0.01675


@pytest.fixture(scope="module")
def emulator():
    """The emulator module with its kernel compiled (or loaded from cache) once."""
    from waveabsorb.experiment import emulator as module

    module.warm_up()
    return module


@pytest.fixture(scope="module")
def loop_setup():
    return build_loop(default_beam(), LoopSettings(law="sqrt-filter", gain=3.0, dt=0.01, modes=16))


def test_linear_emulator_equals_the_discrete_closed_loop(emulator, loop_setup):
    plant, zpk = loop_setup.plant, loop_setup.controller
    hardware = Hardware(sensor_gain_rad_per_v=SG, actuator_gain_nm_per_v=AG).linear()
    n = 4000
    d = 0.05 * np.sin(2 * np.pi * 1.0 * np.arange(n) * 0.01)
    x0 = np.zeros(32)
    x0[0], x0[3] = 2e-3, -1e-3
    result = emulator.emulate(
        plant, DiscreteController.from_zpk(zpk), hardware, n, disturbance=d[:, None],
        initial_state=x0,
    )  # fmt: skip
    loop = close_loop(plant, zpk)
    x0_loop = np.concatenate([x0, np.zeros(loop.a.shape[0] - 32)])
    ref = plain_recursion((loop.a, loop.b, loop.c, loop.d), d, x0_loop)
    scale = np.max(np.abs(ref[:, 0]))
    assert np.max(np.abs(result.theta_rad - ref[:, 0])) < 1e-12 * scale
    assert np.max(np.abs(result.moment_nm - ref[:, -1])) < 1e-12 * np.max(np.abs(ref[:, -1]))
    assert result.saturation_events == 0 and result.adc_clips == 0


def reference_loop(plant, ctrl, hw, steps, d, x0, noise):
    """Plain-Python lab loop, written from the chain's description."""
    a, b, _, _ = plant.state_space()
    c = plant.output
    ac, bc, cc, dc = ctrl.matrices()
    x, xc = x0.copy(), np.zeros(ac.shape[0])
    lsb = 2 * hw.adc_range_v / 2**hw.adc_bits
    theta, volts, counts = [], [], [0, 0, 0]
    for k in range(steps):
        y = c @ x
        v = y[0] / SG + noise[k]
        if abs(v) > hw.adc_range_v:
            v = math.copysign(hw.adc_range_v, v)
            counts[0] += 1
        code = min(max(math.floor(v / lsb + 0.5), -(2 ** (hw.adc_bits - 1))),
                   2 ** (hw.adc_bits - 1) - 1)  # fmt: skip
        e = code * lsb * SG
        u = float(cc[0] @ xc + dc[0, 0] * e)
        xc = ac @ xc + bc[:, 0] * e
        dac = -u / (AG * hw.amplifier_gain)
        if abs(dac) > hw.dac_limit_v:
            dac = math.copysign(hw.dac_limit_v, dac)
            counts[1] += 1
        amp = dac * hw.amplifier_gain
        if abs(amp) > hw.amplifier_limit_v:
            amp = math.copysign(hw.amplifier_limit_v, amp)
            counts[2] += 1
        x = a @ x + b[:, 0] * (amp * AG + d[k])
        theta.append(y[0])
        volts.append(amp)
    return np.array(theta), np.array(volts), counts


def test_saturating_quantized_noisy_loop_matches_plain_python_reference(emulator, loop_setup):
    plant, zpk = loop_setup.plant, loop_setup.controller
    ctrl = DiscreteController.from_zpk(zpk * 30.0)  # unstable gain: saturation certain
    hw = Hardware(sensor_gain_rad_per_v=SG, actuator_gain_nm_per_v=AG, adc_bits=10,
                  dac_limit_v=0.01, amplifier_gain=7.5, amplifier_limit_v=0.05,
                  noise_rms_v=0.05, noise_bandwidth_hz=math.inf)  # fmt: skip
    n = 1500
    x0 = np.zeros(32)
    x0[0] = 5e-4
    d = np.zeros(n)
    rng = np.random.default_rng(11)
    result = emulator.emulate(plant, ctrl, hw, n, initial_state=x0, rng=rng)
    noise = 0.05 * np.random.default_rng(11).standard_normal(n)
    theta, volts, counts = reference_loop(plant, ctrl, hw, n, d, x0, noise)
    np.testing.assert_allclose(result.theta_rad, theta, rtol=0, atol=1e-12 * np.abs(theta).max())
    np.testing.assert_allclose(result.actuator_v, volts, rtol=0, atol=1e-9)
    assert [result.adc_clips, result.dac_saturations, result.amplifier_saturations] == counts
    # The transducer constants need millivolts here, so the limits are set that low.
    assert result.dac_saturations > 0 and result.amplifier_saturations > 0
    assert np.max(np.abs(result.actuator_v)) <= 0.05
    assert result.max_voltage_step_v == pytest.approx(np.max(np.abs(np.diff(volts))), abs=1e-9)
    lsb = 2 * 10.0 / 2**10
    codes = result.sensor_v / lsb
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)


def test_band_limited_noise_has_the_rms_and_the_bandwidth(emulator):
    rng = np.random.default_rng(2)
    dt = 1e-3
    x = emulator.band_limited_noise(400_000, 0.03, 20.0, dt, rng)
    assert np.sqrt(np.mean(x**2)) == pytest.approx(0.03, rel=0.02)
    spectrum = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(x.size, dt)
    low = spectrum[(f > 1) & (f < 10)].mean()
    high = spectrum[(f > 200) & (f < 400)].mean()
    assert high < 1e-3 * low  # 2nd-order roll-off: ~ (20/300)^4 ≈ 2e-5
    assert np.all(emulator.band_limited_noise(10, 0.0, 20.0, dt, rng) == 0)


def test_hardware_and_config_validation(emulator, loop_setup):
    with pytest.raises(ValidationError):
        Hardware(noise_rms_v=float("nan"))
    with pytest.raises(ValidationError, match="Nyquist"):
        Hardware(sensor_filter_rad_s=400.0)
    assert Hardware(amplifier_limit_v=math.inf).amplifier_limit_v == math.inf
    with pytest.raises(ValidationError, match="10 V"):
        Wheel(set_speed_v=9.9, modulation_v=0.5)
    assert Wheel().torque_amplitude_nm(1.0) == pytest.approx(
        0.01 * 300 * 2 * math.pi / 60 * 0.0015 * 2 * math.pi
    )
    study = parse_study(
        "[beam]\nyoungs_modulus_pa = 1.0\nsecond_moment_m4 = 1.0\nmass_per_length_kg_m = 1.0\n"
        "length_m = 1.0\nelements = 2\n[experiment.hardware]\nsample_rate_hz = 200.0\n"
    )
    assert study.experiment.hardware.dt == 0.005
    with pytest.raises(ValueError, match=r"unknown_key|Extra inputs"):
        parse_study(
            "[beam]\nyoungs_modulus_pa = 1.0\nsecond_moment_m4 = 1.0\n"
            "mass_per_length_kg_m = 1.0\nlength_m = 1.0\nelements = 2\n"
            "[experiment.wheel]\nunknown_key = 1\n"
        )
    with pytest.raises(ValueError, match="differs"):
        emulator.emulate(loop_setup.plant, None, Hardware(sample_rate_hz=50.0,
                         sensor_gain_rad_per_v=SG, actuator_gain_nm_per_v=AG), 10)  # fmt: skip


@pytest.fixture(scope="module")
def thesis_run(emulator):
    from waveabsorb.experiment.runs import run_experiment

    return run_experiment(default_beam())


def test_experiment_reproduces_the_thesis_qualitatively(thesis_run):
    rig = thesis_run.rig
    free = thesis_run.free_decay.rows
    # Identified from noisy, quantized records; the model's modal damping is 0.0036.
    for row, f_model in zip(free, rig.elastic_frequencies_hz[:2], strict=True):
        assert row.damping_ratio == pytest.approx(0.0036, rel=0.03)
        assert row.frequency_hz == pytest.approx(f_model, rel=1e-3)
    rows = {r.law: r for r in thesis_run.initial_condition.rows}
    # √s adds damping (here ~4.9×, the thesis ~9.5×) without exciting mode 2 ...
    assert rows["sqrt-filter"].damping_ratio > 4 * rows["none"].damping_ratio
    assert not rows["sqrt-filter"].mode2_growing
    linear = {check.law: check for check in thesis_run.initial_condition.linear}
    assert rows["sqrt-filter"].damping_ratio == pytest.approx(
        linear["sqrt-filter"].mode1_damping_ratio, rel=0.05
    )
    # ... while derivative control at the same gain drives mode 2 unstable.
    assert rows["derivative-filter"].mode2_growing
    assert not linear["derivative-filter"].stable
    forced = {r.law: r for r in thesis_run.forced.rows}
    assert forced["sqrt-filter"].reduction_db > 10.0
    assert forced["sqrt-filter"].reduction_db > forced["derivative-filter"].reduction_db


def test_experiment_command_json_and_figures(run_cli, tmp_path, emulator):
    out = tmp_path / "figs"
    status, text, err = run_cli("experiment", "--json", "--out", str(out))
    assert status == 0, err
    payload = json.loads(text)
    assert set(payload["free_decay"][0]) == {"mode", "frequency_hz", "damping_ratio"}
    assert set(payload["initial_condition"][0]) == {
        "law", "frequency_hz", "damping_ratio", "mode2_growing"
    }  # fmt: skip
    assert set(payload["forced"][0]) == {
        "law", "reduction_db", "saturation_events", "max_voltage_step_v"
    }  # fmt: skip
    # Each published table lines up row by row with its emulated one (the tables pair them).
    thesis = payload["thesis"]
    assert [r["mode"] for r in thesis["free_decay"]] == [r["mode"] for r in payload["free_decay"]]
    for key in ("initial_condition", "forced", "forced_1hz"):
        published = thesis["forced" if key == "forced_1hz" else key]
        assert [r["law"] for r in published] == [r["law"] for r in payload[key]], key
    assert len(list(out.glob("fig*.png"))) == 6
    (out / "fig15_free_decay_mode1.png").write_bytes(b"edited")
    status, _, err = run_cli("experiment", "--json", "--out", str(out))
    assert status == 2 and "exists" in err


def test_identify_command_on_csv(run_cli, tmp_path):
    t = np.arange(0.0, 30.0, 0.01)
    x = np.exp(-0.004 * 2 * np.pi * t) * np.cos(2 * np.pi * t)
    good = tmp_path / "decay.csv"
    good.write_text(
        "time,signal\n" + "\n".join(f"{a:.6f},{b:.9f}" for a, b in zip(t, x, strict=True))
    )
    status, text, err = run_cli("identify", str(good), "--json")
    assert status == 0, err
    payload = json.loads(text)
    assert payload["damping_ratio_envelope"] == pytest.approx(0.004, rel=0.01)
    bad = {
        "nan.csv": "0,1\n0.01,nan\n" * 20,
        "backwards.csv": "\n".join(f"{-a},{b}" for a, b in zip(t, x, strict=True)),
        "single.csv": "\n".join(f"{a}" for a in t),
        "short.csv": "0,1\n0.01,0.5\n",
        "flat.csv": "\n".join(f"{a},{np.cos(2 * np.pi * a)}" for a in t),
    }
    for name, content in bad.items():
        path = tmp_path / name
        path.write_text(content)
        status, _, err = run_cli("identify", str(path))
        assert status == 2, name
        assert err.startswith("waveabsorb: error:") and len(err.strip().splitlines()) == 1


# The compiled kernel as it was before the structure-of-arrays rework (a verbatim copy of
# its loop, helpers inlined): the reference the current kernel must reproduce.
def previous_emulate(emulator, plant, ctrl, hw, steps, dist, x0, control_from, seed, sg, ag):
    """The previous kernel's records, fed as ``emulate`` feeds the current one."""
    n_modes, n_out = plant.n_modes, plant.output.shape[0]
    if ctrl is None:
        ac, bc, cc, dc, xc0 = np.zeros((0, 0)), np.zeros(0), np.zeros(0), 0.0, np.zeros(0)
    else:
        a, b, c, d = ctrl.matrices()
        ac, bc, cc, dc, xc0 = a, b[:, 0].copy(), c[0].copy(), float(d[0, 0]), ctrl.state
    noise = emulator.band_limited_noise(steps, hw.noise_rms_v, hw.noise_bandwidth_hz, plant.dt,
                                        np.random.default_rng(seed))  # fmt: skip
    records = {
        "outputs": np.empty((steps, n_out)), "sensor_v": np.empty(steps),
        "actuator_v": np.empty(steps), "moment_nm": np.empty(steps),
    }  # fmt: skip
    counts = np.zeros(3, dtype=np.int64)
    lsb = hw.adc_lsb_v
    max_step, x, xc = previous_kernel(
        np.ascontiguousarray(plant.blocks), np.ascontiguousarray(plant.input_blocks),
        np.ascontiguousarray(plant.output.reshape(n_out, n_modes, 2)), np.ascontiguousarray(ac),
        bc, cc, dc, x0.reshape(n_modes, 2).copy(), xc0, dist, noise, sg, ag,
        hw.amplifier_gain, hw.adc_range_v, lsb, bool(hw.quantization and lsb > 0.0),
        hw.dac_limit_v, hw.amplifier_limit_v, control_from, records["outputs"],
        records["sensor_v"], records["actuator_v"], records["moment_nm"], counts,
    )  # fmt: skip
    records.update(final_state=x.ravel(), final_controller_state=xc)
    return records, counts.tolist(), max_step


@pytest.fixture(scope="module")
def rig():
    from waveabsorb.experiment.rig import build_rig

    return build_rig(default_beam())


def _random_zpk(rng, dt):
    """A stable discrete controller mixing every section kind of the cascade realization."""
    radius, angle = rng.uniform(0.3, 0.97, 3), rng.uniform(0.05, 2.5, 3)
    pairs = radius * np.exp(1j * angle)
    poles = [*pairs, *pairs.conj(), *rng.uniform(-0.9, 0.99, 4)]
    zero_pair = 0.8 * np.exp(1j * rng.uniform(0.1, 2.0))
    zeros = [zero_pair, zero_pair.conjugate(), *rng.uniform(-0.9, 0.99, rng.integers(0, 4))]
    return Zpk(zeros, poles, rng.uniform(-5.0, 5.0), dt=dt)


def _scenario(case, loop_setup, rig):
    """(plant, controller, hardware, steps, disturbance, x0, control_from, sg, ag)."""
    plant, zpk = loop_setup.plant, loop_setup.controller
    hw = Hardware(sensor_gain_rad_per_v=SG, actuator_gain_nm_per_v=AG)
    steps, n_in = 4000, plant.input_blocks.shape[2]
    x0 = np.zeros(2 * plant.n_modes)
    x0[0] = 5e-4
    ctrl = DiscreteController.from_zpk(zpk)
    dist, control_from, sg, ag = np.zeros((steps, n_in)), 0, SG, AG
    rng = np.random.default_rng(sum(map(ord, case)))
    if case == "saturating":
        ctrl = DiscreteController.from_zpk(zpk * 30.0)
        hw = Hardware(sensor_gain_rad_per_v=SG, actuator_gain_nm_per_v=AG, adc_bits=10,
                      adc_range_v=4.0, dac_limit_v=0.01, amplifier_limit_v=0.05,
                      noise_rms_v=0.05, noise_bandwidth_hz=math.inf)  # fmt: skip
    elif case == "unquantized":  # a stable loop that clips early (an unstable one would
        # amplify the reordered sums' rounding, with nothing to quantize it away)
        hw = hw.model_copy(update={"quantization": False, "noise_rms_v": 0.01,
                                   "adc_range_v": 0.5, "dac_limit_v": 0.002,
                                   "amplifier_limit_v": 0.01})  # fmt: skip
        dist[:, 0] = 1e-3 * rng.standard_normal(steps)
        ctrl.state = 1e-4 * rng.standard_normal(ctrl.order)
    elif case == "open-loop":
        ctrl = None
    elif case == "dense":  # not a cascade: the dense fallback
        a = rng.standard_normal((5, 5))
        a *= 0.95 / np.max(np.abs(np.linalg.eigvals(a)))
        ctrl = DiscreteController(a, rng.standard_normal(5), rng.standard_normal(5), 0.3, 0.01)
    elif case == "hub":  # two inputs, three outputs, a rigid mode; control switched on late
        plant = rig.discrete(rig.hardware.sample_rate_hz)
        sg, ag, hw = rig.sensor_gain_rad_per_v, rig.actuator_gain_nm_per_v, rig.hardware
        ctrl = rig.controller("sqrt-filter", rig.gains["sqrt-filter"])
        dist = np.zeros((steps, 2))
        dist[:, 1] = -0.03 * np.cos(2 * np.pi * 0.7 * np.arange(steps) * plant.dt)
        dist[:, 0] = 1e-3 * rng.standard_normal(steps)
        x0, control_from = 1e-3 * rng.standard_normal(2 * plant.n_modes), 700
    elif case.startswith("random"):
        from waveabsorb.plant.modal import ModalPlant
        from waveabsorb.plant.sampled import discretize_plant

        n_modes, n_in, n_out = rng.integers(1, 20), rng.integers(1, 4), rng.integers(1, 4)
        continuous = ModalPlant(
            np.sort(rng.uniform(1.0, 150.0, n_modes)), rng.uniform(1e-3, 0.05, n_modes),
            rng.standard_normal((n_modes, n_in)), rng.standard_normal((n_out, n_modes)),
            0.01 * rng.standard_normal((n_out, n_modes)),
            tuple(f"u{i}" for i in range(n_in)), tuple(f"y{i}" for i in range(n_out)),
        )  # fmt: skip
        plant = discretize_plant(continuous, 0.01)
        ctrl = DiscreteController.from_zpk(_random_zpk(rng, 0.01))
        ctrl.state = 1e-3 * rng.standard_normal(ctrl.order)
        sg, ag = 1e-3 * rng.uniform(0.5, 2.0), 1e-2 * rng.uniform(0.5, 2.0) * rng.choice([-1, 1])
        hw = Hardware(sensor_gain_rad_per_v=sg, actuator_gain_nm_per_v=ag,
                      adc_bits=int(rng.integers(8, 17)), adc_range_v=rng.uniform(0.1, 1.0),
                      dac_limit_v=rng.uniform(0.01, 0.2), amplifier_limit_v=rng.uniform(0.2, 2.0),
                      noise_rms_v=0.01)  # fmt: skip
        dist = 0.05 * rng.standard_normal((steps, n_in)) * (rng.uniform(size=n_in) < 0.7)
        x0 = 1e-3 * rng.standard_normal(2 * n_modes)
        control_from = int(rng.integers(0, 50))
    return plant, ctrl, hw, steps, dist, x0, control_from, sg, ag


COMPARED_CASES = ["fss", "saturating", "unquantized", "open-loop", "dense", "hub",
                  "random-1", "random-2", "random-3", "random-4"]  # fmt: skip


@pytest.mark.parametrize("case", COMPARED_CASES)
def test_kernel_reproduces_the_previous_kernel(emulator, loop_setup, rig, case):
    from waveabsorb.experiment.kernels import cascade_layout

    plant, ctrl, hw, steps, dist, x0, control_from, sg, ag = _scenario(case, loop_setup, rig)
    if ctrl is not None:  # the case takes the path it is meant to test
        a, b, c, _ = ctrl.matrices()
        assert (cascade_layout(a, b[:, 0], c[0]) is None) == (case == "dense")
    seed = 5
    new = emulator.emulate(
        plant, ctrl, hw, steps, disturbance=dist, initial_state=x0,
        control_from_step=control_from, rng=np.random.default_rng(seed),
        sensor_gain_rad_per_v=sg, actuator_gain_nm_per_v=ag,
    )  # fmt: skip
    old, counts, max_step = previous_emulate(
        emulator, plant, ctrl, hw, steps, dist, x0, control_from, seed, sg, ag
    )
    # A reading on an exact half-LSB tie could round either way after a reordered sum;
    # the noise makes that a measure-zero event, and a flip would be reported here.
    lsb = hw.adc_lsb_v
    if hw.quantization and lsb > 0:
        flips = np.flatnonzero(np.round(new.sensor_v / lsb) != np.round(old["sensor_v"] / lsb))
        assert flips.size == 0, f"A/D codes differ at samples {flips[:10]}"
    for name, reference in old.items():
        got = getattr(new, name)
        scale = np.max(np.abs(reference), axis=0, initial=0.0)
        assert np.all(np.max(np.abs(got - reference), axis=0, initial=0.0) <= 1e-13 * scale), name
    assert [new.adc_clips, new.dac_saturations, new.amplifier_saturations] == counts
    assert new.max_voltage_step_v == pytest.approx(max_step, rel=1e-13, abs=0.0)
    if case in ("saturating", "unquantized"):
        assert min(counts) > 0  # every clip taken


def test_the_section_reading_of_cascade_realizations(emulator, loop_setup):
    from waveabsorb.experiment import kernels

    dt, rng = 0.01, np.random.default_rng(3)
    controllers = [
        loop_setup.controller, Zpk([], [0.5, -0.2], 2.0, dt=dt), Zpk([0.1], [0.5], 1.0, dt=dt),
        Zpk([0.3 + 0.4j, 0.3 - 0.4j], [0.5, 0.7], -1.5, dt=dt), Zpk([], [], 3.0, dt=dt),
        Zpk([0.2], [0.6 + 0.3j, 0.6 - 0.3j, 0.1], 0.7, dt=dt), _random_zpk(rng, dt),
    ]  # fmt: skip
    for zpk in controllers:
        a, b, c, d = (np.asarray(m, dtype=float) for m in zpk.state_space())
        layout = kernels.cascade_layout(a, b[:, 0], c[0])
        assert layout is not None, zpk
        e = rng.standard_normal(200)
        x, xc = np.zeros(a.shape[0]), np.zeros(a.shape[0])
        free = np.empty(layout[0].size)
        f = kernels.cascade_free(*layout, xc, free)
        for ek in e:
            u_dense = c[0] @ x + d[0, 0] * ek
            x = a @ x + b[:, 0] * ek
            u_sections = f + d[0, 0] * ek
            f = kernels.cascade_advance(*layout, xc, free, ek)
            assert u_sections == pytest.approx(u_dense, rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(xc, x, rtol=1e-12, atol=1e-12)
    full = rng.standard_normal((4, 4))
    assert kernels.cascade_layout(full, np.ones(4), np.ones(4)) is None
    lower = np.tril(full)  # triangular, but the rows are not one cascade's outputs
    assert kernels.cascade_layout(lower, np.ones(4), np.ones(4)) is None
