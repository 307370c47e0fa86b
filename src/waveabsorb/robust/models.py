"""The model set a controller is designed over, and the evaluation of a controller on it.

The set is the emulated experiment's loop (the beam on the simulator's hub, every mode the
model has, actuator → sensor, zero-order hold at T; :meth:`Rig.analysis_plant
<waveabsorb.experiment.rig.Rig.analysis_plant>`) for the nominal beam and for every corner
of the uncertain parameters' supports (``--vary`` specs, :mod:`~waveabsorb.robust.uncertainty`).
The default set is the one of issue 15's acceptance: Young's modulus × [0.85, 1.05] (which
covers the lab beam's 0.95 Hz) × the tip mass × [0.9, 1.1]: four corners and the nominal.

Beside the beam, a set may vary the implementation (:mod:`~waveabsorb.robust.members`):
the computation delay ``delay_s``, the clock ``ts_s`` (the plant sampled at T′, the
controller's coefficients those of T) and the loop gain ``loop_gain_db``. A member is then a
sampled plant, a gain factor and its own T′ (its ζ from s = ln λ / T′). Each distinct beam
gets one modal analysis, whatever the loop dimensions ask of it.

A controller is the continuous C(s) (N·m/rad, filter included), realized by matched
pole–zero at T as every law of the experiment; each member's loop is closed by the batched
analysis of :mod:`waveabsorb.loop.sweep` (the same poles as :func:`~waveabsorb.loop.poles.analyse`).

The loops keep every mode the finite-element model has (:data:`~waveabsorb.experiment.rig.
MAX_RIG_MODES` is above the hub beam's degrees of freedom): no mode is truncated, so no
residual term is needed (:attr:`ModelSet.modes_retained`, :attr:`ModelSet.fe_dof`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from waveabsorb.modal.description import ModalDescription
from waveabsorb.robust.members import (
    check_dimensions,
    parse_dimension,
    sampled,
    split_row,
)
from waveabsorb.robust.set_evaluation import (  # noqa: F401  (re-exported)
    COARSE_MARGIN_GAINS,
    MARGIN_SEARCH_TOP,
    SetEvaluation,
    discrete_controller,
    evaluate_on_set,
)
from waveabsorb.robust.uncertainty import Uncertain, parse_uncertain

MAX_SET_PARAMETERS = 12
"""At most 12 parameters: a modal model's frequencies and damping of six modes; the check's
grid is then the box's 4,096 vertices (:data:`MAX_GRID_MODELS`)."""
ALL_CORNERS = 7
"""Up to 7 parameters the set holds every corner (2⁷ = 128 loops, each closed at every
evaluation of the search); beyond, the two extreme corners and the 2d corners next to them
(one parameter flipped), and the check's worst loops join the set in the design–check
rounds (:mod:`~waveabsorb.robust.refine`)."""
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
        The controller's sampling period T (s); a member sampled at another T′ has it as
        its plant's ``dt``.
    elastic_frequencies_hz
        Nominal elastic natural frequencies (Hz).
    gains
        ``(n_models,)`` loop-gain factors (linear; ``None``: all 1).
    fe_dof
        Degrees of freedom of the nominal beam's finite-element model (0: not recorded).
    """

    names: tuple[str, ...]
    values: np.ndarray
    plants: tuple
    dt: float
    elastic_frequencies_hz: np.ndarray
    gains: np.ndarray | None = None
    fe_dof: int = 0

    @property
    def n_models(self) -> int:
        return len(self.plants)

    @property
    def loop_gains(self) -> np.ndarray:
        """``(n_models,)`` loop-gain factors."""
        return np.ones(self.n_models) if self.gains is None else np.asarray(self.gains)

    @property
    def periods(self) -> np.ndarray:
        """``(n_models,)`` each member's sampling period T′ (s)."""
        return np.array([float(p.dt) for p in self.plants])

    @property
    def delays(self) -> np.ndarray:
        """``(n_models,)`` each member's computation delay (s)."""
        return np.array([float(p.delay_s) for p in self.plants])

    @property
    def modes_retained(self) -> int:
        """Modes of the nominal loop (rigid rotation included)."""
        return int(self.plants[0].n_modes)

    def subset(self, indices) -> ModelSet:
        """The members ``indices``."""
        idx = [int(i) for i in np.atleast_1d(indices)]
        return replace(self, values=self.values[idx], plants=tuple(self.plants[i] for i in idx),
                       gains=self.loop_gains[idx])  # fmt: skip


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


def _loop_settings(dt: float, delay_s: float = 0.0) -> dict[str, float]:
    """The loop settings ``--vary`` specs are read against (nominal T and delay)."""
    return {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": dt, "delay_s": delay_s}


def _uncertain(
    beam, vary: tuple[str, ...] | None, dt: float, implementation: bool = False,
    delay_s: float = 0.0,
) -> list[Uncertain]:  # fmt: skip
    """The set's parameters; ``implementation``: the loop dimensions of
    :mod:`~waveabsorb.robust.members` are allowed too (else only the beam varies)."""
    modal = isinstance(beam, ModalDescription)
    if modal and vary is None:
        raise ValueError(
            "vary: a modal model's design set has no default: give --vary (e.g. "
            "frequency_hz=±20% and damping_ratio=0.0002:0.02)"
        )
    specs = default_vary(beam) if vary is None else tuple(vary)
    if modal:  # NAME of a per-mode parameter is NAME[k] for every mode
        from waveabsorb.robust.modal_parameters import expand_per_mode

        specs = tuple(one for text in specs for one in expand_per_mode(text, beam))
    loop = _loop_settings(dt, delay_s)
    read = parse_dimension if implementation else parse_uncertain
    uncertain: list[Uncertain] = [read(text, beam, loop) for text in specs]
    names = tuple(u.name for u in uncertain)
    if len(set(names)) != len(names):
        raise ValueError(f"vary names a parameter twice ({', '.join(names)})")
    if len(names) > MAX_SET_PARAMETERS:
        raise ValueError(f"vary: at most {MAX_SET_PARAMETERS} parameters (got {len(names)})")
    if implementation:
        check_dimensions(uncertain, dt)
        return uncertain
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


def set_of(
    beam, names: tuple[str, ...], rows, dt: float, experiment=None, delay_s: float = 0.0
) -> ModelSet:
    """The hub loops of ``beam`` with the parameters ``names`` set to each row of ``rows``
    (``(n_models, n_parameters)``; row 0 is taken as the nominal). ``names`` may hold the
    loop dimensions (:mod:`~waveabsorb.robust.members`); ``delay_s`` is the delay of the
    rows that do not vary it (0: the rig's own, ``[experiment.hardware]
    computation_delay_s``)."""
    if isinstance(beam, ModalDescription):  # its own loops, no rig
        return _modal_set(beam, names, rows, dt, delay_s)
    from waveabsorb.experiment.rig import build_rig

    settings = _settings(dt, experiment)
    delay_s = delay_s or float(settings.hardware.computation_delay_s)
    rows = np.asarray(rows, dtype=float).reshape(-1, len(names))
    plants, gains, rigs = [], [], {}
    frequencies, dof = None, 0
    for row in rows:
        beam_names, beam_values, period, delay, gain = split_row(names, row, dt, delay_s)
        rig = rigs.get(beam_values)
        if rig is None:  # one modal analysis per distinct beam
            rig = build_rig(_beam_with(beam, beam_names, beam_values), settings, sweep=False)
            rigs[beam_values] = rig
        plants.append(sampled(rig, period, delay))
        gains.append(gain)
        if frequencies is None:
            frequencies, dof = rig.elastic_frequencies_hz, int(rig.modal.fe.n_dof)
    return ModelSet(tuple(names), rows, tuple(plants), float(dt), np.asarray(frequencies),
                    np.array(gains), dof)  # fmt: skip


def _modal_set(model, names: tuple[str, ...], rows, dt: float, delay_s: float) -> ModelSet:
    """The loops of a modal model (first input → first output, every mode, ZOH at each
    member's T′ with its delay) with ``names`` set to each row."""
    from waveabsorb.plant.described import described_plant
    from waveabsorb.plant.sampled import discretize_plant
    from waveabsorb.robust.modal_parameters import perturbed

    rows = np.asarray(rows, dtype=float).reshape(-1, len(names))
    plants, gains, models = [], [], {}
    for row in rows:
        model_names, model_values, period, delay, gain = split_row(names, row, dt, delay_s)
        plant = models.get(model_values)
        if plant is None:
            member = perturbed(model, model_names, model_values)
            plant = described_plant(member, inputs=("actuator",), outputs=("sensor",))
            models[model_values] = plant
        plants.append(discretize_plant(plant, period, delay_s=delay))
        gains.append(gain)
    omega = model.natural_frequencies_rad_s
    return ModelSet(tuple(names), rows, tuple(plants), float(dt),
                    omega[omega > 0] / (2 * np.pi), np.array(gains), 0)  # fmt: skip


def model_set(
    beam, vary: tuple[str, ...] | None, dt: float, experiment=None, delay_s: float = 0.0
) -> ModelSet:
    """Build the design set (module docstring).

    Parameters
    ----------
    beam
        The configured beam (clamped or hub root, with a patch), or a modal model (its
        first input → first output; :mod:`~waveabsorb.robust.modal_parameters`).
    vary
        ``NAME=SPEC`` texts (``None``: :func:`default_vary`; a modal model has no
        default): beam (or modal) parameters and the loop dimensions ``delay_s``,
        ``ts_s``, ``loop_gain_db`` (:mod:`~waveabsorb.robust.members`).
    dt
        Sampling period T (s) of the loop (the controller's).
    experiment
        :class:`~waveabsorb.experiment.hardware.ExperimentSettings` (default: the thesis').
    delay_s
        The nominal computation delay (s).
    """
    from waveabsorb.robust.members import nominal_row
    from waveabsorb.robust.uncertainty import nominal_value

    uncertain = _uncertain(beam, vary, dt, implementation=True, delay_s=delay_s)
    names = tuple(u.name for u in uncertain)
    loop = _loop_settings(dt, delay_s)
    nominal = nominal_row(names, lambda n: nominal_value(beam, n, loop), dt, delay_s)
    corners = _corners([u.support() for u in uncertain])
    rows = np.array([nominal, *corners], dtype=float).reshape(-1, len(names))
    return set_of(beam, names, rows, dt, experiment, delay_s)


def _corners(supports: list[tuple[float, float]]) -> list[tuple[float, ...]]:
    """The set's corners (:data:`ALL_CORNERS`): all of them, or beyond 7 parameters the
    all-low and all-high corners and each with one parameter flipped (2d + 2)."""
    if len(supports) <= ALL_CORNERS:
        return list(itertools.product(*supports))
    lows, highs = [lo for lo, _ in supports], [hi for _, hi in supports]
    rows = [tuple(lows), tuple(highs)]
    for k in range(len(supports)):
        rows.append(tuple(highs[j] if j == k else lows[j] for j in range(len(supports))))
        rows.append(tuple(lows[j] if j == k else highs[j] for j in range(len(supports))))
    return rows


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
    delay_s: float = 0.0

    def at(self, rows) -> ModelSet:
        """The loops at ``rows`` (``(k, n_parameters)``, clipped to the box)."""
        rows = np.clip(np.atleast_2d(np.asarray(rows, dtype=float)), self.lower, self.upper)
        return set_of(self.beam, self.grid.names, rows, self.grid.dt, self.experiment,
                      self.delay_s)  # fmt: skip


def grid_set(
    beam, vary: tuple[str, ...] | None, dt: float, points: int, experiment=None,
    delay_s: float = 0.0,
) -> ModelSet:  # fmt: skip
    """The tensor grid of the set's box: ``points`` evenly spaced values across each
    parameter's support (``points ** n_parameters`` loops, at most :data:`MAX_GRID_MODELS`).

    The corners alone do not cover the box: as E varies, each mode above Nyquist folds onto
    a frequency that sweeps across the loop's band (elastic mode 6 of the FSS hub beam, 213–237 Hz
    over E × [0.85, 1.05], folds onto 13–37 Hz), so a loop stable at every corner can have an
    aliased mode unstable inside.
    """
    return box_check(beam, vary, dt, points, experiment, delay_s).grid


def box_check(
    beam, vary: tuple[str, ...] | None, dt: float, points: int, experiment=None,
    delay_s: float = 0.0,
) -> BoxCheck:  # fmt: skip
    """:class:`BoxCheck` of the set's box with a ``points``-per-parameter grid."""
    from waveabsorb._checks import check_count

    check_count(points, "check_points", 2)
    uncertain = _uncertain(beam, vary, dt, implementation=True, delay_s=delay_s)
    if points ** len(uncertain) > MAX_GRID_MODELS:
        raise ValueError(
            f"check_points = {points} gives {points ** len(uncertain)} loops over "
            f"{len(uncertain)} parameters (at most {MAX_GRID_MODELS})"
        )
    supports = np.array([u.support() for u in uncertain], dtype=float).reshape(-1, 2)
    axes = [np.linspace(lo, hi, points) for lo, hi in supports]
    rows = np.array(list(itertools.product(*axes)), dtype=float)
    grid = set_of(beam, tuple(u.name for u in uncertain), rows, dt, experiment, delay_s)
    return BoxCheck(grid, supports[:, 0], supports[:, 1], beam, experiment, delay_s)


def extended(models: ModelSet, more: ModelSet, indices) -> ModelSet:
    """``models`` with the loops ``indices`` of ``more`` appended (same parameters)."""
    if more.names != models.names or more.dt != models.dt:
        raise ValueError("the sets must vary the same parameters at the same T")
    idx = [int(i) for i in np.atleast_1d(indices)]
    return replace(
        models,
        values=np.vstack([models.values, more.values[idx]]),
        plants=(*models.plants, *(more.plants[i] for i in idx)),
        gains=np.concatenate([models.loop_gains, more.loop_gains[idx]]),
    )
