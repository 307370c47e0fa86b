"""Time responses of the sampled loop: the BEAM.M forced response and initial conditions.

The closed loop is assembled once in state space (:func:`waveabsorb.loop.assembly.close_loop`)
and stepped exactly by the lifted recursion of :mod:`waveabsorb.simulate.lifted`, in NumPy:
no compiled code, so a forced response costs milliseconds from a cold start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import check_positive
from waveabsorb._display import Rows, Summary, num
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.frequency import plant_response
from waveabsorb.plant.sampled import DiscreteModalPlant
from waveabsorb.simulate.lifted import lifted_response

MAX_SAMPLES = 4_000_000
"""Longest record a time response may ask for (samples): 4 s and 300 MB at 40 states."""
BEAM_M_DISTURBANCE_NM = 0.05
MAX_AMPLITUDE_NM = 1e9
"""Largest disturbance amplitude (N·m): far beyond any actuator (the FSS's is 0.05 N·m, a
spacecraft's largest reaction wheels give ~1 N·m); the response is linear in it, and 1e308
had overflowed the record, whose peaks then read null."""
"""BEAM.M's disturbance amplitude: u = 0.05 sin(2πft) N·m at the plant input."""
BEAM_M_DISTURBANCE_HZ = 1.0
"""BEAM.M's disturbance frequency f (Hz)."""


def simulate_discrete(
    system: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    u: np.ndarray,
    x0: np.ndarray | None = None,
) -> np.ndarray:
    """Outputs ``(n_steps, n_out)`` of x⁺ = Ax + Bu, y = Cx + Du for an input ``u``
    ``(n_steps,)`` or ``(n_steps, n_in)``, from ``x0`` (default zero); exact (lifted)."""
    return lifted_response(system, u, x0)


def simulate_loop(
    plant: DiscreteModalPlant,
    controller: Zpk | None,
    disturbance_nm: np.ndarray,
    initial_state: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Sensor angle θ (rad) and control moment u (N·m) of the sampled loop, per sample.

    The disturbance moment (N·m) is added at the actuator; the plant starts from
    ``initial_state`` (``(2 n_modes,)``, default rest) and the controller at rest
    (``None``: open loop, u = 0). With a computation delay τ (``plant.delay_s``) u is the
    moment computed at each sample, which reaches the actuator τ later (the commands
    before the start are zero); the disturbance is not delayed.
    """
    if plant.input_blocks.shape[2] != 1:
        raise ValueError("simulate_loop expects a single-input plant (the actuator)")
    d = np.asarray(disturbance_nm, dtype=float).ravel()
    n = 2 * plant.n_modes
    x0 = np.zeros(n) if initial_state is None else np.asarray(initial_state, dtype=float)
    if controller is None:
        y = lifted_response(plant.undelayed_state_space(), d, x0)
        return y[:, 0], np.zeros(d.size)
    if not controller.is_discrete or abs(controller.dt - plant.dt) > 1e-12 * plant.dt:
        raise ValueError("controller must be discrete with the plant's sampling period")
    loop = close_loop(plant, controller)
    state = np.concatenate([x0, np.zeros(loop.a.shape[0] - n)])
    y = lifted_response((loop.a, loop.b, loop.c, loop.d), d, state)
    return y[:, 0], y[:, -1]


@dataclass(frozen=True, repr=False)
class ForcedResponse(Summary):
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
        mode 1 needs ~40 s). An unstable closed loop has no steady state: NaN.
    stable, spectral_radius
        The closed loop's verdict and max |z| of its poles.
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
    stable: bool
    spectral_radius: float

    @property
    def reduction_db(self) -> float:
        """20 log10(open/closed steady amplitude) in dB; NaN for an unstable loop."""
        return float(20 * np.log10(self.amplitude_open_rad / self.amplitude_closed_rad))

    @property
    def peak_moment_nm(self) -> float:
        """Largest |M| of the control moment within the record (N·m)."""
        return float(np.max(np.abs(self.moment_closed_nm)))

    def _summary(self) -> tuple[str, Rows]:
        if self.stable:
            verdict = f"stable, reduction {num(self.reduction_db)} dB"
            steady = (
                f"{num(self.amplitude_open_rad)} rad open, "
                f"{num(self.amplitude_closed_rad)} rad closed"
            )
        else:
            verdict, steady = "UNSTABLE", "none (the closed loop is unstable)"
        return f"ForcedResponse at {self.frequency_hz:g} Hz: {verdict}", [
            ("steady amplitude", steady),
            (
                "peak in the record",
                f"{num(self.peak_open_rad)} rad open, "
                f"{num(self.peak_closed_rad)} rad closed, |M| {num(self.peak_moment_nm)} N·m",
            ),
            ("closed-loop poles", f"max |z| = {num(self.spectral_radius, 6)}"),
            ("record", _record(self.time_s) + " (.time_s, .theta_open_rad, .theta_closed_rad)"),
        ]


def _record(time_s: np.ndarray) -> str:
    """``1001 samples over 10 s``."""
    span = float(time_s[-1] - time_s[0]) if time_s.size else 0.0
    return f"{time_s.size} samples over {span:g} s"


def forced_response(
    plant: DiscreteModalPlant,
    controller: Zpk,
    frequency_hz: float,
    *,
    amplitude_nm: float = BEAM_M_DISTURBANCE_NM,
    duration_s: float | None = None,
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

    Returns
    -------
    ForcedResponse

    Examples
    --------
    >>> import waveabsorb as wa
    >>> setup = wa.build_loop(wa.fss(), wa.LoopSettings())
    >>> response = wa.forced_response(setup.plant, setup.controller, 1.0)
    >>> float(response.time_s[-1]), round(response.reduction_db, 2)  # BEAM.M's 20/f record
    (20.0, 4.61)
    """
    f = check_positive(frequency_hz, "frequency_hz", "Hz")
    check_positive(amplitude_nm, "amplitude_nm", "N·m")
    if amplitude_nm > MAX_AMPLITUDE_NM:
        raise ValueError(
            f"amplitude_nm must be at most {MAX_AMPLITUDE_NM:g} N·m (got {amplitude_nm:g})"
        )
    dt = plant.dt
    if f >= 0.5 / dt:
        raise ValueError(
            f"frequency_hz = {f:g} Hz is not below the Nyquist frequency {0.5 / dt:g} Hz"
        )
    duration = 20.0 / f if duration_s is None else check_positive(duration_s, "duration_s", "s")
    if not np.isfinite(duration):  # 20/f of a denormal f
        raise ValueError(f"frequency_hz = {f:g} Hz is too low: its 20/f record has no end")
    time = sample_times(duration, dt)
    d = amplitude_nm * np.sin(2 * np.pi * f * time)
    open_y, _ = simulate_loop(plant, None, d)
    theta, moment = simulate_loop(plant, controller, d)
    omega = np.array([2 * np.pi * f])
    g = plant_response(plant, omega)[0]
    g_disturbance = plant_response(plant.without_delay(), omega)[0]  # d is not delayed
    steady_open = amplitude_nm * abs(g_disturbance)
    radius = float(np.max(np.abs(close_loop(plant, controller).poles)))
    stable = radius < 1.0
    steady_closed = (
        amplitude_nm * abs(g_disturbance / (1.0 + controller.frequency_response(omega)[0] * g))
        if stable
        else np.nan
    )
    return ForcedResponse(
        frequency_hz=f,
        time_s=time,
        disturbance_nm=d,
        theta_open_rad=open_y,
        theta_closed_rad=theta,
        moment_closed_nm=moment,
        amplitude_open_rad=float(steady_open),
        amplitude_closed_rad=float(steady_closed),
        peak_open_rad=float(np.max(np.abs(open_y))),
        peak_closed_rad=float(np.max(np.abs(theta))),
        stable=stable,
        spectral_radius=radius,
    )


def sample_times(duration_s: float, dt: float) -> np.ndarray:
    """0, T, 2T, … up to ``duration_s`` (to the nearest sample); at most :data:`MAX_SAMPLES`."""
    samples = np.floor(duration_s / dt + 0.5) + 1  # inf for a denormal frequency's 20/f
    if not samples <= MAX_SAMPLES:
        raise ValueError(
            f"a {duration_s:g} s record at dt = {dt:g} s is {samples:.3g} samples "
            f"(more than {MAX_SAMPLES:.0e}); shorten it or raise the frequency"
        )
    return np.arange(int(samples)) * dt


def modal_initial_state(plant_modes: int, amplitudes: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Plant state ``[ωη, η̇]`` per mode for modal displacement amplitudes η (m·√kg)."""
    state = np.zeros(2 * plant_modes)
    scale = np.where(omega > 0, omega, 1.0)
    state[0::2] = np.asarray(amplitudes, dtype=float) * scale
    return state


@dataclass(frozen=True, repr=False)
class InitialConditionResponse(Summary):
    """Free response from an initial plant state, open and closed loop (θ in rad)."""

    time_s: np.ndarray
    theta_open_rad: np.ndarray
    theta_closed_rad: np.ndarray
    moment_closed_nm: np.ndarray

    def _summary(self) -> tuple[str, Rows]:
        def peak(x: np.ndarray) -> str:
            return num(float(np.max(np.abs(x)))) if x.size else "—"

        return f"InitialConditionResponse: {_record(self.time_s)}", [
            (
                "peak |θ|",
                f"{peak(self.theta_open_rad)} rad open, {peak(self.theta_closed_rad)} rad closed",
            ),
            ("peak |M|", f"{peak(self.moment_closed_nm)} N·m"),
        ]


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
    time = sample_times(duration, dt)
    zeros = np.zeros(time.size)
    open_y, _ = simulate_loop(plant, None, zeros, x0)
    theta, moment = simulate_loop(plant, controller, zeros, x0)
    return InitialConditionResponse(time, open_y, theta, moment)
