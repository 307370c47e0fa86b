"""A modal model: the modes of a structure at its actuators and sensors.

Each mode i has its natural frequency fᵢ (Hz), damping ratio ζᵢ and its mode-shape values
at the inputs (bᵢⱼ) and outputs (cₖᵢ), scaled to unit modal mass, so that

    η̈ᵢ + 2ζᵢωᵢ η̇ᵢ + ωᵢ² ηᵢ = Σⱼ bᵢⱼ uⱼ,      yₖ = Σᵢ cₖᵢ ηᵢ   (ωᵢ = 2π fᵢ)

and the residue of mode i from input j to output k is cₖᵢ bᵢⱼ. Only residues are
observable from a test: any split of them into gains is the same plant. Outputs in a rate
unit (``m/s``, ``rad/s``) read η̇ instead of η.

Plain frozen dataclasses, validated once on construction; every error is a ``ValueError``
naming the mode and the field. Modes are kept in ascending frequency (a file's order is
kept where frequencies tie).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

INPUT_UNITS = ("N·m", "N", "V")
"""Units of an input u: a moment, a force, or a drive voltage (an amplifier and transducer
folded into the gains)."""
OUTPUT_UNITS = ("rad", "m", "V", "rad/s", "m/s")
"""Units of an output y; ``rad/s`` and ``m/s`` are rate outputs (they read η̇)."""
RATE_UNITS = ("rad/s", "m/s")
_ALIASES = {"N*m": "N·m", "Nm": "N·m", "N m": "N·m", "N.m": "N·m"}
MAX_MODES = 2_000
"""Most modes a model may hold: a test gives tens, an FE model's first hundreds are what a
controller band sees; 2,000 modes are a 4,000-state plant, whose eigenvalues take seconds."""
MAX_SIGNALS = 64
"""Most inputs or outputs: a modal test's reference and response points at a few locations."""
MAX_FREQUENCY_HZ = 1e7
MAX_GAIN = 1e12
"""Largest |mode-shape value|: unit-modal-mass shapes of a 1 g structure in mm are ~1e2; a
value beyond 1e12 is a unit mistake, and its squares would lose the small modes' digits."""


def _finite(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{where} must be a number (got {value!r})")
    try:
        number = float(value)
    except OverflowError:  # a TOML integer beyond a double (10**400): refused, not a crash
        raise ValueError(f"{where} must be finite (got an integer beyond ±1.8e308)") from None
    if not math.isfinite(number):
        raise ValueError(f"{where} must be finite (got {number!r})")
    return number


def _gains(values: object, count: int, names: str, where: str) -> tuple[float, ...]:
    if not isinstance(values, list | tuple | np.ndarray):
        raise ValueError(f"{where} must be an array of {count} numbers, one per {names[:-1]}")
    if len(values) != count:
        raise ValueError(
            f"{where} has {len(values)} value(s) for {count} {names} (one per {names[:-1]})"
        )
    gains = tuple(_finite(v, f"{where}[{k}]") for k, v in enumerate(values))
    for k, g in enumerate(gains):
        if abs(g) > MAX_GAIN:
            raise ValueError(f"{where}[{k}] = {g:g} is beyond ±{MAX_GAIN:g}: check its unit")
    return gains


FREQUENCY_AGREEMENT = 1e-12
"""How closely a mode's ``natural_frequency_rad_s``, where given, must equal 2π·f: the two
are one number, written twice (an FE tool reports ω; rounding is all that may part them)."""


@dataclass(frozen=True)
class Mode:
    """One mode: frequency (Hz, 0 for a rigid-body mode), damping ratio in [0, 1), and its
    unit-modal-mass shape at each input and each output. ``natural_frequency_rad_s``
    (optional) is ω itself, as an FE model computed it: 2π·f cannot reach every double ω,
    so a model written from an FE model carries both and its loop is the FE's to the bit."""

    frequency_hz: float
    damping_ratio: float
    input_gains: tuple[float, ...]
    output_gains: tuple[float, ...]
    natural_frequency_rad_s: float | None = None

    @property
    def omega_rad_s(self) -> float:
        """ω (rad/s): ``natural_frequency_rad_s`` where given, else 2π·f."""
        if self.natural_frequency_rad_s is not None:
            return self.natural_frequency_rad_s
        return 2.0 * math.pi * self.frequency_hz

    def check(self, where: str, n_inputs: int, n_outputs: int) -> Mode:
        """This mode with its numbers checked (``where`` names it in messages)."""
        f = _finite(self.frequency_hz, f"{where}.frequency_hz")
        if not 0.0 <= f <= MAX_FREQUENCY_HZ:
            raise ValueError(
                f"{where}.frequency_hz = {f:g} Hz must be in 0 … {MAX_FREQUENCY_HZ:g} "
                "(0: a rigid-body mode)"
            )
        zeta = _finite(self.damping_ratio, f"{where}.damping_ratio")
        if not 0.0 <= zeta < 1.0:
            raise ValueError(
                f"{where}.damping_ratio = {zeta:g} must be in [0, 1) (an underdamped mode)"
            )
        omega = self.natural_frequency_rad_s
        if omega is not None:
            omega = _finite(omega, f"{where}.natural_frequency_rad_s")
            if abs(omega - 2.0 * math.pi * f) > FREQUENCY_AGREEMENT * max(omega, 1e-300):
                raise ValueError(
                    f"{where}.natural_frequency_rad_s = {omega!r} is not 2π × frequency_hz "
                    f"= {2.0 * math.pi * f!r} (they must agree to {FREQUENCY_AGREEMENT:g})"
                )
        return Mode(
            f,
            zeta,
            _gains(self.input_gains, n_inputs, "inputs", f"{where}.input_gains"),
            _gains(self.output_gains, n_outputs, "outputs", f"{where}.output_gains"),
            omega,
        )


@dataclass(frozen=True)
class WaveMedium:
    """The bending-wave medium at the controlled pair: EI (N·m²) and ρA (kg/m), which give
    the wave-absorbing gain κ = (√2/3)(EI)^¾(ρA)^¼ (:func:`waveabsorb.waves.kappa_hinf`)."""

    flexural_rigidity_n_m2: float
    linear_density_kg_m: float

    def __post_init__(self) -> None:
        for name in ("flexural_rigidity_n_m2", "linear_density_kg_m"):
            value = _finite(getattr(self, name), f"modal.wave_medium.{name}")
            if not 0.0 < value <= 1e15:
                raise ValueError(f"modal.wave_medium.{name} must be in (0, 1e15] (got {value:g})")
            object.__setattr__(self, name, value)


def _names(values: object, where: str) -> tuple[str, ...]:
    if not isinstance(values, list | tuple) or not values:
        raise ValueError(f"{where} must be a non-empty array of names")
    if len(values) > MAX_SIGNALS:
        raise ValueError(f"{where}: {len(values)} names (at most {MAX_SIGNALS})")
    for k, name in enumerate(values):
        if not isinstance(name, str) or not name or len(name) > 100 or not name.isprintable():
            raise ValueError(f"{where}[{k}] must be 1–100 printable characters (got {name!r})")
    if len(set(values)) != len(values):
        twice = next(n for n in values if list(values).count(n) > 1)
        raise ValueError(f"{where}: {twice!r} is named twice")
    return tuple(values)


@dataclass(frozen=True, repr=False)
class ModalDescription:
    """A structure's modal model at its inputs and outputs (module docstring).

    Attributes
    ----------
    name
        The model's name.
    inputs, outputs
        Names of the actuators and the sensors; the loop closes the first output onto the
        first input.
    input_unit, output_unit
        One of :data:`INPUT_UNITS` and :data:`OUTPUT_UNITS`.
    modes
        The modes, in ascending frequency.
    wave_medium
        EI and ρA at the controlled pair, for the wave-absorbing laws, or ``None``.
    kappa_nm_s05_per_rad
        The wave-absorbing gain κ at each input (N·m·s^½/rad), where a junction's own design
        gave it (a structure's joint), or ``None``: κ then comes from ``wave_medium``.
    source
        Where the model came from (``"FE of beam fss"``, a file), for the record only.
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    modes: tuple[Mode, ...]
    input_unit: str = "N·m"
    output_unit: str = "rad"
    wave_medium: WaveMedium | None = None
    kappa_nm_s05_per_rad: tuple[float, ...] | None = None
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        name = self.name
        if not isinstance(name, str) or not name or len(name) > 200 or not name.isprintable():
            raise ValueError(f"modal.name must be 1–200 printable characters (got {name!r})")
        object.__setattr__(self, "inputs", _names(self.inputs, "modal.inputs"))
        object.__setattr__(self, "outputs", _names(self.outputs, "modal.outputs"))
        units = (("input_unit", INPUT_UNITS), ("output_unit", OUTPUT_UNITS))
        for key, options in units:
            unit = _ALIASES.get(getattr(self, key), getattr(self, key))
            if unit == "m/s²" or unit == "m/s^2":
                raise ValueError(
                    f"modal.{key} = {unit!r}: acceleration outputs need a feedthrough term, "
                    "not supported yet; integrate to m/s or give displacement shapes"
                )
            if unit not in options:
                raise ValueError(f"modal.{key} must be one of {options} (got {unit!r})")
            object.__setattr__(self, key, unit)
        if not isinstance(self.modes, list | tuple) or not self.modes:
            raise ValueError("modal.modes must hold at least one mode ([[modal.modes]])")
        if len(self.modes) > MAX_MODES:
            raise ValueError(f"modal.modes: {len(self.modes):,} modes (at most {MAX_MODES:,})")
        checked = []
        for k, mode in enumerate(self.modes):
            if not isinstance(mode, Mode):
                raise ValueError(f"modal.modes[{k}] must be a Mode (got {type(mode).__name__})")
            checked.append(mode.check(f"modal.modes[{k}]", len(self.inputs), len(self.outputs)))
        checked.sort(key=lambda m: m.frequency_hz)  # stable: ties keep the file's order
        object.__setattr__(self, "modes", tuple(checked))
        if self.wave_medium is not None and not isinstance(self.wave_medium, WaveMedium):
            raise ValueError("modal.wave_medium must be a WaveMedium")
        if self.kappa_nm_s05_per_rad is not None:
            kappas = _gains(self.kappa_nm_s05_per_rad, len(self.inputs), "inputs",
                            "modal.kappa_nm_s05_per_rad")  # fmt: skip
            if not all(k > 0 for k in kappas):
                raise ValueError(f"modal.kappa_nm_s05_per_rad must be positive (got {kappas})")
            object.__setattr__(self, "kappa_nm_s05_per_rad", kappas)

    @property
    def n_modes(self) -> int:
        return len(self.modes)

    @property
    def natural_frequencies_rad_s(self) -> np.ndarray:
        """ωᵢ (rad/s), ``(n_modes,)``: each mode's ``natural_frequency_rad_s`` or 2π·fᵢ."""
        return np.array([m.omega_rad_s for m in self.modes], dtype=float)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """fᵢ (Hz), ``(n_modes,)``."""
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def damping_ratios(self) -> np.ndarray:
        """ζᵢ, ``(n_modes,)``."""
        return np.array([m.damping_ratio for m in self.modes])

    @property
    def input_gains(self) -> np.ndarray:
        """bᵢⱼ, ``(n_modes, n_inputs)``."""
        return np.array([m.input_gains for m in self.modes], dtype=float)

    @property
    def output_gains(self) -> np.ndarray:
        """cₖᵢ, ``(n_outputs, n_modes)``."""
        return np.array([m.output_gains for m in self.modes], dtype=float).T

    @property
    def rate_outputs(self) -> bool:
        """Whether the outputs read η̇ (:data:`RATE_UNITS`)."""
        return self.output_unit in RATE_UNITS

    @property
    def first_elastic_frequency_rad_s(self) -> float:
        """ω of the first mode above 0 Hz (rad/s)."""
        omega = self.natural_frequencies_rad_s
        elastic = omega[omega > 0.0]
        if elastic.size == 0:
            raise ValueError(f"modal model {self.name!r} has no elastic mode (all at 0 Hz)")
        return float(elastic[0])

    def __repr__(self) -> str:
        f = self.frequencies_hz
        return (
            f"ModalDescription({self.name!r}: {self.n_modes} modes, {f[0]:.4g} … {f[-1]:.4g} Hz, "
            f"inputs {list(self.inputs)} ({self.input_unit}), outputs {list(self.outputs)} "
            f"({self.output_unit}))"
        )
