"""The emulated Flexible Spacecraft Simulator: the beam on its hub, plants, controllers, gains.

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
from waveabsorb.controllers.laws import COMPARED_LAWS as LAWS
from waveabsorb.controllers.laws import DEFAULT_CUTOFF_RAD_S, discretize_law, low_pass, make_law
from waveabsorb.controllers.realtime import DiscreteController
from waveabsorb.experiment.hardware import ExperimentSettings, Hardware
from waveabsorb.plant.modal import ModalPlant, modal_plant
from waveabsorb.plant.sampled import DiscreteModalPlant, discretize_plant

MAX_RIG_MODES = 64
"""Modes of the emulated plant: every mode the FSS model has (17 with the hub), and a bound
for fine meshes (the emulator steps each mode every sample)."""
GAIN_MARGIN = 0.5
"""Gains are this fraction of the stability limit (a 6 dB gain margin)."""


TIP_DEFLECTION_M = 0.0015
"""Initial tip deflection (m) of the free-decay and initial-condition runs: chosen so that
the sensor starts near 6 V, inside the ±10 V A/D range (the thesis does not give it)."""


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
    compiled: bool = False
    designed: object = None
    """The continuous ``Zpk`` of the law ``designed`` (filter included), or ``None``."""

    @property
    def laws(self) -> tuple[str, ...]:
        """The laws run: the thesis' two, and ``designed`` when a controller file is given."""
        return (*LAWS, "designed") if self.designed is not None else LAWS

    @property
    def hardware(self) -> Hardware:
        return self.settings.hardware

    def discrete(self, rate_hz: float) -> DiscreteModalPlant:
        """The hub plant (every input and output) sampled at ``rate_hz`` with the hardware's
        computation delay on the actuator (the hub torque, a disturbance, undelayed)."""
        return discretize_plant(self.plant, 1.0 / rate_hz,
                                delay_s=self.hardware.computation_delay_s)  # fmt: skip

    def analysis_plant(self) -> DiscreteModalPlant:
        """The linear SISO loop plant (actuator → sensor), ZOH at the hardware rate with its
        computation delay. The hub's rigid rotation, which the patch neither sees nor
        drives, is kept: the loop analysis reports it apart and leaves it out of the
        stability verdict."""
        p = self.plant
        siso = ModalPlant(
            p.natural_frequencies_rad_s, p.damping_ratios, p.modal_input[:, :1],
            p.modal_output[:1], p.modal_output_rate[:1], ("actuator",), ("sensor",),
        )  # fmt: skip
        return discretize_plant(siso, self.hardware.dt, delay_s=self.hardware.computation_delay_s)

    def controller(self, law: str, gain: float):
        """The real-time controller of ``law`` at ``gain`` (waveabsorb convention): the
        Python one, or with ``compiled`` the exported C, compiled and loaded."""
        zpk = _controller_zpk(self, law) * gain
        if self.compiled:
            from waveabsorb.export.compiled import compiled_loop_controller

            return compiled_loop_controller(zpk, law.replace("-", "_"))
        return DiscreteController.from_zpk(zpk)


def build_rig(
    beam: Beam,
    settings: ExperimentSettings | None = None,
    *,
    compiled: bool = False,
    sweep: bool = True,
    designed=None,
) -> Rig:
    """Hub beam, all its modes, inputs (actuator, hub torque), outputs (sensor, tip, ψ).

    ``sweep = False`` skips the laws' gain sweeps (no gains: for a caller that only needs
    the plants). ``designed`` (a :class:`~waveabsorb.controllers.designed.DesignedController`)
    adds the law ``designed``, at its own gain factor 1 (its stability limit is swept too).
    """
    from waveabsorb.loop.sweep import TRADE_OFF_GAINS, gain_sweep

    settings = ExperimentSettings() if settings is None else settings
    if beam.patch is None:
        raise ValueError("the experiment needs a beam with a patch (sensor/actuator pair)")
    hub_beam = hub_variant(beam, settings)
    fe = assemble(hub_beam)
    modal = modal_analysis(fe, min(fe.n_dof, MAX_RIG_MODES))
    plant = modal_plant(modal, inputs=("actuator", "hub_torque"), outputs=("sensor", "tip", "hub"))
    elastic = elastic_part(plant)
    hardware = settings.hardware
    sg = hardware.sensor_gain_rad_per_v or beam.patch.sensor_gain_rad_per_v
    ag = hardware.actuator_gain_nm_per_v or beam.patch.actuator_gain_nm_per_v
    design_beam = beam if beam.root != "hub" else hub_beam
    rig = Rig(
        design_beam, hub_beam, modal, plant, settings, sg, ag,
        elastic.natural_frequencies_rad_s / (2 * math.pi), compiled=compiled,
        designed=None if designed is None else designed.zpk,
    )  # fmt: skip
    if not sweep:
        return rig
    analysis_plant = rig.analysis_plant()
    for law in rig.laws:
        swept = gain_sweep(
            analysis_plant,
            _controller_zpk(rig, law),
            np.linspace(*TRADE_OFF_GAINS[:2], TRADE_OFF_GAINS[2]),
        )
        rig.stability_limits[law] = swept.max_stable_gain
        rig.gains[law] = GAIN_MARGIN * swept.max_stable_gain
    if designed is not None:
        rig.gains["designed"] = 1.0  # as designed: its gain is in its roots' gain
    return rig


def _controller_zpk(rig: Rig, law: str):
    dt = rig.hardware.dt
    if law == "designed":
        zpk = discretize_law(
            make_law(rig.beam, "designed", zeros_rad_s=rig.designed.zeros,
                     poles_rad_s=rig.designed.poles, rational_gain=rig.designed.gain), dt,
        )  # fmt: skip
        if rig.hardware.sensor_filter_rad_s is not None:
            zpk = tustin(low_pass(rig.hardware.sensor_filter_rad_s), dt) * zpk
        return zpk
    design = make_law(
        rig.beam, law, cutoff_rad_s=DEFAULT_CUTOFF_RAD_S,
        reference_rad_s=2 * math.pi * float(rig.elastic_frequencies_hz[0]),
    )  # fmt: skip
    zpk = discretize_law(design, dt)
    if rig.hardware.sensor_filter_rad_s is not None:
        zpk = tustin(low_pass(rig.hardware.sensor_filter_rad_s), dt) * zpk
    return zpk


def loop_analysis(rig: Rig, law: str, gain: float):
    """Closed-loop poles of the linear sampled hub loop (the rigid rotation reported apart)."""
    from waveabsorb.loop.poles import analyse

    return analyse(rig.analysis_plant(), _controller_zpk(rig, law) * gain)


def tip_deflection_state(rig: Rig, deflection_m: float) -> np.ndarray:
    """Plant state at rest in the static shape of a tip load, scaled to ``deflection_m``.

    The shape is the elastic modes' static sum Σ φᵢ φᵢᵀ f / ωᵢ² (relative to the hub;
    the rigid rotation is not excited), over the plant's modes.
    """
    fe = rig.modal.fe
    force = fe.load_vector({(rig.hub_beam.n_elements, "w"): 1.0})
    omega = rig.plant.natural_frequencies_rad_s
    elastic = ~rigid_modes(omega)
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
    elastic = np.flatnonzero(~rigid_modes(omega))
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
