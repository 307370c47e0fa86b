"""The contents of the HTML report (``waveabsorb report``, and ``run``'s report.html).

One function, :func:`build_report`, computes everything the report shows with the
library's own functions: the main job (both laws, thesis Figs. 4, 9 and 10), the user's
loop (pole map, damping per mode, margins, Bode, forced response, gain trade-off), the beam
against its exact model, the wave design with the absorbed power against frequency, the
√s approximation error and, for the built-in beam, the emulated experiment beside the
thesis' Tables 3–5. :mod:`waveabsorb.report.html` lays it out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.simulate.responses import BEAM_M_DISTURBANCE_HZ

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.controllers.fractional import ApproximationComparison
    from waveabsorb.experiment.runs import ExperimentResult
    from waveabsorb.loop.setup import LoopSettings
    from waveabsorb.loop.study import LoopStudy
    from waveabsorb.loop.truncation import TruncationReport
    from waveabsorb.report.main_job import MainJob
    from waveabsorb.simulate.explore import ExploreUpdate

EXACT_MODES = 8
"""Exact modes compared with the FE mesh (the FSS mesh has 16; above 8 its error is large)."""
POWER_POINTS = 200


@dataclass(frozen=True)
class Report:
    """Everything the HTML report shows (figures as SVG text, by name)."""

    beam_name: str
    builtin: bool
    job: MainJob
    loop: ExploreUpdate
    study: LoopStudy
    truncation: TruncationReport | None
    """``None`` where the exact model does not cover the beam's end conditions (a hub)."""
    approximations: tuple[ApproximationComparison, ...]
    power_frequency_hz: np.ndarray
    absorbed_hinf: np.ndarray
    absorbed_power: np.ndarray
    experiment: ExperimentResult | None
    """``None`` for a beam other than the built-in one, or when not asked for (``run``)."""
    figures: dict[str, str]
    loop_is_job_law: str | None = None
    """The main job's law that the user's loop is (same settings, same poles), whose Bode,
    forced response and trade-off the report shows once, or ``None``."""
    cards: dict | None = None
    """Label → :class:`~waveabsorb.robust.card.RobustnessCard` of √s + filter and the designed
    controller on the emulated rig (with the experiment), else ``None``."""


def build_report(
    beam: Beam,
    settings: LoopSettings,
    *,
    disturbance_hz: float = BEAM_M_DISTURBANCE_HZ,
    job: MainJob | None = None,
    designed=None,
    experiment: bool = True,
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Compute the report of ``beam`` with the user's loop ``settings``.

    Parameters
    ----------
    beam
        The beam (with a patch).
    settings
        The loop studied in the report's "closed loop" section (sampled); the main job's
        comparison of the two laws uses its sampling period and cutoff.
    disturbance_hz
        Frequency of BEAM.M's disturbance for the user's loop (Hz).
    job
        The main job, when the caller has run it already; else it is run here (with
        ``designed`` beside its two laws, as :func:`~waveabsorb.report.main_job.main_job`),
        while a forked child computes the exact beam's modes.
    designed
        A designed controller for the main job (when ``job`` is ``None``).
    experiment
        Run the emulated lab experiment for the built-in beam (Tables 3–5). ``run`` leaves
        it out: it would be 0.8 s of its 2-s budget; ``waveabsorb report`` includes it.
    progress
        Called with the name of each step as it starts.

    Returns
    -------
    Report
    """
    from waveabsorb.beam.exact import SUPPORTED_ENDS
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import modal_analysis
    from waveabsorb.config import default_beam
    from waveabsorb.loop.study import loop_study
    from waveabsorb.loop.truncation import truncation_report
    from waveabsorb.report import figures, report_figures
    from waveabsorb.report.main_job import main_job
    from waveabsorb.report.parallel import Workers, render_all
    from waveabsorb.simulate.explore import explore_update

    def step(text: str) -> None:
        if progress is not None:
            progress(text)

    if settings.dt is None:
        raise ValueError("dt must be set: the report studies the sampled loop")
    modal = modal_analysis(assemble(beam))
    exact = beam.root in SUPPORTED_ENDS and beam.tip in SUPPORTED_ENDS
    count = min(EXACT_MODES, modal.n_modes)
    # Two workers, started now, import matplotlib while this process computes the loops:
    # the first free one computes the exact beam's modes (a root search, and SciPy's
    # optimizers to import), which need nothing else, and both draw every figure while
    # this process goes on.
    with Workers(2 if job is None else 0, initializer=figures.load_matplotlib) as workers:
        exact_modes = workers.submit(partial(truncation_report, beam, count)) if exact else None
        builtin = beam == default_beam()
        cards = None
        if experiment and builtin and job is None:  # the rig's card, in a worker meanwhile
            from waveabsorb.robust.card import experiment_cards

            cards = workers.submit(partial(experiment_cards, beam, designed))
        if job is None:
            job = main_job(beam, settings.dt, settings.cutoff_rad_s, progress=progress,
                           designed=designed)  # fmt: skip
        step("your loop")
        update = explore_update(beam, settings, disturbance_hz=disturbance_hz, modal=modal)
        study = loop_study(beam, settings, modal=modal)
        approximations, emulated, rest = _rest(beam, settings, job, experiment and builtin,
                                               step)  # fmt: skip
        step("report figures")
        shared = _job_law_of(update, job)
        drawings = _figures(update, approximations, *rest, job, shared)
        drawn = render_all(drawings, prepare=figures.load_matplotlib)
        step("exact beam")
        truncation = None if exact_modes is None else exact_modes.result()
        first = {} if truncation is None else render_all(
            {"fe_exact": partial(report_figures.fe_against_exact, truncation)})  # fmt: skip
        if cards is not None:
            from waveabsorb.report.card_figure import card_figure

            step("robustness card")
            cards = cards.result()
            first = {**first, **render_all({"card": partial(card_figure, cards)})}
    return Report(
        beam_name=beam.name,
        builtin=builtin,
        job=job,
        loop=update,
        study=study,
        truncation=truncation,
        approximations=approximations,
        power_frequency_hz=rest[0],
        absorbed_hinf=rest[1],
        absorbed_power=rest[2],
        experiment=emulated,
        figures={**first, **drawn},  # all drawn: the workers' block has closed
        loop_is_job_law=shared,
        cards=cards,
    )


def _rest(beam, settings, job, experiment: bool, step):
    """The √s approximations, the emulated experiment (when asked: the built-in beam) and
    the absorbed power against frequency."""
    from waveabsorb.controllers.fractional import compare_approximations

    approximations = compare_approximations(0.5, settings.band_rad_s, settings.order)
    frequency_hz, hinf, power = _absorption(beam, job)
    emulated = None
    if experiment:
        from waveabsorb.experiment.runs import run_experiment

        step("emulated experiment")
        emulated = run_experiment(beam)
    return approximations, emulated, (frequency_hz, hinf, power)


def _absorption(beam: Beam, job: MainJob) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Absorbed fraction of incident power with κ_H∞ and κ_power, over the design band ×10."""
    from waveabsorb.waves.basis import WaveMedium
    from waveabsorb.waves.junction import root_junction
    from waveabsorb.waves.power import absorbed_fraction

    design = job.design
    medium = WaveMedium.from_beam(beam)
    junction = root_junction(beam.root)
    low, high = design.frequency_min_hz / 10, design.frequency_max_hz * 10
    frequency = np.logspace(np.log10(low), np.log10(high), POWER_POINTS)
    omega = 2 * np.pi * frequency
    alpha = design.controller_exponent

    def law(kappa: float):
        return lambda s: kappa * np.asarray(s, dtype=complex) ** alpha

    hinf = absorbed_fraction(junction, medium, omega, law(design.kappa_hinf))
    power = absorbed_fraction(junction, medium, omega, law(design.kappa_power))
    return frequency, hinf, power


def _job_law_of(update: ExploreUpdate, job: MainJob) -> str | None:
    """The main job's law that the user's loop is: the same settings (the job fixes the
    mode count the user left to its default) and the same closed-loop poles."""
    for law in job.laws:
        settings = law.setup.settings
        if (
            update.settings.with_(modes=settings.modes) == settings
            and update.analysis.poles.shape == law.analysis.poles.shape
            and np.array_equal(update.analysis.poles, law.analysis.poles)
            and update.disturbance_hz == law.forced.frequency_hz
        ):
            return law.law
    return None


def _figures(update, approximations, frequency_hz, hinf, power, job,
             shared: str | None) -> dict:  # fmt: skip
    """The report's own figures, as functions that draw them (the caller renders them)."""
    from waveabsorb.report import figures, report_figures

    settings, analysis = update.settings, update.analysis
    name = f"closed, {settings.law} gain {settings.gain:g}"
    marked = () if analysis.stable else (figures.unstable_label(name, analysis.unstable),)
    closed_name = marked[0] if marked else name
    forced = update.forced
    sweep = update.sweep
    design = job.design
    # Partials of module-level functions on plain data: picklable, for the workers.
    drawings = {}
    drawings["pole_map"] = partial(
        report_figures.pole_map,
        analysis,
        update.open_poles,
        update.folded_modes,
        title=f"Closed-loop poles, z-plane, T = {settings.dt:g} s",
    )
    drawings["damping"] = partial(
        report_figures.damping_bars,
        analysis,
        title=f"Damping per mode, {settings.law} gain {settings.gain:g}",
    )
    if shared is None:  # else the main job's figures of that law show this loop
        drawings["loop_bode"] = partial(
            figures.bode_figure,
            update.omega_rad_s,
            [("open loop", update.open_loop), (closed_name, update.closed_loop)],
            title=f"θ/M (rad/(N·m)), T = {settings.dt:g} s",
            nyquist_rad_s=np.pi / settings.dt,
            unstable=marked,
            fmt="svg",
        )
        drawings["loop_forced"] = partial(
            figures.time_response_figure,
            forced.time_s,
            [("open loop", forced.theta_open_rad), (closed_name, forced.theta_closed_rad)],
            title=f"Response to 0.05 sin(2π·{forced.frequency_hz:g}t) N·m",
            ylabel="θ (rad)",
            unstable=marked,
            fmt="svg",
        )
        drawings["loop_trade_off"] = partial(
            figures.sweep_figure,
            sweep.gains,
            [(settings.law, sweep.damping_ratios[:, sweep.first_elastic_mode - 1], sweep.stable)],
            title="Mode-1 damping vs gain",
            current_gain=settings.gain,
            fmt="svg",
        )
    drawings["absorbed_power"] = partial(
        report_figures.absorbed_power,
        frequency_hz,
        [(f"κ_H∞ = {design.kappa_hinf:.4g}", hinf), (f"κ_power = {design.kappa_power:.4g}", power)],
    )
    drawings["approximation_error"] = partial(report_figures.approximation_errors, approximations)
    return drawings  # fmt: skip
