"""waveabsorb: wave-absorbing vibration control of flexible structures (after Strong, 1994).

The everyday vocabulary, imported lazily so that ``import waveabsorb`` costs milliseconds
and each name loads only the layer it lives in:

| name                   | what it is                                                     |
|------------------------|----------------------------------------------------------------|
| ``load_beam``, ``fss`` | a beam from TOML (``preset:NAME``) or the built-in FSS beam    |
| ``load_study``         | beam and experiment settings from TOML                         |
| ``modal_analysis``     | natural frequencies and mode shapes (FE, banded, factored)     |
| ``exact_beam``         | the exact (dynamic-stiffness) beam model                       |
| ``design``             | the H∞ wave-absorbing design at the root (κ, X, σ̄, power)      |
| ``kappa_hinf``         | the closed-form gain κ of eq. (2.66)                           |
| ``make_law``           | a control law (κ√s and its rational approximation, …)          |
| ``LoopSettings``       | every setting of a closed loop, validated when built           |
| ``build_loop``         | beam + settings → sampled plant and controller                 |
| ``analyse``            | closed-loop poles and damping per mode, stability verdict      |
| ``margins``            | gain and phase margins                                         |
| ``gain_sweep``         | damping against gain, largest stable gain                      |
| ``loop_study``         | build, analyse, margins and sweep in one call                  |
| ``forced_response``    | BEAM.M's forced response, open against closed loop             |
| ``truncation_report``  | exact against truncated loops, mode by mode                    |
| ``emulate``            | the lab's sampled loop with noise, A/D, D/A, saturation        |
| ``run_experiment``     | the thesis' experiment (Tables 3–5) on the emulator            |
| ``identify_decay``     | damping of a measured free decay                               |
| ``estimate_frf``       | H1, coherence and modal fit of a measured input/output record  |
| ``calibrate_beam``     | beam parameters fitted to measured natural frequencies         |
| ``main_job``           | everything ``waveabsorb run`` computes                         |
| ``export_controller``  | the digital controller as C99, JSON or Python, with its report |

Examples
--------
>>> import waveabsorb as wa
>>> setup = wa.build_loop(wa.fss(), wa.LoopSettings(law="sqrt-filter", gain=1.0))
>>> wa.analyse(setup.plant, setup.controller).stable
True
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_HOME = {
    "load_beam": "config",
    "load_study": "config",
    "fss": ("config", "default_beam"),
    "modal_analysis": "beam.modal",
    "exact_beam": "beam.exact",
    "design": ("waves.summary", "root_design"),
    "kappa_hinf": "waves.gain",
    "make_law": "controllers.laws",
    "LoopSettings": "loop.setup",
    "build_loop": "loop.setup",
    "analyse": "loop.poles",
    "margins": "loop.frequency",
    "gain_sweep": "loop.sweep",
    "loop_study": "loop.study",
    "forced_response": "simulate.responses",
    "truncation_report": "loop.truncation",
    "emulate": "experiment.emulator",
    "run_experiment": "experiment.runs",
    "identify_decay": "experiment.identify",
    "estimate_frf": "experiment.frf",
    "calibrate_beam": ("calibrate.fit", "calibrate"),  # the bare name is the subpackage
    "main_job": "report.main_job",
    "export_controller": "export.targets",
}

__all__ = [
    "LoopSettings",
    "analyse",
    "build_loop",
    "calibrate_beam",
    "design",
    "emulate",
    "estimate_frf",
    "exact_beam",
    "export_controller",
    "forced_response",
    "fss",
    "gain_sweep",
    "identify_decay",
    "kappa_hinf",
    "load_beam",
    "load_study",
    "loop_study",
    "main_job",
    "make_law",
    "margins",
    "modal_analysis",
    "run_experiment",
    "truncation_report",
]


def __getattr__(name: str):
    # PEP 562: the module holding a name is imported on first use, not with the package.
    if name not in _HOME:
        raise AttributeError(f"module 'waveabsorb' has no attribute {name!r}")
    home = _HOME[name]
    module, attribute = (home, name) if isinstance(home, str) else home
    value = getattr(importlib.import_module(f"waveabsorb.{module}"), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    # The vocabulary only: not this module's own imports (importlib, TYPE_CHECKING, …) nor
    # the subpackages that become attributes once a name has loaded them.
    return list(__all__)


if TYPE_CHECKING:  # for type checkers and IDEs; never executed
    from waveabsorb.beam.exact import exact_beam as exact_beam
    from waveabsorb.beam.modal import modal_analysis as modal_analysis
    from waveabsorb.calibrate.fit import calibrate as calibrate_beam
    from waveabsorb.config import default_beam as fss
    from waveabsorb.config import load_beam as load_beam
    from waveabsorb.config import load_study as load_study
    from waveabsorb.controllers.laws import make_law as make_law
    from waveabsorb.experiment.emulator import emulate as emulate
    from waveabsorb.experiment.frf import estimate_frf as estimate_frf
    from waveabsorb.experiment.identify import identify_decay as identify_decay
    from waveabsorb.experiment.runs import run_experiment as run_experiment
    from waveabsorb.export.targets import export_controller as export_controller
    from waveabsorb.loop.frequency import margins as margins
    from waveabsorb.loop.poles import analyse as analyse
    from waveabsorb.loop.setup import LoopSettings as LoopSettings
    from waveabsorb.loop.setup import build_loop as build_loop
    from waveabsorb.loop.study import loop_study as loop_study
    from waveabsorb.loop.sweep import gain_sweep as gain_sweep
    from waveabsorb.loop.truncation import truncation_report as truncation_report
    from waveabsorb.report.main_job import main_job as main_job
    from waveabsorb.simulate.responses import forced_response as forced_response
    from waveabsorb.waves.gain import kappa_hinf as kappa_hinf
    from waveabsorb.waves.summary import root_design as design
