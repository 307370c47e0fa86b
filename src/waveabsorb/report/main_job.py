"""The main job (``waveabsorb run``): the whole pipeline on one beam, with its figures.

Modes, the wave design, the √s+filter and derivative+filter loops at the sampling period,
their Bode plot (thesis Fig. 9), the 1-Hz forced response (Fig. 10), the gain trade-off and
the √s approximations (Fig. 4).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._display import Rows, Summary, num
from waveabsorb.controllers.laws import COMPARED_LAWS as LAWS
from waveabsorb.controllers.laws import DEFAULT_CUTOFF_RAD_S
from waveabsorb.loop.setup import DEFAULT_DT_S
from waveabsorb.loop.sweep import TRADE_OFF_GAINS as SWEEP_GAINS
from waveabsorb.simulate.responses import BEAM_M_DISTURBANCE_HZ as DISTURBANCE_HZ

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.loop.poles import LoopAnalysis
    from waveabsorb.loop.setup import LoopSetup
    from waveabsorb.loop.sweep import SweepResult
    from waveabsorb.simulate.responses import ForcedResponse
    from waveabsorb.waves.summary import RootDesign

DESIGN_POINTS = 11
"""Frequencies of the design grid (the closed form is evaluated there)."""
FIGURES = ("bode", "forced_response", "gain_sweep", "approximation")
"""The main job's figures, by name; ``run`` writes each as ``NAME.svg``, the report inlines
the same SVG."""


@dataclass(frozen=True, repr=False)
class LawResult(Summary):
    """One law of the main job: its loop, analysis, forced response and gain sweep."""

    law: str
    setup: LoopSetup
    analysis: LoopAnalysis
    forced: ForcedResponse
    sweep: SweepResult

    def _line(self) -> str:
        a = self.analysis
        k = a.first_elastic_mode - 1
        mode1, mode2 = a.modes[k], a.modes[k + 1]
        verdict = "stable" if a.stable else "UNSTABLE (" + ", ".join(a.unstable) + ")"
        limit = ("≥ " if self.sweep.all_stable else "") + num(self.sweep.max_stable_gain)
        return (f"{verdict}; ζ1 {num(mode1.open_loop_damping_ratio)} → "
                f"{num(mode1.damping_ratio)}, ζ2 → {num(mode2.damping_ratio)}; "
                f"max stable gain {limit}")  # fmt: skip

    def _summary(self) -> tuple[str, Rows]:
        return f"LawResult: {self.law} at gain 1", [("loop", self._line())]


@dataclass(frozen=True, repr=False)
class MainJob(Summary):
    """Everything ``waveabsorb run`` reports, and its figures (PNG bytes by file name)."""

    beam_name: str
    dt: float
    cutoff_rad_s: float
    frequencies_hz: np.ndarray
    modes_above_nyquist: int
    design: RootDesign
    laws: tuple[LawResult, ...]
    figures: Mapping[str, str]
    """The figures as inline SVG text, by name (:data:`FIGURES`); one rendering serves the
    report and, through :func:`~waveabsorb.report.figures.standalone_svg`, the files."""

    def _summary(self) -> tuple[str, Rows]:
        head = (f"MainJob: {self.beam_name}, T = {self.dt:g} s, cutoff "
                f"{self.cutoff_rad_s:g} rad/s")  # fmt: skip
        rows = [
            ("modes", f"{self.frequencies_hz.size} ({self.modes_above_nyquist} above Nyquist)"),
            ("κ (H∞)", f"{num(self.design.kappa_hinf, 6)} N·m·s^½/rad"),
        ]
        rows += [(law.law, law._line()) for law in self.laws]
        rows.append(("figures", ", ".join(self.figures) + " (SVG text)"))
        return head, rows


SETTLING_TIME_CONSTANTS = 5.0
"""Records drawn for :data:`SETTLING_TIME_CONSTANTS` time constants 1/(ζω) of the slowest
open-loop elastic mode: its transient is then below e⁻⁵ ≈ 0.7 % of where it began."""
MAX_RECORD_S = 600.0
"""Longest drawn record (s): 60,000 samples at 100 Hz, milliseconds to simulate."""


def _resonances(modes) -> list[tuple[float, float]]:
    """``(frequency_hz, damping_ratio)`` of the open loop's oscillating modes (a rigid
    rotation has neither)."""
    pairs = [(m.open_loop_frequency_hz, m.open_loop_damping_ratio) for m in modes]
    return [(f, z) for f, z in pairs if f is not None and z is not None and f > 0]


def settling_time_s(resonances: list[tuple[float, float]], disturbance_hz: float) -> float:
    """Length (s) of a forced record that reaches steady state: BEAM.M's 20/f at least,
    :data:`SETTLING_TIME_CONSTANTS` time constants of the slowest decaying open-loop
    resonance (``(frequency_hz, damping_ratio)`` pairs), at most :data:`MAX_RECORD_S` (an
    undamped model never settles)."""
    rates = [2 * np.pi * f * z for f, z in resonances]
    slowest = min((r for r in rates if r > 0), default=0.0)
    settle = SETTLING_TIME_CONSTANTS / slowest if slowest > 0 else MAX_RECORD_S
    return float(min(max(20.0 / disturbance_hz, settle), MAX_RECORD_S))


def main_job(
    beam: Beam,
    dt: float = DEFAULT_DT_S,
    cutoff_rad_s: float = DEFAULT_CUTOFF_RAD_S,
    *,
    progress: Callable[[str], None] | None = None,
    designed=None,
) -> MainJob:
    """Run the whole pipeline on ``beam``.

    Parameters
    ----------
    beam
        The beam (with a patch).
    dt
        Sampling period T (s).
    cutoff_rad_s
        Sensor filter cutoff ω_c (rad/s), below π/T.
    progress
        Called with the name of each step as it starts (e.g. to draw a spinner).
    designed
        A :class:`~waveabsorb.controllers.designed.DesignedController` run beside the two
        laws as ``designed`` (at its own gain 1; its filter is in it).

    Returns
    -------
    MainJob

    Examples
    --------
    >>> import waveabsorb as wa
    >>> job = wa.main_job(wa.fss())
    >>> [(law.law, law.analysis.stable) for law in job.laws]
    [('sqrt-filter', True), ('derivative-filter', False)]
    >>> sorted(job.figures)
    ['approximation', 'bode', 'forced_response', 'gain_sweep']
    """
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import default_mode_count, modal_analysis
    from waveabsorb.controllers import fractional
    from waveabsorb.loop.frequency import closed_loop_response, plant_response
    from waveabsorb.loop.poles import analyse
    from waveabsorb.loop.setup import LoopSettings, build_loop
    from waveabsorb.loop.sweep import gain_sweep
    from waveabsorb.report import figures
    from waveabsorb.report.parallel import render_all
    from waveabsorb.simulate.responses import forced_response
    from waveabsorb.waves.summary import root_design

    def step(text: str) -> None:
        if progress is not None:
            progress(text)

    # Settings first: a bad sampling period or cutoff fails before any work.
    laws = LAWS if designed is None else (*LAWS, "designed")
    settings = [LoopSettings(law=law, cutoff_rad_s=cutoff_rad_s, dt=dt) for law in LAWS]
    if designed is not None:
        settings.append(LoopSettings(law="designed", dt=dt, zeros_rad_s=designed.zeros_rad_s,
                                     poles_rad_s=designed.poles_rad_s,
                                     rational_gain=designed.gain,
                                     controller_source=designed.source,
                                     controller_sha256=designed.sha256))  # fmt: skip
    if dt is not None and DISTURBANCE_HZ >= 0.5 / dt:
        raise ValueError(
            f"dt = {dt:g} s puts the Nyquist frequency ({0.5 / dt:g} Hz) at or below the "
            f"{DISTURBANCE_HZ:g}-Hz disturbance of the forced response (the thesis' test): a "
            f"sampling period below {0.5 / DISTURBANCE_HZ:g} s is needed"
        )
    step("modal analysis")
    modal = modal_analysis(assemble(beam))
    n_modes = default_mode_count(modal.n_modes)
    step("wave-scattering design")
    design = root_design(beam, points=DESIGN_POINTS)
    step("closed loops")
    setups = [build_loop(beam, s.with_(modes=n_modes), modal) for s in settings]
    analyses = [analyse(s.plant, s.controller) for s in setups]
    step(f"{DISTURBANCE_HZ:g}-Hz forced response")
    forced = [forced_response(s.plant, s.controller, DISTURBANCE_HZ) for s in setups]
    step("gain trade-off")
    gains = np.linspace(*SWEEP_GAINS[:2], SWEEP_GAINS[2])
    sweeps = [gain_sweep(s.plant, s.unit_controller, gains) for s in setups]
    step("figures")
    modes = _resonances(analyses[0].modes)
    nyquist = np.pi / dt
    omega_n = np.array([2 * np.pi * f for f, _ in modes])
    folded = np.abs((omega_n + nyquist) % (2 * nyquist) - nyquist)  # where sampled peaks lie
    omega = figures.bode_grid(1.0, nyquist, folded, np.array([z for _, z in modes]))
    # The figure's record reaches steady state (BEAM.M's 20/f does not: the open loop's
    # mode 1 decays with a time constant of 44 s); the reported numbers keep BEAM.M's.
    duration = settling_time_s(modes, DISTURBANCE_HZ)
    record = [forced_response(s.plant, s.controller, DISTURBANCE_HZ, duration_s=duration)
              for s in setups]  # fmt: skip
    unstable = {law: a.unstable for law, a in zip(laws, analyses, strict=True) if not a.stable}

    def name(law: str) -> str:
        # An unstable loop's curves say so, naming the modes that grow (issue 13).
        label = f"closed, {law}"
        return figures.unstable_label(label, unstable[law]) if law in unstable else label

    marked = [name(law) for law in unstable]
    responses = [("open loop", plant_response(setups[0].plant, omega))]
    responses += [
        (name(law), closed_loop_response(s.plant, s.controller, omega))
        for law, s in zip(laws, setups, strict=True)
    ]
    series = [("open loop", record[0].theta_open_rad)]
    series += [(name(law), f.theta_closed_rad) for law, f in zip(laws, record, strict=True)]
    curves = [
        (law, sweep.damping_ratios[:, sweep.first_elastic_mode - 1], sweep.stable)
        for law, sweep in zip(laws, sweeps, strict=True)
    ]
    w = np.logspace(-4, 5, 600)
    candidates = [
        ("Oustaloup n=6, 0.1–1000 rad/s", fractional.oustaloup(0.5, (0.1, 1e3), 6)),
        ("thesis eq. 2.67 (unscaled)", fractional.thesis_sqrt()),
    ]
    # Partials of module-level functions on plain data: picklable, so that a worker
    # process can draw them (report.parallel).
    drawings = {
        "bode": partial(figures.bode_figure,
            omega, responses, title=f"θ/M, T = {dt:g} s (thesis Fig. 9)",
            nyquist_rad_s=np.pi / dt, unstable=marked, fmt="svg",
        ),
        "forced_response": partial(figures.time_response_figure,
            record[0].time_s, series, ylabel="θ (rad)",
            title=f"Response to 0.05 sin(2π·{DISTURBANCE_HZ:g}t) N·m (thesis Fig. 10)",
            unstable=marked, fmt="svg",
        ),
        "gain_sweep": partial(figures.sweep_figure,
            gains, curves, title=f"Mode-1 damping vs gain, T = {dt:g} s", current_gain=1.0,
            max_stable_gains=[sweep.max_stable_gain for sweep in sweeps], fmt="svg",
        ),
        "approximation": partial(figures.approximation_figure,
            w, [(n, tf.frequency_response(w)) for n, tf in candidates], 0.5,
            title="Rational estimates of √s (thesis Fig. 4)", fmt="svg",
        ),
    }  # fmt: skip
    return MainJob(
        beam_name=beam.name,
        dt=dt,
        cutoff_rad_s=cutoff_rad_s,
        frequencies_hz=modal.frequencies_hz[:n_modes],
        modes_above_nyquist=setups[0].modes_above_nyquist,
        design=design,
        laws=tuple(
            LawResult(*parts) for parts in zip(laws, setups, analyses, forced, sweeps, strict=True)
        ),
        figures=render_all(drawings, prepare=figures.load_matplotlib),
    )
