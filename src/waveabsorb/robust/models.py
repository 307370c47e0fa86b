"""The model set a controller is designed over, and the evaluation of a controller on it.

The set is the emulated experiment's loop (the beam on the simulator's hub, every mode the
model has, actuator → sensor, zero-order hold at T; :meth:`Rig.analysis_plant
<waveabsorb.experiment.rig.Rig.analysis_plant>`) for the nominal beam and for every corner
of the uncertain parameters' supports (``--vary`` specs, :mod:`~waveabsorb.robust.uncertainty`).
The default set is the one of issue 15's acceptance: Young's modulus × [0.85, 1.05] (which
covers the lab beam's 0.95 Hz) × the tip mass × [0.9, 1.1]: four corners and the nominal.

A controller is the continuous C(s) (N·m/rad, filter included), realized by matched
pole–zero at T as every law of the experiment; each beam's loop is closed by the batched
analysis of :mod:`waveabsorb.loop.sweep` (the same poles as :func:`~waveabsorb.loop.poles.analyse`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.uncertainty import Uncertain, parse_uncertain

MAX_SET_PARAMETERS = 6
"""At most 2⁶ = 64 corners (each one modal analysis and one closed loop per evaluation)."""
MARGIN_SEARCH_TOP = 1000.0
"""Gain margins are searched up to a factor 1000 (60 dB)."""
MAX_GRID_MODELS = 4096
"""Largest check grid (loops)."""
GAIN_MARGIN_PROBE = 2.0
"""The search's gain-margin test for 6 dB: the nominal loop is also closed at this factor."""


def default_vary(beam) -> tuple[str, ...]:
    """The acceptance's set: E × [0.85, 1.05] and the first lumped (tip) mass × [0.9, 1.1]."""
    e = beam.youngs_modulus_pa
    specs = [f"youngs_modulus_pa={0.85 * e!r}:{1.05 * e!r}"]
    if beam.lumped_masses:
        m = beam.lumped_masses[0].mass_kg
        specs.append(f"lumped_masses[0].mass_kg={0.9 * m!r}:{1.1 * m!r}")
    return tuple(specs)


@dataclass(frozen=True)
class ModelSet:
    """Nominal and corner loops of the design set.

    Attributes
    ----------
    names
        The uncertain parameters.
    values
        ``(n_models, n_parameters)``: row 0 the nominal, then the corners.
    plants
        The sampled hub loops, one per row.
    dt
        Sampling period T (s).
    elastic_frequencies_hz
        Nominal elastic natural frequencies (Hz).
    """

    names: tuple[str, ...]
    values: np.ndarray
    plants: tuple
    dt: float
    elastic_frequencies_hz: np.ndarray

    @property
    def n_models(self) -> int:
        return len(self.plants)


def _beam_with(beam, names, values):
    from waveabsorb.beam.description import Beam
    from waveabsorb.robust.evaluate import _PATH

    data = beam.model_dump(exclude_none=True)
    data["lumped_masses"] = [dict(m) for m in data.get("lumped_masses", ())]
    if data.get("patch") is not None:
        data["patch"] = dict(data["patch"])
    for name, value in zip(names, values, strict=True):
        if (match := _PATH.match(name)) is not None:
            data["lumped_masses"][int(match.group(2))][match.group(3)] = float(value)
        elif name.startswith("patch."):
            data["patch"][name.removeprefix("patch.")] = float(value)
        else:
            data[name] = float(value)
    return Beam.model_validate(data)


def _loop_settings(dt: float) -> dict[str, float]:
    """The loop settings ``--vary`` specs are read against (the set varies only the beam)."""
    return {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": dt, "delay_s": 0.0}


def _uncertain(beam, vary: tuple[str, ...] | None, dt: float) -> list[Uncertain]:
    specs = default_vary(beam) if vary is None else tuple(vary)
    loop = _loop_settings(dt)
    uncertain: list[Uncertain] = [parse_uncertain(text, beam, loop) for text in specs]
    names = tuple(u.name for u in uncertain)
    if len(set(names)) != len(names):
        raise ValueError(f"vary names a parameter twice ({', '.join(names)})")
    if len(names) > MAX_SET_PARAMETERS:
        raise ValueError(f"vary: at most {MAX_SET_PARAMETERS} parameters (got {len(names)})")
    for u in uncertain:
        if u.name in loop:
            raise ValueError(
                f"vary {u.name}: the design set varies the beam; the loop's {u.name} is fixed"
            )
    return uncertain


def _settings(dt: float, experiment):
    from waveabsorb.experiment.hardware import ExperimentSettings

    settings = ExperimentSettings() if experiment is None else experiment
    hardware = settings.hardware.model_copy(update={"sample_rate_hz": 1.0 / dt})
    return settings.model_copy(update={"hardware": hardware})


def set_of(beam, names: tuple[str, ...], rows, dt: float, experiment=None) -> ModelSet:
    """The hub loops of ``beam`` with the parameters ``names`` set to each row of ``rows``
    (``(n_models, n_parameters)``; row 0 is taken as the nominal for the margin)."""
    from waveabsorb.experiment.rig import build_rig

    settings = _settings(dt, experiment)
    rows = np.asarray(rows, dtype=float).reshape(-1, len(names))
    plants = []
    frequencies = None
    for row in rows:
        rig = build_rig(_beam_with(beam, names, row), settings, sweep=False)
        plants.append(rig.analysis_plant())
        if frequencies is None:
            frequencies = rig.elastic_frequencies_hz
    return ModelSet(tuple(names), rows, tuple(plants), float(dt), np.asarray(frequencies))


def model_set(beam, vary: tuple[str, ...] | None, dt: float, experiment=None) -> ModelSet:
    """Build the design set (module docstring).

    Parameters
    ----------
    beam
        The configured beam (clamped or hub root, with a patch).
    vary
        ``NAME=SPEC`` texts (``None``: :func:`default_vary`); loop settings cannot vary here.
    dt
        Sampling period T (s) of the loop.
    experiment
        :class:`~waveabsorb.experiment.hardware.ExperimentSettings` (default: the thesis').
    """
    from waveabsorb.robust.uncertainty import nominal_value

    uncertain = _uncertain(beam, vary, dt)
    names = tuple(u.name for u in uncertain)
    nominal = [nominal_value(beam, n, _loop_settings(dt)) for n in names]
    corners = list(itertools.product(*(u.support() for u in uncertain)))
    rows = np.array([nominal, *corners], dtype=float).reshape(-1, len(names))
    return set_of(beam, names, rows, dt, experiment)


@dataclass(frozen=True)
class BoxCheck:
    """A check of the set's whole box: a tensor grid and a way to build any loop inside.

    Attributes
    ----------
    grid
        The loops of the tensor grid (:func:`grid_set`).
    lower, upper
        The box, ``(n_parameters,)``.
    beam, experiment
        What a loop at any point is built from (:func:`set_of`).
    """

    grid: ModelSet
    lower: np.ndarray
    upper: np.ndarray
    beam: object
    experiment: object = None

    def at(self, rows) -> ModelSet:
        """The loops at ``rows`` (``(k, n_parameters)``, clipped to the box)."""
        rows = np.clip(np.atleast_2d(np.asarray(rows, dtype=float)), self.lower, self.upper)
        return set_of(self.beam, self.grid.names, rows, self.grid.dt, self.experiment)


def grid_set(
    beam, vary: tuple[str, ...] | None, dt: float, points: int, experiment=None
) -> ModelSet:
    """The tensor grid of the set's box: ``points`` evenly spaced values across each
    parameter's support (``points ** n_parameters`` loops, at most :data:`MAX_GRID_MODELS`).

    The corners alone do not cover the box: as E varies, each mode above Nyquist folds onto
    a frequency that sweeps across the loop's band (elastic mode 6 of the FSS hub beam, 213–237 Hz
    over E × [0.85, 1.05], folds onto 13–37 Hz), so a loop stable at every corner can have an
    aliased mode unstable inside.
    """
    return box_check(beam, vary, dt, points, experiment).grid


def box_check(beam, vary: tuple[str, ...] | None, dt: float, points: int, experiment=None):
    """:class:`BoxCheck` of the set's box with a ``points``-per-parameter grid."""
    from waveabsorb._checks import check_count

    check_count(points, "check_points", 2)
    uncertain = _uncertain(beam, vary, dt)
    if points ** len(uncertain) > MAX_GRID_MODELS:
        raise ValueError(
            f"check_points = {points} gives {points ** len(uncertain)} loops over "
            f"{len(uncertain)} parameters (at most {MAX_GRID_MODELS})"
        )
    supports = np.array([u.support() for u in uncertain], dtype=float).reshape(-1, 2)
    axes = [np.linspace(lo, hi, points) for lo, hi in supports]
    rows = np.array(list(itertools.product(*axes)), dtype=float)
    grid = set_of(beam, tuple(u.name for u in uncertain), rows, dt, experiment)
    return BoxCheck(grid, supports[:, 0], supports[:, 1], beam, experiment)


def extended(models: ModelSet, more: ModelSet, indices) -> ModelSet:
    """``models`` with the loops ``indices`` of ``more`` appended (same parameters)."""
    if more.names != models.names or more.dt != models.dt:
        raise ValueError("the sets must vary the same parameters at the same T")
    idx = [int(i) for i in np.atleast_1d(indices)]
    return ModelSet(
        models.names,
        np.vstack([models.values, more.values[idx]]),
        (*models.plants, *(more.plants[i] for i in idx)),
        models.dt,
        models.elastic_frequencies_hz,
    )


@dataclass(frozen=True)
class SetEvaluation:
    """A controller on every loop of the set.

    Attributes
    ----------
    damping_ratios
        ``(n_models, k)``: elastic modes 1..k (NaN where not computable).
    stable
        ``(n_models,)``: every pole of the loop inside the unit circle.
    spectral_radius
        ``(n_models,)``.
    gain_margin_db
        Nominal loop's gain margin (dB): ``20 log10`` of the largest factor up to which the
        loop stays stable (:func:`~waveabsorb.loop.sweep.gain_sweep` from 1 to
        :data:`MARGIN_SEARCH_TOP`, refined by bisection; ``inf`` if stable beyond it, NaN
        if not computed or unstable at 1). Counted on the poles, not on a Bode crossing: a
        designed controller's loop may cross −180° where the loop gain is far above one.
    """

    damping_ratios: np.ndarray
    stable: np.ndarray
    spectral_radius: np.ndarray
    gain_margin_db: float

    @property
    def all_stable(self) -> bool:
        return bool(np.all(self.stable))

    @property
    def worst(self) -> np.ndarray:
        """Per mode, the least damping over the set, ``(k,)``."""
        return np.min(self.damping_ratios, axis=0)


def discrete_controller(controller: Zpk, dt: float) -> Zpk:
    """``controller`` (continuous) by matched pole–zero at ``dt``, as the experiment's laws."""
    from waveabsorb.controllers.discretize import matched

    return matched(controller, dt)


def evaluate_on_set(
    models: ModelSet,
    controller: Zpk,
    modes: int = 3,
    *,
    gains: np.ndarray | None = None,
    margins: bool = True,
) -> SetEvaluation | list[SetEvaluation]:
    """Close each loop of the set with ``g·controller``.

    ``gains`` (``None``: just g = 1) returns one :class:`SetEvaluation` per gain (the gain
    margin is then not computed); with one gain the nominal margin is computed unless
    ``margins`` is false.
    """
    from waveabsorb.loop.sweep import batched_analysis

    zd = discrete_controller(controller, models.dt)
    factors = np.array([1.0]) if gains is None else np.asarray(gains, dtype=float)
    damping = np.full((factors.size, models.n_models, modes), np.nan)
    stable = np.zeros((factors.size, models.n_models), dtype=bool)
    radius = np.full((factors.size, models.n_models), np.nan)
    for j, plant in enumerate(models.plants):
        batch = batched_analysis(plant, zd, factors)
        first = batch.first_elastic_mode - 1
        k = min(modes, batch.damping_ratios.shape[1] - first)
        damping[:, j, :k] = batch.damping_ratios[:, first : first + k]
        stable[:, j] = batch.stable
        radius[:, j] = batch.spectral_radius
    margin = np.nan
    if gains is None and margins and stable[0, 0]:
        from waveabsorb.loop.sweep import gain_sweep

        sweep = gain_sweep(models.plants[0], zd, np.geomspace(1.0, MARGIN_SEARCH_TOP, 121))
        margin = math.inf if sweep.all_stable else 20.0 * math.log10(sweep.max_stable_gain)
    out = [SetEvaluation(damping[i], stable[i], radius[i], margin) for i in range(factors.size)]
    return out[0] if gains is None else out
