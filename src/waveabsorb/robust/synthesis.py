"""Designing a controller: the weighted wave design, its rational fit, and a robust objective.

:func:`design_controller` runs the steps a user states with ``waveabsorb design``:

1. the weighted, fixed-part-aware scattering design at the root junction (collocated or with
   the sensor offset), per frequency (:func:`waveabsorb.waves.weighted.weighted_design`);
2. the fit of its designed part ``C_d = C_tot / P_f`` by a stable, minimum-phase rational
   function of the chosen order (:func:`waveabsorb.controllers.fit.fit_rational`); the
   implemented controller is ``C = C_d · F`` (``F`` the sensor filter, kept);
3. optionally an objective, searched over the fit's gain and root sections (every candidate
   stable and minimum phase by construction, :func:`~waveabsorb.controllers.fit.sections_zpk`):

   * ``max-damping``: maximize the worst, over the model set (:mod:`~waveabsorb.robust.models`)
     and over modes 1..k, of ζ_i / target_i, subject to every loop of the set stable and the
     nominal loop stable at every factor up to twice the gain (a 6 dB gain margin; other
     margins up to 10^(g/20)). SciPy's ``differential_evolution`` with a fixed seed, the fit in the
     initial population: the objective is a minimum over modes and models, so it is not
     differentiable where the worst mode changes and is flat where a mode cannot be moved;
     a population search needs neither a gradient nor a smooth surrogate and is reproducible
     with its seed. A tenth of the mean ratio (each capped at 1) is added so the search has a
     slope where the worst mode does not move.
   * ``absorbed-power``: minimize the mean shortfall, over the band, of the absorbed fraction
     of incident wave power from the per-frequency optimum's, on the semi-infinite junction
     with the fixed part; Nelder–Mead from the fit (deterministic; the shortfall's ``max(0,
     ·)`` has no gradient at zero).

Then the controller is evaluated on the set: poles of every loop, the nominal gain margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from waveabsorb.controllers.fit import (
    DAMPING_BOUNDS,
    RationalFit,
    fit_rational,
    parameter_bounds,
    sections_zpk,
)
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.models import (
    GAIN_MARGIN_PROBE,
    ModelSet,
    SetEvaluation,
    evaluate_on_set,
    model_set,
)
from waveabsorb.waves.weighted import FixedPart, Weight, WeightedDesign, weighted_design

OBJECTIVES: tuple[str, ...] = ("none", "max-damping", "absorbed-power")
DEFAULT_TARGETS = (0.037, 0.01, 0.01)
"""Issue 15's targets: mode 1 at the thesis' lab ζ (Table 4), modes 2 and 3 at ζ = 0.01."""
MAX_DESIGN_ORDER = 32
MARGIN_PROBES = 15
"""Gain factors, 1 to the margin's, at which the nominal loop must be stable during a search."""
SEARCH_HALF_WIDTH = 4.0
"""The search box: each log-parameter of the fit ± 4 (a factor e⁴ ≈ 55 in a root's scale)."""


@dataclass(frozen=True)
class DesignSpec:
    """What ``waveabsorb design`` asks for (every field checked when built).

    Attributes
    ----------
    fmin_hz, fmax_hz, points
        Design and fit band (Hz) and its log-spaced points.
    reflected, effort
        Weights on the reflected waves and the normalized effort (``None``: no effort term).
    filter_cutoff_rad_s, ts_s, delay_s
        The fixed part: the sensor filter (rad/s; ``None`` for none), the sampling period
        (s; the ZOH and the loop's T) and a computation delay (s).
    sensor_offset_m
        Sensor offset (m) outboard of the actuator, at most the patch element's length.
    order
        Order of the fitted designed part, 1 … 32.
    objective
        One of :data:`OBJECTIVES`.
    modes, targets, gain_margin_db
        ``max-damping``: modes 1..k, their ζ targets, and the nominal gain margin (dB).
    vary
        The model set's ``NAME=SPEC`` texts (``None``: the default set).
    seed, maxiter, popsize
        The search's seed and size.
    fit_root_top
        Top of the fit's root band as a fraction of Nyquist (0.8: matched mapping faithful;
        up to 0.98).
    """

    fmin_hz: float = 0.3
    fmax_hz: float = 8.0
    points: int = 60
    reflected: Weight = field(default_factory=Weight)
    effort: Weight | None = None
    filter_cutoff_rad_s: float | None = 30.0
    ts_s: float = 0.01
    delay_s: float = 0.0
    sensor_offset_m: float = 0.0
    order: int = 4
    objective: str = "none"
    modes: int = 3
    targets: tuple[float, ...] = DEFAULT_TARGETS
    gain_margin_db: float = 6.0
    vary: tuple[str, ...] | None = None
    seed: int = 0
    maxiter: int = 60
    popsize: int = 12
    fit_root_top: float = 0.8

    def __post_init__(self) -> None:
        from waveabsorb._checks import check_count, check_positive

        check_positive(self.fmin_hz, "fmin_hz", "Hz")
        check_positive(self.fmax_hz, "fmax_hz", "Hz")
        if not self.fmin_hz < self.fmax_hz:
            raise ValueError(f"fmin_hz ({self.fmin_hz:g}) must be below fmax_hz ({self.fmax_hz:g})")
        check_positive(self.ts_s, "ts_s", "s")
        if 2 * math.pi * self.fmax_hz >= math.pi / self.ts_s:
            raise ValueError(
                f"fmax_hz = {self.fmax_hz:g} Hz is not below the Nyquist frequency "
                f"{0.5 / self.ts_s:g} Hz of ts_s = {self.ts_s:g} s"
            )
        check_count(self.order, "order", 1, MAX_DESIGN_ORDER)
        check_count(self.points, "points", 2 * self.order + 1, 2000)
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES} (got {self.objective!r})")
        check_count(self.modes, "modes", 1, 16)
        targets = tuple(float(t) for t in self.targets)
        if len(targets) < self.modes:  # the last target holds for the remaining modes
            targets = (*targets, *[targets[-1]] * (self.modes - len(targets)))
        object.__setattr__(self, "targets", targets[: self.modes])
        for t in self.targets:
            if not (math.isfinite(t) and 0 < t < 1):
                raise ValueError(f"damping targets must lie in (0, 1) (got {t!r})")
        check_positive(self.gain_margin_db, "gain_margin_db", "dB")
        check_count(self.seed, "seed", 0)
        check_count(self.maxiter, "maxiter", 1, 10_000)
        check_count(self.popsize, "popsize", 2, 200)
        if not 0.1 <= self.fit_root_top <= 0.98:
            raise ValueError(f"fit_root_top must lie in [0.1, 0.98] (got {self.fit_root_top!r})")
        FixedPart(self.filter_cutoff_rad_s, ts_s=self.ts_s, delay_s=self.delay_s)

    @property
    def fixed_part(self) -> FixedPart:
        """The sensor filter as the loop runs it (digital, matched at T), the ZOH, the delay."""
        return FixedPart(self.filter_cutoff_rad_s, ts_s=self.ts_s, delay_s=self.delay_s,
                         digital_filter=True)  # fmt: skip

    @property
    def omega_rad_s(self) -> np.ndarray:
        return 2 * math.pi * np.geomspace(self.fmin_hz, self.fmax_hz, self.points)

    @property
    def root_band_rad_s(self) -> tuple[float, float]:
        """Where the designed part's roots may lie (rad/s): a decade below the band, and up
        to a decade above it but below ``fit_root_top`` × Nyquist (0.8: where matched
        pole–zero mapping keeps a root's response; a root beyond Nyquist aliases)."""
        omega = self.omega_rad_s
        top = self.fit_root_top * math.pi / self.ts_s
        return float(omega[0] / 10.0), float(min(omega[-1] * 10.0, top))

    @property
    def search_root_band_rad_s(self) -> tuple[float, float]:
        """The search's root band (rad/s): as the fit's, but up to 0.98 × Nyquist. The search
        judges each candidate on the sampled loops themselves, so a root near Nyquist (where
        matched mapping is no longer faithful to the continuous response) is judged by what
        it does, and it is what reaches the modes just below Nyquist."""
        return self.root_band_rad_s[0], float(0.98 * math.pi / self.ts_s)


@dataclass(frozen=True)
class SearchResult:
    """The objective's search: what was run and what it reached."""

    objective: str
    optimizer: str
    value: float
    evaluations: int
    seed: int
    start_value: float
    parameters: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """The found ``[log|g|, sections…]`` (:func:`~waveabsorb.controllers.fit.sections_zpk`)."""


@dataclass(frozen=True)
class ControllerDesign:
    """Everything :func:`design_controller` produced.

    Attributes
    ----------
    spec
        The request.
    wave
        The per-frequency weighted design (the bound ``wave.sigma_max``).
    fit
        The rational fit of the designed part.
    fit_sigma_max
        The weighted σ̄ the fitted controller achieves on the band (≥ the bound).
    designed_part
        ``C_d`` after the objective (the fit if none).
    controller
        The implemented ``C = C_d · F`` (N·m/rad, continuous).
    search
        The objective's search, or ``None``.
    models
        The model set.
    evaluation
        ``controller`` on the set (modes 1..k, stability, nominal gain margin).
    """

    spec: DesignSpec
    wave: WeightedDesign
    fit: RationalFit
    fit_sigma_max: float
    designed_part: Zpk
    controller: Zpk
    search: SearchResult | None
    models: ModelSet
    evaluation: SetEvaluation

    @property
    def predicted_stable(self) -> bool:
        return self.evaluation.all_stable


def _sampled(controller: Zpk, dt: float, omega: np.ndarray) -> np.ndarray:
    """The controller's response as the sampled loop runs it (matched at ``dt``)."""
    from waveabsorb.robust.models import discrete_controller

    return discrete_controller(controller, dt).frequency_response(omega)


def _filter_zpk(cutoff_rad_s: float | None) -> Zpk | None:
    from waveabsorb.controllers.laws import low_pass

    return None if cutoff_rad_s is None else low_pass(cutoff_rad_s)


def _total(designed: Zpk, cutoff_rad_s: float | None) -> Zpk:
    f = _filter_zpk(cutoff_rad_s)
    return designed if f is None else designed * f


def damping_score(
    evaluation: SetEvaluation, targets: tuple[float, ...], nominal_margin_ok: bool
) -> float:
    """The ``max-damping`` value to minimize: ``−(worst ratio + 0.1·mean capped ratio)`` for
    a feasible loop, ``1 + excess spectral radius`` (> 0) for an infeasible one."""
    if not (evaluation.all_stable and nominal_margin_ok):
        return 1.0 + float(np.nanmax(np.abs(evaluation.spectral_radius) - 1.0).clip(0.0))
    ratio = evaluation.damping_ratios / np.asarray(targets)[None, :]
    if not np.all(np.isfinite(ratio)):
        return 1.0
    return -float(np.min(ratio) + 0.1 * np.mean(np.minimum(ratio, 1.0)))


def _max_damping(spec: DesignSpec, models: ModelSet, fit: RationalFit, start=None):
    from scipy.optimize import differential_evolution

    probe = 10 ** (spec.gain_margin_db / 20.0)
    if spec.gain_margin_db == 6.0:  # "6 dB" as the thesis' rule means it: half the limit
        probe = GAIN_MARGIN_PROBE
    # Stable at every factor from 1 to the probe, not just at its ends: a conditionally
    # stable loop can be stable at 1 and at 2 and unstable between (a 0.04 dB margin found
    # so by a direct search); the reported margin is the true one (``margins``).
    probes = np.geomspace(1.0, probe, MARGIN_PROBES)[1:]
    count = [0]

    def objective(x: np.ndarray) -> float:
        count[0] += 1
        try:
            c = _total(sections_zpk(x, spec.order, fit.sign), spec.filter_cutoff_rad_s)
            at_one = evaluate_on_set(models, c, spec.modes, margins=False)
            nominal = evaluate_on_set(
                ModelSet(models.names, models.values[:1], models.plants[:1], models.dt,
                         models.elastic_frequencies_hz), c, spec.modes, gains=probes,
            )  # fmt: skip
        except ValueError:
            return 10.0
        margin_ok = all(bool(e.stable[0]) for e in nominal)
        return damping_score(at_one, spec.targets, margin_ok)

    x0 = fit.parameters
    # Lightly damped controller poles are allowed here (unlike in the fit): every candidate's
    # loops are checked for stability on the whole set, so a resonance cannot hide.
    lower, upper = parameter_bounds(spec.order, *spec.search_root_band_rad_s, DAMPING_BOUNDS[0])
    bounds = [(max(lo, v - SEARCH_HALF_WIDTH), min(hi, v + SEARCH_HALF_WIDTH))
              for v, lo, hi in zip(x0, lower, upper, strict=True)]  # fmt: skip
    bounds[0] = (x0[0] - 2 * SEARCH_HALF_WIDTH, x0[0] + SEARCH_HALF_WIDTH)  # gain: mostly down
    if start is not None:  # a previous search's result (e.g. along a trade-off curve)
        lo, hi = np.array(bounds).T
        x0 = np.clip(np.asarray(start, dtype=float), lo, hi)
    start_value = objective(x0)
    result = differential_evolution(
        objective, bounds, x0=x0, seed=spec.seed, maxiter=spec.maxiter, popsize=spec.popsize,
        tol=1e-10, polish=False, updating="immediate",
    )  # fmt: skip
    # The population holds the start, but in DE's unit-cube scaling: keep the start itself
    # when nothing beat it (not a rounding of it).
    best_x, best = (result.x, float(result.fun)) if result.fun < start_value else (x0, start_value)
    if best >= 0.0:
        raise ValueError(
            "objective max-damping is infeasible: no controller of order "
            f"{spec.order} found stable on every model of the set with a nominal gain margin "
            f"of {spec.gain_margin_db:g} dB (try a larger --order, a smaller set or margin)"
        )
    search = SearchResult("max-damping", "scipy differential_evolution", -best, count[0],
                          spec.seed, -start_value, np.array(best_x, dtype=float))  # fmt: skip
    return sections_zpk(best_x, spec.order, fit.sign), search


def _absorbed_power(spec: DesignSpec, wave: WeightedDesign, fit: RationalFit):
    from scipy.optimize import minimize

    from waveabsorb.waves.power import absorbed_fraction

    omega, fixed = wave.omega_rad_s, wave.fixed
    total = wave.total[:, 0, 0]
    args = (wave.junction, wave.medium, omega)
    best = absorbed_fraction(*args, lambda s: total, offset_m=wave.offset_m)
    count = [0]

    def shortfall(x: np.ndarray) -> float:
        count[0] += 1
        values = _sampled(sections_zpk(x, spec.order, fit.sign), spec.ts_s, omega) * fixed
        got = absorbed_fraction(*args, lambda s: values, offset_m=wave.offset_m)
        return float(np.mean(np.maximum(best - got, 0.0)))

    start = shortfall(fit.parameters)
    result = minimize(
        shortfall,
        fit.parameters,
        method="Nelder-Mead",
        options={"maxiter": 40 * spec.maxiter, "xatol": 1e-8, "fatol": 1e-12},
    )
    x = result.x if result.fun <= start else fit.parameters
    value = min(float(result.fun), start)
    search = SearchResult("absorbed-power", "scipy Nelder-Mead", value, count[0], 0, start, x)
    return sections_zpk(x, spec.order, fit.sign), search


def _patch_junction(root: str):
    """The root junction the patch makes, with its sensor reading an angle (θ, as the loop's
    plant does): a clamped, pinned or hub root is the thesis junction (see
    :func:`~waveabsorb.waves.junction.root_junction`)."""
    from waveabsorb.waves.junction import free_moment_junction, thesis_junction

    if root in ("clamped", "pinned", "hub"):
        return thesis_junction("angle")
    if root == "free":
        return free_moment_junction("angle")
    raise ValueError(f"a {root} root holds the rotation: the patch's moment cannot act there")


def design_controller(
    beam, spec: DesignSpec, experiment=None, start: np.ndarray | None = None
) -> ControllerDesign:
    """Run the design of :class:`DesignSpec` for ``beam`` (module docstring).

    Parameters
    ----------
    beam
        The beam; its root junction is designed for, its hub loop evaluated (it needs a patch).
    spec
        The request.
    experiment
        The experiment's settings (hub, hardware; default: the thesis').
    start
        ``max-damping``: the search's starting parameters instead of the fit's (e.g. a
        previous :attr:`SearchResult.parameters`, to follow a trade-off curve), clipped to
        the search box.

    Returns
    -------
    ControllerDesign
    """
    from waveabsorb.waves.basis import WaveMedium
    from waveabsorb.waves.noncollocated import check_offset
    from waveabsorb.waves.weighted import weighted_sigma

    if beam.patch is None:
        raise ValueError("the design needs a beam with a patch (the sensor/actuator pair)")
    lengths = beam.element_lengths_m
    element = float(sum(lengths[beam.patch.start_node : beam.patch.end_node]))
    offset = check_offset(spec.sensor_offset_m, element)
    junction = _patch_junction(beam.root)
    medium = WaveMedium.from_beam(beam)
    wave = weighted_design(
        junction, medium, spec.omega_rad_s, reflected=spec.reflected, effort=spec.effort,
        fixed=spec.fixed_part, offset_m=offset,
    )  # fmt: skip
    fit = fit_rational(wave.omega_rad_s, wave.designed[:, 0, 0], spec.order,
                       root_band_rad_s=spec.root_band_rad_s, dt=spec.ts_s)  # fmt: skip
    achieved = weighted_sigma(wave, _sampled(fit.zpk, spec.ts_s, wave.omega_rad_s) * wave.fixed)
    models = model_set(beam, spec.vary, spec.ts_s, experiment)
    if spec.modes > models.elastic_frequencies_hz.size:
        raise ValueError(
            f"modes = {spec.modes}, but the loop has {models.elastic_frequencies_hz.size} "
            "elastic modes"
        )
    designed, search = fit.zpk, None
    if spec.objective == "max-damping":
        designed, search = _max_damping(spec, models, fit, start)
    elif spec.objective == "absorbed-power":
        designed, search = _absorbed_power(spec, wave, fit)
    controller = _total(designed, spec.filter_cutoff_rad_s)
    evaluation = evaluate_on_set(models, controller, spec.modes)
    return ControllerDesign(
        spec, wave, fit, float(np.max(achieved)), designed, controller, search, models,
        evaluation,
    )  # fmt: skip
