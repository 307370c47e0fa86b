"""Rational approximations of the fractional operator s^α (0 < α < 1), chiefly √s.

* :func:`thesis_sqrt` — the 4-zero/4-pole form of thesis eq. 2.67, as printed (unscaled:
  its magnitude is ~1e-4 at DC and 1 at high frequency, far below √s in its band).
* :func:`oustaloup` — Oustaloup's recursive distribution of real zeros and poles over a
  band [ωb, ωh], optionally *refined* (the Xue–Chen modified filter, which corrects the
  band edges).
* :func:`scale_to_centre` — rescale any approximation so |H(jω_c)| = ω_c^α at the band's
  geometric centre ω_c = √(ωb ωh).

No library offers these as zero-pole-gain objects with the band scaling convention used
here, so they are written out; each is a few lines of closed-form root placement.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import check_count
from waveabsorb.controllers.zpk import Zpk

THESIS_ZEROS_RAD_S = np.array([-1e-4, -1e-2, -1e0, -1e2])
THESIS_POLES_RAD_S = np.array([-1e-3, -1e-1, -1e1, -1e3])
THESIS_BAND_RAD_S = (1e-4, 1e3)
DEFAULT_BAND_RAD_S = (1e-1, 1e3)
"""The default approximation band (rad/s): four decades around the FSS modes 1–2."""
DEFAULT_ORDER = 6
"""Zero/pole pairs of the Oustaloup √s approximation by default."""
MAX_ORDER = 64
"""Most zero/pole pairs accepted (far beyond what double precision can place usefully)."""
BAND_LIMITS_RAD_S = (1e-8, 1e10)
"""An approximation band lies within these frequencies (rad/s): 18 decades, any structure's
band with room, and far from overflow of the roots' products."""


def check_alpha(alpha: float) -> float:
    """The exponent α of s^α: a number in (0, 1)."""
    if isinstance(alpha, bool) or not (np.isfinite(alpha) and 0.0 < alpha < 1.0):
        raise ValueError(f"alpha must lie in (0, 1) (got {alpha!r})")
    return float(alpha)


def check_band(band_rad_s: tuple[float, float]) -> tuple[float, float]:
    """An approximation band (low, high) in rad/s, inside :data:`BAND_LIMITS_RAD_S`."""
    try:
        low, high = (float(v) for v in band_rad_s)
    except (TypeError, ValueError):
        raise ValueError(f"band_rad_s must be two frequencies (got {band_rad_s!r})") from None
    if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low < high):
        raise ValueError(f"band_rad_s must satisfy 0 < low < high (got {band_rad_s!r})")
    lowest, highest = BAND_LIMITS_RAD_S
    if low < lowest or high > highest:
        raise ValueError(
            f"band_rad_s must lie within [{lowest:g}, {highest:g}] rad/s (got {low:g}:{high:g})"
        )
    return low, high


def thesis_sqrt() -> Zpk:
    """Eq. 2.67 exactly as printed: zeros at −1e-4, −1e-2, −1, −1e2; poles at −1e-3 … −1e3."""
    return Zpk(THESIS_ZEROS_RAD_S, THESIS_POLES_RAD_S, 1.0, name="thesis √s (eq. 2.67)")


def oustaloup(
    alpha: float = 0.5,
    band_rad_s: tuple[float, float] = DEFAULT_BAND_RAD_S,
    order: int = DEFAULT_ORDER,
    *,
    refined: bool = False,
) -> Zpk:
    """Oustaloup approximation of s^α with ``order`` real zero/pole pairs over the band.

    Pairs k = 1..n sit at ωz = ωb r^{(k−1+(1−α)/2)/n}, ωp = ωb r^{(k−1+(1+α)/2)/n} with
    r = ωh/ωb (for odd n this is Oustaloup's classic 2N+1 = n distribution). With
    ``refined`` the Xue–Chen correction (b = 10, d = 9) adds a zero at the origin, a zero
    at −bωh/d and a real or complex pole pair; it flattens the error near the band edges.
    The result is scaled by :func:`scale_to_centre`.
    """
    alpha = check_alpha(alpha)
    low, high = check_band(band_rad_s)
    order = check_count(order, "order", 1, MAX_ORDER)
    ratio = high / low
    k = np.arange(order)
    zeros = -low * ratio ** ((k + (1 - alpha) / 2) / order)
    poles = -low * ratio ** ((k + (1 + alpha) / 2) / order)
    name = f"Oustaloup s^{alpha:g}, n={order}, [{low:g}, {high:g}] rad/s"
    approximation = Zpk(zeros, poles, 1.0, name=name)
    if refined:
        b, d = 10.0, 9.0
        extra_poles = np.roots([d * (1 - alpha), b * high, d * alpha])
        correction = Zpk([0.0, -b * high / d], extra_poles, 1.0)
        approximation = Zpk(
            np.concatenate([zeros, correction.zeros]),
            np.concatenate([poles, correction.poles]),
            1.0,
            name="refined " + name,
        )
    return scale_to_centre(approximation, alpha, (low, high))


def scale_to_centre(approximation: Zpk, alpha: float, band_rad_s: tuple[float, float]) -> Zpk:
    """Scale so that |H(jω_c)| = ω_c^α at ω_c = √(ωb ωh)."""
    low, high = check_band(band_rad_s)
    centre = np.sqrt(low * high)
    magnitude = abs(complex(approximation.evaluate(1j * centre)))
    scaled = approximation * (centre**alpha / magnitude)
    return Zpk(scaled.zeros, scaled.poles, scaled.gain, name=approximation.name)


@dataclass(frozen=True)
class ApproximationError:
    """Error of an approximation against s^α on a frequency grid.

    Attributes
    ----------
    omega_rad_s
        The grid.
    magnitude_error_db, phase_error_deg
        20 log10|H/s^α| (dB) and ∠H − 90α (deg) at each grid point.
    """

    omega_rad_s: np.ndarray
    magnitude_error_db: np.ndarray
    phase_error_deg: np.ndarray

    @property
    def max_magnitude_error_db(self) -> float:
        return float(np.max(np.abs(self.magnitude_error_db)))

    @property
    def max_phase_error_deg(self) -> float:
        return float(np.max(np.abs(self.phase_error_deg)))


def approximation_error(
    approximation: Zpk,
    alpha: float = 0.5,
    band_rad_s: tuple[float, float] = DEFAULT_BAND_RAD_S,
    points: int = 400,
) -> ApproximationError:
    """Magnitude (dB) and phase (deg) error of ``approximation`` against s^α across a band."""
    alpha = check_alpha(alpha)
    low, high = check_band(band_rad_s)
    omega = np.logspace(np.log10(low), np.log10(high), points)
    ratio = approximation.evaluate(1j * omega) / (1j * omega) ** alpha
    return ApproximationError(
        omega_rad_s=omega,
        magnitude_error_db=20 * np.log10(np.abs(ratio)),
        phase_error_deg=np.degrees(np.angle(ratio)),
    )


@dataclass(frozen=True)
class ApproximationComparison:
    """One candidate of :func:`compare_approximations`: its name, the rational function and
    its error against s^α over the band."""

    name: str
    approximation: Zpk
    error: ApproximationError

    @property
    def order(self) -> int:
        return self.approximation.order


def compare_approximations(
    alpha: float = 0.5,
    band_rad_s: tuple[float, float] = DEFAULT_BAND_RAD_S,
    order: int = DEFAULT_ORDER,
) -> tuple[ApproximationComparison, ...]:
    """Oustaloup, refined Oustaloup and (for α = ½) eq. 2.67 scaled, against s^α.

    Parameters
    ----------
    alpha
        The exponent α in (0, 1).
    band_rad_s
        The approximation band (rad/s).
    order
        Zero/pole pairs of the Oustaloup filters.

    Returns
    -------
    tuple of ApproximationComparison

    Examples
    --------
    >>> from waveabsorb.controllers.fractional import compare_approximations
    >>> [row.name for row in compare_approximations()]
    ['oustaloup', 'refined-oustaloup', 'thesis-eq-2.67-scaled']
    """
    candidates = [
        ("oustaloup", oustaloup(alpha, band_rad_s, order)),
        ("refined-oustaloup", oustaloup(alpha, band_rad_s, order, refined=True)),
    ]
    if alpha == 0.5:
        candidates.append(
            ("thesis-eq-2.67-scaled", scale_to_centre(thesis_sqrt(), 0.5, THESIS_BAND_RAD_S))
        )
    return tuple(
        ApproximationComparison(name, tf, approximation_error(tf, alpha, band_rad_s))
        for name, tf in candidates
    )
