"""Closed-loop assembly and analysis: M = −C θ around the modal plant.

The loop is assembled in state space from the plant's modal realization and the
controller's cascade realization; poles are eigenvalues of that matrix (never roots of a
characteristic polynomial). Discrete poles are reported through s = ln(z)/T; for a
zero-order-hold plant, modes above the Nyquist frequency alias, and each mode's pole is
put back on the branch nearest its open-loop continuous pole (for a Tustin plant, which
warps rather than aliases, the principal branch is kept).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from waveabsorb.beam.modal import rigid_modes
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.plant import ModalPlant
from waveabsorb.sampling import DiscreteModalPlant

StateSpace = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class ModeDamping:
    """One structural mode in the closed loop.

    ``frequency_hz`` is the pole's natural frequency |s|/2π, ``damping_ratio`` is −Re s/|s|.
    """

    mode: int
    frequency_hz: float
    damping_ratio: float
    open_loop_frequency_hz: float
    open_loop_damping_ratio: float
    pole: complex

    def as_dict(self) -> dict:
        return {
            "mode": self.mode,
            "frequency_hz": self.frequency_hz,
            "damping_ratio": self.damping_ratio,
            "open_loop_frequency_hz": self.open_loop_frequency_hz,
            "open_loop_damping_ratio": self.open_loop_damping_ratio,
        }


@dataclass(frozen=True)
class ClosedLoop:
    """A closed loop in state space with its disturbance input and outputs.

    Input: a moment disturbance d (N·m) added to the actuator moment. Outputs: the plant
    outputs (first: the sensor θ, rad), then the control moment M = −C θ (N·m).
    State: plant states, then controller states.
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


def feedback(plant: StateSpace, controller: StateSpace) -> StateSpace:
    """Negative feedback u = −K(y₀) around a single-input plant, disturbance at the input.

    Works identically for continuous and discrete realizations. The algebraic loop of
    two direct feedthroughs is solved exactly: u = −(1 + D_c D_p)⁻¹(…).

    Returns
    -------
    A, B, C, D
        Input: disturbance; outputs: plant outputs then the control moment u.
    """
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


def close_loop(plant: ModalPlant | DiscreteModalPlant, controller: Zpk) -> ClosedLoop:
    """Close M = −C θ around a continuous or discrete plant (first output = sensor)."""
    discrete = isinstance(plant, DiscreteModalPlant)
    if discrete != controller.is_discrete:
        raise ValueError("plant and controller must both be continuous or both discrete")
    if discrete and abs(plant.dt - controller.dt) > 1e-12 * plant.dt:
        raise ValueError(f"plant dt = {plant.dt} differs from controller dt = {controller.dt}")
    names = plant.continuous.output_names if discrete else plant.output_names
    a, b, c, d = feedback(plant.state_space(), controller.state_space())
    return ClosedLoop(
        a,
        b,
        c,
        d,
        plant.dt if discrete else None,
        2 * plant.n_modes,
        (*names, "moment"),
    )


# Poles and modes -------------------------------------------------------------------------


def _open_loop_poles(plant: ModalPlant | DiscreteModalPlant) -> tuple[np.ndarray, np.ndarray]:
    """Per mode: the open-loop pole in the loop's domain (s or z) and its reference s."""
    if isinstance(plant, DiscreteModalPlant):
        eig = np.linalg.eigvals(plant.blocks)  # (n, 2)
        upper = np.where(eig[:, 0].imag >= eig[:, 1].imag, eig[:, 0], eig[:, 1])
        s_principal = np.log(upper) / plant.dt
        if plant.method == "zoh":
            continuous = _continuous_poles(plant.continuous)
            s_reference = _unalias(s_principal, continuous.imag, plant.dt)
        else:
            s_reference = s_principal
        return upper, s_reference
    poles = _continuous_poles(plant)
    return poles, poles


def _continuous_poles(plant: ModalPlant) -> np.ndarray:
    omega, zeta = plant.natural_frequencies_rad_s, plant.damping_ratios
    return -zeta * omega + 1j * omega * np.sqrt(1 - zeta**2)


def _unalias(s: np.ndarray, target_imag: np.ndarray, dt: float) -> np.ndarray:
    """Shift Im s by multiples of 2π/T towards ``target_imag`` (and reflect if needed)."""
    period = 2 * np.pi / dt
    shifted = s + 1j * period * np.round((target_imag - s.imag) / period)
    mirrored = s.conjugate() + 1j * period * np.round((target_imag + s.imag) / period)
    use_mirror = np.abs(mirrored.imag - target_imag) < np.abs(shifted.imag - target_imag)
    return np.where(use_mirror, mirrored, shifted)


def _match(open_poles: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Assign each open-loop pole one candidate, globally nearest pairs first."""
    scale = np.maximum(np.abs(open_poles), 1e-12)[:, None]
    cost = np.abs(candidates[None, :] - open_poles[:, None]) / scale
    assignment = np.full(open_poles.size, -1)
    taken = np.zeros(candidates.size, dtype=bool)
    for flat in np.argsort(cost, axis=None):
        i, j = divmod(int(flat), candidates.size)
        if assignment[i] < 0 and not taken[j]:
            assignment[i] = j
            taken[j] = True
            if np.all(assignment >= 0):
                break
    return assignment


@dataclass(frozen=True)
class LoopAnalysis:
    """Poles, per-mode damping and the stability verdict of a closed loop.

    Attributes
    ----------
    poles
        All closed-loop poles: s (continuous) or z (discrete).
    poles_s
        Their continuous equivalents s = ln(z)/T (principal branch) or s itself.
    modes
        One :class:`ModeDamping` per structural mode, mode 1 first.
    stable
        Every pole strictly inside the unit circle (discrete) or left half-plane.
    unstable
        Human-readable labels of the offending poles (``"mode 3"``, ``"controller pole
        at 0.1 Hz"``); empty when stable.
    spectral_radius
        max |z| (discrete) or max Re s (continuous).
    """

    poles: np.ndarray
    poles_s: np.ndarray
    modes: tuple[ModeDamping, ...]
    stable: bool
    unstable: tuple[str, ...]
    spectral_radius: float
    dt: float | None
    rigid_modes: tuple[int, ...] = ()

    @property
    def first_elastic_mode(self) -> int:
        """Number of the first mode that is not an uncoupled rigid-body mode."""
        return next(m.mode for m in self.modes if m.mode not in self.rigid_modes)


def _uncoupled_rigid_modes(plant: ModalPlant | DiscreteModalPlant) -> np.ndarray:
    """Rigid-body modes (ω = 0) that the loop's sensor does not see and its actuator does not
    move — e.g. a free hub's rotation under a patch's internal moment pair."""
    modal = plant.continuous if isinstance(plant, DiscreteModalPlant) else plant
    b = np.abs(modal.modal_input[:, 0])
    c = np.abs(modal.modal_output[0]) + np.abs(modal.modal_output_rate[0])
    tiny_b = b <= 1e-12 * max(float(b.max()), 1e-300)
    tiny_c = c <= 1e-12 * max(float(c.max()), 1e-300)
    return rigid_modes(modal.natural_frequencies_rad_s) & tiny_b & tiny_c


def _keep_modes(plant: ModalPlant | DiscreteModalPlant, keep: np.ndarray):
    if isinstance(plant, DiscreteModalPlant):
        n_out = plant.output.shape[0]
        output = plant.output.reshape(n_out, plant.n_modes, 2)[:, keep].reshape(n_out, -1)
        return replace(
            plant,
            continuous=_keep_modes(plant.continuous, keep),
            blocks=plant.blocks[keep],
            input_blocks=plant.input_blocks[keep],
            output=output,
        )
    return replace(
        plant,
        natural_frequencies_rad_s=plant.natural_frequencies_rad_s[keep],
        damping_ratios=plant.damping_ratios[keep],
        modal_input=plant.modal_input[keep],
        modal_output=plant.modal_output[:, keep],
        modal_output_rate=plant.modal_output_rate[:, keep],
    )


def analyse(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, loop: ClosedLoop | None = None
) -> LoopAnalysis:
    """Close the loop (unless ``loop`` is given) and describe its poles mode by mode.

    Rigid-body modes that the loop neither sees nor moves keep their poles at z = 1 (s = 0)
    whatever the controller does: they are reported with zero frequency and damping, listed
    in ``rigid_modes`` and left out of the stability verdict.
    """
    rigid = _uncoupled_rigid_modes(plant)
    if loop is None and rigid.any() and not rigid.all():
        inner = analyse(_keep_modes(plant, ~rigid), controller)
        elastic = iter(inner.modes)
        modes = []
        for i, is_rigid in enumerate(rigid):
            if is_rigid:
                pole = 1.0 + 0j if inner.dt is not None else 0j
                modes.append(ModeDamping(i + 1, 0.0, 0.0, 0.0, 0.0, pole))
            else:
                modes.append(replace(next(elastic), mode=i + 1))
        unstable = tuple(_renumber(label, rigid) for label in inner.unstable)
        rigid_modes = tuple(int(k) + 1 for k in np.flatnonzero(rigid))
        return replace(inner, modes=tuple(modes), unstable=unstable, rigid_modes=rigid_modes)
    loop = close_loop(plant, controller) if loop is None else loop
    poles = loop.poles
    open_poles, s_reference = _open_loop_poles(plant)
    discrete = loop.dt is not None
    upper = poles.imag >= -1e-12 * np.maximum(1.0, np.abs(poles))
    candidates_idx = np.flatnonzero(upper)
    assignment = _match(open_poles, poles[candidates_idx])
    modes = []
    for i, j in enumerate(assignment):
        pole = poles[candidates_idx[j]]
        if discrete:
            s = np.log(pole) / loop.dt
            if isinstance(plant, DiscreteModalPlant) and plant.method == "zoh":
                s = _unalias(np.array([s]), np.array([s_reference[i].imag]), loop.dt)[0]
        else:
            s = pole
        ref = s_reference[i]
        modes.append(
            ModeDamping(
                mode=i + 1,
                frequency_hz=float(abs(s) / (2 * np.pi)),
                damping_ratio=float(-s.real / abs(s)) if abs(s) > 0 else 0.0,
                open_loop_frequency_hz=float(abs(ref) / (2 * np.pi)),
                open_loop_damping_ratio=float(-ref.real / abs(ref)) if abs(ref) > 0 else 0.0,
                pole=complex(pole),
            )
        )
    with np.errstate(divide="ignore"):
        poles_s = np.log(poles.astype(complex)) / loop.dt if discrete else poles
    if discrete:
        radius = float(np.max(np.abs(poles))) if poles.size else 0.0
        bad = np.abs(poles) >= 1.0
    else:
        radius = float(np.max(poles.real)) if poles.size else -np.inf
        bad = poles.real >= 0.0
    labels = []
    pole_to_mode = {int(candidates_idx[j]): i + 1 for i, j in enumerate(assignment)}
    for k in np.flatnonzero(bad):
        if poles[k].imag < -1e-12 * max(1.0, abs(poles[k])):
            continue  # the conjugate is reported
        if k in pole_to_mode:
            labels.append(f"mode {pole_to_mode[k]}")
        else:
            labels.append(f"controller pole at {abs(poles_s[k]) / (2 * np.pi):.4g} Hz")
    return LoopAnalysis(
        poles=poles,
        poles_s=poles_s,
        modes=tuple(modes),
        stable=not bool(np.any(bad)),
        unstable=tuple(labels),
        spectral_radius=radius,
        dt=loop.dt,
    )


def _renumber(label: str, rigid: np.ndarray) -> str:
    """Map "mode k" of the elastic-only loop back to the full mode numbering."""
    if not label.startswith("mode "):
        return label
    elastic = np.flatnonzero(~rigid)
    return f"mode {int(elastic[int(label.split()[1]) - 1]) + 1}"


# Frequency domain -------------------------------------------------------------------------


def plant_response(plant: ModalPlant | DiscreteModalPlant, omega_rad_s: np.ndarray) -> np.ndarray:
    """Sensor response θ/M at ω (first output, the actuator input), complex ``(nfreq,)``."""
    return plant.frequency_response(omega_rad_s)[:, 0, 0]


def loop_gain(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, omega_rad_s: np.ndarray
) -> np.ndarray:
    """L(jω) = C·G (negative feedback), complex ``(nfreq,)``."""
    return controller.frequency_response(omega_rad_s) * plant_response(plant, omega_rad_s)


def closed_loop_response(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, omega_rad_s: np.ndarray
) -> np.ndarray:
    """θ/d from a disturbance moment at the actuator: G/(1 + CG), complex ``(nfreq,)``."""
    g = plant_response(plant, omega_rad_s)
    return g / (1.0 + controller.frequency_response(omega_rad_s) * g)


@dataclass(frozen=True)
class Margins:
    """Classical stability margins of L = C·G over (0, Nyquist) or (0, ω_max).

    ``gain_margin_db`` is the smallest −20 log10|L| where L crosses the negative real axis
    (``inf`` if it never does); ``phase_margin_deg`` the smallest 180° − |∠L| (∠L in
    (−180°, 180°]) where |L| = 1 (``inf`` if |L| never crosses 1). Frequencies in rad/s,
    NaN when absent. Stability itself is decided from the poles, not from these.
    """

    gain_margin_db: float
    phase_margin_deg: float
    phase_crossover_rad_s: float
    gain_crossover_rad_s: float


def _refine(f, lo: np.ndarray, hi: np.ndarray, iterations: int = 60) -> np.ndarray:
    """Vectorized bisection on brackets with a sign change of the real function f."""
    f_lo = f(lo)
    for _ in range(iterations):
        mid = np.sqrt(lo * hi)
        f_mid = f(mid)
        left = np.sign(f_mid) == np.sign(f_lo)
        lo = np.where(left, mid, lo)
        f_lo = np.where(left, f_mid, f_lo)
        hi = np.where(left, hi, mid)
    return np.sqrt(lo * hi)


def margins(
    plant: ModalPlant | DiscreteModalPlant,
    controller: Zpk,
    *,
    omega_max_rad_s: float | None = None,
    points: int = 6000,
) -> Margins:
    """Gain and phase margins, crossings located on a log grid and refined by bisection."""
    discrete = isinstance(plant, DiscreteModalPlant)
    if discrete:
        top = np.pi / plant.dt * (1 - 1e-9)
    else:
        omega_n = plant.natural_frequencies_rad_s
        top = omega_max_rad_s or 10.0 * float(omega_n.max())
    bottom = top * 1e-6
    grid = np.logspace(np.log10(bottom), np.log10(top), points)

    def gain(w):
        return loop_gain(plant, controller, w)

    values = gain(grid)
    imag, mag = values.imag, np.abs(values) - 1.0
    gm, wgm = np.inf, np.nan
    brackets = np.flatnonzero(np.sign(imag[:-1]) != np.sign(imag[1:]))
    if brackets.size:
        w = _refine(lambda x: gain(x).imag, grid[brackets], grid[brackets + 1])
        at = gain(w)
        negative = at.real < 0
        if np.any(negative):
            magnitudes = np.abs(at[negative])
            k = int(np.argmax(magnitudes))
            gm, wgm = float(-20 * np.log10(magnitudes[k])), float(w[negative][k])
    pm, wpm = np.inf, np.nan
    brackets = np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))
    if brackets.size:
        w = _refine(lambda x: np.abs(gain(x)) - 1.0, grid[brackets], grid[brackets + 1])
        # Distance of the phase (in (−180°, 180°]) from ±180°, the nearest instability.
        candidate = 180.0 - np.abs(np.degrees(np.angle(gain(w))))
        k = int(np.argmin(candidate))
        pm, wpm = float(candidate[k]), float(w[k])
    return Margins(gm, pm, wgm, wpm)


# Gain sweep -------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """Damping of every mode against the controller gain factor.

    Attributes
    ----------
    gains
        The gain factors, shape ``(n_gains,)``.
    damping_ratios
        ``(n_gains, n_modes)``.
    stable
        ``(n_gains,)`` verdicts.
    max_stable_gain
        Largest gain with every pole stable (bisection-refined between the last stable and
        first unstable grid gains; the top of the grid if all are stable; 0 if none).
    max_stable_mode1_damping
        Largest damping ratio of the first elastic mode ("mode 1" of a clamped beam; the
        mode after the rigid rotation of a free hub) over the stable gains of the grid (and
        at ``max_stable_gain``).
    first_elastic_mode
        Its mode number.
    """

    gains: np.ndarray
    damping_ratios: np.ndarray
    stable: np.ndarray
    max_stable_gain: float
    max_stable_mode1_damping: float
    all_stable: bool
    first_elastic_mode: int = 1


def gain_sweep(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, gains: np.ndarray
) -> SweepResult:
    """Scale the controller by each gain factor and analyse the loop (gain 1 = ``controller``)."""
    gains = np.asarray(gains, dtype=float)
    if gains.ndim != 1 or gains.size == 0 or np.any(~np.isfinite(gains)) or np.any(gains < 0):
        raise ValueError(f"gains must be a non-empty list of finite values >= 0 (got {gains})")
    gains = np.sort(gains)

    def at(g: float) -> LoopAnalysis:
        return analyse(plant, controller * g)

    results = [at(g) for g in gains]
    damping = np.array([[m.damping_ratio for m in r.modes] for r in results])
    stable = np.array([r.stable for r in results])
    if stable.all():
        max_gain = float(gains[-1])
    elif not stable[0]:
        max_gain = 0.0
    else:
        first_bad = int(np.argmin(stable))
        lo, hi = float(gains[first_bad - 1]), float(gains[first_bad])
        for _ in range(200):  # to a relative tolerance, whatever the grid's span
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if at(mid).stable else (lo, mid)
            if hi - lo <= 1e-9 * hi:
                break
        max_gain = lo
    first = results[0].first_elastic_mode - 1
    stable_damping = damping[stable, first] if stable.any() else np.array([np.nan])
    best = float(np.nanmax(stable_damping))
    if 0 < max_gain and not stable.all():
        edge = at(max_gain)
        if edge.stable:
            best = max(best, edge.modes[first].damping_ratio)
    return SweepResult(gains, damping, stable, max_gain, best, bool(stable.all()), first + 1)


def continuous_loop(plant: ModalPlant, controller: Zpk) -> LoopAnalysis:
    """:func:`analyse` for a continuous plant and controller (s-domain poles)."""
    if isinstance(plant, DiscreteModalPlant) or controller.is_discrete:
        raise ValueError("continuous_loop needs a continuous plant and controller")
    return analyse(plant, controller)
