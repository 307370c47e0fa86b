"""What the commands compute for a structure: modes (exact and FE), the closed loop with
every joint controller, and a placement study over candidate joints."""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from waveabsorb.structure.closed_loop import StructureLoop, closed_loop
from waveabsorb.structure.control import design_controllers
from waveabsorb.structure.description import Structure
from waveabsorb.structure.dofs import joint_dofs
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_loop import check_loop_size, signal_vectors
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.fe import (
    MAX_ALL_MODES_DOFS,
    assemble_frame,
    check_all_modes,
    fe_dof_count,
    frame_modes,
)
from waveabsorb.structure.placement_fe import (
    BAND_MARGIN,
    ModalPlacement,
    band_of,
    candidate_actuator,
    modal_placement,
)
from waveabsorb.structure.placement_search import check_method, evaluation_count, greedy_search
from waveabsorb.structure.sampled import SampledStructureLoop, sampled_closed_loop
from waveabsorb.structure.sensors import with_sensor_nodes

MAX_COUNT = 100
"""Modes a command reports at most (the exact count itself goes to 500)."""
TRUNCATED_FE_MODES = 200
"""FE modes the FE closed loop keeps of a model too large to keep them all (above
:data:`~waveabsorb.structure.fe.MAX_ALL_MODES_DOFS`): the lowest, by ARPACK, the rest as
their static residual (:func:`~waveabsorb.structure.closed_loop.fe_closed_loop`; measured
on the 100-bay space truss with 20 controllers: ``benchmarks/bench_structure3d_loop.py``)."""
MAX_PLACEMENTS = 1000
"""Sets of joints an exhaustive placement study tries at most: C(candidates, actuators).
Each is one local design and one exact closed loop; on ``truss10`` at the default 5 modes
that is 0.3–0.5 processor seconds (median 0.4, measured over 24 placements of 1, 2 and 3
actuators), so 1,000 placements are about 7 processor minutes. Beyond that the count grows
combinatorially (20 candidates: 1,140 sets of 3, 4,845 of 4): narrow the candidates, or
search greedily (n + (n − 1) + … sets, never refused by this bound)."""
MODELS = ("exact", "fe")
"""A placement's closed loop: exact (no truncation; on the band beyond 300 joint DOFs) or
FE-modal."""
FE_MODES = 20
"""FE modes a placement's modal plant keeps by default (``model="fe"``; at most the FE
model's DOFs). On truss3d-100 (8 moment actuators chosen greedily among 300 joints, 5
modes scored) the chosen set's damping changes by at most 1.4e-3 per mode with 40 or 80
modes, and the greedy with 40 chooses the same set (``benchmarks/bench_placement.py``)."""


def _check_count(count: int) -> int:
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_COUNT:
        raise ValueError(f"count must be an integer in 1..{MAX_COUNT} (got {count!r})")
    return count


@dataclass(frozen=True)
class StructureModes:
    """Exact (Wittrick–Williams) and FE natural frequencies of a structure.

    ``fe_shapes`` are the FE model's mass-normalized shapes ``(n_dof, count)`` (for figures).
    """

    structure: Structure
    exact_rad_s: np.ndarray
    fe_rad_s: np.ndarray
    fe_shapes: np.ndarray
    fe_dofs: int

    @property
    def relative_error(self) -> np.ndarray:
        """(FE − exact)/exact per mode; ≥ 0 up to rounding (consistent-mass FE is an upper
        bound)."""
        return (self.fe_rad_s - self.exact_rad_s) / self.exact_rad_s


def structure_modes(structure: Structure, count: int = 10) -> StructureModes:
    """The first ``count`` modes of ``structure``, exact and FE.

    Raises
    ------
    ValueError
        A bad count, or an unsupported structure (rigid-body motion or mechanism).
    """
    _check_count(count)
    structure.require_supported()
    exact = natural_frequencies(exact_frame(structure), count)
    fe = assemble_frame(structure)
    if count > fe.n_dof:
        raise ValueError(f"count must be at most {fe.n_dof}, the FE model's DOFs (got {count})")
    modal = frame_modes(fe, count)
    return StructureModes(structure, exact, modal.natural_frequencies_rad_s, modal.shapes, fe.n_dof)


def design_band(structure: Structure, band_hz=(None, None)) -> tuple[float, float]:
    """The controllers' design band (rad/s): ``band_hz`` where given, otherwise
    [ω₁/3, 3ω₁₀] of the structure's first 10 exact modes."""
    low, high = band_hz
    if low is None or high is None:
        structure.require_supported()
        omega = natural_frequencies(exact_frame(structure), 10)
        low = omega[0] / BAND_MARGIN / (2 * np.pi) if low is None else low
        high = omega[-1] * BAND_MARGIN / (2 * np.pi) if high is None else high
    if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low < high):
        raise ValueError(f"the design band must be 0 < fmin_hz < fmax_hz (got {low!r}, {high!r})")
    return float(2 * np.pi * low), float(2 * np.pi * high)


@dataclass(frozen=True)
class StructureStudy:
    """The closed loop of a structure with its joint controllers (and, with a sampling
    period, the sampled loop: ``sampled`` and its damping of the followed modes)."""

    loop: StructureLoop
    band_rad_s: tuple[float, float]
    sampled: SampledStructureLoop | None = None
    sampled_damping: np.ndarray | None = None


def structure_loop(
    structure: Structure, count: int = 10, *, fe: bool = True, dt: float | None = None
) -> StructureStudy:
    """Design a controller at every actuator from its joint alone, close all loops, and
    follow the first ``count`` modes (exact model; FE too unless ``fe`` is False: every FE
    mode, or the lowest :data:`TRUNCATED_FE_MODES` of a model above
    :data:`~waveabsorb.structure.fe.MAX_ALL_MODES_DOFS`, said in
    :attr:`StructureLoop.fe_modes`); with ``dt`` (s) also the sampled-data loop (matched
    controllers, ZOH plant, all FE modes).

    The design band is [ω₁/3, 3ωₙ] of the followed open-loop modes.

    Raises
    ------
    ValueError
        No actuators, a bad count or an unsupported structure.
    """
    _check_count(count)
    structure.require_supported()
    if not structure.actuators:
        raise ValueError(f"structure {structure.name!r} has no actuators ([[structure.actuators]])")
    check_loop_size(structure)  # refuse a model too large before any work
    split = with_sensor_nodes(structure)[0]
    if dt is not None:  # the sampled loop keeps every FE mode
        check_all_modes(split)
    modes, n_fe = None, fe_dof_count(split)  # every FE mode, or a large model's lowest
    if fe and n_fe > MAX_ALL_MODES_DOFS:
        modes = min(TRUNCATED_FE_MODES, n_fe - 2)
    omega = natural_frequencies(exact_frame(structure), count)
    band = band_of(omega)
    controllers = design_controllers(structure, band, rational=True)
    loop = closed_loop(structure, controllers, count, fe=fe, modes=modes)
    if dt is None:
        return StructureStudy(loop, band)
    sampled = sampled_closed_loop(structure, controllers, dt)
    return StructureStudy(loop, band, sampled, sampled.damping_near(loop.exact_poles))


@dataclass(frozen=True)
class Placement:
    """Damping of the first modes with actuators at one set of joints."""

    nodes: tuple[str, ...]
    damping: np.ndarray

    @property
    def score(self) -> float:
        """The smallest closed-loop damping ratio over the followed modes (what limits a
        spacecraft's settling time)."""
        return float(self.damping.min())


def _evaluate(structure: Structure, nodes, kind, count, band, axis=None) -> Placement:
    actuators = tuple(candidate_actuator(structure, n, kind, axis) for n in nodes)
    trial = replace(structure, actuators=actuators)
    controllers = design_controllers(trial, band)
    loop = closed_loop(trial, controllers, count, fe=False)
    return Placement(tuple(nodes), loop.exact_damping)


def _evaluate_fe(modal: ModalPlacement, nodes) -> Placement:
    return Placement(tuple(nodes), modal.damping([modal.candidates.index(n) for n in nodes]))


def fe_modes_kept(structure: Structure, count: int, modes: int | None = None) -> int:
    """The FE modes a ``model="fe"`` placement keeps: ``modes``, or by default
    :data:`FE_MODES` (at most the FE model's DOFs, at least ``count``)."""
    return max(count, min(FE_MODES, fe_dof_count(structure))) if modes is None else modes


def placement_sets(
    structure: Structure,
    candidates,
    actuators: int,
    kind: str = "moment",
    axis=None,
    method: str = "exhaustive",
) -> int:
    """Check a placement study's candidates and actuator count before any work; returns the
    number of sets it evaluates, without listing them: C(len(candidates), actuators)
    (``method="exhaustive"``) or Σᵢ₌₀ᵏ⁻¹ (n − i) (``"greedy"``). ``axis``: the global
    direction of a 3-D structure's moment actuators (required there, refused on a planar
    structure or with force actuators).

    Raises
    ------
    ValueError
        No candidate, a candidate given twice, an unknown node, a pinned joint, a joint
        where the actuator would act on a DOF its support removes, ``actuators`` outside
        1..len(candidates), an unknown method, or (exhaustive) more than
        :data:`MAX_PLACEMENTS` placements. The message names ``candidates``, ``actuators``
        or ``method``.
    """
    check_method(method)
    candidates = tuple(candidates)
    if not candidates:
        raise ValueError("candidates must name at least one joint (got none)")
    seen = set()
    for node in candidates:
        if not isinstance(node, str):
            raise ValueError(f"candidates must be node ids (got {node!r})")
        if node in seen:
            raise ValueError(f"candidates must name each joint once (got {node!r} twice)")
        seen.add(node)
        try:
            structure.node(node)
        except ValueError:
            known = [n.id for n in structure.nodes]
            more = f", … ({len(known)} in all)" if len(known) > 12 else ""
            listed = ", ".join(known[:12]) + more
            raise ValueError(
                f"candidates: {node!r} is not a node of {structure.name!r} (its nodes: {listed})"
            ) from None
    if kind not in ("moment", "force"):
        raise ValueError(f"kind must be 'moment' or 'force' (got {kind!r})")
    if axis is not None and (kind != "moment" or not structure.is_spatial):
        raise ValueError("axis applies to the moment actuators of a 3-D structure")
    if axis is None and kind == "moment" and structure.is_spatial:
        raise ValueError(
            f"axis: {structure.name!r} is 3-D; its moment actuators need an axis [ax, ay, az]"
        )
    for node in candidates:
        if structure.node(node).joint != "rigid":
            raise ValueError(
                f"candidates: {node!r} is a pinned joint; the local design (joint scattering) "
                "is built for rigid joints"
            )
    # An actuator must act on a DOF the supports leave free: only a supported node can fail
    # (a free rigid joint keeps every DOF), so only those are tried, and the first candidate
    # (an actuator the description refuses fails everywhere). One trial per candidate cost
    # 0.24 s on truss3d-100 (a validated copy of 900 members and its DOFs): 71 s for 300.
    for node in dict.fromkeys((candidates[0], *(
        n for n in candidates if structure.node(n).support != "free"
    ))):  # fmt: skip
        trial = replace(structure, actuators=(candidate_actuator(structure, node, kind, axis),))
        try:
            signal_vectors(trial, joint_dofs(trial))
        except ValueError:
            support = structure.node(node).support
            raise ValueError(
                f"candidates: a {kind} actuator at {node!r} would act on a DOF its support "
                f"({support}) removes"
            ) from None
    n = len(candidates)
    if isinstance(actuators, bool) or not isinstance(actuators, int) or not 1 <= actuators <= n:
        raise ValueError(
            f"actuators must be in 1..{n}, the number of candidates (got {actuators!r})"
        )
    sets = evaluation_count(n, actuators, method)
    if method == "exhaustive" and sets > MAX_PLACEMENTS:
        raise ValueError(
            f"actuators = {actuators} among candidates = {n} joints give C({n}, {actuators}) = "
            f"{sets:,} placements to try (at most {MAX_PLACEMENTS:,}: each is a closed-loop "
            "analysis, 0.4 processor s on truss10; docs/limits.md); give fewer candidates "
            "or actuators, or use the greedy method"
        )
    return sets


Progress = Callable[[int, int, int], None]
"""``progress(done, total, workers)``: called with ``done = 0`` just before the first
placement, then after each one (``workers``: how many run at once)."""


def placement_study(
    structure: Structure,
    candidates,
    actuators: int = 2,
    count: int = 5,
    *,
    kind: str = "moment",
    scheduler: str = "serial",
    progress: Progress | None = None,
    axis=None,
    method: str = "exhaustive",
    model: str = "exact",
    modes: int | None = None,
) -> tuple[Placement, ...]:
    """Choose ``actuators`` joints among ``candidates``, scored by the smallest closed-loop
    damping over the first ``count`` modes; each set's controllers are designed joint by
    joint, each from its own joint.

    ``method``: ``exhaustive`` tries every set (at most :data:`MAX_PLACEMENTS`) and returns
    them all, best first (ties keep the order of enumeration). ``greedy`` adds one joint at a
    time, the candidate whose set so far plus it scores best (equal scores to
    :data:`~waveabsorb.structure.placement_search.SCORE_TIE`: the larger next-smallest
    damping, then the earlier candidate; deterministic), n + (n − 1) + … evaluations, never
    refused by the bound; it returns the chosen set (its joints in the order chosen), then
    the set after each earlier step, ``actuators − 1`` joints down to one.

    ``model``: ``exact`` — each set's exact closed loop (ideal √s; on the band beyond
    :data:`~waveabsorb.structure.exact_loop.MAX_LOOP_DOFS` joint DOFs; the design band
    [ω₁/3, 3ω_count] of the exact modes). ``fe`` — the FE model's lowest ``modes`` modes
    (default :data:`FE_MODES`, at most the FE DOFs), computed once, as the plant of every
    set, rational √s (:mod:`~waveabsorb.structure.placement_fe`; the band from the FE
    modes). The modes above ``modes`` are left out: the score is the truncated model's.

    ``scheduler``: ``serial`` (here), ``processes`` (a Dask ``LocalCluster`` of one
    single-threaded worker per core, as the robustness engine starts) or a running
    scheduler's ``tcp://host:port``; exhaustive only (a greedy step waits for the last).
    The result does not depend on it: the first placement is always evaluated here (its
    time is what an estimate of the whole study can use), the others where the scheduler
    says.

    ``progress`` (see :data:`Progress`) is told of every evaluation; its ``total`` is what
    :func:`placement_sets` counts. ``axis``: a 3-D structure's moment direction.

    Raises
    ------
    ValueError
        Bad candidates or actuators (:func:`placement_sets`), a bad count, scheduler,
        method or model, ``modes`` outside ``count..n_dof`` or given with the exact model,
        or an unsupported structure.
    """
    _check_count(count)
    structure.require_supported()
    from waveabsorb.robust.execute import check_scheduler

    check_scheduler(scheduler)  # a malformed address, even where one placement runs here
    check_method(method)
    if model not in MODELS:
        raise ValueError(f"model must be 'exact' or 'fe' (got {model!r})")
    if model == "exact" and modes is not None:
        raise ValueError(
            f"modes applies to model = 'fe' (the exact loop keeps every mode; got {modes!r})"
        )
    if method == "greedy" and scheduler != "serial":
        raise ValueError(
            "scheduler: the greedy search runs serially, each step after the last "
            f"(got {scheduler!r})"
        )
    candidates = tuple(candidates)
    total = placement_sets(structure, candidates, actuators, kind, axis, method)
    if model == "exact":
        check_loop_size(structure)
        omega = natural_frequencies(exact_frame(structure), count)
        band = band_of(omega)
        evaluate = functools.partial(
            _evaluate, structure, kind=kind, count=count, band=band, axis=axis
        )
    else:
        modes = fe_modes_kept(structure, count, modes)
        modal = modal_placement(structure, candidates, kind, count, modes, axis)
        evaluate = functools.partial(_evaluate_fe, modal)
    report = progress or (lambda done, total, workers: None)
    if method == "greedy":
        report(0, total, 1)
        steps = greedy_search(candidates, actuators, evaluate, lambda done: report(done, total, 1))
        return (steps[-1], *reversed(steps[:-1]))
    sets = itertools.combinations(candidates, actuators)

    def first(workers: int) -> list[Placement]:  # timed by ``progress``, here in any case
        report(0, total, workers)
        result = [evaluate(next(sets))]
        report(1, total, workers)
        return result

    if scheduler == "serial" or total == 1:
        results = first(1)
        for nodes in sets:
            results.append(evaluate(nodes))
            report(len(results), total, 1)
    else:
        results = _distributed(scheduler, sets, total, evaluate, first, report)
    return tuple(sorted(results, key=lambda p: -p.score))


def _distributed(scheduler: str, sets, total, evaluate, first, report) -> list[Placement]:
    """The first placement here (``first``), the ``total - 1`` others of ``sets`` on Dask."""
    from distributed import as_completed

    from waveabsorb.robust.execute import dask_client

    with dask_client(scheduler, total - 1) as client:
        workers = max(1, sum(client.nthreads().values()))
        results = first(workers)
        futures = client.map(evaluate, list(sets), pure=False)
        for done, _ in enumerate(as_completed(futures), start=2):
            report(done, total, workers)
        return results + client.gather(futures)


def estimate_s(first_s: float, total: int, workers: int = 1) -> float:
    """Wall-clock seconds a study of ``total`` placements takes, from the first one's
    ``first_s``: the rest, ``workers`` at a time."""
    return first_s * (1 + math.ceil((total - 1) / max(1, workers)))
