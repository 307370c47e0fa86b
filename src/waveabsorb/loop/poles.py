"""Closed-loop poles, mode by mode, and the stability verdict.

Poles are eigenvalues of the assembled state matrix (never roots of a characteristic
polynomial). Discrete poles are reported through s = ln(z)/T; for a zero-order-hold plant,
modes above the Nyquist frequency alias, and each mode's pole is put back on the branch
nearest its open-loop continuous pole (for a Tustin plant, which warps rather than aliases,
the principal branch is kept)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from waveabsorb._display import Rows, Summary, count, num
from waveabsorb.beam.modal import rigid_modes
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.assembly import close_loop
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import DiscreteModalPlant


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


RESOLVED_RADIUS = 1e-10
"""A sampled pole closer than this to z = 0 (a mode that decays by ten orders within one
sample) has no resolvable angle: the eigenvalue computation is accurate to ~1e-15·‖A‖ in
absolute terms. Its frequency and damping are reported as not computable (NaN)."""


MODES_SHOWN = 4
"""Modes a printed :class:`LoopAnalysis` lists (the rest are one attribute away)."""


@dataclass(frozen=True, repr=False)
class LoopAnalysis(Summary):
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

    def _summary(self) -> tuple[str, Rows]:
        if self.dt is None:
            where, radius = "continuous", f"max Re s = {num(self.spectral_radius)} 1/s"
        else:
            where, radius = f"T = {self.dt:g} s", f"max |z| = {num(self.spectral_radius, 6)}"
        verdict = "stable" if self.stable else "UNSTABLE"
        head = f"LoopAnalysis: {verdict}, {where}, {count(len(self.modes), 'mode')}, {radius}"
        rows = mode_rows(self.modes, self.rigid_modes)
        if self.unstable:
            rows.insert(0, ("unstable", ", ".join(self.unstable)))
        return head, rows


def mode_rows(modes: tuple[ModeDamping, ...], rigid: tuple[int, ...] = ()) -> Rows:
    """``mode k: f₀ → f Hz, ζ₀ → ζ`` for the first :data:`MODES_SHOWN` modes."""
    rows = []
    for m in modes[:MODES_SHOWN]:
        if m.mode in rigid:
            rows.append((f"mode {m.mode}", "rigid-body, not coupled to the loop"))
            continue
        rows.append(
            (
                f"mode {m.mode}",
                f"{num(m.open_loop_frequency_hz)} → {num(m.frequency_hz)} Hz, "
                f"ζ {num(m.open_loop_damping_ratio)} → {num(m.damping_ratio)}",
            )
        )
    if len(modes) > MODES_SHOWN:
        rows.append(("", f"… {len(modes) - MODES_SHOWN} more in .modes"))
    return rows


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
            split_input_blocks=None
            if plant.split_input_blocks is None
            else plant.split_input_blocks[keep],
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
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, gain: float = 1.0
) -> LoopAnalysis:
    """Close M = −g·C θ and describe the loop's poles mode by mode.

    Parameters
    ----------
    plant
        Continuous or discrete modal plant (first output: the sensor).
    controller
        The controller C in the plant's domain (N·m/rad).
    gain
        Factor g on the controller (see :func:`waveabsorb.loop.assembly.close_loop`).

    Returns
    -------
    LoopAnalysis

    Notes
    -----
    Rigid-body modes that the loop neither sees nor moves keep their poles at z = 1 (s = 0)
    whatever the controller does: they are reported with zero frequency and damping, listed
    in ``rigid_modes`` and left out of the stability verdict.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> setup = wa.build_loop(wa.fss(), wa.LoopSettings())
    >>> result = wa.analyse(setup.plant, setup.controller)
    >>> result.stable, round(result.modes[0].damping_ratio, 4)
    (True, 0.0071)
    >>> print(result)  # doctest: +ELLIPSIS
    LoopAnalysis: stable, T = 0.01 s, 16 modes, max |z| = 0.999544
      mode 1: 1.013 → 1.022 Hz, ζ 0.0036 → 0.007103
      mode 2: 17.75 → 17.74 Hz, ζ 0.0036 → 0.003352
    ...
    """
    rigid = _uncoupled_rigid_modes(plant)
    if rigid.any() and not rigid.all():
        inner = analyse(_keep_modes(plant, ~rigid), controller, gain)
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
    loop = close_loop(plant, controller, gain)
    return described_poles(loop.poles, plant, loop.dt)


def described_poles(
    poles: np.ndarray, plant: ModalPlant | DiscreteModalPlant, dt: float | None
) -> LoopAnalysis:
    """The :class:`LoopAnalysis` of a closed loop's ``poles`` (z, or s for ``dt = None``)
    around ``plant``: each mode's pole found and put on its branch, the verdict, the labels
    (the second half of :func:`analyse`, for a loop assembled elsewhere, e.g. several
    pairs: :mod:`waveabsorb.loop.pairs`)."""
    if not np.all(np.isfinite(poles)):
        raise ValueError(
            "the closed loop's poles could not be computed (non-finite values): the model's "
            "scales are outside what double precision resolves (docs/limits.md)"
        )
    open_poles, s_reference = _open_loop_poles(plant)
    discrete = dt is not None
    upper = poles.imag >= -1e-12 * np.maximum(1.0, np.abs(poles))
    candidates_idx = np.flatnonzero(upper)
    assignment = _match(open_poles, poles[candidates_idx])
    modes = []
    for i, j in enumerate(assignment):
        pole = poles[candidates_idx[j]]
        if discrete:
            s = np.log(pole) / dt
            if isinstance(plant, DiscreteModalPlant) and plant.method == "zoh":
                s = _unalias(np.array([s]), np.array([s_reference[i].imag]), dt)[0]
        else:
            s = pole
        ref = s_reference[i]
        resolved = not discrete or abs(pole) >= RESOLVED_RADIUS
        modes.append(
            ModeDamping(
                mode=i + 1,
                frequency_hz=float(abs(s) / (2 * np.pi)) if resolved else np.nan,
                damping_ratio=(float(-s.real / abs(s)) if abs(s) > 0 else 0.0)
                if resolved
                else np.nan,
                open_loop_frequency_hz=float(abs(ref) / (2 * np.pi)),
                open_loop_damping_ratio=float(-ref.real / abs(ref)) if abs(ref) > 0 else 0.0,
                pole=complex(pole),
            )
        )
    with np.errstate(divide="ignore"):
        poles_s = np.log(poles.astype(complex)) / dt if discrete else poles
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
        dt=dt,
    )


def _renumber(label: str, rigid: np.ndarray) -> str:
    """Map "mode k" of the elastic-only loop back to the full mode numbering."""
    if not label.startswith("mode "):
        return label
    elastic = np.flatnonzero(~rigid)
    return f"mode {int(elastic[int(label.split()[1]) - 1]) + 1}"


def continuous_loop(plant: ModalPlant, controller: Zpk) -> LoopAnalysis:
    """:func:`analyse` for a continuous plant and controller (s-domain poles)."""
    if isinstance(plant, DiscreteModalPlant) or controller.is_discrete:
        raise ValueError("continuous_loop needs a continuous plant and controller")
    return analyse(plant, controller)
