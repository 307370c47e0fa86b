"""A closed-loop study in one call: set up, poles per mode, margins, and a gain sweep.

This is what ``waveabsorb loop`` prints; :mod:`waveabsorb.report.serialize` writes it as
JSON.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._display import Rows, Summary, num
from waveabsorb.loop.frequency import Margins, margins
from waveabsorb.loop.poles import MODES_SHOWN, LoopAnalysis, analyse, mode_rows
from waveabsorb.loop.setup import LoopSettings, LoopSetup, build_loop
from waveabsorb.loop.sweep import SweepResult, gain_sweep

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.beam.modal import ModalModel

MAX_SWEEP_POINTS = 10_000
"""Most gains a sweep may ask for (each is one eigenvalue problem)."""
MAX_SWEEP_WORK = 1e9
"""gains × states³ of a sweep: 10,000 gains of the 40-state FSS loop are 6e8 (about 2 s)."""


@dataclass(frozen=True, repr=False)
class LoopStudy(Summary):
    """A loop, its analysis at the set gain, its margins and optionally a gain sweep."""

    setup: LoopSetup
    analysis: LoopAnalysis
    margins: Margins
    sweep: SweepResult | None = None

    @property
    def settings(self) -> LoopSettings:
        """The settings of the loop."""
        return self.setup.settings

    def _summary(self) -> tuple[str, Rows]:
        s, a, m = self.settings, self.analysis, self.margins
        where = "continuous" if s.dt is None else f"T = {s.dt:g} s"
        verdict = "stable" if a.stable else "UNSTABLE (" + ", ".join(a.unstable) + ")"
        rows = mode_rows(a.modes, a.rigid_modes)[: MODES_SHOWN - 1]
        rows.append(
            ("margins", f"gain {num(m.gain_margin_db)} dB, phase {num(m.phase_margin_deg)}°")
        )
        if self.sweep is not None:
            top = ("≥ " if self.sweep.all_stable else "") + num(self.sweep.max_stable_gain)
            rows.append(
                (
                    "sweep",
                    f"max stable gain {top}, best ζ of mode "
                    f"{self.sweep.first_elastic_mode} {num(self.sweep.max_stable_mode1_damping)}",
                )
            )
        rows.append(("", "details: .analysis, .margins, .sweep, .setup"))
        return f"LoopStudy: {s.law} at gain {s.gain:g}, {where}: {verdict}", rows


def sweep_gains(low: float, high: float, count: int) -> np.ndarray:
    """``count`` equally spaced gain factors from ``low`` to ``high``, checked."""
    if not (
        np.isfinite(low)
        and np.isfinite(high)
        and 0 <= low < high
        and float(count).is_integer()
        and 2 <= count <= MAX_SWEEP_POINTS
    ):
        raise ValueError(
            "gains LO:HI:COUNT need 0 <= LO < HI and 2 <= COUNT <= "
            f"{MAX_SWEEP_POINTS} (got {low:g}:{high:g}:{count:g})"
        )
    return np.linspace(low, high, int(count))


def loop_study(
    beam: Beam,
    settings: LoopSettings,
    *,
    gains: np.ndarray | None = None,
    modal: ModalModel | None = None,
) -> LoopStudy:
    """Build the loop, analyse it, compute its margins and sweep ``gains`` (if given).

    Parameters
    ----------
    beam, settings, modal
        As for :func:`waveabsorb.loop.setup.build_loop`.
    gains
        Gain factors to sweep (see :func:`sweep_gains`); the loop is built once and its
        unit-gain controller scaled.

    Returns
    -------
    LoopStudy

    Examples
    --------
    >>> import waveabsorb as wa
    >>> study = wa.loop_study(wa.fss(), wa.LoopSettings(law="derivative-filter"))
    >>> study.analysis.stable, study.analysis.unstable  # derivative control excites mode 2
    (False, ('mode 2',))
    """
    setup = build_loop(beam, settings, modal)
    if gains is not None:
        states = 2 * setup.plant.n_modes + setup.unit_controller.order
        if len(gains) * states**3 > MAX_SWEEP_WORK:
            raise ValueError(
                f"gains: {len(gains)} gains of a {states}-state loop is too much work "
                f"(gains × states³ at most {MAX_SWEEP_WORK:.0e}); ask for at most "
                f"{int(MAX_SWEEP_WORK // states**3)} gains"
            )
    analysis = analyse(setup.plant, setup.unit_controller, settings.gain)
    margin = margins(setup.plant, setup.controller)
    sweep = None if gains is None else gain_sweep(setup.plant, setup.unit_controller, gains)
    return LoopStudy(setup, analysis, margin, sweep)
