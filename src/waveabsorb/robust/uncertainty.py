"""Uncertain parameters: what may vary, how, and within which physical limits.

A parameter is named by its config key (``youngs_modulus_pa``, ``lumped_masses[0].mass_kg``,
``patch.sensor_gain_rad_per_v``) or by a loop setting (``gain``, ``cutoff_rad_s``, ``ts_s``,
``delay_s``). A spec says how it varies:

| spec                       | distribution                                                      |
|----------------------------|-------------------------------------------------------------------|
| ``±5%`` or ``+-5%``        | uniform on nominal·(1 ± 0.05), the nominal from the config        |
| ``200:400``                | uniform on [200, 400] (asymmetric about the nominal is fine)      |
| ``normal(0.0036,0.0004)``  | normal, mean and standard deviation, truncated at ±6σ             |
| ``lognormal(0.4672,0.05)`` | log-normal: median and σ of its logarithm, truncated at ±6σ of it |

A spec whose support reaches a non-physical value (a modulus ≤ 0, a damping ratio ≥ 1, …)
is refused when it is parsed, naming the parameter and the limit: samples are never
silently clipped. Every distribution is a map from the unit interval (its inverse CDF), so
Monte Carlo, Latin hypercube and Sobol points all go through the same code.

A design map (``--grid``) gives a parameter as ``NAME=LO:HI:COUNT`` (:func:`parse_grid`):
COUNT evenly spaced values from LO to HI, checked against the same limits. A parameter is
given once: a second spec for the same name is refused (:func:`check_unique`), never
silently preferred. The loop settings have physical bounds (:data:`LOOP_PARAMETERS`); a
computation delay is at most :data:`MAX_DELAY_SAMPLES` sampling periods
(:func:`check_delay`; the bound lives with the delayed plant,
:mod:`waveabsorb.plant.delay`), which also bounds each design's work (a delay of d
periods and a fraction adds d + 1 states to its closed loop).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._checks import _plain, check_unique, plain_numbers  # noqa: F401 (re-exported)
from waveabsorb.controllers.laws import CUTOFF_LIMITS_RAD_S, MAX_GAIN
from waveabsorb.modal.description import ModalDescription
from waveabsorb.plant.delay import DELAY_SNAP_PERIODS, MAX_DELAY_SAMPLES

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

MAX_TS_S = math.pi / CUTOFF_LIMITS_RAD_S[0]
"""The longest sampling period (s), π / 1e-6 rad/s ≈ 3.1e6 s: beyond it the Nyquist
frequency π/T lies below every filter cutoff a loop accepts, so no sampled loop exists."""
LOOP_PARAMETERS = {
    "gain": (0.0, MAX_GAIN),
    "cutoff_rad_s": CUTOFF_LIMITS_RAD_S,
    "ts_s": (1e-9, MAX_TS_S),
    "delay_s": (0.0, MAX_DELAY_SAMPLES * MAX_TS_S),
    "clock_factor": (0.5, 2.0),
}
"""Loop settings that may vary, with their valid ranges (the loop's own limits: the gain's,
the filter cutoff's, and :data:`MAX_TS_S`; a delay is bounded in sampling periods by
:func:`check_delay`). ``ts_s`` designs the loop at another period (the controller
discretized there); ``clock_factor`` is a clock error: the plant sampled at T × factor
while the controller keeps the coefficients computed for T (within a factor of 2: a rig's
clock is off by percent, not by octaves)."""
MAX_SPEC_CHARS = 200
"""The longest ``NAME=SPEC`` text: a spec is a few numbers; a longer one is a mistake (and
would make the number patterns' matching needlessly slow)."""
MAX_GRID_POINTS = 200
"""Values per design-map axis (at most two axes: 40,000 designs)."""
TRUNCATION_SIGMAS = 6.0
_LARGEST_EXPONENT = 709.0  # math.exp overflows a double beyond e^709.78
_POSITIVE = (0.0, math.inf)
_BEAM_RANGES = {
    "youngs_modulus_pa": _POSITIVE,
    "second_moment_m4": _POSITIVE,
    "mass_per_length_kg_m": _POSITIVE,
    "density_kg_m3": _POSITIVE,
    "area_m2": _POSITIVE,
    "length_m": _POSITIVE,
    "damping_ratio": (0.0, 1.0),
    "hub_inertia_kg_m2": _POSITIVE,
    "hub_radius_m": (0.0, math.inf),
    "mass_kg": (0.0, math.inf),
    "rotary_inertia_kg_m2": (0.0, math.inf),
    "sensor_gain_rad_per_v": (-math.inf, math.inf),
    "actuator_gain_nm_per_v": (-math.inf, math.inf),
    "root_rotational_stiffness_nm_per_rad": _POSITIVE,
    "root_translational_stiffness_n_per_m": _POSITIVE,
}
BEAM_KEYS = (
    "youngs_modulus_pa", "second_moment_m4", "mass_per_length_kg_m", "density_kg_m3",
    "area_m2", "length_m", "damping_ratio", "hub_inertia_kg_m2", "hub_radius_m",
    "root_rotational_stiffness_nm_per_rad", "root_translational_stiffness_n_per_m",
)  # fmt: skip
_OPEN_AT_LOW = {"youngs_modulus_pa", "second_moment_m4", "mass_per_length_kg_m", "density_kg_m3",
                "area_m2", "length_m", "hub_inertia_kg_m2", "cutoff_rad_s", "ts_s",
                "root_rotational_stiffness_nm_per_rad",
                "root_translational_stiffness_n_per_m"}  # fmt: skip
_OPEN_AT_HIGH = {"damping_ratio"}


@dataclass(frozen=True)
class Uncertain:
    """One uncertain parameter.

    Attributes
    ----------
    name
        The parameter (config key or loop setting).
    kind
        ``"uniform"``, ``"normal"`` or ``"lognormal"``.
    first, second
        uniform: low and high; normal: mean and standard deviation; lognormal: median and
        the standard deviation of the logarithm.
    """

    name: str
    kind: str
    first: float
    second: float

    def support(self) -> tuple[float, float]:
        """The smallest and largest value a sample can take."""
        if self.kind == "uniform":
            return self.first, self.second
        if self.kind == "normal":
            spread = TRUNCATION_SIGMAS * self.second
            return self.first - spread, self.first + spread
        spread = TRUNCATION_SIGMAS * self.second
        if spread > _LARGEST_EXPONENT:  # exp overflows: the support is unbounded
            return 0.0, math.inf
        return self.first * math.exp(-spread), self.first * math.exp(spread)

    def values(self, unit: np.ndarray) -> np.ndarray:
        """The parameter at points ``unit`` of (0, 1) (the inverse CDF), ``unit``'s shape."""
        from scipy.special import ndtr, ndtri

        u = np.asarray(unit, dtype=float)
        if self.kind == "uniform":
            return self.first + u * (self.second - self.first)
        # Truncated at ±6σ: map (0, 1) onto the CDF between the two truncation points.
        low, high = ndtr(-TRUNCATION_SIGMAS), ndtr(TRUNCATION_SIGMAS)
        z = ndtri(low + u * (high - low))
        if self.kind == "normal":
            return self.first + self.second * z
        return self.first * np.exp(self.second * z)


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PERCENT = re.compile(rf"^(?:±|\+-|\+/-)\s*({_NUMBER})\s*%$")
_INTERVAL = re.compile(rf"^({_NUMBER})\s*:\s*({_NUMBER})$")
_CALL = re.compile(rf"^(normal|lognormal)\(\s*({_NUMBER})\s*,\s*({_NUMBER})\s*\)$")
_AXIS = re.compile(rf"^({_NUMBER})\s*:\s*({_NUMBER})\s*:\s*({_NUMBER})$")
_PATH = re.compile(r"^(lumped_masses)\[(\d+)\]\.(mass_kg|rotary_inertia_kg_m2)$")


def parameter_names(beam: Beam | ModalDescription) -> list[str]:
    """Every parameter of this beam (or modal model: :mod:`.modal_parameters`) and loop
    that may vary."""
    if isinstance(beam, ModalDescription):
        from waveabsorb.robust.modal_parameters import modal_parameter_names

        return [*modal_parameter_names(beam), *LOOP_PARAMETERS]
    data = beam.model_dump()
    names = [n for n in BEAM_KEYS if data.get(n) is not None]
    for i in range(len(beam.lumped_masses)):
        names += [f"lumped_masses[{i}].mass_kg", f"lumped_masses[{i}].rotary_inertia_kg_m2"]
    if beam.patch is not None:
        names += ["patch.sensor_gain_rad_per_v", "patch.actuator_gain_nm_per_v"]
    return [*names, *LOOP_PARAMETERS]


def nominal_value(beam: Beam, name: str, loop: dict[str, float]) -> float:
    """The configured value of a parameter (``loop`` holds the loop settings')."""
    if name == "clock_factor":  # a clock error: none configured
        return float(loop.get(name, 1.0))
    if name in LOOP_PARAMETERS:
        return float(loop[name])
    if isinstance(beam, ModalDescription):
        from waveabsorb.robust.modal_parameters import modal_nominal

        return modal_nominal(beam, name)
    match = _PATH.match(name)
    if match:
        return float(getattr(beam.lumped_masses[int(match.group(2))], match.group(3)))
    if name.startswith("patch."):
        return float(getattr(beam.patch, name.removeprefix("patch.")))
    value = getattr(beam, name)
    if isinstance(value, tuple):
        raise ValueError(f"{name} is a per-mode list: give one damping_ratio to vary it")
    return float(value)


def _range(name: str) -> tuple[float, float]:
    from waveabsorb.robust.modal_parameters import MODAL_RANGES, base_name

    if name in LOOP_PARAMETERS:
        return LOOP_PARAMETERS[name]
    if base_name(name) != name or name in MODAL_RANGES:  # a modal model's
        return MODAL_RANGES[base_name(name)]
    key = name.rsplit(".", 1)[-1]
    return _BEAM_RANGES[key]


def parse_uncertain(
    text: str, beam: Beam, loop: dict[str, float], option: str = "vary"
) -> Uncertain:
    """Parse ``NAME=SPEC`` (see the module docstring) against a beam and its loop.

    Parameters
    ----------
    text
        E.g. ``"youngs_modulus_pa=±5%"``, ``"gain=200:400"``.
    beam
        The configured beam (nominal values; which parameters exist).
    loop
        The configured loop settings ``gain``, ``cutoff_rad_s``, ``ts_s``, ``delay_s``.
    option
        The name messages begin with (``"vary"``; the command line names its option).

    Returns
    -------
    Uncertain

    Raises
    ------
    ValueError
        An unknown name (the valid ones are listed), a malformed spec, or a spec that
        reaches a non-physical value (which one is said). Every message begins with
        ``option``.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> loop = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": 0.01, "delay_s": 0.0}
    >>> spec = parse_uncertain("youngs_modulus_pa=±5%", wa.fss(), loop)
    >>> spec.kind, round(spec.first / 71e9, 3), round(spec.second / 71e9, 3)
    ('uniform', 0.95, 1.05)
    """
    name, spec = _split(text, beam, option, "SPEC", "youngs_modulus_pa=±5%")
    if (match := _PERCENT.match(spec)) is not None:
        try:
            nominal = nominal_value(beam, name, loop)
        except ValueError as exc:
            raise ValueError(f"{option} {name}={spec}: {exc}") from None
        fraction = float(match.group(1)) / 100.0
        if fraction < 0:  # ±-5% would be read as ±5%: a sign typed by mistake
            raise ValueError(f"{option} {name}={spec}: the ± half-width must not be negative")
        low, high = sorted((nominal * (1 - fraction), nominal * (1 + fraction)))
        if not low < high:
            raise ValueError(
                f"{option} {name}={spec} is no range (the configured {name} is "
                f"{_plain(nominal)}): give LOW:HIGH"
            )
        uncertain = Uncertain(name, "uniform", low, high)
    elif (match := _INTERVAL.match(spec)) is not None:
        low, high = float(match.group(1)), float(match.group(2))
        if not low < high:
            raise ValueError(f"{option} {name}: the interval {spec!r} needs low < high")
        uncertain = Uncertain(name, "uniform", low, high)
    elif (match := _CALL.match(spec)) is not None:
        kind, first, second = match.group(1), float(match.group(2)), float(match.group(3))
        if not second > 0:
            raise ValueError(f"{option} {name}: the spread of {spec!r} must be positive")
        if kind == "lognormal" and not first > 0:
            raise ValueError(f"{option} {name}: a lognormal's median must be positive ({spec!r})")
        uncertain = Uncertain(name, kind, first, second)
    else:
        raise ValueError(
            f"{option} {name}: cannot read {spec!r} (use ±5%, LOW:HIGH, normal(MEAN,SD) or "
            "lognormal(MEDIAN,SD_OF_LOG))"
        )
    _check_support(uncertain, f"{name}={spec}", option)
    return uncertain


def parse_grid(
    text: str, beam: Beam, loop: dict[str, float], option: str = "grid"
) -> tuple[str, np.ndarray]:
    """Parse a design-map axis ``NAME=LO:HI:COUNT``: COUNT evenly spaced values, LO to HI.

    Parameters
    ----------
    text
        E.g. ``"gain=1:15:15"``.
    beam, loop
        As for :func:`parse_uncertain`.
    option
        The name messages begin with.

    Returns
    -------
    (str, numpy.ndarray)
        The parameter and its ``(COUNT,)`` values.

    Raises
    ------
    ValueError
        A malformed axis, an unknown name, COUNT outside 2 … :data:`MAX_GRID_POINTS`, or a
        range that reaches a non-physical value; every message begins with ``option``.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> loop = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": 0.01, "delay_s": 0.0}
    >>> name, values = parse_grid("gain=1:15:3", wa.fss(), loop)
    >>> name, values.tolist()
    ('gain', [1.0, 8.0, 15.0])
    """
    name, spec = _split(text, beam, option, "LO:HI:COUNT", "gain=1:15:15")
    match = _AXIS.match(spec)
    if match is None:
        raise ValueError(f"{option} {name}: cannot read {spec!r} (give LO:HI:COUNT, e.g. 1:15:15)")
    low, high, count = (float(match.group(k)) for k in (1, 2, 3))
    if not (count.is_integer() and 2 <= count <= MAX_GRID_POINTS):
        raise ValueError(
            f"{option} {name}: COUNT must be a whole number 2..{MAX_GRID_POINTS} "
            f"(got {match.group(3)})"
        )
    if not low < high:
        raise ValueError(f"{option} {name}: the range {spec!r} needs LO < HI")
    _check_support(Uncertain(name, "uniform", low, high), f"{name}={spec}", option)
    return name, np.linspace(low, high, int(count))


def check_delay(
    ranges: dict[str, tuple[float, float]], loop: dict[str, float], option: str
) -> None:
    """Refuse a computation delay of more than :data:`MAX_DELAY_SAMPLES` sampling periods.

    Parameters
    ----------
    ranges
        The varying parameters' smallest and largest values (``delay_s``, ``ts_s`` read).
    loop
        The configured loop settings (the nominal ``ts_s`` and ``delay_s``).
    option
        The name messages begin with.

    Raises
    ------
    ValueError
        The longest delay, at the shortest sampling period, exceeds the bound.
    """
    delay_high = ranges.get("delay_s", (loop["delay_s"], loop["delay_s"]))[1]
    ts_low = ranges.get("ts_s", (loop["ts_s"], loop["ts_s"]))[0]
    if not ts_low > 0:
        return  # no sampled loop: refused where the loop is built
    periods = delay_high / ts_low
    if periods > MAX_DELAY_SAMPLES + DELAY_SNAP_PERIODS:  # the loop's own bound, exactly
        raise ValueError(
            f"{option} delay_s reaches {_plain(delay_high)} s, {_plain(periods)} sampling "
            f"periods of {_plain(ts_low)} s, but a computation delay is at most "
            f"{MAX_DELAY_SAMPLES} sampling periods (docs/limits.md)"
        )


def _split(text: str, beam: Beam, option: str, form: str, example: str) -> tuple[str, str]:
    if not isinstance(text, str):
        raise ValueError(f"{option} must be NAME={form} text (got a {type(text).__name__})")
    if len(text) > MAX_SPEC_CHARS:
        raise ValueError(
            f"{option}: a NAME={form} is at most {MAX_SPEC_CHARS} characters (got {len(text)})"
        )
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or not name or not spec:
        raise ValueError(f"{option} must be NAME={form}, e.g. {example} (got {text!r})")
    valid = parameter_names(beam)
    if name not in valid:
        shown_names = [n for n in valid if not n.endswith("]") or n.endswith("[all]")]
        if len(shown_names) < len(valid):  # a modal model's NAME[k], k = 1 … n
            shown_names.insert(3, f"NAME[k] (k = 1…{beam.n_modes})")
        raise ValueError(f"{option}: unknown parameter {name!r} (valid: {', '.join(shown_names)})")
    return name, spec


def _check_support(uncertain: Uncertain, spec: str, option: str) -> None:
    name = uncertain.name
    low, high = uncertain.support()
    truncated = (
        "" if uncertain.kind == "uniform" else " (the normal and lognormal are truncated at ±6σ)"
    )
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ValueError(
            f"{option} {spec} reaches {low:.4g}..{high:.4g}: {name} must stay finite{truncated}"
        )
    from waveabsorb.robust.modal_parameters import OPEN_AT_HIGH, OPEN_AT_LOW, base_name

    valid_low, valid_high = _range(name)
    base = base_name(name)
    # The modal names are open by their base name, a shared one (frequency_scale) too: no
    # beam key shares a modal base name, so one set serves both.
    open_low = name in _OPEN_AT_LOW or base in OPEN_AT_LOW
    open_high = name in _OPEN_AT_HIGH or (base != name and base in OPEN_AT_HIGH)
    if low < valid_low or (low == valid_low and open_low):
        bound = f"{'>' if open_low else '>='} {valid_low:g}"
    elif high > valid_high or (high == valid_high and open_high):
        bound = f"{'<' if open_high else '<='} {valid_high:g}"
    else:
        return
    raise ValueError(
        f"{option} {spec} reaches {low:.4g}..{high:.4g}, but {name} must be {bound}{truncated}"
    )
