"""One update of the interactive design explorer: a loop's poles, Bode, forced response and
gain trade-off, checked against the user's requirements.

The web app (:mod:`waveabsorb.explore`) only parses the page's settings and serializes what
:func:`explore_update` returns; every number it shows is computed here, with the same
functions as ``waveabsorb loop`` and ``waveabsorb simulate``, so the page and the command
line agree digit for digit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.loop.frequency import Margins, closed_loop_response, margins, plant_response
from waveabsorb.loop.poles import LoopAnalysis, analyse
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.loop.sweep import TRADE_OFF_GAINS, SweepResult, gain_sweep
from waveabsorb.simulate.responses import BEAM_M_DISTURBANCE_HZ, ForcedResponse, forced_response

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.beam.modal import ModalModel

BODE_POINTS = 400
"""Frequencies of the explorer's Bode plot (log-spaced, 3.5 decades below Nyquist)."""
MAX_REQUIRED_DAMPING = 1.0
MAX_REQUIRED_MARGIN_DB = 60.0
"""Requirements above these are not requirements of a passive-looking loop: ζ ≤ 1 by
definition; a 60-dB gain margin is a factor of 1000."""


@dataclass(frozen=True)
class Requirements:
    """Design requirements drawn on the explorer's plots (MATLAB's shaded regions).

    Attributes
    ----------
    min_mode1_damping
        Smallest acceptable closed-loop damping ratio of the first elastic mode, in [0, 1].
    min_gain_margin_db
        Smallest acceptable gain margin (dB), in [0, 60].
    """

    min_mode1_damping: float = 0.0
    min_gain_margin_db: float = 0.0

    def __post_init__(self) -> None:
        for name, top in (
            ("min_mode1_damping", MAX_REQUIRED_DAMPING),
            ("min_gain_margin_db", MAX_REQUIRED_MARGIN_DB),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{name} must be a number (got {value!r})")
            if not (np.isfinite(value) and 0.0 <= value <= top):
                raise ValueError(f"{name} must be in [0, {top:g}] (got {value!r})")
            object.__setattr__(self, name, float(value))


@dataclass(frozen=True)
class ExploreUpdate:
    """Everything the explorer draws for one set of settings.

    Attributes
    ----------
    settings, requirements, disturbance_hz
        What was asked.
    analysis, margins
        Closed-loop poles per mode and verdict; gain and phase margins (as ``loop``).
    omega_rad_s
        Bode frequencies (rad/s), ``(BODE_POINTS,)``, up to Nyquist.
    open_loop, closed_loop
        θ/M without and with control (rad/(N·m)), complex ``(BODE_POINTS,)``; the closed
        loop of an unstable design is no steady-state response (``analysis.stable``).
    open_poles
        The open-loop poles per mode in the z-plane, ``(n_modes,)`` complex.
    folded_modes
        Modes whose natural frequency lies above Nyquist π/T (their sampled poles fold).
    forced
        The forced response to BEAM.M's disturbance at ``disturbance_hz`` (as ``simulate``).
    sweep
        Mode-1 damping against the gain factor (the trade-off curve).
    mode1_damping
        Closed-loop ζ of the first elastic mode.
    damping_met, margin_met
        The requirements' verdicts (an unstable loop meets neither).
    """

    settings: LoopSettings
    requirements: Requirements
    disturbance_hz: float
    analysis: LoopAnalysis
    margins: Margins
    omega_rad_s: np.ndarray
    open_loop: np.ndarray
    closed_loop: np.ndarray
    open_poles: np.ndarray
    folded_modes: tuple[int, ...]
    forced: ForcedResponse
    sweep: SweepResult
    mode1_damping: float
    damping_met: bool
    margin_met: bool


def trade_off(beam: Beam, settings: LoopSettings, modal: ModalModel | None = None) -> SweepResult:
    """The gain trade-off of ``settings``' loop (the main job's grid): it does not depend on
    ``settings.gain``, so a caller may keep it while only the gain moves."""
    setup = build_loop(beam, settings, modal)
    gains = np.linspace(*TRADE_OFF_GAINS[:2], TRADE_OFF_GAINS[2])
    return gain_sweep(setup.plant, setup.unit_controller, gains)


def explore_update(
    beam: Beam,
    settings: LoopSettings,
    *,
    disturbance_hz: float = BEAM_M_DISTURBANCE_HZ,
    requirements: Requirements | None = None,
    modal: ModalModel | None = None,
    sweep: SweepResult | None = None,
) -> ExploreUpdate:
    """Analyse one design of the explorer.

    Parameters
    ----------
    beam
        The beam (with a patch).
    settings
        A sampled loop (``settings.dt`` set): the explorer draws the z-plane.
    disturbance_hz
        Frequency (Hz) of BEAM.M's 0.05 N·m disturbance, below Nyquist.
    requirements
        Minimum mode-1 damping and gain margin (default: none).
    modal
        The beam's modal model, when the caller keeps it.
    sweep
        :func:`trade_off` of these settings, when the caller keeps it (computed otherwise).

    Returns
    -------
    ExploreUpdate

    Examples
    --------
    >>> import waveabsorb as wa
    >>> from waveabsorb.simulate.explore import explore_update
    >>> update = explore_update(wa.fss(), wa.LoopSettings(gain=12.0))
    >>> update.analysis.stable, update.analysis.unstable
    (False, ('mode 2',))
    """
    if settings.dt is None:
        raise ValueError("dt must be set: the explorer studies the sampled loop (z-plane)")
    requirements = Requirements() if requirements is None else requirements
    setup = build_loop(beam, settings, modal)
    analysis = analyse(setup.plant, setup.unit_controller, settings.gain)
    margin = margins(setup.plant, setup.controller)
    nyquist = np.pi / settings.dt
    omega = np.logspace(np.log10(nyquist) - 3.5, np.log10(nyquist), BODE_POINTS)
    open_loop = plant_response(setup.plant, omega)
    closed = closed_loop_response(setup.plant, setup.controller, omega)
    forced = forced_response(setup.plant, setup.controller, disturbance_hz)
    if sweep is None:
        sweep = gain_sweep(
            setup.plant,
            setup.unit_controller,
            np.linspace(*TRADE_OFF_GAINS[:2], TRADE_OFF_GAINS[2]),
        )
    open_poles = np.exp(
        np.array([_open_pole(m.open_loop_frequency_hz, m.open_loop_damping_ratio)
                  for m in analysis.modes]) * settings.dt
    )  # fmt: skip
    folded = tuple(m.mode for m in analysis.modes if 2 * np.pi * m.open_loop_frequency_hz > nyquist)
    mode1 = analysis.modes[analysis.first_elastic_mode - 1].damping_ratio
    stable = analysis.stable
    return ExploreUpdate(
        settings=settings,
        requirements=requirements,
        disturbance_hz=forced.frequency_hz,
        analysis=analysis,
        margins=margin,
        omega_rad_s=omega,
        open_loop=open_loop,
        closed_loop=closed,
        open_poles=open_poles,
        folded_modes=folded,
        forced=forced,
        sweep=sweep,
        mode1_damping=mode1,
        damping_met=bool(stable and mode1 >= requirements.min_mode1_damping),
        margin_met=bool(stable and margin.gain_margin_db >= requirements.min_gain_margin_db),
    )


def _open_pole(frequency_hz: float, damping: float) -> complex:
    omega = 2 * np.pi * frequency_hz
    return complex(-damping * omega, omega * np.sqrt(max(1.0 - damping**2, 0.0)))
