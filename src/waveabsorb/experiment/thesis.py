"""The thesis' experiment (Strong 1994, §IV.B) run on the emulator, and its published values.

Runs, as in the lab:

* free decay of mode 1 (sensor at 100 Hz, released from a tip deflection) and of mode 2
  (recorded at 500 Hz, 14 Hz high-pass FIR), identified by envelope fit (Table 3);
* initial-condition response with √s+filter and derivative+filter control (Table 4),
  with mode 2's growth judged from the 14 Hz high-passed record;
* forced response to the momentum wheel: open loop in steady state, control switched on,
  amplitude before/after (Table 5).

The plant is the hub variant of the beam (the wheel torques the centre body) with every
mode the model has, the rigid rotation included; the controllers are designed on the
clamped beam, as BEAM.M did. Gains follow one rule for both laws: the largest gain with a
6 dB gain margin on the sampled hub loop (half the stability limit). The thesis instead
raised the √s gain until the amplifier's ±75 V was used; with the thesis' transducer
constants the emulated loop needs millivolts at every stable gain, so that rule cannot
bind here (see ``docs/experiment.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from waveabsorb.beam.description import Beam
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import ModalModel, modal_analysis, rigid_modes
from waveabsorb.controllers.discretize import tustin
from waveabsorb.controllers.laws import DEFAULT_CUTOFF_RAD_S, discretize_law, low_pass, make_law
from waveabsorb.controllers.realtime import DiscreteController
from waveabsorb.experiment.hardware import ExperimentSettings, Hardware
from waveabsorb.plant import ModalPlant, modal_plant
from waveabsorb.sampling import DiscreteModalPlant, zero_order_hold

PUBLISHED = {
    "free_decay": [
        {"mode": 1, "frequency_hz": 0.95, "damping_ratio": 3.7e-3},
        {"mode": 2, "frequency_hz": 17.0, "damping_ratio": 3.9e-3},
    ],
    "initial_condition": [
        {"law": "none", "frequency_hz": 0.95, "damping_ratio": 3.9e-3},
        {"law": "sqrt-filter", "frequency_hz": 0.98, "damping_ratio": 3.7e-2},
        {"law": "derivative-filter", "frequency_hz": 0.96, "damping_ratio": 3.9e-2},
    ],
    "forced": [
        {"law": "sqrt-filter", "amplitude_ratio": 5.0, "reduction_db": 14.0},
        {"law": "derivative-filter", "amplitude_ratio": 3.35, "reduction_db": 10.5},
    ],
    "sources": {
        "free_decay": "Strong (1994) Table 3, §IV.B.2 (mode 2 at 500 Hz, 14 Hz high-pass FIR)",
        "initial_condition": "Table 4, §IV.B.3 (derivative excites mode 2 after ~30 s)",
        "forced": "Table 5, §IV.B.4 (1 Hz wheel disturbance; derivative: higher modes after ~55 s)",
    },
}
"""The thesis' measured values, with where they are printed."""

LAWS = ("sqrt-filter", "derivative-filter")
GAIN_MARGIN = 0.5
"""Gains are this fraction of the stability limit (a 6 dB gain margin)."""
MODE2_HIGHPASS_HZ = 14.0
MODE2_RATE_HZ = 500.0
TIP_DEFLECTION_M = 0.0015
"""Initial tip deflection (m) of the free-decay and initial-condition runs: chosen so that
the sensor starts near 6 V, inside the ±10 V A/D range (the thesis does not give it)."""
FREE_DECAY_S = 60.0
MODE2_DECAY_S = 10.0
CONTROLLED_S = 60.0
FORCED_OPEN_S = 20.0
FORCED_CLOSED_S = 100.0
AMPLITUDE_WINDOW_S = 20.0


def hub_variant(beam: Beam, settings: ExperimentSettings) -> Beam:
    """The beam on the simulator's hub (unchanged if its root already is a hub)."""
    if beam.root == "hub":
        return beam
    if beam.root != "clamped":
        raise ValueError(f"the experiment needs a clamped or hub root (got {beam.root!r})")
    data = beam.model_dump(exclude_none=True)
    data.update(
        root="hub",
        hub_inertia_kg_m2=settings.hub.inertia_kg_m2,
        hub_radius_m=settings.hub.radius_m,
    )
    return Beam.model_validate(data)


def elastic_part(plant: ModalPlant) -> ModalPlant:
    """The plant without its rigid-body modes (the patch neither sees nor drives them)."""
    keep = ~rigid_modes(plant.natural_frequencies_rad_s)
    return ModalPlant(
        plant.natural_frequencies_rad_s[keep], plant.damping_ratios[keep],
        plant.modal_input[keep], plant.modal_output[:, keep], plant.modal_output_rate[:, keep],
        plant.input_names, plant.output_names,
    )  # fmt: skip


@dataclass(frozen=True)
class Rig:
    """Everything the runs share: hub beam, modal model, plants, the laws' controllers."""

    beam: Beam
    hub_beam: Beam
    modal: ModalModel
    plant: ModalPlant
    settings: ExperimentSettings
    sensor_gain_rad_per_v: float
    actuator_gain_nm_per_v: float
    elastic_frequencies_hz: np.ndarray
    gains: dict[str, float] = field(default_factory=dict)
    stability_limits: dict[str, float] = field(default_factory=dict)

    @property
    def hardware(self) -> Hardware:
        return self.settings.hardware

    def discrete(self, rate_hz: float) -> DiscreteModalPlant:
        return zero_order_hold(self.plant, 1.0 / rate_hz)

    def analysis_plant(self) -> DiscreteModalPlant:
        """The linear SISO loop plant (actuator → sensor), ZOH at the hardware rate. The
        hub's rigid rotation, which the patch neither sees nor drives, is kept: the loop
        analysis reports it apart and leaves it out of the stability verdict."""
        p = self.plant
        siso = ModalPlant(
            p.natural_frequencies_rad_s, p.damping_ratios, p.modal_input[:, :1],
            p.modal_output[:1], p.modal_output_rate[:1], ("actuator",), ("sensor",),
        )  # fmt: skip
        return zero_order_hold(siso, self.hardware.dt)

    def controller(self, law: str, gain: float) -> DiscreteController:
        """The real-time controller of ``law`` at ``gain`` (waveabsorb convention)."""
        return DiscreteController.from_zpk(_controller_zpk(self, law) * gain)


def build_rig(beam: Beam, settings: ExperimentSettings | None = None) -> Rig:
    """Hub beam, all its modes, inputs (actuator, hub torque), outputs (sensor, tip, ψ)."""
    from waveabsorb.loop import gain_sweep

    settings = ExperimentSettings() if settings is None else settings
    if beam.patch is None:
        raise ValueError("the experiment needs a beam with a patch (sensor/actuator pair)")
    hub_beam = hub_variant(beam, settings)
    modal = modal_analysis(assemble(hub_beam))
    plant = modal_plant(
        modal, inputs=("actuator", "hub_torque"), outputs=("sensor", "tip", "theta:0")
    )
    elastic = elastic_part(plant)
    hardware = settings.hardware
    sg = hardware.sensor_gain_rad_per_v or beam.patch.sensor_gain_rad_per_v
    ag = hardware.actuator_gain_nm_per_v or beam.patch.actuator_gain_nm_per_v
    design_beam = beam if beam.root != "hub" else hub_beam
    rig = Rig(
        design_beam, hub_beam, modal, plant, settings, sg, ag,
        elastic.natural_frequencies_rad_s / (2 * math.pi),
    )  # fmt: skip
    analysis_plant = rig.analysis_plant()
    for law in LAWS:
        sweep = gain_sweep(analysis_plant, _controller_zpk(rig, law), np.linspace(0.0, 40.0, 81))
        rig.stability_limits[law] = sweep.max_stable_gain
        rig.gains[law] = GAIN_MARGIN * sweep.max_stable_gain
    return rig


def _controller_zpk(rig: Rig, law: str):
    dt = rig.hardware.dt
    design = make_law(
        rig.beam, law, 1.0, cutoff_rad_s=DEFAULT_CUTOFF_RAD_S,
        reference_rad_s=2 * math.pi * float(rig.elastic_frequencies_hz[0]),
    )  # fmt: skip
    zpk = discretize_law(design, dt)
    if rig.hardware.sensor_filter_rad_s is not None:
        zpk = tustin(low_pass(rig.hardware.sensor_filter_rad_s), dt) * zpk
    return zpk


def loop_analysis(rig: Rig, law: str, gain: float):
    """Closed-loop poles of the linear sampled hub loop (the rigid rotation reported apart)."""
    from waveabsorb.loop import analyse

    return analyse(rig.analysis_plant(), _controller_zpk(rig, law) * gain)


def tip_deflection_state(rig: Rig, deflection_m: float) -> np.ndarray:
    """Plant state at rest in the static shape of a tip load, scaled to ``deflection_m``.

    The shape is the elastic modes' static sum Σ φᵢ φᵢᵀ f / ωᵢ² (relative to the hub;
    the rigid rotation is not excited), over the plant's modes.
    """
    fe = rig.modal.fe
    force = fe.load_vector({(rig.hub_beam.n_elements, "w"): 1.0})
    omega = rig.plant.natural_frequencies_rad_s
    elastic = omega > 1e-6 * omega.max()
    eta = np.zeros(omega.size)
    eta[elastic] = (rig.modal.mode_shapes[:, elastic].T @ force) / omega[elastic] ** 2
    tip = rig.plant.modal_output[1] @ eta
    eta *= deflection_m / tip
    state = np.zeros(2 * omega.size)
    state[0::2] = np.where(elastic, omega, 1.0) * eta
    return state


def modal_state(rig: Rig, amplitudes: dict[int, float]) -> np.ndarray:
    """Plant state at rest with elastic mode k (1 = first elastic) at tip amplitude (m)."""
    omega = rig.plant.natural_frequencies_rad_s
    elastic = np.flatnonzero(omega > 1e-6 * omega.max())
    state = np.zeros(2 * omega.size)
    for mode, tip_m in amplitudes.items():
        i = elastic[mode - 1]
        eta = tip_m / rig.plant.modal_output[1, i]
        state[2 * i] = omega[i] * eta
    return state


def steady_state(plant: DiscreteModalPlant, input_index: int, amplitude: complex, omega: float):
    """Exact periodic state of x⁺ = Φx + Γu for u_k = Re(amplitude e^{jωkT}), at k = 0."""
    z = np.exp(1j * omega * plant.dt)
    x = np.empty(2 * plant.n_modes)
    for i in range(plant.n_modes):
        block = z * np.eye(2) - plant.blocks[i]
        sol = np.linalg.solve(block, plant.input_blocks[i, :, input_index] * amplitude)
        x[2 * i : 2 * i + 2] = sol.real
    return x


def sinusoid_amplitude(time_s: np.ndarray, signal: np.ndarray, frequency_hz: float) -> float:
    """Least-squares amplitude of a sinusoid of known frequency (plus offset)."""
    w = 2 * math.pi * frequency_hz
    basis = np.column_stack([np.cos(w * time_s), np.sin(w * time_s), np.ones_like(time_s)])
    coef, *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return float(math.hypot(coef[0], coef[1]))


# The runs ----------------------------------------------------------------------------------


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
    from waveabsorb.identify import identify_decay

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
    from waveabsorb.identify import isolate

    t, x = isolate(time_s, signal, highpass_hz=MODE2_HIGHPASS_HZ)
    early = np.sqrt(np.mean(x[t < t[0] + 2.0] ** 2))
    late = np.sqrt(np.mean(x[3 * (t.size // 4) :] ** 2))
    return bool(late > early)


def initial_condition(rig: Rig, rng: np.random.Generator) -> tuple[list[dict], dict]:
    """Table 4: release from a tip deflection with no control, √s+filter and
    derivative+filter (both at the √s gain: the thesis' claim is about the same effort)."""
    from waveabsorb.identify import identify_decay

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
