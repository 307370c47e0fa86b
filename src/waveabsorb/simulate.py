"""Time responses of the sampled loop: the BEAM.M forced response and initial conditions.

Discrete linear systems are simulated in their eigen-coordinates, q⁺ = Λq + βu, one
complex multiply-add per state and step in a Numba-compiled loop (NumPy has no recursion
primitive, and ``scipy.signal.lfilter`` would need one call per eigenvalue). Where the
eigenvector matrix is ill-conditioned (cond > 1e8, a nearly defective system) the plain
state recursion is used instead; both give the same samples to rounding (a test checks it).
Numba is imported on first use, not with the package.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import check_positive
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop import ClosedLoop, close_loop, closed_loop_response, plant_response
from waveabsorb.sampling import DiscreteModalPlant

EIGEN_CONDITION_LIMIT = 1e8
BEAM_M_DISTURBANCE_NM = 0.05
"""BEAM.M's disturbance amplitude: u = 0.05 sin(2πft) N·m at the plant input."""


def simulate_discrete(
    system: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    u: np.ndarray,
    x0: np.ndarray | None = None,
    *,
    method: str = "auto",
    eigen: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Outputs ``(n_steps, n_out)`` of x⁺ = Ax + Bu, y = Cx + Du for a single input ``u``.

    ``method`` is ``"eigen"``, ``"recursion"`` or ``"auto"`` (eigen unless ill-conditioned);
    ``eigen`` = (values, vectors, inverse of vectors) of A when already known.
    """
    a, b, c, d = system
    u = np.asarray(u, dtype=float).ravel()
    n = a.shape[0]
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    if method not in ("auto", "eigen", "recursion"):
        raise ValueError(f"method must be 'auto', 'eigen' or 'recursion' (got {method!r})")
    if method != "recursion":
        if eigen is None:
            lam, vec = np.linalg.eig(a)
            inverse = np.linalg.inv(vec)
        else:
            lam, vec, inverse = eigen
        # Frobenius-norm condition number: an upper bound of the 2-norm one, no SVD needed.
        condition = np.linalg.norm(vec) * np.linalg.norm(inverse)
        if method == "eigen" or condition < EIGEN_CONDITION_LIMIT:
            return _simulate_eigen(lam, vec, inverse, b[:, 0], c, d[:, 0], u, x0)
    return _simulate_recursion(a, b[:, 0], c, d[:, 0], u, x0)


def _simulate_eigen(lam, vec, inverse, b, c, d, u, x0) -> np.ndarray:
    # LAPACK returns exactly conjugate eigenpairs (and eigenvectors) for a real matrix, and
    # with real inputs their coordinates stay conjugate: run one of each pair, count it twice.
    keep = lam.imag >= 0.0
    weight = np.where(lam.imag > 0.0, 2.0, 1.0)[keep]
    beta = (inverse @ b.astype(complex))[keep]
    q0 = (inverse @ x0.astype(complex))[keep]
    c_modal = (c @ vec)[:, keep] * weight
    out = np.empty((u.size, c.shape[0]))
    _kernels().diagonal(lam[keep], beta, q0, c_modal.astype(complex), d.astype(float), u, out)
    return out


def _simulate_recursion(a, b, c, d, u, x0) -> np.ndarray:
    out = np.empty((u.size, c.shape[0]))
    _kernels().dense(a, b.astype(float), c, d.astype(float), u, x0.astype(float), out)
    return out


def _kernels():
    from waveabsorb import _simulation_kernels

    return _simulation_kernels


@dataclass(frozen=True)
class ForcedResponse:
    """Open- and closed-loop response to a sinusoidal disturbance moment at the actuator.

    Attributes
    ----------
    time_s, disturbance_nm
        Sample times (s) and the disturbance (N·m).
    theta_open_rad, theta_closed_rad
        Sensor angle without and with control (rad).
    moment_closed_nm
        The control moment M = −Cθ (N·m).
    amplitude_open_rad, amplitude_closed_rad
        Steady-state amplitudes, exact, from the discrete frequency responses at the
        disturbance frequency (the record itself may be too short to settle: at ζ = 0.0036
        mode 1 needs ~40 s).
    peak_open_rad, peak_closed_rad
        Largest |θ| within the simulated record (BEAM.M's plot).
    reduction_db
        20 log10(amplitude_open / amplitude_closed).
    """

    frequency_hz: float
    time_s: np.ndarray
    disturbance_nm: np.ndarray
    theta_open_rad: np.ndarray
    theta_closed_rad: np.ndarray
    moment_closed_nm: np.ndarray
    amplitude_open_rad: float
    amplitude_closed_rad: float
    peak_open_rad: float
    peak_closed_rad: float

    @property
    def reduction_db(self) -> float:
        return float(20 * np.log10(self.amplitude_open_rad / self.amplitude_closed_rad))

    def summary(self) -> dict:
        return {
            "disturbance_hz": self.frequency_hz,
            "amplitude_open_rad": self.amplitude_open_rad,
            "amplitude_closed_rad": self.amplitude_closed_rad,
            "reduction_db": self.reduction_db,
            "peak_open_rad": self.peak_open_rad,
            "peak_closed_rad": self.peak_closed_rad,
            "peak_moment_nm": float(np.max(np.abs(self.moment_closed_nm))),
        }

    def csv_text(self) -> str:
        header = "time_s,disturbance_nm,theta_open_rad,theta_closed_rad,moment_closed_nm"
        columns = np.column_stack(
            [
                self.time_s,
                self.disturbance_nm,
                self.theta_open_rad,
                self.theta_closed_rad,
                self.moment_closed_nm,
            ]
        )
        lines = [header] + [",".join(f"{v:.12g}" for v in row) for row in columns]
        return "\n".join(lines) + "\n"


def forced_response(
    plant: DiscreteModalPlant,
    controller: Zpk,
    frequency_hz: float,
    *,
    amplitude_nm: float = BEAM_M_DISTURBANCE_NM,
    duration_s: float | None = None,
    loop: ClosedLoop | None = None,
) -> ForcedResponse:
    """BEAM.M's forced response: d = A sin(2πft) N·m at the plant input, t ∈ [0, 20/f].

    Parameters
    ----------
    plant, controller
        The sampled loop (same dt).
    frequency_hz
        Disturbance frequency f (Hz), below Nyquist.
    amplitude_nm
        Disturbance amplitude (N·m).
    duration_s
        Record length (s); BEAM.M's 20/f by default.
    loop
        The closed loop of ``plant`` and ``controller`` if already built.
    """
    f = check_positive(frequency_hz, "frequency_hz", "Hz")
    check_positive(amplitude_nm, "amplitude_nm", "N·m")
    dt = plant.dt
    if f >= 0.5 / dt:
        raise ValueError(
            f"frequency_hz = {f:g} Hz is not below the Nyquist frequency {0.5 / dt:g} Hz"
        )
    duration = 20.0 / f if duration_s is None else check_positive(duration_s, "duration_s", "s")
    time = np.arange(0.0, duration + 0.5 * dt, dt)
    d = amplitude_nm * np.sin(2 * np.pi * f * time)
    open_y = simulate_discrete(plant.state_space(), d, eigen=plant.eigen())[:, 0]
    loop = close_loop(plant, controller) if loop is None else loop
    closed = simulate_discrete((loop.a, loop.b, loop.c, loop.d), d, eigen=loop.eigen)
    omega = np.array([2 * np.pi * f])
    steady_open = amplitude_nm * abs(plant_response(plant, omega)[0])
    steady_closed = amplitude_nm * abs(closed_loop_response(plant, controller, omega)[0])
    return ForcedResponse(
        frequency_hz=f,
        time_s=time,
        disturbance_nm=d,
        theta_open_rad=open_y,
        theta_closed_rad=closed[:, 0],
        moment_closed_nm=closed[:, -1],
        amplitude_open_rad=float(steady_open),
        amplitude_closed_rad=float(steady_closed),
        peak_open_rad=float(np.max(np.abs(open_y))),
        peak_closed_rad=float(np.max(np.abs(closed[:, 0]))),
    )


def modal_initial_state(plant_modes: int, amplitudes: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Plant state ``[ωη, η̇]`` per mode for modal displacement amplitudes η (m·√kg)."""
    state = np.zeros(2 * plant_modes)
    scale = np.where(omega > 0, omega, 1.0)
    state[0::2] = np.asarray(amplitudes, dtype=float) * scale
    return state


@dataclass(frozen=True)
class InitialConditionResponse:
    """Free response from an initial plant state, open and closed loop (θ in rad)."""

    time_s: np.ndarray
    theta_open_rad: np.ndarray
    theta_closed_rad: np.ndarray
    moment_closed_nm: np.ndarray


def initial_condition_response(
    plant: DiscreteModalPlant,
    controller: Zpk,
    initial_state: np.ndarray,
    duration_s: float,
) -> InitialConditionResponse:
    """Release the plant from ``initial_state`` (controller at rest) for ``duration_s``."""
    duration = check_positive(duration_s, "duration_s", "s")
    x0 = np.asarray(initial_state, dtype=float)
    if x0.shape != (2 * plant.n_modes,):
        raise ValueError(f"initial_state must have {2 * plant.n_modes} entries (got {x0.shape})")
    dt = plant.dt
    time = np.arange(0.0, duration + 0.5 * dt, dt)
    zeros = np.zeros(time.size)
    open_y = simulate_discrete(plant.state_space(), zeros, x0, eigen=plant.eigen())[:, 0]
    loop = close_loop(plant, controller)
    x0_loop = np.concatenate([x0, np.zeros(loop.a.shape[0] - x0.size)])
    closed = simulate_discrete((loop.a, loop.b, loop.c, loop.d), zeros, x0_loop, eigen=loop.eigen)
    return InitialConditionResponse(time, open_y, closed[:, 0], closed[:, -1])
