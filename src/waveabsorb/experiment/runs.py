"""The thesis' experiment (Strong 1994, §IV.B) run on the emulated rig.

Runs, as in the lab:

* free decay of mode 1 (sensor at 100 Hz, released from a tip deflection) and of mode 2
  (recorded at 500 Hz, 14 Hz high-pass FIR), identified by envelope fit (Table 3);
* initial-condition response with √s+filter and derivative+filter control (Table 4),
  with mode 2's growth judged from the 14 Hz high-passed record;
* forced response to the momentum wheel: open loop in steady state, control switched on,
  amplitude before/after (Table 5).
"""

from __future__ import annotations

import math

import numpy as np

from waveabsorb.beam.description import Beam
from waveabsorb.experiment.hardware import ExperimentSettings
from waveabsorb.experiment.rig import (
    LAWS,
    TIP_DEFLECTION_M,
    Rig,
    build_rig,
    loop_analysis,
    modal_state,
    sinusoid_amplitude,
    steady_state,
    tip_deflection_state,
)

MODE2_HIGHPASS_HZ = 14.0


MODE2_RATE_HZ = 500.0


FREE_DECAY_S = 60.0


MODE2_DECAY_S = 10.0


CONTROLLED_S = 60.0


FORCED_OPEN_S = 20.0


FORCED_CLOSED_S = 100.0


AMPLITUDE_WINDOW_S = 20.0


def _emulate(rig: Rig, rate_hz: float, steps: int, controller=None, **kwargs):
    from waveabsorb.experiment.emulator import emulate

    hardware = rig.hardware
    if rate_hz != hardware.sample_rate_hz:
        hardware = hardware.model_copy(update={"sample_rate_hz": rate_hz})
    return emulate(
        rig.discrete(rate_hz), controller, hardware, steps,
        sensor_gain_rad_per_v=rig.sensor_gain_rad_per_v,
        actuator_gain_nm_per_v=rig.actuator_gain_nm_per_v, **kwargs,
    )  # fmt: skip


def free_decay(rig: Rig, rng: np.random.Generator) -> tuple[list[dict], dict]:
    """Table 3: open-loop decays of modes 1 and 2, identified from the A/D record."""
    from waveabsorb.experiment.identify import identify_decay

    rate = rig.hardware.sample_rate_hz
    steps = round(FREE_DECAY_S * rate)
    first = _emulate(rig, rate, steps, initial_state=tip_deflection_state(rig, TIP_DEFLECTION_M),
                     rng=rng)  # fmt: skip
    f1 = float(rig.elastic_frequencies_hz[0])
    one = identify_decay(first.time_s, first.sensor_v, mode_hz=f1)
    # Mode 2 data at 500 Hz (thesis §IV.B.2): a pluck exciting both modes, then the FIR.
    steps2 = round(MODE2_DECAY_S * MODE2_RATE_HZ)
    state = modal_state(rig, {1: TIP_DEFLECTION_M, 2: -0.2 * TIP_DEFLECTION_M})
    second = _emulate(rig, MODE2_RATE_HZ, steps2, initial_state=state, rng=rng)
    f2 = float(rig.elastic_frequencies_hz[1])
    two = identify_decay(second.time_s, second.sensor_v, mode_hz=f2, highpass_hz=MODE2_HIGHPASS_HZ)
    rows = [
        {"mode": 1, "frequency_hz": one.frequency_hz, "damping_ratio": one.damping_ratio_envelope},
        {"mode": 2, "frequency_hz": two.frequency_hz, "damping_ratio": two.damping_ratio_envelope},
    ]
    extra = {
        "log_decrement": [one.damping_ratio_log_decrement, two.damping_ratio_log_decrement],
        "model_damping_ratio": [float(rig.plant.damping_ratios[1]),
                                float(rig.plant.damping_ratios[2])],
        "records": {"mode1": first, "mode2": second},
    }  # fmt: skip
    return rows, extra


def _mode2_growing(time_s: np.ndarray, signal: np.ndarray) -> bool:
    """Mode 2 grows if the 14 Hz high-passed RMS over the last quarter of the record exceeds
    that over its first 2 s (the released initial condition's own mode-2 content)."""
    from waveabsorb.experiment.identify import isolate

    t, x = isolate(time_s, signal, highpass_hz=MODE2_HIGHPASS_HZ)
    early = np.sqrt(np.mean(x[t < t[0] + 2.0] ** 2))
    late = np.sqrt(np.mean(x[3 * (t.size // 4) :] ** 2))
    return bool(late > early)


def initial_condition(rig: Rig, rng: np.random.Generator) -> tuple[list[dict], dict]:
    """Table 4: release from a tip deflection with no control, √s+filter and
    derivative+filter (both at the √s gain: the thesis' claim is about the same effort)."""
    from waveabsorb.experiment.identify import identify_decay

    rate = rig.hardware.sample_rate_hz
    steps = round(CONTROLLED_S * rate)
    x0 = tip_deflection_state(rig, TIP_DEFLECTION_M)
    f1 = float(rig.elastic_frequencies_hz[0])
    gain = rig.gains["sqrt-filter"]
    rows, records, linear = [], {}, {}
    for law in ("none", *LAWS):
        controller = None if law == "none" else rig.controller(law, gain)
        result = _emulate(rig, rate, steps, controller, initial_state=x0, rng=rng)
        records[law] = result
        try:
            estimate = identify_decay(result.time_s, result.sensor_v, mode_hz=f1)
            frequency, zeta = estimate.frequency_hz, estimate.damping_ratio_envelope
        except ValueError:
            frequency, zeta = float("nan"), float("nan")
        rows.append({
            "law": law, "frequency_hz": frequency, "damping_ratio": zeta,
            "mode2_growing": _mode2_growing(result.time_s, result.sensor_v),
        })  # fmt: skip
        if law != "none":
            analysis = loop_analysis(rig, law, gain)
            first = analysis.first_elastic_mode - 1  # after the hub's rigid rotation
            linear[law] = {
                "stable": analysis.stable,
                "mode1_damping_ratio": analysis.modes[first].damping_ratio,
                "mode2_damping_ratio": analysis.modes[first + 1].damping_ratio,
                "saturation_events": result.saturation_events,
                "max_voltage_step_v": result.max_voltage_step_v,
            }
    # Derivative at its own (6 dB margin) gain, for the mode-1 damping it can give stably.
    own = rig.gains["derivative-filter"]
    result = _emulate(rig, rate, steps, rig.controller("derivative-filter", own),
                      initial_state=x0, rng=rng)  # fmt: skip
    estimate = identify_decay(result.time_s, result.sensor_v, mode_hz=f1)
    own_row = {
        "law": "derivative-filter", "frequency_hz": estimate.frequency_hz,
        "damping_ratio": estimate.damping_ratio_envelope,
        "mode2_growing": _mode2_growing(result.time_s, result.sensor_v),
    }  # fmt: skip
    records["derivative-filter (own gain)"] = result
    return rows, {"gain": gain, "linear": linear, "records": records,
                  "derivative_own_gain": {"gain": own, **own_row}}  # fmt: skip


def forced(rig: Rig, frequency_hz: float, rng: np.random.Generator) -> tuple[list[dict], dict]:
    """Table 5: the wheel modulated at ``frequency_hz``; open loop in steady state, control
    on after ``FORCED_OPEN_S``; amplitudes by least-squares sinusoid over 20 s windows of
    the A/D record (before the switch, and at the end)."""
    hardware = rig.hardware
    rate = hardware.sample_rate_hz
    plant = rig.discrete(rate)
    wheel = rig.settings.wheel
    omega = 2 * math.pi * frequency_hz
    torque = wheel.torque_amplitude_nm(frequency_hz)
    on = round(FORCED_OPEN_S * rate)
    steps = on + round(FORCED_CLOSED_S * rate)
    k = np.arange(steps)
    # τ = −I_w dΩ/dt with Ω ∝ sin(ωt): −τ̂ cos(ωt) on the hub, sampled and held.
    disturbance = np.zeros((steps, 2))
    disturbance[:, 1] = -torque * np.cos(omega * k * plant.dt)
    x0 = steady_state(plant, 1, -torque, omega)
    rows, records, amplitudes = [], {}, []
    window = round(AMPLITUDE_WINDOW_S * rate)
    for law in LAWS:
        gain = rig.gains[law]
        result = _emulate(
            rig, rate, steps, rig.controller(law, gain), disturbance=disturbance,
            initial_state=x0, control_from_step=on, rng=rng,
        )  # fmt: skip
        t, v = result.time_s, result.sensor_v
        before = sinusoid_amplitude(t[on - window : on], v[on - window : on], frequency_hz)
        after = sinusoid_amplitude(t[-window:], v[-window:], frequency_hz)
        records[law] = result
        rows.append({
            "law": law, "reduction_db": 20 * math.log10(before / after),
            "saturation_events": result.saturation_events,
            "max_voltage_step_v": result.max_voltage_step_v,
        })  # fmt: skip
        amplitudes.append({
            "law": law, "gain": gain, "initial_amplitude_v": before,
            "final_amplitude_v": after, "amplitude_ratio": before / after,
        })  # fmt: skip
    return rows, {"torque_amplitude_nm": torque, "records": records, "switch_on_s": on / rate,
                  "amplitudes": amplitudes, "frequency_hz": frequency_hz}  # fmt: skip


def run_experiment(
    beam: Beam, settings: ExperimentSettings | None = None, *, seed: int = 0
) -> dict:
    """All runs; returns plain results (rows as in the CLI JSON) plus the records."""
    rig = build_rig(beam, settings)
    rng = np.random.default_rng(seed)
    free_rows, free_extra = free_decay(rig, rng)
    ic_rows, ic_extra = initial_condition(rig, rng)
    f1 = float(rig.elastic_frequencies_hz[0])
    forced_rows, forced_extra = forced(rig, f1, rng)
    literal_rows, literal_extra = forced(rig, 1.0, rng)
    return {
        "rig": rig,
        "free_decay": free_rows,
        "free_decay_extra": free_extra,
        "initial_condition": ic_rows,
        "initial_condition_extra": ic_extra,
        "forced": forced_rows,
        "forced_extra": forced_extra,
        "forced_1hz": literal_rows,
        "forced_1hz_extra": literal_extra,
        "forced_frequency_hz": f1,
    }
