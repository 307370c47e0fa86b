"""The epigraph search (:mod:`~waveabsorb.robust.epigraph`) started from a continuous
designed part, and checked on a grid over the set's box in a cutting-plane loop."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.epigraph import EpigraphResult, epigraph_search


@dataclass(frozen=True)
class Refinement:
    """The refinement of a designed part: the search, and the loops it had to add.

    Attributes
    ----------
    search
        The last epigraph search (on the design set with the added loops).
    models
        The design set with the loops of the check grid that were added (a cutting-plane
        loop: design, check the grid, add its worst loop, design again).
    added
        Parameter rows of the added loops, ``(n_added, n_parameters)``.
    rounds
        Design–check rounds run.
    worst
        The box check of the returned design (:class:`BoxWorst`), or ``None`` (no box, or
        the last round found no feasible design and the previous one was kept unchecked).
    """

    search: EpigraphResult
    models: object
    added: np.ndarray
    rounds: int
    worst: object = None


def _other_radius(batch, modes: int) -> float:
    first = batch.first_elastic_mode - 1
    poles = batch.poles[0]
    keep = np.ones(poles.size, dtype=bool)
    for pole in batch.mode_poles[0, first : first + modes]:
        for p in (pole, np.conj(pole)):
            keep[np.argmin(np.where(keep, np.abs(poles - p), np.inf))] = False
    return float(np.abs(poles[keep]).max(initial=0.0))


def other_radius(plant, controller: Zpk, modes: int, gain: float = 1.0) -> float:
    """The largest modulus of the loop's poles other than those of elastic modes 1..k (and
    their conjugates): what the margin δ of :mod:`~waveabsorb.robust.epigraph` bounds.
    ``controller`` is discrete (its coefficients run at the plant's T), at ``gain``."""
    from waveabsorb.loop.sweep import batched_analysis
    from waveabsorb.robust.members import member_controller

    batch = batched_analysis(plant, member_controller(controller, plant), np.array([gain]))
    return _other_radius(batch, modes)


def _measures(
    plant, controller: Zpk, targets: np.ndarray, gain: float = 1.0, probes=()
) -> tuple[float, float]:
    """One member's worst ζ_i/target_i (−∞ if unstable, a mode is missing or it is unstable
    at a margin probe ``gain·p``) and its other radius, from its closed loops."""
    from waveabsorb.loop.sweep import batched_analysis
    from waveabsorb.robust.members import member_controller

    factors = gain * np.concatenate([[1.0], np.asarray(probes, dtype=float).reshape(-1)])
    batch = batched_analysis(plant, member_controller(controller, plant), factors)
    first = batch.first_elastic_mode - 1
    zeta = batch.damping_ratios[0, first : first + targets.size]
    ratio = float(np.min(zeta / targets)) if zeta.size == targets.size else math.nan
    if not batch.stable.all() or not math.isfinite(ratio):
        ratio = -math.inf
    return ratio, _other_radius(batch, targets.size)


LOCAL_STARTS = 3
"""Grid loops each local search of the box starts from (the worst few)."""
LOCAL_EVALUATIONS = 40
"""Loops one local search of the box may build and close."""


@dataclass(frozen=True)
class BoxWorst:
    """The worst loop the check found in the box.

    Attributes
    ----------
    row
        Its parameters, ``(n_parameters,)``.
    ratio
        Its worst ζ_i/target_i (−∞ if it breaks the margin or a targeted mode is unstable).
    other_radius
        The largest modulus of the poles other than the targeted modes', over the grid and
        the local searches.
    loops
        Loops the check closed (grid and local searches).
    """

    row: np.ndarray
    ratio: float
    other_radius: float
    loops: int


def worst_in_box(box, controller: Zpk, targets, margin: float | None = None, probes=()) -> BoxWorst:
    """Search the box for the loop that most breaks the design's requirements.

    The grid first; then, from its worst few loops (by the other radius, and by the worst
    ratio), a bounded Nelder–Mead over the box (scaled to the unit cube), which finds a
    narrow band the grid steps over: an aliased mode whose folded frequency passes a sharp
    feature of the controller goes unstable over a range of E narrower than a 21-point
    grid's step (seen: E × 1.025 on the FSS, between 1.02 and 1.03). A loop breaking the
    margin δ, or unstable at a gain-margin probe ``g_k·p`` (``probes``), is the worst
    (ratio −∞); otherwise the lowest ratio found."""
    from scipy.optimize import minimize

    from waveabsorb.robust.epigraph import STABILITY_MARGIN
    from waveabsorb.robust.models import discrete_controller

    margin = STABILITY_MARGIN if margin is None else margin
    zd = discrete_controller(controller, box.grid.dt)
    targets = np.asarray(targets, dtype=float)
    grid = box.grid
    rows = [grid.values[i] for i in range(grid.n_models)]
    gains = grid.loop_gains
    measured = [_measures(p, zd, targets, gains[i], probes) for i, p in enumerate(grid.plants)]
    ratios, radii = [m[0] for m in measured], [m[1] for m in measured]
    ratio, radius = np.array(ratios), np.array(radii)
    span = np.where(box.upper > box.lower, box.upper - box.lower, 1.0)
    for which, order in (("radius", np.argsort(-radius)), ("ratio", np.argsort(ratio))):
        for i in order[:LOCAL_STARTS]:

            def f(u, which=which):
                row = box.lower + np.clip(u, 0.0, 1.0) * span
                member = box.at(row)
                r, rad = _measures(member.plants[0], zd, targets, member.loop_gains[0], probes)
                rows.append(row)
                ratios.append(r)
                radii.append(rad)
                return -rad if which == "radius" else (r if math.isfinite(r) else -1e3)

            start = (grid.values[i] - box.lower) / span
            minimize(f, start, method="Nelder-Mead", bounds=[(0.0, 1.0)] * start.size,
                     options={"maxfev": LOCAL_EVALUATIONS, "initial_simplex":
                              np.vstack([start, start + 0.02 * np.eye(start.size)])})  # fmt: skip
    ratios, radii = np.array(ratios), np.array(radii)
    if np.any(radii > 1.0 - margin):
        k = int(np.argmax(radii))
        return BoxWorst(np.asarray(rows[k]), -math.inf, float(radii.max()), len(rows))
    k = int(np.argmin(ratios))
    return BoxWorst(np.asarray(rows[k]), float(ratios[k]), float(radii.max()), len(rows))


def refine_designed_part(
    models,
    designed: Zpk,
    targets,
    *,
    filter_cutoff_rad_s: float | None,
    probes,
    runs: int,
    seed: int = 0,
    box=None,
    rounds: int = 8,
    tol: float = 1e-3,
    margin: float | None = None,
) -> tuple[Zpk, Refinement]:
    """The epigraph search started from a continuous designed part ``C_d`` (biproper).

    ``C_d`` is taken to z-sections of its matched image at ``models.dt`` (an odd order is
    padded by a cancelling real pair); the sensor filter (matched) is the fixed part in
    series. With a ``box`` (:func:`~waveabsorb.robust.models.box_check`), each result is
    checked over it (:func:`worst_in_box`), and while a loop there breaks the margin or falls
    below the design set's worst ratio by more than ``tol``, that loop joins the design set
    and the search runs again from the last result (at most ``rounds`` rounds). Returns the
    refined ``C_d`` (the continuous image of the best D(z), so that ``C_d·F`` run by matched
    pole–zero is that loop). ``margin``: δ of the search and the check (``None``: the
    epigraph's default).
    """
    from waveabsorb.controllers.discrete_sections import (
        continuous_image,
        discrete_sections,
        sections_discrete,
    )
    from waveabsorb.controllers.laws import low_pass
    from waveabsorb.robust.epigraph import STABILITY_MARGIN
    from waveabsorb.robust.models import discrete_controller, extended

    dt = models.dt
    delta = STABILITY_MARGIN if margin is None else float(margin)
    d = discrete_controller(designed, dt)
    order = d.poles.size + d.poles.size % 2
    x, sign = discrete_sections(d, order)
    fixed = None
    if filter_cutoff_rad_s is not None:
        fixed = discrete_controller(low_pass(filter_cutoff_rad_s), dt)

    def image(parameters):
        return continuous_image(sections_discrete(parameters, order, sign, dt))

    def search(on, start):
        return epigraph_search(on, targets, start, sign, order, fixed=fixed, probes=probes,
                               restarts=runs, seed=seed, margin=delta)  # fmt: skip

    result = search(models, x)
    added: list[np.ndarray] = []
    done, worst = 0, None
    while box is not None and math.isfinite(result.value):
        total = image(result.parameters)
        if filter_cutoff_rad_s is not None:
            total = total * low_pass(filter_cutoff_rad_s)
        worst = worst_in_box(box, total, targets, delta, probes)
        if worst.ratio >= result.value - tol or done >= rounds:
            break
        done += 1
        models = extended(models, box.at(worst.row), [0])
        added.append(worst.row)
        again = search(models, result.parameters)
        if not math.isfinite(again.value):  # no feasible point with that loop: keep the last
            worst = None
            break
        result = again
    rows = np.array(added).reshape(-1, models.values.shape[1])
    return image(result.parameters), Refinement(result, models, rows, done, worst)
