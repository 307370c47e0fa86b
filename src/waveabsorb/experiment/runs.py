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
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._display import Rows, Summary, num
from waveabsorb.beam.description import Beam
from waveabsorb.experiment.hardware import ExperimentSettings
from waveabsorb.experiment.published import PUBLISHED, FreeDecayRow, Published
from waveabsorb.experiment.rig import (
    TIP_DEFLECTION_M,
    Rig,
    build_rig,
    loop_analysis,
    modal_state,
    steady_state,
    tip_deflection_state,
)

if TYPE_CHECKING:
    from waveabsorb.experiment.emulator import EmulatorResult

MODE2_HIGHPASS_HZ = 14.0
"""High-pass cutoff (Hz) of the FIR that isolates mode 2 (thesis §IV.B.2)."""
MODE2_RATE_HZ = 500.0
"""Sampling rate (Hz) of the mode-2 free decay (thesis §IV.B.2)."""
FREE_DECAY_S = 60.0
MODE2_DECAY_S = 10.0
CONTROLLED_S = 60.0
FORCED_OPEN_S = 20.0
FORCED_CLOSED_S = 100.0
AMPLITUDE_WINDOW_S = 20.0
"""Record lengths (s): free decays, controlled decays, forced open/closed, fit windows."""


@dataclass(frozen=True)
class ControlledDecayRow:
    """One law's initial-condition response (thesis Table 4)."""

    law: str
    frequency_hz: float
    damping_ratio: float
    mode2_growing: bool


@dataclass(frozen=True)
class LinearCheck:
    """The linear sampled loop of a law at the run's gain, beside the emulated run."""

    law: str
    stable: bool
    mode1_damping_ratio: float
    mode2_damping_ratio: float
    saturation_events: int
    max_voltage_step_v: float


@dataclass(frozen=True)
class ForcedRow:
    """One law's forced response (thesis Table 5)."""

    law: str
    reduction_db: float
    saturation_events: int
    max_voltage_step_v: float


@dataclass(frozen=True)
class ForcedAmplitude:
    """Sensor amplitudes (V) before control and at the end of the forced run."""

    law: str
    gain: float
    initial_amplitude_v: float
    final_amplitude_v: float
    amplitude_ratio: float


@dataclass(frozen=True)
class FreeDecay:
    """Table 3: the rows, the log-decrement estimates, the model's ζ and the records."""

    rows: tuple[FreeDecayRow, ...]
    log_decrement: tuple[float, float]
    model_damping_ratio: tuple[float, float]
    records: dict[str, EmulatorResult]


@dataclass(frozen=True)
class InitialCondition:
    """Table 4: both laws at the √s gain, the derivative also at its own gain."""

    rows: tuple[ControlledDecayRow, ...]
    gain: float
    own_gain: float
    own_gain_row: ControlledDecayRow
    linear: tuple[LinearCheck, ...]
    records: dict[str, EmulatorResult]


@dataclass(frozen=True)
class Forced:
    """Table 5 at one wheel frequency."""

    frequency_hz: float
    rows: tuple[ForcedRow, ...]
    amplitudes: tuple[ForcedAmplitude, ...]
    torque_amplitude_nm: float
    switch_on_s: float
    records: dict[str, EmulatorResult]


@dataclass(frozen=True, repr=False)
class ExperimentResult(Summary):
    """Every run of :func:`run_experiment`, the rig and the published values."""

    rig: Rig
    free_decay: FreeDecay
    initial_condition: InitialCondition
    forced: Forced
    forced_1hz: Forced
    published: Published

    def _summary(self) -> tuple[str, Rows]:
        thesis = self.published
        rows = [
            (
                "Table 3, free ζ",
                ", ".join(
                    f"mode {row.mode} {num(row.damping_ratio)} (thesis {num(ref.damping_ratio)})"
                    for row, ref in zip(self.free_decay.rows, thesis.free_decay, strict=False)
                ),
            )
        ]
        decay_ref = {row.law: row.damping_ratio for row in thesis.initial_condition}
        for row in self.initial_condition.rows:
            ref = f" (thesis {num(decay_ref[row.law])})" if row.law in decay_ref else ""
            grows = ", mode 2 grows" if row.mode2_growing else ""
            rows.append((f"Table 4, {row.law}", f"ζ {num(row.damping_ratio)}{ref}{grows}"))
        forced_ref = {row.law: row.reduction_db for row in thesis.forced}
        for row in self.forced.rows:
            ref = f" (thesis {num(forced_ref[row.law])})" if row.law in forced_ref else ""
            rows.append((f"Table 5, {row.law}", f"{num(row.reduction_db)} dB{ref}"))
        head = (
            f"ExperimentResult: the thesis' experiment on the emulated rig (gain "
            f"{num(self.initial_condition.gain)}, wheel at {num(self.forced.frequency_hz)} Hz)"
        )
        return head, rows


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


def _identified(time_s, signal, **options) -> tuple[float, float, float]:
    """Frequency (Hz), ζ by envelope fit and by log decrement of a record; NaN where the
    record shows no measurable decay (e.g. an undamped model)."""
    from waveabsorb.experiment.identify import identify_decay

    try:
        estimate = identify_decay(time_s, signal, **options)
    except ValueError:
        return math.nan, math.nan, math.nan
    return (
        estimate.frequency_hz,
        estimate.damping_ratio_envelope,
        estimate.damping_ratio_log_decrement,
    )


def free_decay(rig: Rig, rng: np.random.Generator) -> FreeDecay:
    """Table 3: open-loop decays of modes 1 and 2, identified from the A/D record (NaN where
    a record shows no measurable decay)."""
    rate = rig.hardware.sample_rate_hz
    steps = round(FREE_DECAY_S * rate)
    first = _emulate(rig, rate, steps, initial_state=tip_deflection_state(rig, TIP_DEFLECTION_M),
                     rng=rng)  # fmt: skip
    f1 = float(rig.elastic_frequencies_hz[0])
    one = _identified(first.time_s, first.sensor_v, mode_hz=f1)
    # Mode 2 data at 500 Hz (thesis §IV.B.2): a pluck exciting both modes, then the FIR.
    steps2 = round(MODE2_DECAY_S * MODE2_RATE_HZ)
    state = modal_state(rig, {1: TIP_DEFLECTION_M, 2: -0.2 * TIP_DEFLECTION_M})
    second = _emulate(rig, MODE2_RATE_HZ, steps2, initial_state=state, rng=rng)
    f2 = float(rig.elastic_frequencies_hz[1])
    two = _identified(second.time_s, second.sensor_v, mode_hz=f2, highpass_hz=MODE2_HIGHPASS_HZ)
    return FreeDecay(
        rows=(FreeDecayRow(1, one[0], one[1]), FreeDecayRow(2, two[0], two[1])),
        log_decrement=(one[2], two[2]),
        model_damping_ratio=(float(rig.plant.damping_ratios[1]),
                             float(rig.plant.damping_ratios[2])),
        records={"mode1": first, "mode2": second},
    )  # fmt: skip


def _mode2_growing(time_s: np.ndarray, signal: np.ndarray) -> bool:
    """Mode 2 grows if the 14 Hz high-passed RMS over the last quarter of the record exceeds
    that over its first 2 s (the released initial condition's own mode-2 content)."""
    from waveabsorb.experiment.filters import isolate

    t, x = isolate(time_s, signal, highpass_hz=MODE2_HIGHPASS_HZ)
    early = np.sqrt(np.mean(x[t < t[0] + 2.0] ** 2))
    late = np.sqrt(np.mean(x[3 * (t.size // 4) :] ** 2))
    return bool(late > early)


def _decay_row(law: str, result, f1: float) -> ControlledDecayRow:
    """Frequency and ζ identified from a controlled decay (NaN where no decay is found)."""
    frequency, zeta, _ = _identified(result.time_s, result.sensor_v, mode_hz=f1)
    return ControlledDecayRow(law, frequency, zeta, _mode2_growing(result.time_s, result.sensor_v))


def initial_condition(rig: Rig, rng: np.random.Generator) -> InitialCondition:
    """Table 4: release from a tip deflection with no control, √s+filter and
    derivative+filter (both at the √s gain: the thesis' claim is about the same effort), and
    a designed controller (law ``designed``) at its own gain 1, when the rig has one."""
    rate = rig.hardware.sample_rate_hz
    steps = round(CONTROLLED_S * rate)
    x0 = tip_deflection_state(rig, TIP_DEFLECTION_M)
    f1 = float(rig.elastic_frequencies_hz[0])
    gain = rig.gains["sqrt-filter"]
    rows, records, linear = [], {}, []
    for law in ("none", *rig.laws):
        at = rig.gains["designed"] if law == "designed" else gain
        controller = None if law == "none" else rig.controller(law, at)
        result = _emulate(rig, rate, steps, controller, initial_state=x0, rng=rng)
        records[law] = result
        rows.append(_decay_row(law, result, f1))
        if law != "none":
            analysis = loop_analysis(rig, law, at)
            first = analysis.first_elastic_mode - 1  # after the hub's rigid rotation
            linear.append(
                LinearCheck(
                    law,
                    analysis.stable,
                    analysis.modes[first].damping_ratio,
                    analysis.modes[first + 1].damping_ratio,
                    result.saturation_events,
                    result.max_voltage_step_v,
                )
            )
    # Derivative at its own (6 dB margin) gain, for the mode-1 damping it can give stably.
    own = rig.gains["derivative-filter"]
    result = _emulate(rig, rate, steps, rig.controller("derivative-filter", own),
                      initial_state=x0, rng=rng)  # fmt: skip
    records["derivative-filter (own gain)"] = result
    return InitialCondition(
        rows=tuple(rows),
        gain=gain,
        own_gain=own,
        own_gain_row=_decay_row("derivative-filter", result, f1),
        linear=tuple(linear),
        records=records,
    )


def _reduction_db(before: float, after: float) -> float:
    """20 log10(before/after) in dB: inf if the response vanished (below the A/D's LSB),
    NaN if there was nothing to reduce."""
    if before == 0.0:
        return math.nan
    return math.inf if after == 0.0 else 20 * math.log10(before / after)


def forced(rig: Rig, frequency_hz: float, rng: np.random.Generator) -> Forced:
    """Table 5: the wheel modulated at ``frequency_hz``; open loop in steady state, control
    on after ``FORCED_OPEN_S``; amplitudes by least-squares sinusoid over 20 s windows of
    the A/D record (before the switch, and at the end)."""
    from waveabsorb.experiment.identify import sinusoid_amplitude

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
    for law in rig.laws:
        gain = rig.gains[law]
        result = _emulate(
            rig, rate, steps, rig.controller(law, gain), disturbance=disturbance,
            initial_state=x0, control_from_step=on, rng=rng,
        )  # fmt: skip
        t, v = result.time_s, result.sensor_v
        before = sinusoid_amplitude(t[on - window : on], v[on - window : on], frequency_hz)
        after = sinusoid_amplitude(t[-window:], v[-window:], frequency_hz)
        records[law] = result
        rows.append(
            ForcedRow(
                law, _reduction_db(before, after), result.saturation_events,
                result.max_voltage_step_v,
            )
        )  # fmt: skip
        ratio = before / after if after > 0 else math.inf
        amplitudes.append(ForcedAmplitude(law, gain, before, after, ratio))
    return Forced(
        frequency_hz=frequency_hz,
        rows=tuple(rows),
        amplitudes=tuple(amplitudes),
        torque_amplitude_nm=torque,
        switch_on_s=on / rate,
        records=records,
    )


def run_experiment(
    beam: Beam,
    settings: ExperimentSettings | None = None,
    *,
    seed: int = 0,
    compiled_controller: bool = False,
    designed=None,
) -> ExperimentResult:
    """Every run of the thesis' experiment on the emulated rig.

    Parameters
    ----------
    beam
        The beam (clamped, or already on a hub), with a patch.
    settings
        The lab's hardware, wheel and hub (default: the thesis').
    seed
        Seed of the sensor noise.
    compiled_controller
        Run the exported controllers as C, compiled with the system compiler and loaded,
        instead of the Python ones (the same records to rounding).
    designed
        A :class:`~waveabsorb.controllers.designed.DesignedController` to run beside the
        thesis' laws, as the law ``designed`` at its own gain (``None``: the thesis' two).

    Returns
    -------
    ExperimentResult

    Examples
    --------
    >>> import waveabsorb as wa
    >>> result = wa.run_experiment(wa.fss())
    >>> [row.law for row in result.initial_condition.rows]
    ['none', 'sqrt-filter', 'derivative-filter']
    >>> result.initial_condition.rows[2].mode2_growing  # derivative control, thesis Table 4
    True
    """
    if compiled_controller:
        from waveabsorb.export.compiled import find_compiler

        find_compiler()  # before any work: refuse at once without a compiler
    rig = build_rig(beam, settings, compiled=compiled_controller, designed=designed)
    rng = np.random.default_rng(seed)
    decay = free_decay(rig, rng)
    released = initial_condition(rig, rng)
    at_mode1 = forced(rig, float(rig.elastic_frequencies_hz[0]), rng)
    at_1hz = forced(rig, 1.0, rng)
    return ExperimentResult(rig, decay, released, at_mode1, at_1hz, PUBLISHED)
