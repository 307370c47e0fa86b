"""Sampled-data loops of a structure: every joint controller digital, at one sampling period.

The plant is the FE model in modal form (:class:`waveabsorb.plant.modal.ModalPlant`, all
actuators as inputs, all sensors as displacement-type outputs), discretized by zero-order
hold mode by mode (:func:`waveabsorb.plant.sampled.discretize_plant`, exact for a sampled
loop). Each moment controller κR(s) is discretized by matched pole–zero (or Tustin); the
force law κs becomes κ(z − 1)/(zT), the backward difference of the sampled displacement.
The loop has no computational delay (u_k from y_k, as the beam's loop).

Closed-loop damping of a discrete pole z is that of s = ln(z)/T.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import check_dt
from waveabsorb.controllers.discretize import matched, tustin
from waveabsorb.controllers.laws import low_pass
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import discretize_plant
from waveabsorb.structure.description import Structure
from waveabsorb.structure.exact_loop import signal_vectors
from waveabsorb.structure.fe import all_modes, assemble_frame, frame_modes
from waveabsorb.structure.sensors import with_sensor_nodes

METHODS = ("matched", "tustin")


@dataclass(frozen=True)
class SampledStructureLoop:
    """Eigenvalues of the sampled closed loop.

    Attributes
    ----------
    dt
        Sampling period T (s).
    z_poles
        Every closed-loop eigenvalue (plant and controller states), z-plane.
    s_poles
        ln(z)/T of each (rad/s); undefined (nan) at z = 0.
    stable
        All |z| < 1.
    """

    dt: float
    z_poles: np.ndarray
    s_poles: np.ndarray
    stable: bool

    def damping_near(self, poles_rad_s: np.ndarray) -> np.ndarray:
        """Damping ratio of the sampled pole nearest each given continuous pole (rad/s)."""
        poles = np.asarray(poles_rad_s, dtype=complex)
        candidates = self.s_poles[np.isfinite(self.s_poles) & (self.s_poles.imag > 0.0)]
        nearest = candidates[np.argmin(np.abs(candidates[None, :] - poles[:, None]), axis=1)]
        return -nearest.real / np.abs(nearest)


def _digital(controller, dt: float, method: str, cutoff_rad_s: float | None) -> Zpk:
    roll_off = None if cutoff_rad_s is None else low_pass(cutoff_rad_s)
    if controller.kind == "force":  # κ s → κ (z − 1)/(z T)
        law = Zpk([1.0], [0.0], controller.gain / dt, dt, name="backward difference")
        if roll_off is not None:
            law = law * (matched(roll_off, dt) if method == "matched" else tustin(roll_off, dt))
        return law
    if controller.rational is None:
        raise ValueError("a sampled loop needs a rational √s: design with rational=True")
    law = controller.rational * controller.gain
    if roll_off is not None:
        law = law * roll_off
    return matched(law, dt) if method == "matched" else tustin(law, dt)


def sampled_closed_loop(
    structure: Structure,
    controllers,
    dt: float,
    *,
    method: str = "matched",
    cutoff_rad_s: float | None = None,
    modes: int | None = None,
) -> SampledStructureLoop:
    """The structure's sampled closed loop at period ``dt`` (s) with every controller digital.

    Parameters
    ----------
    structure, controllers
        As for :func:`waveabsorb.structure.closed_loop.closed_loop`.
    dt
        Sampling period T (s).
    method
        Controller discretization: ``"matched"`` or ``"tustin"``.
    cutoff_rad_s
        A second-order low-pass (:func:`waveabsorb.controllers.laws.low_pass`) in series
        with every controller, or ``None``. Without one, the rational √s keeps a large
        high-frequency gain, and FE modes far above the design band (between a few times
        the band and Nyquist) go unstable, however fast the loop samples; a roll-off adds
        phase lag that does the same to modes near its cutoff. The followed modes converge
        to the continuous loop as T → 0 (``tests/test_structure.py``).
    modes
        FE modes in the plant (default: all).
    """
    dt = check_dt(dt)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS} (got {method!r})")
    if len(controllers) != len(structure.actuators):
        raise ValueError(
            f"controllers: {len(controllers)} given for {len(structure.actuators)} actuators"
        )
    split, _ = with_sensor_nodes(structure)
    fe = assemble_frame(split)
    modal = all_modes(fe) if modes is None else frame_modes(fe, min(modes, fe.n_dof))
    b, c = signal_vectors(structure, fe.joints)
    phi = modal.shapes
    bq = phi.T @ fe.joint_vector(b)
    cq = fe.joint_vector(c).T @ phi
    names = tuple(f"{a.kind}:{a.node}" for a in structure.actuators)
    plant = ModalPlant(
        modal.natural_frequencies_rad_s,
        np.zeros(phi.shape[1]),
        bq,
        cq,
        np.zeros_like(cq),
        names,
        names,
    )
    pa, pb, pc, _ = discretize_plant(plant, dt, "zoh").state_space()
    n_p = pa.shape[0]
    parts = [_digital(k, dt, method, cutoff_rad_s).state_space() for k in controllers]
    n_c = sum(p[0].shape[0] for p in parts)
    full = np.zeros((n_p + n_c, n_p + n_c))
    full[:n_p, :n_p] = pa
    offset = n_p
    for k, (ac, bc, cc, dc) in enumerate(parts):
        size = ac.shape[0]
        rows = slice(offset, offset + size)
        full[:n_p, :n_p] -= dc[0, 0] * np.outer(pb[:, k], pc[k])  # u = −(Cc xc + Dc y)
        full[:n_p, rows] = -np.outer(pb[:, k], cc[0])
        full[rows, :n_p] = np.outer(bc[:, 0], pc[k])
        full[rows, rows] = ac
        offset += size
    z = np.linalg.eigvals(full)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(z) > 0.0, np.log(z.astype(complex)) / dt, np.nan)
    return SampledStructureLoop(dt, z, s, bool(np.all(np.abs(z) < 1.0)))
