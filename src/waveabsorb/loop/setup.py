"""The BEAM.M pipeline as one function: beam → truncated plant → controller → sampled loop.

:class:`LoopSettings` holds every choice BEAM.M offers (and the ones it should have);
:func:`build_loop` turns a beam and settings into the plant and controller that the
analysis (:mod:`waveabsorb.loop`) and simulation (:mod:`waveabsorb.simulate`) take.

Conventions:

* ``"waveabsorb"`` (default): gain 1 = κ√s; the √s approximation is scaled to √ω at its
  band centre; controller by matched pole–zero; plant by zero-order hold (exact for a
  sampled loop) unless asked otherwise.
* ``"thesis"``: BEAM.M literally — Tustin plant, eq. 2.67 unscaled × kh × gain by matched
  pole–zero, derivative (z − 1)/(Tz) × Tustin filter; gains are BEAM.M gain factors.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from waveabsorb._checks import check_count, check_positive
from waveabsorb.beam.description import Beam
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import ModalModel, default_mode_count, modal_analysis
from waveabsorb.controllers.laws import (
    DEFAULT_BAND_RAD_S,
    DEFAULT_CUTOFF_RAD_S,
    DEFAULT_ORDER,
    ControlLaw,
    beam_m_law,
    check_cutoff_below_nyquist,
    discretize_law,
    make_law,
)
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.plant.modal import ModalPlant, modal_plant
from waveabsorb.plant.sampled import DiscreteModalPlant, discretize_plant

Convention = Literal["waveabsorb", "thesis"]


@dataclass(frozen=True)
class LoopSettings:
    """Every setting of a closed-loop study.

    Attributes
    ----------
    law, gain, cutoff_rad_s, approximation, order, band_rad_s
        The control law (see :func:`waveabsorb.controllers.laws.make_law`).
    modes
        Retained modes N (``None``: all the model has, at most 16).
    dt
        Sampling period T (s); ``None`` for a continuous-time loop.
    plant_discretization
        ``"zoh"`` or ``"tustin"`` (the thesis convention forces Tustin).
    convention
        ``"waveabsorb"`` or ``"thesis"`` (module docstring).
    zeros_rad_s, poles_rad_s, rational_gain
        The user's rational controller for ``law="rational"``.
    outputs
        Plant outputs; the first must be the sensor the controller reads.
    """

    law: str = "sqrt-filter"
    gain: float = 1.0
    cutoff_rad_s: float = DEFAULT_CUTOFF_RAD_S
    modes: int | None = None
    dt: float | None = 0.01
    approximation: str = "oustaloup"
    order: int = DEFAULT_ORDER
    band_rad_s: tuple[float, float] = DEFAULT_BAND_RAD_S
    plant_discretization: str = "zoh"
    convention: str = "waveabsorb"
    zeros_rad_s: tuple[complex, ...] = ()
    poles_rad_s: tuple[complex, ...] = ()
    rational_gain: float = 1.0
    outputs: tuple[str, ...] = ("sensor",)

    def with_(self, **changes) -> LoopSettings:
        return replace(self, **changes)


@dataclass(frozen=True)
class LoopSetup:
    """What :func:`build_loop` produces.

    Attributes
    ----------
    plant
        Continuous or discrete modal plant (first output: sensor θ, rad).
    controller
        The controller C (N·m/rad) in the same domain, gain included.
    law
        The continuous law (waveabsorb convention), or ``None`` in the thesis convention.
    modal
        The modal model the plant was truncated from.
    settings
        The settings used.
    """

    plant: ModalPlant | DiscreteModalPlant
    controller: Zpk
    law: ControlLaw | None
    modal: ModalModel
    settings: LoopSettings

    @property
    def continuous_plant(self) -> ModalPlant:
        if isinstance(self.plant, DiscreteModalPlant):
            return self.plant.continuous
        return self.plant


def build_loop(beam: Beam, settings: LoopSettings, modal: ModalModel | None = None) -> LoopSetup:
    """Build plant and controller for ``settings`` (computing the modal model if not given)."""
    if settings.convention not in ("waveabsorb", "thesis"):
        raise ValueError(
            f"convention must be 'waveabsorb' or 'thesis' (got {settings.convention!r})"
        )
    if settings.dt is not None:
        check_positive(settings.dt, "dt (sampling period)", "s")
    if modal is None:
        modal = modal_analysis(assemble(beam))
    modes = default_mode_count(modal.n_modes) if settings.modes is None else settings.modes
    check_count(modes, "modes", 1, modal.n_modes)
    plant = modal_plant(modal, modes, outputs=settings.outputs)
    if settings.convention == "thesis":
        if settings.dt is None:
            raise ValueError("the thesis convention is discrete: give a sampling period")
        _reject_options_the_thesis_ignores(settings)
        controller = beam_m_law(
            settings.law, settings.gain, settings.dt, cutoff_rad_s=settings.cutoff_rad_s
        )
        return LoopSetup(
            discretize_plant(plant, settings.dt, "tustin"), controller, None, modal, settings
        )
    law = make_law(
        beam,
        settings.law,
        settings.gain,
        cutoff_rad_s=settings.cutoff_rad_s,
        approximation=settings.approximation,
        order=settings.order,
        band_rad_s=settings.band_rad_s,
        zeros_rad_s=settings.zeros_rad_s,
        poles_rad_s=settings.poles_rad_s,
        rational_gain=settings.rational_gain,
        reference_rad_s=modal.first_elastic_frequency_rad_s,
    )
    if settings.dt is None:
        return LoopSetup(plant, law.rational, law, modal, settings)
    check_cutoff_below_nyquist(law.cutoff_rad_s, settings.dt)
    _check_resolvable(law.rational, settings.dt)
    return LoopSetup(
        discretize_plant(plant, settings.dt, settings.plant_discretization),
        discretize_law(law, settings.dt),
        law,
        modal,
        settings,
    )


def _reject_options_the_thesis_ignores(settings: LoopSettings) -> None:
    defaults = LoopSettings()
    ignored = [
        name
        for name in ("approximation", "order", "band_rad_s", "plant_discretization")
        if getattr(settings, name) != getattr(defaults, name)
    ]
    if settings.law == "rational" or settings.zeros_rad_s or settings.poles_rad_s:
        ignored.append("rational law")
    if ignored:
        raise ValueError(
            "the thesis convention is BEAM.M literally (eq. 2.67, Tustin plant); "
            f"{', '.join(ignored)} do not apply to it"
        )


RESOLVABLE_POLE_DT = 1e-9
"""Smallest |p|·T of a controller pole: closer to z = 1 than this, rounding decides stability."""


def _check_resolvable(law: Zpk, dt: float) -> None:
    radii = np.abs(law.poles[law.poles != 0]) * dt
    if radii.size and radii.min() < RESOLVABLE_POLE_DT:
        slowest = float(np.abs(law.poles[law.poles != 0]).min())
        raise ValueError(
            f"dt = {dt:g} s is too short for the controller's slowest pole ({slowest:g} rad/s): "
            f"it maps within {RESOLVABLE_POLE_DT:g} of z = 1, where double precision cannot "
            "tell stable from unstable; use a longer sampling period or a narrower band"
        )


def modes_above_nyquist(modal: ModalModel, modes: int, dt: float) -> int:
    """How many of the first ``modes`` natural frequencies lie above π/T."""
    return int((modal.natural_frequencies_rad_s[:modes] > 3.141592653589793 / dt).sum())
