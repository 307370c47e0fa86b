"""A design's robustness card: how far each thing a rig gets wrong can go before the loop
goes unstable — Young's modulus, the tip mass, the sampling clock, the loop gain, the
computation delay — one axis at a time, around the nominal loop.

Each limit is found the same way: the loop is closed at evenly spaced points from the
nominal value to the edge of the search range; at the first unstable point the boundary is
bisected between it and the last stable one. The limit is therefore the edge of the
interval around nominal on which every *sampled* point is stable (a narrow unstable pocket
between two points can be missed; :data:`AXIS_POINTS` sets the resolution), and a limit at
the search range's edge means "stable to there at least".

The loops are the emulated experiment's (the hub beam, every mode, ZOH at T: the design
set's, :mod:`waveabsorb.robust.models`). A clock error keeps the controller's coefficients
(computed for T) and samples the plant at T′; a loop-gain error scales the controller; a
computation delay holds the output from kT + τ (the plant's exact delayed ZOH).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.zpk import Zpk

AXIS_POINTS = 16
"""Points from nominal to each edge of the search range before the bisection."""
BISECTIONS = 10
"""Bisection steps at the first unstable point: the limit to 2⁻¹⁰ of the point spacing."""
SEARCH = {
    "youngs_modulus_factor": (0.5, 1.5),
    "tip_mass_factor": (0.5, 1.5),
    "sample_period_factor": (0.8, 1.2),
    "loop_gain_db": (-40.0, 40.0),
    "delay_periods": (0.0, 3.0),
}
"""The search range of each axis (factors of nominal; dB; sampling periods)."""


@dataclass(frozen=True)
class AxisLimit:
    """The stable interval around nominal along one axis.

    Attributes
    ----------
    name
        The axis (a key of :data:`SEARCH`).
    nominal
        Its nominal value (1 for a factor, 0 dB, 0 periods).
    low, high
        The interval's ends; an end equal to the search range's means stable to there.
    searched
        The search range ``(low, high)``.
    """

    name: str
    nominal: float
    low: float
    high: float
    searched: tuple[float, float]

    @property
    def bounded_low(self) -> bool:
        """An instability was found below nominal."""
        return self.low > self.searched[0]

    @property
    def bounded_high(self) -> bool:
        """An instability was found above nominal."""
        return self.high < self.searched[1]


@dataclass(frozen=True)
class RobustnessCard:
    """The stability limits of one controller along each axis, over a set of loops.

    Attributes
    ----------
    limits
        One :class:`AxisLimit` per axis searched.
    dt
        The controller's design sampling period (s).
    set_names, set_values
        The set every axis value is checked on: its parameters and its loops
        ``(n_loops, n_parameters)`` (row 0 the nominal). Along an axis that is one of the
        set's parameters, the other parameters take the set's values.
    """

    limits: tuple[AxisLimit, ...]
    dt: float
    set_names: tuple[str, ...] = ()
    set_values: np.ndarray | None = None

    def limit(self, name: str) -> AxisLimit:
        """The limit of the axis ``name``."""
        for axis in self.limits:
            if axis.name == name:
                return axis
        raise ValueError(f"name must be one of {[a.name for a in self.limits]} (got {name!r})")


def _edge(stable: Callable[[float], bool], nominal: float, edge: float) -> float:
    """The last value towards ``edge`` before the first unstable sampled point, bisected."""
    last = nominal
    for value in np.linspace(nominal, edge, AXIS_POINTS + 1)[1:]:
        if not stable(float(value)):
            good, bad = last, float(value)
            for _ in range(BISECTIONS):
                middle = 0.5 * (good + bad)
                good, bad = (middle, bad) if stable(middle) else (good, middle)
            return good
        last = float(value)
    return float(edge)


def _axis(name: str, stable: Callable[[float], bool], nominal: float) -> AxisLimit:
    low, high = SEARCH[name]
    return AxisLimit(name, nominal, _edge(stable, nominal, low), _edge(stable, nominal, high),
                     (low, high))  # fmt: skip


AXIS_PARAMETERS = {
    "youngs_modulus_factor": "youngs_modulus_pa",
    "tip_mass_factor": "lumped_masses[0].mass_kg",
}
"""The axes that scale a beam parameter, and the parameter."""


def robustness_card(
    beam,
    controller: Zpk,
    experiment=None,
    axes: tuple[str, ...] | None = None,
    vary: tuple[str, ...] | None = (),
    points: int = 2,
) -> RobustnessCard:
    """The stability limits of the discrete ``controller`` on ``beam``'s hub loops.

    Parameters
    ----------
    beam
        The configured beam (a patch; a lumped tip mass for that axis).
    controller
        The discrete controller C(z) (N·m/rad) as it runs, at its design period ``dt``.
    experiment
        :class:`~waveabsorb.experiment.hardware.ExperimentSettings` (default: the thesis').
    axes
        The axes to search (keys of :data:`SEARCH`); default all the beam has.
    vary
        The set every axis value must be stable on, as ``--vary`` specs of beam parameters
        (``None``: the design set, E × [0.85, 1.05] × tip mass × [0.9, 1.1]; ``()``: the
        nominal loop alone).
    points
        Values per set parameter (a tensor grid; 2: the corners), with the nominal.

    Returns
    -------
    RobustnessCard

    Raises
    ------
    ValueError
        A continuous controller, an unknown axis, or a set loop unstable at nominal.
    """
    import itertools

    from waveabsorb._checks import check_count
    from waveabsorb.loop.sweep import batched_analysis
    from waveabsorb.robust.models import _uncertain, set_of
    from waveabsorb.robust.uncertainty import nominal_value

    if not controller.is_discrete:
        raise ValueError("controller must be discrete (the one that runs, at its dt)")
    check_count(points, "check_points", 2)
    dt = float(controller.dt)
    names = tuple(SEARCH) if axes is None else tuple(axes)
    unknown = [n for n in names if n not in SEARCH]
    if unknown:
        raise ValueError(f"axes must be among {tuple(SEARCH)} (got {unknown[0]!r})")
    if not beam.lumped_masses:
        names = tuple(n for n in names if n != "tip_mass_factor")
    uncertain = _uncertain(beam, vary, dt) if vary != () else []
    set_names = tuple(u.name for u in uncertain) or ("youngs_modulus_pa",)
    loop = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": dt, "delay_s": 0.0}
    nominal = [nominal_value(beam, n, loop) for n in set_names]
    grids = [np.linspace(*u.support(), points) for u in uncertain]
    corners = list(itertools.product(*grids)) if uncertain else []
    rows = np.array([nominal, *corners], dtype=float)

    def all_stable(rows_: np.ndarray, period: float, zpk: Zpk, gain: float = 1.0,
                   delay_s: float | None = None) -> bool:  # fmt: skip
        # delay_s None: the rig's own (its hardware's computation delay).
        for row in rows_:
            if delay_s is not None:
                plant = _delayed(beam, set_names, row, period, delay_s, experiment)
            else:
                plant = set_of(beam, set_names, [row], period, experiment).plants[0]
            if not batched_analysis(plant, zpk, np.array([gain])).stable[0]:
                return False
        return True

    if not all_stable(rows, dt, controller):
        raise ValueError("a loop of the set is unstable at nominal: it has no stability limits")

    def on_beam(axis: str) -> Callable[[float], bool]:
        parameter = AXIS_PARAMETERS[axis]
        base = nominal_value(beam, parameter, loop)
        # The axis' parameter replaces the set's own (its other parameters keep theirs).
        others = [i for i, n in enumerate(set_names) if n != parameter]
        axis_names = (*(set_names[i] for i in others), parameter)
        others_rows = np.unique(rows[:, others], axis=0) if others else np.zeros((1, 0))

        def stable(factor: float) -> bool:
            full = np.hstack([others_rows, np.full((len(others_rows), 1), base * factor)])
            for row in full:
                plant = set_of(beam, axis_names, [row], dt, experiment).plants[0]
                if not batched_analysis(plant, controller, np.array([1.0])).stable[0]:
                    return False
            return True

        return stable

    def clock(factor: float) -> bool:
        period = dt * factor
        return all_stable(rows, period, Zpk(controller.zeros, controller.poles,
                                            controller.gain, period))  # fmt: skip

    searches = {
        "sample_period_factor": (clock, 1.0),
        "loop_gain_db": (lambda db: all_stable(rows, dt, controller, 10.0 ** (db / 20.0)), 0.0),
        "delay_periods": (
            lambda k: all_stable(rows, dt, controller, delay_s=k * dt),
            _hardware_delay(experiment) / dt,
        ),
    }
    for axis in AXIS_PARAMETERS:
        if axis in names:
            searches[axis] = (on_beam(axis), 1.0)
    limits = tuple(_axis(name, *searches[name]) for name in names)
    return RobustnessCard(limits, dt, tuple(u.name for u in uncertain),
                          rows if uncertain else None)  # fmt: skip


def _hardware_delay(experiment) -> float:
    """The rig's own computation delay (s): the delay axis' nominal."""
    from waveabsorb.experiment.hardware import ExperimentSettings

    settings = ExperimentSettings() if experiment is None else experiment
    return float(settings.hardware.computation_delay_s)


def _delayed(beam, names, row, dt: float, delay_s: float, experiment):
    """The hub loop's plant at T with exactly the computation delay ``delay_s``."""
    from waveabsorb.experiment.rig import build_rig
    from waveabsorb.robust.members import sampled
    from waveabsorb.robust.models import _beam_with, _settings

    rig = build_rig(_beam_with(beam, names, row), _settings(dt, experiment), sweep=False)
    return sampled(rig, dt, delay_s)


def design_card(beam, design, experiment=None) -> RobustnessCard:
    """The card of a ``design --objective max-damping`` result: its controller as it runs
    (matched pole–zero at the design's T) over its set's beam parameters; the loop
    dimensions of the set (delay, clock, gain) are the card's own axes.

    Parameters
    ----------
    beam
        The configured beam.
    design
        A :class:`~waveabsorb.robust.synthesis.ControllerDesign`.
    experiment
        The experiment's settings the design set was built with.
    """
    from waveabsorb.robust.members import LOOP_DIMENSIONS
    from waveabsorb.robust.models import discrete_controller

    vary = design.spec.vary
    if vary is not None:
        vary = tuple(text for text in vary if text.split("=", 1)[0].strip() not in LOOP_DIMENSIONS)
    controller = discrete_controller(design.controller, design.spec.ts_s)
    return robustness_card(beam, controller, experiment, vary=vary)


def experiment_cards(
    beam, designed=None, experiment=None, laws: tuple[str, ...] = ("sqrt-filter",), **options
) -> dict[str, RobustnessCard]:
    """The cards of the experiment's ``laws`` at their 6-dB gains and, when given, of a
    designed controller (a :class:`~waveabsorb.controllers.designed.DesignedController`,
    matched at the rig's T, labelled by its file), over the design set: label → card.
    ``options`` are :func:`robustness_card`'s (``axes``, ``vary``, ``points``)."""
    from waveabsorb.experiment.rig import _controller_zpk, build_rig
    from waveabsorb.robust.models import discrete_controller

    rig = build_rig(beam, experiment)
    controllers = {}
    for law in laws:
        gain = rig.gains[law]
        controllers[f"{law} (gain {gain:.3g})"] = _controller_zpk(rig, law) * gain
    if designed is not None:
        label = designed.source or "designed"
        controllers[label] = discrete_controller(designed.zpk, rig.hardware.dt)
    options.setdefault("vary", None)
    return {label: robustness_card(beam, zpk, experiment, **options)
            for label, zpk in controllers.items()}  # fmt: skip


def end_text(value: float, bounded: bool, number: str) -> str:
    """An interval's end as text (``number`` its formatted value): marked where the search
    range ended with every loop still stable."""
    return number if bounded else f"{number} (search edge)"
