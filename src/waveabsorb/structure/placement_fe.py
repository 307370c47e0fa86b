"""A placement study's FE-modal evaluator: the modes once, then one small eigenproblem per set.

The plant is the FE model's lowest ``modes`` modes, undamped, in modal form ``[η, η̇]``
(:func:`~waveabsorb.structure.fe.frame_modes`: dense LAPACK for small models, ARPACK in
shift-invert mode above 800 DOFs), computed **once per study**; every candidate joint's
modal input and output vectors (Φᵀb, cᵀΦ) and its controller (designed from its own joint,
:func:`~waveabsorb.structure.control.design_controllers`, rational √s) are computed once too.
A set of joints is then scored by the eigenvalues of its closed loop — the modal plant with
that set's controllers, the same physics as
:func:`~waveabsorb.structure.closed_loop.fe_closed_loop`: a moment controller κR(s) in
state space, a force controller as rate feedback κ·u̇, negative feedback. The state matrix
is ``2·modes + Σ order(R)`` square (8 states per moment controller at the default order),
whatever the size of the FE model.

**Truncation.** The modes above the lowest ``modes`` are left out of the plant: their
static and dynamic contribution at the actuators is dropped, so the score is that of the
truncated model, not of the full FE model (``modes = n_dof`` keeps them all and equals the
FE closed loop of :func:`~waveabsorb.structure.closed_loop.closed_loop`). Check convergence
by scoring the chosen set again with more modes (``benchmarks/bench_placement.py`` does,
with ``modes`` and 2·``modes``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from waveabsorb.structure.closed_loop import assigned, modal_loop_parts
from waveabsorb.structure.control import JointController, design_controllers
from waveabsorb.structure.description import Actuator, Structure
from waveabsorb.structure.exact_loop import _DEGENERATE, signal_vectors
from waveabsorb.structure.fe import assemble_frame, frame_modes
from waveabsorb.structure.sensors import with_sensor_nodes

MIN_STEP = 1.0 / 1024.0
"""The smallest gain step of the poles' continuation; below it the step is taken as it is
(a pole that moves that far in 1/1024 of its gain is no longer told from its neighbour)."""
BAND_MARGIN = 3.0
"""The controllers' design band spans the followed modes, widened by this factor each way:
[ω₁/3, 3ω_count] (of the exact modes in the exact study, of the FE modes here)."""


def band_of(omega_rad_s: np.ndarray) -> tuple[float, float]:
    """The design band (rad/s) of followed modes ωₙ (ascending): [ω₁, ωₙ] widened by
    :data:`BAND_MARGIN` each way."""
    return float(omega_rad_s[0] / BAND_MARGIN), float(omega_rad_s[-1] * BAND_MARGIN)


def candidate_actuator(structure: Structure, node: str, kind: str, axis=None) -> Actuator:
    """The actuator a placement study puts at joint ``node``: on the first member that ends
    there, about ``axis`` (3-D moment) or along that member (force)."""
    member = next(m for m in structure.members if node in (m.start, m.end))
    return Actuator(node, member.id, kind, axis=axis if kind == "moment" else None)


def followed_poles(
    open_matrix: np.ndarray,
    feedback: np.ndarray,
    omega_rad_s: np.ndarray,
    count: int,
) -> tuple[np.ndarray, int]:
    """The closed-loop poles (rad/s) continued from jωₙ of the first ``count`` modes while
    the gains grow from 0 to their design values, ``(count,)``, and the eigenvalue solves
    it took.

    At each gain g the eigenvalues of ``open_matrix + g·feedback`` with Im s ≥ 0 are
    assigned one to each followed pole's prediction (the last step's motion extrapolated),
    minimizing the summed distance (distinct poles, so a degenerate pair — a symmetric
    truss's bending twins — gets two). The step is taken when each assigned eigenvalue is
    at least 3× closer to its prediction than any other eigenvalue (its twins' aside: they
    start together), else halved; a step taken doubles the next. A lightly damped loop
    with well-separated modes takes one step, one eigenvalue solve; where a mode's pole
    swings past a close neighbour (ζ ≈ 0.8, or two modes 0.5 % apart) it takes tens, and
    matching the designed loop's poles to jωₙ directly would take the neighbour's pole for
    it. Below :data:`MIN_STEP` the step is taken as it is.

    ``omega_rad_s``: the open-loop ωₙ (rad/s), ascending, ``(n_m,)``.
    """
    omega = np.asarray(omega_rad_s, dtype=float)
    twins = np.abs(omega[:, None] - omega[None, :]) < _DEGENERATE * omega[:, None]
    track = int(np.flatnonzero(twins[count - 1])[-1]) + 1  # a pair cut by count: both
    twins = twins[:track, :track]
    poles = 1j * omega[:track].astype(complex)
    velocity = np.zeros_like(poles)  # d(pole)/dg of the last step taken
    scale, step, solves = 0.0, 1.0, 0
    while scale < 1.0:
        target = min(1.0, scale + step)
        predicted = poles + velocity * (target - scale)
        eigenvalues = np.linalg.eigvals(open_matrix + target * feedback)
        solves += 1
        upper = eigenvalues[eigenvalues.imag >= 0.0]
        chosen = assigned(upper, predicted)
        error = np.abs(upper[chosen] - predicted)
        others = np.abs(upper[None, :] - predicted[:, None])
        for k in range(track):
            others[k, chosen[twins[k]]] = np.inf  # its own and its twins'
        if np.all(error < others.min(axis=1) / 3.0) or step < MIN_STEP:
            velocity = (upper[chosen] - poles) / (target - scale)
            poles, scale = upper[chosen], target
            step *= 2.0
        else:
            step /= 2.0
    return poles[:count], solves


@dataclass(frozen=True)
class ModalPlacement:
    """What every set of a placement study shares: the modal plant and the candidates.

    Attributes
    ----------
    candidates
        Joint node ids, in the study's order, ``(n_cand,)``.
    omega_rad_s
        The kept FE modes' natural frequencies (rad/s), ascending, ``(modes,)``.
    inputs
        Modal input vector Φᵀb of each candidate's actuator, ``(modes, n_cand)``.
    outputs
        Modal output vector cᵀΦ of each candidate's sensor, ``(n_cand, modes)``.
    controllers
        Each candidate's controller, designed from its own joint (rational √s), ``(n_cand,)``.
    band_rad_s
        The design band (rad/s): [ω₁/3, 3ω_count] of the FE modes.
    count
        The modes scored: the first ``count`` of the kept ones.
    n_dof
        The FE model's DOFs (the modes left out: ``n_dof − modes``).
    """

    candidates: tuple[str, ...]
    omega_rad_s: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    controllers: tuple[JointController, ...]
    band_rad_s: tuple[float, float]
    count: int
    n_dof: int

    @property
    def modes(self) -> int:
        return int(self.omega_rad_s.size)

    def loop_parts(self, indices) -> tuple[np.ndarray, np.ndarray]:
        """The closed loop's ``(open, feedback)`` state matrices (:func:`modal_loop_parts`)
        with actuators at the candidates numbered ``indices``."""
        index = list(indices)
        chosen = [self.controllers[i] for i in index]
        return modal_loop_parts(
            self.omega_rad_s, self.inputs[:, index], self.outputs[index], chosen
        )

    def poles(self, indices) -> np.ndarray:
        """Closed-loop poles (rad/s) of the first ``count`` modes with actuators at the
        candidates numbered ``indices``, continued from jωₙ (:func:`followed_poles`;
        truncated plant: the modes above ``modes`` left out), ``(count,)``."""
        open_matrix, feedback = self.loop_parts(indices)
        return followed_poles(open_matrix, feedback, self.omega_rad_s, self.count)[0]

    def damping(self, indices) -> np.ndarray:
        """Closed-loop damping ratio ζ = −Re s/|s| of :meth:`poles`, ``(count,)``."""
        poles = self.poles(indices)
        return -poles.real / np.abs(poles)


def check_modes(modes, count: int, n_dof: int) -> int:
    """``modes`` if it is an integer in ``count..n_dof`` (the scored modes must be kept)."""
    if (
        isinstance(modes, bool)
        or not isinstance(modes, int | np.integer)
        or not (count <= modes <= n_dof)
    ):
        raise ValueError(
            f"modes must be an integer in {count}..{n_dof} (at least count = {count}, at most "
            f"the FE model's DOFs) (got {modes!r})"
        )
    return int(modes)


def modal_placement(
    structure: Structure, candidates, kind: str, count: int, modes: int, axis=None
) -> ModalPlacement:
    """Assemble the FE model, find its lowest ``modes`` modes (once) and prepare every
    candidate's actuator, sensor and controller for :meth:`ModalPlacement.damping`.

    The candidates are taken as checked (:func:`~waveabsorb.structure.study.placement_sets`);
    the structure's own actuators are ignored.

    Raises
    ------
    ValueError
        ``modes`` outside ``count..n_dof`` (:func:`check_modes`), or an unsupported
        structure (:func:`~waveabsorb.structure.fe.frame_modes`).
    """
    candidates = tuple(candidates)
    actuators = tuple(candidate_actuator(structure, n, kind, axis) for n in candidates)
    trial = replace(structure, actuators=actuators)
    split, _ = with_sensor_nodes(trial)  # collocated sensors: the structure itself
    fe = assemble_frame(split)
    modal = frame_modes(fe, check_modes(modes, count, fe.n_dof))
    omega = modal.natural_frequencies_rad_s
    band = band_of(omega[:count])
    controllers = design_controllers(trial, band, rational=True)
    b, c = signal_vectors(trial, fe.joints)
    phi = modal.shapes
    return ModalPlacement(
        candidates,
        omega,
        phi.T @ fe.joint_vector(b),
        fe.joint_vector(c).T @ phi,
        controllers,
        band,
        count,
        fe.n_dof,
    )
