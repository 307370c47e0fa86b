"""Closed-loop assembly in state space: M = −C θ around the modal plant, with a disturbance
moment at the actuator. Works identically for continuous and discrete realizations."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import DiscreteModalPlant

StateSpace = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class ClosedLoop:
    """A closed loop in state space with its disturbance input and outputs.

    Input: a moment disturbance d (N·m) added to the actuator moment. Outputs: the plant
    outputs (first: the sensor θ, rad), then the control moment M = −C θ (N·m), as the
    controller computes it (with a computation delay τ it reaches the actuator τ later;
    the disturbance acts at the actuator, undelayed). State: plant states (with a delay,
    the past commands after the structure's), then controller states.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float | None
    n_plant_states: int
    output_names: tuple[str, ...] = field(default=())

    @property
    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.a)


def feedback(
    plant: StateSpace,
    controller: StateSpace,
    disturbance: tuple[np.ndarray, np.ndarray] | None = None,
) -> StateSpace:
    """Negative feedback u = −K(y₀) around a single-input plant, disturbance at the input.

    Works identically for continuous and discrete realizations. The algebraic loop of
    two direct feedthroughs is solved exactly: u = −(1 + D_c D_p)⁻¹(…).

    Parameters
    ----------
    plant, controller
        ``(A, B, C, D)`` each.
    disturbance
        ``(B_w, D_w)`` (``(n, 1)``, ``(p, 1)``): where the disturbance enters the plant
        when not with u (a delayed plant's undelayed actuator column); default ``(B, D)``.

    Returns
    -------
    A, B, C, D
        Input: disturbance; outputs: plant outputs then the control moment u.
    """
    if disturbance is not None:
        return _feedback_apart(plant, controller, *disturbance)
    ap, bp, cp, dp = plant
    ac, bc, cc, dc = controller
    if bp.shape[1] != 1:
        raise ValueError("feedback expects a single-input plant (the actuator)")
    cp0, dp0 = cp[:1], dp[:1]
    loop = 1.0 + float(dc[0, 0] * dp0[0, 0])
    if abs(loop) < 1e-12:
        raise ValueError("the loop is ill-posed: 1 + D_c·D_p = 0")
    # u = kx·x + kc·xc + kd·d
    kx = -(dc @ cp0) / loop
    kc = -cc / loop
    kd = -(dc @ dp0) / loop
    n, m = ap.shape[0], ac.shape[0]
    a = np.zeros((n + m, n + m))
    a[:n, :n] = ap + bp @ kx
    a[:n, n:] = bp @ kc
    y_x = cp0 + dp0 @ kx
    y_c = dp0 @ kc
    a[n:, :n] = bc @ y_x
    a[n:, n:] = ac + bc @ y_c
    u_d = kd + 1.0  # total plant input per unit disturbance
    b = np.vstack([bp @ u_d, bc @ (dp0 @ u_d)])
    c = np.vstack([np.hstack([cp + dp @ kx, dp @ kc]), np.hstack([kx, kc])])
    d = np.vstack([dp @ u_d, kd])
    return a, b, c, d


def _feedback_apart(plant, controller, bw, dw) -> StateSpace:
    """:func:`feedback` with the disturbance entering at ``(bw, dw)``, not with u."""
    _, bp, _, dp = plant
    _, bc, _, dc = controller
    a, _, c, _ = feedback(plant, controller)
    loop = 1.0 + float(dc[0, 0] * dp[0, 0])
    kd = -(dc @ dw[:1]) / loop  # u per unit disturbance (through D_w and D_c)
    b = np.vstack([bp @ kd + bw, bc @ (dp[:1] @ kd + dw[:1])])
    d = np.vstack([dp @ kd + dw, kd])
    return a, b, c, d


def close_loop(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, gain: float = 1.0
) -> ClosedLoop:
    """Close M = −g·C θ around a continuous or discrete plant (first output = sensor).

    ``gain`` scales the output of the controller's (cached) realization, so a gain sweep
    reuses one realization instead of realizing g·C anew at every gain.
    """
    discrete = isinstance(plant, DiscreteModalPlant)
    if discrete != controller.is_discrete:
        raise ValueError("plant and controller must both be continuous or both discrete")
    if discrete and abs(plant.dt - controller.dt) > 1e-12 * plant.dt:
        raise ValueError(f"plant dt = {plant.dt} differs from controller dt = {controller.dt}")
    names = plant.continuous.output_names if discrete else plant.output_names
    ac, bc, cc, dc = controller.state_space()
    if gain != 1.0:
        cc, dc = gain * cc, gain * dc
    realization = plant.state_space()
    disturbance = None
    if discrete and plant.delay_s:  # the disturbance acts at the actuator, undelayed
        _, b_now, _, d_now = plant.undelayed_state_space()
        rows = realization[0].shape[0] - b_now.shape[0]
        disturbance = (np.vstack([b_now[:, :1], np.zeros((rows, 1))]), d_now[:, :1])
    a, b, c, d = feedback(realization, (ac, bc, cc, dc), disturbance)
    return ClosedLoop(
        a,
        b,
        c,
        d,
        plant.dt if discrete else None,
        realization[0].shape[0],
        (*names, "moment"),
    )
