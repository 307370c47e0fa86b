"""A modal model's plant: :class:`~waveabsorb.modal.description.ModalDescription` →
:class:`~waveabsorb.plant.modal.ModalPlant`, the same plant type a beam gives, so every
layer above takes it without knowing where its modes came from."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from waveabsorb.modal.description import ModalDescription
from waveabsorb.plant.modal import ModalPlant

ALIASES = {"actuator": "inputs", "sensor": "outputs"}
"""``"actuator"`` and ``"sensor"``, the beam's signal names, mean a modal model's first input
and first output unless the model names a signal so itself."""


def _select(model: ModalDescription, names: Sequence[str] | None, side: str) -> list[int]:
    available = getattr(model, side)
    if names is None:
        return list(range(len(available)))
    if not names:
        raise ValueError(f"{side} must name at least one signal")
    chosen = []
    for name in names:
        if name in available:
            chosen.append(available.index(name))
        elif ALIASES.get(name) == side:
            chosen.append(0)
        else:
            raise ValueError(
                f"{side[:-1]} {name!r} is not one of modal model {model.name!r}'s {side} "
                f"({', '.join(available)})"
            )
    return chosen


def described_plant(
    model: ModalDescription,
    modes: int | None = None,
    *,
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
) -> ModalPlant:
    """The plant of ``model``'s first ``modes`` modes at the chosen signals.

    Parameters
    ----------
    model
        The modal model.
    modes
        Modes kept (default: all).
    inputs, outputs
        Signal names, in the plant's order (default: all the model's; ``"actuator"`` and
        ``"sensor"``: :data:`ALIASES`).

    Returns
    -------
    ModalPlant
        Inputs in the model's input unit, outputs in its output unit (rate outputs read η̇).
    """
    n = model.n_modes if modes is None else modes
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= model.n_modes:
        raise ValueError(f"modes must be an integer in 1..{model.n_modes} (got {modes!r})")
    n = int(n)
    rows = _select(model, inputs, "inputs")
    cols = _select(model, outputs, "outputs")
    b = model.input_gains[:n][:, rows]
    c = model.output_gains[cols][:, :n]
    zero = np.zeros_like(c)
    rate = model.rate_outputs
    return ModalPlant(
        natural_frequencies_rad_s=model.natural_frequencies_rad_s[:n],
        damping_ratios=model.damping_ratios[:n],
        modal_input=b,
        modal_output=zero if rate else c,
        modal_output_rate=c if rate else zero,
        input_names=tuple(inputs) if inputs is not None else model.inputs,
        output_names=tuple(outputs) if outputs is not None else model.outputs,
    )


def beam_description(beam, modal=None, modes: int | None = None) -> ModalDescription:
    """The modal model of a beam's FE model at its patch: input ``"actuator"`` (the patch
    moment pair, N·m), output ``"sensor"`` (the rotation difference across it, rad), the
    beam's damping, and its EI and ρA as the wave medium.

    Parameters
    ----------
    beam
        A :class:`~waveabsorb.beam.description.Beam` with a patch.
    modal
        Its :class:`~waveabsorb.beam.modal.ModalModel` (default: computed, as many modes as
        a loop keeps).
    modes
        Modes written (default: as many as a loop on the beam keeps, at most 16).

    Returns
    -------
    ModalDescription
        Whose plant equals the beam's loop plant (:func:`~waveabsorb.plant.modal.modal_plant`)
        bit for bit: each mode carries the FE's ω (``natural_frequency_rad_s``) beside its
        f = ω/2π, as 2π·f cannot reach every double ω.
    """
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import default_mode_count, modal_analysis, modes_to_compute
    from waveabsorb.modal.description import Mode, WaveMedium
    from waveabsorb.plant.modal import modal_plant

    if modal is None:
        fe = assemble(beam)
        modal = modal_analysis(fe, modes_to_compute(fe, modes))
    n = default_mode_count(modal.n_modes) if modes is None else modes
    plant = modal_plant(modal, n)
    return ModalDescription(
        name=beam.name,
        inputs=("actuator",),
        outputs=("sensor",),
        modes=tuple(
            Mode(float(w) / (2 * np.pi), float(z), (float(b),), (float(c),), float(w))
            for w, z, b, c in zip(
                plant.natural_frequencies_rad_s,
                plant.damping_ratios,
                plant.modal_input[:, 0],
                plant.modal_output[0],
                strict=True,
            )
        ),
        input_unit="N·m",
        output_unit="rad",
        wave_medium=WaveMedium(beam.flexural_rigidity_n_m2, beam.linear_density_kg_m),
        source=f"FE of beam {beam.name} ({beam.n_elements} elements)",
    )
