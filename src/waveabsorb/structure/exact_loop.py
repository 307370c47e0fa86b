"""The exact closed loop of a structure with all its joint controllers: its poles.

**Exact** (no truncation): the closed-loop poles are the roots of

    det A(s) = 0,     A(s) = D(s) + Σₖ Cₖ(s) bₖ cₖᵀ,

with D the exact dynamic stiffness, bₖ the actuator's load vector and cₖ its sensor's
selection vector (the loop uₖ = −Cₖ(s) yₖ). Each root is followed from an open-loop
natural frequency jωₙ (found by Wittrick–Williams counting, so none is missed) while the
gains grow from 0 to their design values in :data:`CONTINUATION_STEPS` steps, each step
refined by Newton's method on det A times the members' pole-cancelling denominators
(:meth:`~waveabsorb.structure.exact.ExactFrame.member_denominators`),
s ← s − 1/(tr(A⁻¹ A′) + Σ (log dₘ)′) (derivatives by central differences; A is analytic
off the √s branch cut on the negative real axis).

Up to :data:`MAX_LOOP_DOFS` joint DOFs on dense matrices; beyond, on the band
(:mod:`~waveabsorb.structure.band_loop`).
"""

from __future__ import annotations

import numpy as np

from waveabsorb.structure.description import Structure
from waveabsorb.structure.dofs import actuator_vectors, joint_dofs
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.sensors import with_sensor_nodes

CONTINUATION_STEPS = 12
NEWTON_STEPS = 30
_NEWTON_TOLERANCE = 1e-9
"""|Δs|/|s| at which a Newton iteration has converged. Quadratic convergence takes the
step from 1e-6 to below 1e-12 in one iteration for most modes; a low mode of a frame whose
axial stiffness dwarfs its bending stiffness stalls near 1e-10 (the determinant's own
rounding), so the bar sits above that."""
_NEWTON_STALL = 1e-7
"""|Δs|/|s| under which a Newton iteration that never reaches :data:`_NEWTON_TOLERANCE`
has still converged, to the rounding of det A, if its last :data:`_STALL_STEPS` steps all
stay below it: they wander about the root without progress. A joint stiffness spanning
many orders of magnitude puts the root's own rounding there: an L-frame with a 5-mm stub
(smallest/largest static eigenvalue 3.2e-10) stalls at 2e-9…2e-8 on its first two modes,
a cantilever cut into 100 members (300 DOFs, counted member by member) stalls too; both were
refused ("could not be followed beyond gain fraction …") before. A converging iteration
does not stall: quadratic convergence takes its step from below 1e-7 to below 1e-9 at once,
so the loops that converged before take the same steps."""
_STALL_STEPS = 5
"""Newton steps in a row below :data:`_NEWTON_STALL` without reaching
:data:`_NEWTON_TOLERANCE` that make a stall: five steps shrinking by less than 2.5× each
(1e-7 → 1e-9 needs 100× in all), no convergence but rounding."""
_DEGENERATE = 1e-8
"""Open-loop modes closer than this (relative) are degenerate twins (a symmetric structure);
the bisection of the count resolves frequencies to 1e-13."""
_DIFFERENCE_STEP = 1e-6
"""Central-difference step for A′(s), relative to |s| (error ~1e-12 relative)."""
_POLE_CLEARANCE = 100.0
"""The central difference's step is at most 1/this of the distance to the nearest member
pole (a Newton step's accuracy, not its root, depends on it: (h/δ)² = 1e-4)."""


def signal_vectors(structure: Structure, joints) -> tuple[np.ndarray, np.ndarray]:
    """The actuators' load vectors and their sensors' selection vectors over ``joints``
    (the sensor-split structure's DOFs), ``(n_dof, n_act)`` each."""
    split, sensors = with_sensor_nodes(structure)
    return actuator_vectors(split, joints, sensors)


def loop_matrix(frame, controllers, b, c, s: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """A(s) = D(s) + scale·Σₖ Cₖ(s) bₖ cₖᵀ, ``(nfreq, n, n)``."""
    a = frame.dynamic_stiffness(s)
    for k, controller in enumerate(controllers):
        a += scale * controller.evaluate(s)[:, None, None] * np.outer(b[:, k], c[:, k])[None]
    return a


def _log_derivatives(frame, s, h, denominators) -> np.ndarray:
    """(log dₘ)′ of every member denominator at each s, ``(nfreq, n_members, k)`` (central
    differences: dₘ is entire)."""
    up, down = frame.member_denominators(s + h), frame.member_denominators(s - h)
    return (up - down) / (2.0 * h[:, None, None] * denominators)


def _dense_log_derivative(frame, controllers, b, c, s, h, scale) -> np.ndarray:
    """tr(A⁻¹A′) = d log det A / ds at each s (dense; A′ by central differences)."""
    a = loop_matrix(frame, controllers, b, c, s, scale)
    derivative = (
        loop_matrix(frame, controllers, b, c, s + h, scale)
        - loop_matrix(frame, controllers, b, c, s - h, scale)
    ) / (2.0 * h)[:, None, None]
    try:
        return np.trace(np.linalg.solve(a, derivative), axis1=1, axis2=2)
    except np.linalg.LinAlgError:  # an exact zero pivot: some s is a root to the last bit
        nudged = loop_matrix(frame, controllers, b, c, s * (1.0 + 1e-13), scale)
        return np.trace(np.linalg.solve(nudged, derivative), axis1=1, axis2=2)


def loop_window(frame, controllers, band, s: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """A(s) in the window storage of ``band``
    (:class:`~waveabsorb.structure.band_loop.LoopBand`), ``(nfreq, n, 2b + 1)``."""
    w = frame.window_stiffness(s, band)
    flat = w.reshape(w.shape[0], -1)
    for controller, (positions, values) in zip(controllers, band.controls, strict=True):
        flat[:, positions] += scale * controller.evaluate(s)[:, None] * values[None, :]
    return w


def _band_log_derivative(frame, controllers, band, s, h, scale) -> np.ndarray:
    """d log det A / ds at each s from the band's LU (:mod:`~waveabsorb.structure.band_loop`;
    A′ by central differences, as the dense loop's)."""
    from waveabsorb.structure.band_loop import log_det_derivative

    n = s.size
    every = loop_window(frame, controllers, band, np.concatenate([s, s + h, s - h]), scale)
    a, up, down = every[:n], every[n : 2 * n], every[2 * n :]
    return log_det_derivative(a, (up - down) / (2.0 * h)[:, None, None], band.bandwidth)


def _newton(
    frame, controllers, b, c, s: np.ndarray, scale: float, twins: np.ndarray, band=None
) -> np.ndarray | None:
    """Newton's method on det A from ``s``; ``None`` if it does not converge (to
    :data:`_NEWTON_TOLERANCE`, or to the rounding of det A: :data:`_NEWTON_STALL`), if a
    pole moves farther than a third of the way to its nearest neighbour (it may have jumped
    to another root), or if two poles meet.

    ``twins[k, j]`` marks modes that were degenerate in the open loop (a symmetric
    structure): those are kept apart by the Ehrlich–Aberth correction,
    Δsₖ = −1/(tr(A⁻¹A′) − Σ_twins 1/(sₖ − sⱼ)), and neither limits the other's reach.
    ``band``: the loop's band layout (a large structure: d log det A from the band's LU),
    or ``None`` (dense).
    """
    start = s
    quiet = np.zeros(s.size, dtype=np.int64)  # steps in a row below _NEWTON_STALL
    live = np.ones(s.size, dtype=bool)  # modes still stepping (band: the converged stay)
    far = np.where(twins | np.eye(s.size, dtype=bool), np.inf, np.abs(s[:, None] - s[None, :]))
    reach = np.minimum(far.min(axis=1) / 3.0, 0.5 * np.abs(s))
    for _ in range(NEWTON_STEPS):
        h = _DIFFERENCE_STEP * np.abs(s)
        denominators = frame.member_denominators(s)
        ratio = _log_derivatives(frame, s, h, denominators)
        # A member pole next to the root (within 1e-4 of it: a long member's clamped–clamped
        # frequency approaches its cantilever's as e^(−βL), 1e-6 apart at βL = 14) would
        # fall inside the central difference of A: the step is kept a hundredth of its
        # distance, 1/|d′/d| of the nearest.
        near = 1.0 / np.max(np.abs(ratio), axis=(1, 2))
        if np.any(near < _POLE_CLEARANCE * h):
            h = np.minimum(h, near / _POLE_CLEARANCE)
            ratio = _log_derivatives(frame, s, h, denominators)
        if band is None:
            trace = _dense_log_derivative(frame, controllers, b, c, s, h, scale)
        else:  # a mode that has converged stays (its LU is most of a step's work)
            trace = np.ones(s.size, dtype=complex)
            trace[live] = _band_log_derivative(frame, controllers, band, s[live], h[live], scale)
        # det A has the members' clamped–clamped poles; F = det A · Π(denominators) does
        # not, and F′/F = tr(A⁻¹A′) + Σ (log denominator)′.
        trace = trace + ratio.sum(axis=(1, 2))
        if np.any(twins):
            with np.errstate(divide="ignore", invalid="ignore"):
                repulsion = np.where(twins, 1.0 / (s[:, None] - s[None, :]), 0.0).sum(axis=1)
            trace = trace - repulsion
        step = np.where(live, -1.0 / trace, 0.0)
        s = s + step
        if np.any(np.abs(s - start) > reach) or not np.all(np.isfinite(s)):
            return None
        converged = np.abs(step) <= _NEWTON_TOLERANCE * np.abs(s)
        if band is not None:
            live &= ~converged
        if np.all(converged):
            break
        quiet = np.where(np.abs(step) <= _NEWTON_STALL * np.abs(s), quiet + 1, 0)
        if np.all(converged | (quiet >= _STALL_STEPS)):
            break  # converged to rounding: more steps only wander
    else:
        return None
    gaps = np.where(twins | np.eye(s.size, dtype=bool), np.inf, np.abs(s[:, None] - s[None, :]))
    if np.any(gaps < 1e-6 * np.abs(s)[:, None]):
        return None
    return s


MAX_LOOP_DOFS = 300
"""Joint DOFs (offset sensors' nodes included) up to which the exact closed loop is followed
on dense matrices (``loop``, ``run``, ``placement``): each continuation step solves the
dense loop matrix at every followed mode many times. Measured for 10 modes on trusses of
1-element members (one core): 60 DOFs 2.3 processor s, 150 3.6 s, 300 14 s, 450 78 s, 600
over 10 minutes. Beyond it the loop runs on the band (:mod:`~waveabsorb.structure.band_loop`)."""
MAX_LOOP_BAND_WORK = 2.0e7
"""n·(b + 1)² at most (n joint DOFs, b the loop's half-bandwidth) of a structure whose exact
closed loop runs on the band: one LU with its derivative is about 8·n·b² flops per mode and
Newton step (the 100-bay space truss, n = 1,800 and b = 35: 2.4e6)."""


def loop_layout(structure: Structure):
    """The exact frame of the sensor-split structure, its actuator and sensor vectors, and
    its loop's band layout (``None``: dense).

    Beyond :data:`MAX_LOOP_DOFS` the frame is the structure with its straight runs of like
    members merged, the actuators' and sensors' nodes kept
    (:func:`~waveabsorb.structure.exact_modes.merged_runs`): exact, and a cantilever cut
    into 300 members is then one member, where its 900-DOF joint stiffness (eigenvalues
    spanning 1e12) leaves det A noise at 1e-7 and the poles cannot be followed.

    Raises
    ------
    ValueError
        The band's work n·(b + 1)² above :data:`MAX_LOOP_BAND_WORK`.
    """
    from waveabsorb.structure.band_loop import loop_band
    from waveabsorb.structure.exact_modes import merged_runs

    split, sensors = with_sensor_nodes(structure)
    frame = exact_frame(split)
    if frame.n_dof > MAX_LOOP_DOFS:
        merged = merged_runs(split, keep_actuators=True, keep_nodes=sensors)
        if merged is not split:
            frame = exact_frame(merged)
            split = merged
    b, c = actuator_vectors(split, frame.joints, sensors)
    if frame.n_dof <= MAX_LOOP_DOFS:
        return frame, b, c, None
    band = loop_band(frame.n_dof, frame._assembly[3], b, c)
    work = frame.n_dof * (band.bandwidth + 1) ** 2
    if work > MAX_LOOP_BAND_WORK:
        raise ValueError(
            f"structure {structure.name!r} has {frame.n_dof:,} joint DOFs of half-bandwidth "
            f"{band.bandwidth}; its exact closed loop takes n·(b + 1)² ≤ {MAX_LOOP_BAND_WORK:.0e} "
            f"(got {work:.2g}: a band LU per mode and Newton step; docs/limits.md)"
        )
    return frame, b, c, band


def check_loop_size(structure: Structure) -> None:
    """Refuse (before any work) a structure too large for the exact closed loop
    (:func:`loop_layout`'s bound; a structure of at most :data:`MAX_LOOP_DOFS` joint DOFs
    passes without building its frame)."""
    split, _ = with_sensor_nodes(structure)
    if joint_dofs(split).n_dof > MAX_LOOP_DOFS:
        loop_layout(structure)


def exact_closed_loop_poles(
    structure: Structure, controllers, count: int, layout=None
) -> tuple[np.ndarray, np.ndarray]:
    """Open-loop ωₙ and the exact closed-loop poles of the first ``count`` modes (rad/s).
    ``layout``: the structure's :func:`loop_layout`, if the caller has it.

    Raises
    ------
    ValueError
        If a root cannot be followed (Newton fails to converge at some gain step), or the
        structure is too large (:func:`loop_layout`).
    """
    frame, b, c, band = loop_layout(structure) if layout is None else layout
    omega = natural_frequencies(frame, count)
    twins = np.abs(omega[:, None] - omega[None, :]) < _DEGENERATE * omega[:, None]
    np.fill_diagonal(twins, False)
    # Off the exact roots (A is singular there), and degenerate modes apart from each other.
    rank = np.array([np.count_nonzero(twins[k, :k]) for k in range(omega.size)])
    s = 1j * omega * (1.0 + 1e-9 + 1e-7 * rank) - 1e-9 * omega
    scale, increment = 0.0, 1.0 / CONTINUATION_STEPS
    while scale < 1.0:
        target = min(1.0, scale + increment)
        moved = _newton(frame, controllers, b, c, s, target, twins, band)
        if moved is None:
            increment /= 2.0
            if increment < 1e-4:
                gains = ", ".join(f"{k.gain:.3g} at {k.node}" for k in controllers)
                raise ValueError(
                    f"closed-loop poles could not be followed beyond gain fraction {scale:.3g} "
                    f"(controller gains {gains}): a gain far above its joint's design moves "
                    "them too far to follow; lower [[structure.actuators]] gain"
                )
            continue
        s, scale = moved, target
        increment = min(2.0 * increment, 1.0 / CONTINUATION_STEPS)
    return omega, s
