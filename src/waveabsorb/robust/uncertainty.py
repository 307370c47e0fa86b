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
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

LOOP_PARAMETERS = {
    "gain": (0.0, 1e9),
    "cutoff_rad_s": (1e-6, 1e9),
    "ts_s": (1e-9, math.inf),
    "delay_s": (0.0, math.inf),
}
"""Loop settings that may vary, with their valid ranges."""
TRUNCATION_SIGMAS = 6.0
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
_PATH = re.compile(r"^(lumped_masses)\[(\d+)\]\.(mass_kg|rotary_inertia_kg_m2)$")


def parameter_names(beam: Beam) -> list[str]:
    """Every parameter of this beam and loop that may vary."""
    data = beam.model_dump()
    names = [n for n in BEAM_KEYS if data.get(n) is not None]
    for i in range(len(beam.lumped_masses)):
        names += [f"lumped_masses[{i}].mass_kg", f"lumped_masses[{i}].rotary_inertia_kg_m2"]
    if beam.patch is not None:
        names += ["patch.sensor_gain_rad_per_v", "patch.actuator_gain_nm_per_v"]
    return [*names, *LOOP_PARAMETERS]


def nominal_value(beam: Beam, name: str, loop: dict[str, float]) -> float:
    """The configured value of a parameter (``loop`` holds the loop settings')."""
    if name in LOOP_PARAMETERS:
        return float(loop[name])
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
    if name in LOOP_PARAMETERS:
        return LOOP_PARAMETERS[name]
    key = name.rsplit(".", 1)[-1]
    return _BEAM_RANGES[key]


def parse_uncertain(text: str, beam: Beam, loop: dict[str, float]) -> Uncertain:
    """Parse ``NAME=SPEC`` (see the module docstring) against a beam and its loop.

    Parameters
    ----------
    text
        E.g. ``"youngs_modulus_pa=±5%"``, ``"gain=200:400"``.
    beam
        The configured beam (nominal values; which parameters exist).
    loop
        The configured loop settings ``gain``, ``cutoff_rad_s``, ``ts_s``, ``delay_s``.

    Returns
    -------
    Uncertain

    Raises
    ------
    ValueError
        An unknown name (the valid ones are listed), a malformed spec, or a spec that
        reaches a non-physical value (which one is said).

    Examples
    --------
    >>> import waveabsorb as wa
    >>> loop = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": 0.01, "delay_s": 0.0}
    >>> spec = parse_uncertain("youngs_modulus_pa=±5%", wa.fss(), loop)
    >>> spec.kind, round(spec.first / 71e9, 3), round(spec.second / 71e9, 3)
    ('uniform', 0.95, 1.05)
    """
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or not name or not spec:
        raise ValueError(f"vary must be NAME=SPEC, e.g. youngs_modulus_pa=±5% (got {text!r})")
    valid = parameter_names(beam)
    if name not in valid:
        raise ValueError(f"vary: unknown parameter {name!r} (valid: {', '.join(valid)})")
    if (match := _PERCENT.match(spec)) is not None:
        nominal = nominal_value(beam, name, loop)
        fraction = float(match.group(1)) / 100.0
        low, high = sorted((nominal * (1 - fraction), nominal * (1 + fraction)))
        uncertain = Uncertain(name, "uniform", low, high)
    elif (match := _INTERVAL.match(spec)) is not None:
        low, high = float(match.group(1)), float(match.group(2))
        if not low < high:
            raise ValueError(f"vary {name}: the interval {spec!r} needs low < high")
        uncertain = Uncertain(name, "uniform", low, high)
    elif (match := _CALL.match(spec)) is not None:
        kind, first, second = match.group(1), float(match.group(2)), float(match.group(3))
        if not second > 0:
            raise ValueError(f"vary {name}: the spread of {spec!r} must be positive")
        if kind == "lognormal" and not first > 0:
            raise ValueError(f"vary {name}: a lognormal's median must be positive ({spec!r})")
        uncertain = Uncertain(name, kind, first, second)
    else:
        raise ValueError(
            f"vary {name}: cannot read {spec!r} (use ±5%, LOW:HIGH, normal(MEAN,SD) or "
            "lognormal(MEDIAN,SD_OF_LOG))"
        )
    low, high = uncertain.support()
    valid_low, valid_high = _range(name)
    too_low = low < valid_low or (low == valid_low and name in _OPEN_AT_LOW)
    too_high = high > valid_high or (high == valid_high and name in _OPEN_AT_HIGH)
    if not (math.isfinite(low) and math.isfinite(high)) or too_low or too_high:
        bound = f"> {valid_low:g}" if too_low else f"< {valid_high:g}"
        raise ValueError(
            f"vary {name}={spec} reaches {low:.4g}..{high:.4g}, but {name} must be {bound} "
            "(the normal and lognormal are truncated at ±6σ)"
        )
    return uncertain
