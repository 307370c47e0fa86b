"""Closed loop of a structure with all its joint controllers: exact and FE models.

**Exact** (no truncation): the closed-loop poles continued from the open-loop modes by
Newton's method on det A(s) (:mod:`~waveabsorb.structure.exact_loop`).

**FE**: the frame FE model in modal form (all or the lowest modes), the actuators as
inputs and the sensors as outputs, each controller a state-space realization (the
rational √s of :mod:`waveabsorb.structure.control`; the force law κs as rate feedback);
the closed-loop eigenvalues, each paired with an exact pole (:func:`matched_poles`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.structure.control import JointController
from waveabsorb.structure.description import Structure
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_loop import (
    exact_closed_loop_poles,
    loop_layout,
    loop_matrix,
    loop_window,
    signal_vectors,
)
from waveabsorb.structure.fe import all_modes, assemble_frame, frame_modes
from waveabsorb.structure.sensors import with_sensor_nodes


@dataclass(frozen=True)
class StructureLoop:
    """Closed-loop poles and damping of the first modes.

    Attributes
    ----------
    open_loop_rad_s
        Exact undamped natural frequencies ωₙ (rad/s), ``(n,)``.
    exact_poles
        Exact closed-loop poles (rad/s) continued from jωₙ, ``(n,)``.
    fe_poles
        FE closed-loop poles matched to them, ``(n,)``, or ``None``.
    fe_stable
        Whether no eigenvalue of the FE closed loop (controller states too) lies in the
        right half-plane (marginal ones, an undamped mode no controller reaches, do not
        count; see :data:`MARGINAL`); ``None`` without the FE loop.
    power_share
        ``(n, n_act)``: the share of each mode's dissipated power that each joint
        controller absorbs (exact model, from the mode's closed-loop shape; rows sum to 1).
    fe_modes
        FE modes kept in the FE loop's modal plant (all of the model's, or its lowest when
        it is too large to keep them all); ``None`` without the FE loop.
    """

    structure: Structure
    controllers: tuple[JointController, ...]
    open_loop_rad_s: np.ndarray
    exact_poles: np.ndarray
    fe_poles: np.ndarray | None
    fe_stable: bool | None
    power_share: np.ndarray | None = None
    fe_modes: int | None = None

    @property
    def exact_damping(self) -> np.ndarray:
        return -self.exact_poles.real / np.abs(self.exact_poles)

    @property
    def fe_damping(self) -> np.ndarray | None:
        if self.fe_poles is None:
            return None
        return -self.fe_poles.real / np.abs(self.fe_poles)


MARGINAL = 1e-10
"""A pole with Re s ≤ this × |s| is marginal, not unstable: an undamped mode no controller
reaches (zero at the sensors or actuators: a symmetric structure's local modes) keeps
Re s = 0 up to rounding."""


def unstable(poles: np.ndarray) -> np.ndarray:
    """Which poles (rad/s) lie in the right half-plane beyond rounding (see MARGINAL)."""
    poles = np.asarray(poles, dtype=complex)
    return poles.real > MARGINAL * np.maximum(np.abs(poles), 1e-300)


def modal_loop_parts(
    omega_rad_s: np.ndarray, inputs: np.ndarray, outputs: np.ndarray, controllers
) -> tuple[np.ndarray, np.ndarray]:
    """State matrix of the modal plant closed by joint controllers (negative feedback), as
    ``(open, feedback)``: the loop with the controllers' gains scaled by g is
    ``open + g·feedback`` (g = 1: the designed loop).

    Parameters
    ----------
    omega_rad_s
        The kept modes' natural frequencies ωₙ (rad/s), ``(n_m,)``; the plant is
        η̈ₙ + ωₙ²ηₙ = (Φᵀb)ₙ·u, undamped.
    inputs
        Modal input vectors Φᵀbₖ (mass-normalized shapes: 1/√kg per N or N·m),
        ``(n_m, n_act)``.
    outputs
        Modal output vectors cₖᵀΦ (m/√kg or rad/√kg), ``(n_act, n_m)``.
    controllers
        One :class:`~waveabsorb.structure.control.JointController` per column of
        ``inputs``: a moment controller u = −κR(s)y with R a rational :class:`Zpk`
        (``rational=True``), a force controller u = −κẏ.

    Returns
    -------
    tuple of numpy.ndarray
        Each ``(2n_m + n_c, 2n_m + n_c)``: states ``[η, η̇, controller states]``, the
        moment controllers' states in their order. ``open`` holds the plant, the
        controllers' own dynamics and their reading of y = cᵀΦη; ``feedback`` the gains'
        terms, u into the plant.

    Raises
    ------
    ValueError
        A moment controller without a rational √s.
    """
    omega = np.asarray(omega_rad_s, dtype=float)
    n_m = omega.size
    n_p = 2 * n_m
    realizations = []
    for controller in controllers:
        if controller.kind == "force":
            realizations.append(None)
            continue
        if controller.rational is None:
            raise ValueError("controllers: the FE loop needs a rational √s (rational=True)")
        realizations.append(controller.rational.state_space())
    n_c = sum(r[0].shape[0] for r in realizations if r is not None)
    full = np.zeros((n_p + n_c, n_p + n_c))
    feedback = np.zeros_like(full)
    full[:n_m, n_m:n_p] = np.eye(n_m)
    full[n_m:n_p, :n_m] = -np.diag(omega**2)
    offset = n_p
    for k, (controller, realization) in enumerate(zip(controllers, realizations, strict=True)):
        bq, cq = inputs[:, k], outputs[k]
        if realization is None:  # u = −κ ẏ: acts on η̈ through η̇
            feedback[n_m:n_p, n_m:n_p] -= controller.gain * np.outer(bq, cq)
            continue
        ac, bc, cc, dc = realization
        n = ac.shape[0]
        block = slice(offset, offset + n)
        feedback[n_m:n_p, :n_m] -= controller.gain * dc[0, 0] * np.outer(bq, cq)  # −κ·D·y
        full[block, block] = ac
        full[block, :n_m] = bc[:, 0][:, None] * cq[None, :]  # the controller reads y = cᵀΦη
        feedback[n_m:n_p, block] = -controller.gain * np.outer(bq, cc[0])  # −κ·C·x
        offset += n
    return full, feedback


def modal_loop_matrix(
    omega_rad_s: np.ndarray, inputs: np.ndarray, outputs: np.ndarray, controllers
) -> np.ndarray:
    """The designed loop's state matrix, ``open + feedback`` of :func:`modal_loop_parts`
    (:func:`fe_closed_loop`'s, from the modal data), ``(2n_m + n_c, 2n_m + n_c)``."""
    full, feedback = modal_loop_parts(omega_rad_s, inputs, outputs, controllers)
    return full + feedback


def fe_closed_loop(structure: Structure, controllers, modes: int | None = None):
    """Eigenvalues of the FE closed loop (rad/s) and the FE model's modes.

    The plant is the FE model's ``modes`` lowest modes (default: all), undamped, in modal
    form ``[η, η̇]``; each moment controller a state-space κR(s), each force controller
    rate feedback κ·u̇. With fewer modes than DOFs the modes left out enter as their static
    residual (:func:`_static_residual`): a moment at a truss joint turns it mostly through
    its members' local bending, high modes all, and without them the 100-bay truss's first
    20 modes came out 56–130 % too damped with 100–400 modes kept.
    """
    split, _ = with_sensor_nodes(structure)
    fe = assemble_frame(split)
    modal = all_modes(fe) if modes is None else frame_modes(fe, modes)
    b, c = signal_vectors(structure, fe.joints)
    phi = modal.shapes
    bq = phi.T @ fe.joint_vector(b)  # (n_m, n_act)
    cq = fe.joint_vector(c).T @ phi  # (n_act, n_m)
    omega = modal.natural_frequencies_rad_s
    if omega.size < fe.n_dof:  # truncated: the modes left out as their static residual
        omega2 = omega**2
        residual = _static_residual(fe, fe.joint_vector(b), fe.joint_vector(c), bq, cq, omega2)
        return np.linalg.eigvals(_residual_loop(controllers, bq, cq, omega2, residual)), modal
    return np.linalg.eigvals(modal_loop_matrix(omega, bq, cq, controllers)), modal


def _static_residual(fe, b_full, c_full, bq, cq, omega2) -> np.ndarray:
    """R = cᵀ(K⁻¹ − Φ Ω⁻² Φᵀ) b, ``(n_act, n_act)``: the static flexibility of the modes left
    out between each actuator and each sensor (the static correction of modal truncation).

    cᵀK⁻¹b is taken from the exact model's D(0) over the joints: cubic (and linear axial,
    torsional) elements are statically exact at their nodes, and the joints' matrix is
    well conditioned where a fine mesh's K is not — with 2,000 elements a member K⁻¹b
    wanders by 5e-5 under iterative refinement, more than the residual itself."""
    from scipy.linalg import solveh_banded

    frame = exact_frame(fe.structure)
    n = frame.n_dof
    b, c = b_full[:n], c_full[:n]  # the joint DOFs come first in the FE numbering
    band = frame.band_stiffness(np.zeros(1))[0]  # [j, d] = D[j + d, j], band order
    order = frame.band.order
    static = np.empty_like(b)
    static[order] = solveh_banded(band.T, b[order], lower=True)
    return c.T @ static - (cq / omega2[None, :]) @ bq


def _residual_loop(controllers, bq, cq, omega2, residual) -> np.ndarray:
    """The closed loop's state matrix over [η, η̇, controller states] with the plant's
    feedthrough ``residual`` (y = Cη + R u): u = −D y − C_c x_c − K_f ẏ solved for u,
    (I + D R) u = −D Cη − C_c x_c − K_f C η̇ (the force controllers' rate feedback reads
    the modal velocity: a static residual has none)."""
    n_m, n_act = bq.shape
    d = np.zeros((n_act, n_act))
    k_force = np.zeros((n_act, n_act))
    blocks = []
    for k, controller in enumerate(controllers):
        if controller.kind == "force":
            k_force[k, k] = controller.gain
            continue
        if controller.rational is None:
            raise ValueError("the FE loop needs a rational √s: design with rational=True")
        ac, bc, cc, dc = controller.rational.state_space()
        d[k, k] = controller.gain * dc[0, 0]
        blocks.append((k, ac, bc[:, 0], controller.gain * cc[0]))
    n_c = sum(a.shape[0] for _, a, _, _ in blocks)
    a_c = np.zeros((n_c, n_c))
    b_c = np.zeros((n_c, n_act))
    c_c = np.zeros((n_act, n_c))
    offset = 0
    for k, ac, bc, cc in blocks:
        size = ac.shape[0]
        a_c[offset : offset + size, offset : offset + size] = ac
        b_c[offset : offset + size, k] = bc
        c_c[k, offset : offset + size] = cc
        offset += size
    solve = np.linalg.inv(np.eye(n_act) + d @ residual)
    u_eta, u_rate, u_ctrl = -solve @ d @ cq, -solve @ k_force @ cq, -solve @ c_c
    y_eta, y_rate, y_ctrl = cq + residual @ u_eta, residual @ u_rate, residual @ u_ctrl
    full = np.zeros((2 * n_m + n_c, 2 * n_m + n_c))
    full[:n_m, n_m : 2 * n_m] = np.eye(n_m)
    full[n_m : 2 * n_m, :n_m] = -np.diag(omega2) + bq @ u_eta
    full[n_m : 2 * n_m, n_m : 2 * n_m] = bq @ u_rate
    full[n_m : 2 * n_m, 2 * n_m :] = bq @ u_ctrl
    full[2 * n_m :, :n_m] = b_c @ y_eta
    full[2 * n_m :, n_m : 2 * n_m] = b_c @ y_rate
    full[2 * n_m :, 2 * n_m :] = a_c + b_c @ y_ctrl
    return full


def closed_loop(
    structure: Structure, controllers, count: int = 10, *, fe: bool = True, modes: int | None = None
) -> StructureLoop:
    """Closed-loop poles and damping of the first ``count`` modes, exact and (``fe``) FE.

    Parameters
    ----------
    structure
        With one actuator per controller, in the same order.
    controllers
        From :func:`waveabsorb.structure.control.design_controllers` (``rational=True``
        for the FE loop).
    count
        Modes to follow (exact model).
    modes
        FE modes kept in the modal plant (default: all).
    """
    if len(controllers) != len(structure.actuators):
        raise ValueError(
            f"controllers: {len(controllers)} given for {len(structure.actuators)} actuators"
        )
    layout = loop_layout(structure)  # the frame and band, built once for both
    omega, poles = exact_closed_loop_poles(structure, controllers, count, layout)
    share = joint_power_share(structure, controllers, poles, layout)
    fe_poles, stable = None, None
    if fe:
        eig, modal = fe_closed_loop(structure, controllers, modes)
        stable = not bool(np.any(unstable(eig)))
        fe_poles = matched_poles(eig[eig.imag > 0.0], poles)
        kept = int(modal.natural_frequencies_rad_s.size)
    return StructureLoop(structure, tuple(controllers), omega, poles, fe_poles, stable, share,
                         None if not fe else kept)  # fmt: skip


def assigned(candidates: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Indices into ``candidates``, one distinct one per pole, at the least summed distance
    (:func:`scipy.optimize.linear_sum_assignment`: the nearest alone pairs twin modes of a
    symmetric truss, split by the controllers, with one and the same candidate)."""
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(np.abs(candidates[None, :] - poles[:, None]))
    return cols[np.argsort(rows)]


def matched_poles(candidates: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """The candidates (rad/s) paired one to one with ``poles`` (:func:`assigned`),
    ``poles``' shape."""
    return candidates[assigned(candidates, poles)]


def joint_power_share(
    structure: Structure, controllers, poles: np.ndarray, layout=None
) -> np.ndarray:
    """Share of each closed-loop mode's dissipated power absorbed by each controller.

    The mode's shape d is the null vector of A(sₙ) (its right singular vector of the
    smallest singular value); controller k absorbs Pₖ = ½ Re(Cₖ(jω) yₖ · conj(jω bₖᵀd))
    at ω = |sₙ| with yₖ = cₖᵀd; the shares are Pₖ/ΣP, ``(n_modes, n_act)`` (nan for a
    mode no controller reaches). ``layout``: the structure's
    :func:`~waveabsorb.structure.exact_loop.loop_layout`, if the caller has it.
    """
    frame, b, c, band = loop_layout(structure) if layout is None else layout
    poles = np.asarray(poles, dtype=complex)
    if band is None:
        a = loop_matrix(frame, controllers, b, c, poles)
        shape = np.conj(np.linalg.svd(a)[2][:, -1, :])  # right singular vector of σ_min
    else:
        from waveabsorb.structure.band_loop import null_vectors

        shape = null_vectors(loop_window(frame, controllers, band, poles), band)
    omega = np.abs(poles)
    law = np.column_stack([k.evaluate(1j * omega) for k in controllers])
    y = shape @ c
    x = shape @ b
    power = 0.5 * np.real(law * y * np.conj(1j * omega[:, None] * x))
    total = power.sum(axis=1, keepdims=True)
    # A mode no controller reaches dissipates nothing: its shares are undefined (nan).
    reached = np.abs(total) > 1e-12 * np.abs(power).max()
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(reached, power / total, np.nan)


def absorbed_power_w(
    structure: Structure, controllers, omega_rad_s: np.ndarray, load: np.ndarray
) -> np.ndarray:
    """Time-averaged power (W) each controller absorbs, ``(nfreq, n_act)``, under a harmonic
    load ``load`` (N, N·m over the joint DOFs of the sensor-split structure) at each ω:
    Pₖ = ½ Re(Cₖ yₖ · conj(jω bₖᵀd)), from the exact closed loop."""
    split, _ = with_sensor_nodes(structure)
    frame = exact_frame(split)
    b, c = signal_vectors(structure, frame.joints)
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    s = 1j * omega

    def extra(part):
        return loop_matrix(frame, controllers, b, c, part) - frame.dynamic_stiffness(part)

    d = frame.solve(s, np.asarray(load, dtype=float)[:, None], extra)[:, :, 0]
    y = d @ c
    x = d @ b
    law = np.column_stack([k.evaluate(s) for k in controllers])
    return 0.5 * np.real(law * y * np.conj(1j * omega[:, None] * x))
