"""The loop's plant from either kind of model: a beam (FE → modal analysis → the patch's
plant) or a modal model (its modes at its first input and outputs)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._checks import check_count
from waveabsorb.beam.modal import default_mode_count, modal_analysis, modes_to_compute
from waveabsorb.modal.description import ModalDescription
from waveabsorb.plant.modal import ModalPlant, modal_plant

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.beam.modal import ModalModel
    from waveabsorb.loop.setup import LoopSettings
    from waveabsorb.modal.description import WaveMedium


def model_plant(
    model: Beam | ModalDescription, settings: LoopSettings, modal: ModalModel | None = None
) -> tuple[ModalPlant, ModalModel | ModalDescription, Beam | WaveMedium | float | None]:
    """The continuous plant of a loop, the modal model it was truncated from, and what gives
    κ (the beam, the modal model's wave medium, its first input's own κ, or ``None``).

    A beam keeps ``settings.modes`` (default: at most 16) of its FE modes (``modal``: its
    modal model, when the caller has it); a modal model keeps ``settings.modes`` (default:
    all) of its modes and refuses the thesis convention (BEAM.M's FSS controller).
    """
    if isinstance(model, ModalDescription):
        if settings.convention == "thesis":
            raise ValueError(
                "convention 'thesis' is BEAM.M's controller for the FSS beam; a modal model "
                "takes the waveabsorb convention"
            )
        from waveabsorb.plant.described import described_plant

        modes = model.n_modes if settings.modes is None else settings.modes
        check_count(modes, "modes", 1, model.n_modes)
        plant = described_plant(model, modes, inputs=("actuator",), outputs=settings.outputs)
        # No residue from the actuator to the sensor: the loop sees no mode, and the forced
        # response's reduction is 0/0; a file of zero gains is a mistake, refused by name.
        sensor = plant.modal_output[0] + plant.modal_output_rate[0]
        if not np.any(plant.modal_input[:, 0] * sensor):
            name = settings.outputs[0]
            name = name if name in model.outputs else model.outputs[0]  # "sensor": the first
            raise ValueError(
                f"modal model {model.name!r}: every residue from input {model.inputs[0]!r} to "
                f"output {name!r} of the {modes} mode(s) kept is 0 (their input_gains or "
                "output_gains there are 0): the loop sees no mode"
            )
        if model.kappa_nm_s05_per_rad is not None:  # the first pair's own κ
            return plant, model, model.kappa_nm_s05_per_rad[0]
        return plant, model, model.wave_medium
    if modal is None:
        from waveabsorb.beam.fe import assemble

        fe = assemble(model)
        modal = modal_analysis(fe, modes_to_compute(fe, settings.modes))
    modes = default_mode_count(modal.n_modes) if settings.modes is None else settings.modes
    check_count(modes, "modes", 1, modal.n_modes)
    return modal_plant(modal, modes, outputs=settings.outputs), modal, model
