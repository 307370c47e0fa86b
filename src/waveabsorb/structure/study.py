"""What the commands compute for a structure: modes (exact and FE), the closed loop with
every joint controller, and a placement study over candidate joints."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from waveabsorb.structure.closed_loop import StructureLoop, closed_loop
from waveabsorb.structure.control import design_controllers
from waveabsorb.structure.description import Actuator, Structure
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.fe import assemble_frame, frame_modes
from waveabsorb.structure.sampled import SampledStructureLoop, sampled_closed_loop

MAX_COUNT = 100
"""Modes a command reports at most (the exact count itself goes to 500)."""
BAND_MARGIN = 3.0
"""The controllers' design band spans the followed modes, widened by this factor each way."""
MAX_PLACEMENTS = 2000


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
    follow the first ``count`` modes (exact model; FE too unless ``fe`` is False); with
    ``dt`` (s) also the sampled-data loop (matched controllers, ZOH plant, all FE modes).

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
    omega = natural_frequencies(exact_frame(structure), count)
    band = (float(omega[0] / BAND_MARGIN), float(omega[-1] * BAND_MARGIN))
    controllers = design_controllers(structure, band, rational=True)
    loop = closed_loop(structure, controllers, count, fe=fe)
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


def _actuator_at(structure: Structure, node: str, kind: str) -> Actuator:
    member = next(m for m in structure.members if node in (m.start, m.end))
    return Actuator(node, member.id, kind)


def _evaluate(structure: Structure, nodes, kind, count, band) -> Placement:
    trial = replace(structure, actuators=tuple(_actuator_at(structure, n, kind) for n in nodes))
    controllers = design_controllers(trial, band)
    loop = closed_loop(trial, controllers, count, fe=False)
    return Placement(tuple(nodes), loop.exact_damping)


def placement_study(
    structure: Structure,
    candidates,
    actuators: int = 2,
    count: int = 5,
    *,
    kind: str = "moment",
    scheduler: str = "serial",
) -> tuple[Placement, ...]:
    """Enumerate every set of ``actuators`` joints among ``candidates``; each set gets its
    local designs (ideal √s) and its exact closed loop; best first by the smallest damping
    over the first ``count`` modes.

    ``scheduler``: ``serial`` (here), ``processes`` (a Dask ``LocalCluster`` of one
    single-threaded worker per core, as the robustness engine starts) or a running
    scheduler's ``tcp://host:port``. The result does not depend on it.
    """
    _check_count(count)
    structure.require_supported()
    candidates = tuple(dict.fromkeys(candidates))
    for node in candidates:
        structure.node(node)
    if not 1 <= actuators <= len(candidates):
        raise ValueError(f"actuators must be in 1..{len(candidates)} (got {actuators})")
    sets = list(itertools.combinations(candidates, actuators))
    if len(sets) > MAX_PLACEMENTS:
        raise ValueError(f"{len(sets)} placements to try (at most {MAX_PLACEMENTS})")
    omega = natural_frequencies(exact_frame(structure), count)
    band = (float(omega[0] / BAND_MARGIN), float(omega[-1] * BAND_MARGIN))
    if scheduler == "serial":
        results = [_evaluate(structure, nodes, kind, count, band) for nodes in sets]
    else:
        results = _distributed(scheduler, structure, sets, kind, count, band)
    return tuple(sorted(results, key=lambda p: -p.score))


def _distributed(scheduler: str, structure, sets, kind, count, band) -> list[Placement]:
    from waveabsorb.robust.execute import dask_client

    if scheduler != "processes" and not scheduler.startswith("tcp://"):
        raise ValueError(
            f"scheduler must be serial, processes or tcp://host:port (got {scheduler!r})"
        )
    with dask_client(scheduler, len(sets)) as client:
        n = len(sets)
        futures = client.map(
            _evaluate, [structure] * n, sets, [kind] * n, [count] * n, [band] * n, pure=False
        )
        return client.gather(futures)
