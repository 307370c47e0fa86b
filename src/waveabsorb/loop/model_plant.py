"""The loop's plant from either kind of model: a beam (FE → modal analysis → the patch's
plant) or a modal model (its modes at its first input and outputs)."""

from __future__ import annotations

from typing import TYPE_CHECKING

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
) -> tuple[ModalPlant, ModalModel | ModalDescription, Beam | WaveMedium | None]:
    """The continuous plant of a loop, the modal model it was truncated from, and what gives
    κ (the beam, the modal model's wave medium, or ``None``).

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
        return plant, model, model.wave_medium
    if modal is None:
        from waveabsorb.beam.fe import assemble

        fe = assemble(model)
        modal = modal_analysis(fe, modes_to_compute(fe, settings.modes))
    modes = default_mode_count(modal.n_modes) if settings.modes is None else settings.modes
    check_count(modes, "modes", 1, modal.n_modes)
    return modal_plant(modal, modes, outputs=settings.outputs), modal, model
