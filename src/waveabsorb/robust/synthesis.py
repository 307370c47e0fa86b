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
     and over modes 1..k, of ζ_i / target_i, subject to every loop of the set stable and every
     loop stable at every factor up to twice its own gain factor (a 6 dB gain margin over the
     whole set; other margins up to 10^(g/20)). The set may vary the implementation (computation
     delay, clock, loop gain: :mod:`~waveabsorb.robust.members`). SciPy's
     ``differential_evolution`` with a fixed seed, the fit in the initial population: the
     objective is a minimum over modes and models, so it is not differentiable where the worst
     mode changes and is flat where a mode cannot be moved; a population search needs neither a
     gradient nor a smooth surrogate and is reproducible with its seed. A tenth of the mean ratio
     (each capped at 1) is added so the search has a slope where the worst mode does not move. Its
     best is then refined (``refine_runs``, :mod:`~waveabsorb.robust.epigraph`): the same problem
     as a smooth program, the epigraph of the worst ratio, solved by SLSQP with exact eigenvalue
     derivatives over a digital designed part in z-sections (non-minimum-phase zeros allowed),
     kept when it raises the worst ratio. The population search finds the basin; the gradient
     program climbs it (on the FSS set the worst target ratio goes 0.62 → 1.26 where the
     population search alone stalls).
   * ``absorbed-power``: minimize the mean shortfall, over the band, of the absorbed fraction
     of incident wave power from the per-frequency optimum's, on the semi-infinite junction
     with the fixed part; Nelder–Mead from the fit (deterministic; the shortfall's ``max(0,
     ·)`` has no gradient at zero).

Then the controller is evaluated on the set: poles of every loop, every loop's gain margin
(the nominal's and the least), and on the check grid over the box likewise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.fit import (
    DAMPING_BOUNDS,
    RationalFit,
    fit_rational,
    parameter_bounds,
    sections_zpk,
)
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.modal.description import ModalDescription
from waveabsorb.robust.design_spec import (  # noqa: F401  (re-exported)
    _DE,
    _EPIGRAPH,
    DEFAULT_TARGETS,
    MARGIN_PROBES,
    MAX_DESIGN_ORDER,
    OBJECTIVES,
    SEARCH_HALF_WIDTH,
    DesignSpec,
    SearchResult,
)
from waveabsorb.robust.models import (
    GAIN_MARGIN_PROBE,
    ModelSet,
    SetEvaluation,
    box_check,
    evaluate_on_set,
    model_set,
)
from waveabsorb.waves.weighted import WeightedDesign, weighted_design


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
        The model set (with the loops a ``max-damping`` refinement added from the grid).
    evaluation
        ``controller`` on the set (modes 1..k, stability, every member's gain margin).
    check, check_evaluation
        The check grid over the set's box (:func:`~waveabsorb.robust.models.grid_set`) and
        ``controller`` on it, or ``None`` (``check_points = 0``).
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
    check: ModelSet | None = None
    check_evaluation: SetEvaluation | None = None

    @property
    def predicted_stable(self) -> bool:
        """Stable on every loop of the set and of the check grid."""
        grid = self.check_evaluation
        return self.evaluation.all_stable and (grid is None or grid.all_stable)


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


def damping_score(evaluation: SetEvaluation, targets: tuple[float, ...], margin_ok: bool) -> float:
    """The ``max-damping`` value to minimize: ``−(worst ratio + 0.1·mean capped ratio)`` for
    a feasible loop, ``1 + excess spectral radius`` (> 0) for an infeasible one."""
    if not (evaluation.all_stable and margin_ok):
        return 1.0 + float(np.nanmax(np.abs(evaluation.spectral_radius) - 1.0).clip(0.0))
    ratio = evaluation.damping_ratios / np.asarray(targets)[None, :]
    if not np.all(np.isfinite(ratio)):
        return 1.0
    return -float(np.min(ratio) + 0.1 * np.mean(np.minimum(ratio, 1.0)))


def _max_damping(spec: DesignSpec, models: ModelSet, fit: RationalFit, start=None, box=None):
    from scipy.optimize import differential_evolution

    probe = 10 ** (spec.gain_margin_db / 20.0)
    if spec.gain_margin_db == 6.0:  # "6 dB" as the thesis' rule means it: half the limit
        probe = GAIN_MARGIN_PROBE
    # Stable at every factor from 1 to the probe, not just at its ends: a conditionally
    # stable loop can be stable at 1 and at 2 and unstable between (a 0.04 dB margin found
    # so by a direct search); the reported margin is the true one (``margins``).
    # Every member at its own gain factor times each probe: the margin holds on the whole
    # set (a clock, delay or gain corner may have the least margin), not the nominal alone.
    probes = np.geomspace(1.0, probe, MARGIN_PROBES)[1:]
    count = [0]

    def score(designed: Zpk, on: ModelSet = models) -> float:
        count[0] += 1
        try:
            c = _total(designed, spec.filter_cutoff_rad_s)
            at_one = evaluate_on_set(on, c, spec.modes, margins=False)
            if not at_one.all_stable:  # infeasible already: no probe needed
                return damping_score(at_one, spec.targets, False)
            probed = evaluate_on_set(on, c, spec.modes, gains=probes)
        except ValueError:
            return 10.0
        return damping_score(at_one, spec.targets, all(e.all_stable for e in probed))

    def objective(x: np.ndarray) -> float:
        return score(sections_zpk(x, spec.order, fit.sign))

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
            f"{spec.order} found stable on every model of the set with a gain margin of "
            f"{spec.gain_margin_db:g} dB on each (try a larger --fit-order, a smaller set or "
            "margin)"
        )
    designed, optimizer, refinement = sections_zpk(best_x, spec.order, fit.sign), _DE, None
    if spec.refine_runs:  # the population's best, refined by the smooth epigraph program
        from waveabsorb.robust.epigraph import decay_margin
        from waveabsorb.robust.refine import refine_designed_part

        refined, refinement = refine_designed_part(
            models, designed, spec.targets, filter_cutoff_rad_s=spec.filter_cutoff_rad_s,
            probes=probes, runs=spec.refine_runs, rounds=spec.refine_rounds, seed=spec.seed,
            box=box,
            margin=decay_margin(spec.decay_per_s(models.elastic_frequencies_hz[0]), models.dt),
        )  # fmt: skip
        optimizer = f"{_DE}, then {_EPIGRAPH}"
        models = refinement.models  # the grid's loops it added: both judged on the same set
        value, kept = score(refined, models), score(designed, models)
        designed, best = (refined, value) if value < kept else (designed, kept)
    search = SearchResult("max-damping", optimizer, -best, count[0], spec.seed, -start_value,
                          np.array(best_x, dtype=float), refinement)  # fmt: skip
    return designed, search, models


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


def _modal_junction(model, spec: DesignSpec):
    """A modal model's wave design: the thesis junction (a moment pair at a held root, the
    sensor reading θ) in its wave medium; the sensor is where its output is (no offset)."""
    from waveabsorb.waves.basis import WaveMedium

    if model.wave_medium is None:
        raise ValueError(
            f"modal model {model.name!r} has no [modal.wave_medium] (EI and ρA at the pair): "
            "the weighted wave design starts from it"
        )
    if spec.sensor_offset_m:
        raise ValueError(
            "sensor_offset_m: a modal model's sensor is where its output is (its gains say "
            "so); give no offset"
        )
    medium = model.wave_medium
    junction = _patch_junction("clamped")
    return junction, WaveMedium(medium.flexural_rigidity_n_m2, medium.linear_density_kg_m), 0.0


def design_controller(
    beam, spec: DesignSpec, experiment=None, start: np.ndarray | None = None
) -> ControllerDesign:
    """Run the design of :class:`DesignSpec` for ``beam`` (module docstring).

    Parameters
    ----------
    beam
        The beam; its root junction is designed for, its hub loop evaluated (it needs a patch).
        Or a modal model (:class:`~waveabsorb.modal.description.ModalDescription`): the
        thesis junction in its wave medium is designed for, its first input → first output
        loop evaluated over the ``--vary`` set (no default set; no sensor offset).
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

    if isinstance(beam, ModalDescription):  # the thesis junction, its medium
        junction, medium, offset = _modal_junction(beam, spec)
    else:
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
    models = model_set(beam, spec.vary, spec.ts_s, experiment, spec.delay_s)
    if spec.modes > models.elastic_frequencies_hz.size:
        raise ValueError(
            f"modes = {spec.modes}, but the loop has {models.elastic_frequencies_hz.size} "
            "elastic modes"
        )
    box = None
    if spec.check_points != 0:
        box = box_check(beam, spec.vary, spec.ts_s, spec.grid_points(models.values.shape[1]),
                        experiment, spec.delay_s)  # fmt: skip
    check = None if box is None else box.grid
    designed, search = fit.zpk, None
    if spec.objective == "max-damping":
        designed, search, models = _max_damping(spec, models, fit, start, box)
    elif spec.objective == "absorbed-power":
        designed, search = _absorbed_power(spec, wave, fit)
    controller = _total(designed, spec.filter_cutoff_rad_s)
    evaluation = evaluate_on_set(models, controller, spec.modes)
    on_grid = None
    if check is not None:
        on_grid = evaluate_on_set(check, controller, spec.modes, margins="coarse")
    return ControllerDesign(
        spec, wave, fit, float(np.max(achieved)), designed, controller, search, models,
        evaluation, check, on_grid,
    )  # fmt: skip
