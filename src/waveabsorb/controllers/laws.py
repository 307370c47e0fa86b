"""Control laws from sensor angle θ (rad) to actuator moment M (N·m), applied as M = −C θ.

Gain convention (``waveabsorb``): **gain = 1 is the wave-absorbing design κ√s**, with κ
from :func:`waveabsorb.waves.kappa_hinf`. Laws that are not √s are scaled to the same
magnitude at a reference frequency ω_r (default: the beam's first natural frequency), so
"gain 1" means the same control effort at mode 1 for every law:

| law                   | C(s)                                                          |
|-----------------------|---------------------------------------------------------------|
| ``sqrt``              | g κ √s (rational: g κ R(s))                                   |
| ``sqrt-filter``       | g κ √s F(s)                                                   |
| ``derivative``        | g κ ω_r^{-1/2} s                                              |
| ``derivative-filter`` | g κ ω_r^{-1/2} s F(s)                                         |
| ``integral``          | g κ ω_r^{3/2} / s                                             |
| ``rational``          | g · (user zeros, poles, gain)                                 |
| ``designed``          | g · (a controller file's zeros, poles, gain; filter included) |

F(s) = ω_c²/(s² + 2ζω_c s + ω_c²) with ζ = 0.707 is the sensor low-pass filter, R(s) a
rational approximation of √s (:mod:`waveabsorb.controllers.fractional`).

The literal BEAM.M convention (thesis Appendix A) is :func:`beam_m_law`: it returns the
discrete controller exactly as BEAM.M builds it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from waveabsorb._checks import check_count, check_positive
from waveabsorb._display import Rows, Summary, num
from waveabsorb.controllers import fractional
from waveabsorb.controllers.discretize import _matched, _tustin, matched, tustin
from waveabsorb.controllers.fractional import DEFAULT_BAND_RAD_S, DEFAULT_ORDER, MAX_ORDER
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.waves.gain import KH_BEAM_M as BEAM_M_KH
from waveabsorb.waves.gain import kappa_hinf

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.modal.description import WaveMedium

LawName = Literal[
    "sqrt", "sqrt-filter", "derivative", "derivative-filter", "integral", "rational", "designed"
]
LAWS: tuple[str, ...] = (
    "sqrt",
    "sqrt-filter",
    "derivative",
    "derivative-filter",
    "integral",
    "rational",
    "designed",
)
ROOT_LAWS: tuple[str, ...] = ("rational", "designed")
"""Laws given by their roots: the user's (``rational``) or a controller file's (``designed``,
see :mod:`waveabsorb.controllers.designed`)."""
COMPARED_LAWS: tuple[str, ...] = ("sqrt-filter", "derivative-filter")
"""The two laws the thesis compares, in the simulation and in the lab."""
SQRT_LAWS: tuple[str, ...] = ("sqrt", "sqrt-filter")
"""The laws built on √s: their ideal form is irrational, the rational one approximates it."""
THESIS_LAWS: tuple[str, ...] = ("integral", "derivative-filter", "sqrt", "sqrt-filter")
"""The laws BEAM.M offers (the ``thesis`` convention)."""
ApproximationName = Literal["oustaloup", "refined-oustaloup", "thesis"]
APPROXIMATIONS: tuple[str, ...] = ("oustaloup", "refined-oustaloup", "thesis")

FILTER_DAMPING = 0.707
"""Damping ratio of the second-order sensor filter (thesis §IV.B.1)."""
DEFAULT_CUTOFF_RAD_S = 30.0
"""The filter the experiment settled on: 30 rad/s (4.8 Hz)."""
MAX_GAIN = 1e9
"""Largest gain factor accepted (far beyond any stable loop; keeps the arithmetic finite)."""


def check_gain(gain: float) -> float:
    """A gain factor: a number in [0, :data:`MAX_GAIN`] (0 is the open loop)."""
    if isinstance(gain, bool) or not isinstance(gain, int | float | np.integer | np.floating):
        raise ValueError(f"gain must be a number (got {gain!r})")
    if not (np.isfinite(gain) and 0 <= gain <= MAX_GAIN):
        raise ValueError(f"gain must be a number in [0, {MAX_GAIN:g}] (got {gain!r})")
    return float(gain)


CUTOFF_LIMITS_RAD_S = (1e-6, 1e9)
"""A filter cutoff lies within these frequencies (rad/s)."""


def check_cutoff(cutoff_rad_s: float) -> float:
    """A filter cutoff (rad/s) within :data:`CUTOFF_LIMITS_RAD_S`."""
    wc = check_positive(cutoff_rad_s, "cutoff_rad_s", "rad/s")
    low, high = CUTOFF_LIMITS_RAD_S
    if not low <= wc <= high:
        raise ValueError(f"cutoff_rad_s must lie in [{low:g}, {high:g}] rad/s (got {wc:g})")
    return wc


def low_pass(cutoff_rad_s: float, damping: float = FILTER_DAMPING) -> Zpk:
    """F(s) = ω_c²/(s² + 2ζω_c s + ω_c²), unit DC gain."""
    wc = check_cutoff(cutoff_rad_s)
    if not 0 < damping < 1:
        raise ValueError(f"damping must be in (0, 1) (got {damping!r})")
    pole = wc * complex(-damping, np.sqrt(1 - damping**2))
    return Zpk([], [pole, pole.conjugate()], wc**2, name=f"low-pass {wc:g} rad/s")


def sqrt_approximation(
    approximation: ApproximationName = "oustaloup",
    *,
    order: int = DEFAULT_ORDER,
    band_rad_s: tuple[float, float] = DEFAULT_BAND_RAD_S,
) -> Zpk:
    """A rational R(s) ≈ √s scaled to |R(jω_c)| = √ω_c at the band's geometric centre.

    ``"thesis"`` is eq. 2.67 scaled over its own band [1e-4, 1e3] rad/s (``order`` and
    ``band_rad_s`` do not apply to it).
    """
    if approximation == "thesis":
        return fractional.scale_to_centre(
            fractional.thesis_sqrt(), 0.5, fractional.THESIS_BAND_RAD_S
        )
    if approximation in ("oustaloup", "refined-oustaloup"):
        check_count(order, "order", 1, MAX_ORDER)
        return fractional.oustaloup(
            0.5, band_rad_s, order, refined=approximation == "refined-oustaloup"
        )
    raise ValueError(f"approximation must be one of {APPROXIMATIONS} (got {approximation!r})")


@dataclass(frozen=True, repr=False)
class ControlLaw(Summary):
    """A continuous control law C(s) = M/θ (N·m/rad) with its ideal (irrational) form.

    The law is designed at gain factor 1 (the wave-absorbing design κ√s); the gain of a loop
    is applied where the loop is set up (:attr:`waveabsorb.loop.setup.LoopSetup.controller`).

    Attributes
    ----------
    law
        Law name, one of :data:`LAWS`.
    kappa_nm_s05_per_rad
        κ of the beam (N·m·s^½/rad); ``None`` for a rational or designed law on a plant
        with no wave medium (a modal model without one).
    reference_rad_s
        ω_r used to scale non-√s laws (rad/s), or ``None``.
    cutoff_rad_s
        Filter cutoff (rad/s), or ``None`` for unfiltered laws.
    approximation
        The rational √s approximation of the ``sqrt`` laws, or ``None``.
    rational
        The implementable rational controller at gain 1.
    """

    law: str
    kappa_nm_s05_per_rad: float | None
    reference_rad_s: float | None
    cutoff_rad_s: float | None
    approximation: str | None
    rational: Zpk

    def _summary(self) -> tuple[str, Rows]:
        rows = []
        if self.cutoff_rad_s is not None:
            rows.append(("sensor filter", f"cutoff {num(self.cutoff_rad_s)} rad/s"))
        if self.reference_rad_s is not None:
            rows.append(("scaled at", f"ω_r = {num(self.reference_rad_s)} rad/s"))
        if self.approximation is not None:
            rows.append(("√s approximation", self.approximation))
        r = self.rational
        rows.append(
            ("rational", f"order {r.order}, {r.zeros.size} zeros, gain {num(r.gain)} (.rational)")
        )
        return f"ControlLaw {self.law}: κ = {num(self.kappa_nm_s05_per_rad, 6)} N·m·s^½/rad", rows

    def ideal(self, s) -> np.ndarray:
        """The law with the exact √s (principal branch, cut along the negative real axis).

        Raises
        ------
        ValueError
            For non-finite s or s on the branch cut (real and negative).
        """
        s = np.asarray(s, dtype=complex)
        if not np.all(np.isfinite(s)):
            raise ValueError("s must be finite")
        if self.law in SQRT_LAWS:
            on_cut = (s.imag == 0) & (s.real < 0)
            if np.any(on_cut):
                raise ValueError(
                    f"s = {s[on_cut].ravel()[0]} lies on the branch cut of √s (negative real axis)"
                )
            value = self.kappa_nm_s05_per_rad * np.sqrt(s)
            if self.cutoff_rad_s is not None:
                value = value * low_pass(self.cutoff_rad_s).evaluate(s)
            return value
        return self.rational.evaluate(s)


def make_law(
    beam: Beam | WaveMedium | None,
    law: LawName = "sqrt-filter",
    *,
    cutoff_rad_s: float = DEFAULT_CUTOFF_RAD_S,
    approximation: ApproximationName = "oustaloup",
    order: int = DEFAULT_ORDER,
    band_rad_s: tuple[float, float] = DEFAULT_BAND_RAD_S,
    reference_rad_s: float | None = None,
    zeros_rad_s: Sequence[complex] = (),
    poles_rad_s: Sequence[complex] = (),
    rational_gain: float = 1.0,
    kappa_nm_s05_per_rad: float | None = None,
) -> ControlLaw:
    """Build a control law at gain factor 1 in the waveabsorb convention (module docstring).

    Parameters
    ----------
    beam
        Supplies κ = (√2/3)(EI)^¾(ρA)^¼: a beam, or a modal model's wave medium; ``None``
        (no medium) for the ``rational`` and ``designed`` laws only.
    law
        One of :data:`LAWS`.
    cutoff_rad_s
        Cutoff ω_c (rad/s) of the filter of the ``*-filter`` laws.
    approximation, order, band_rad_s
        The √s approximation (``sqrt`` laws).
    reference_rad_s
        ω_r (rad/s) for ``derivative*`` and ``integral`` (required by them): the beam's first
        elastic natural frequency in the waveabsorb convention.
    zeros_rad_s, poles_rad_s, rational_gain
        The ``rational`` or ``designed`` law's zeros, poles (rad/s) and leading gain.
    kappa_nm_s05_per_rad
        κ itself, where a junction's own design gave it (instead of ``beam``'s formula).

    Returns
    -------
    ControlLaw

    Examples
    --------
    >>> import waveabsorb as wa
    >>> law = wa.make_law(wa.fss(), "sqrt")
    >>> law.rational.order, round(law.kappa_nm_s05_per_rad, 6)
    (6, 0.186209)
    """
    if law not in LAWS:
        raise ValueError(f"law must be one of {LAWS} (got {law!r})")
    kappa = kappa_nm_s05_per_rad
    if kappa is None:
        kappa = None if beam is None else kappa_hinf(beam)
    if kappa is None and law not in ROOT_LAWS:
        raise ValueError(
            f"law {law!r} needs κ from the wave medium at the actuator (EI and ρA; a modal "
            "model's [modal.wave_medium]); without it only law 'rational' or a designed "
            "controller (--controller FILE.json) can be closed"
        )
    filtered = law.endswith("-filter")
    cutoff = check_cutoff(cutoff_rad_s) if filtered else None
    reference = None
    if law in ("derivative", "derivative-filter", "integral"):
        if reference_rad_s is None:
            raise ValueError(
                f"law {law!r} needs reference_rad_s: the frequency (rad/s) where it matches "
                "κ√s, e.g. the first elastic mode's (ModalModel.first_elastic_frequency_rad_s)"
            )
        reference = check_positive(reference_rad_s, "reference_rad_s", "rad/s")
    if law in SQRT_LAWS:
        core = sqrt_approximation(approximation, order=order, band_rad_s=band_rad_s) * kappa
    elif law in ("derivative", "derivative-filter"):
        core = (kappa / np.sqrt(reference), [0.0], [])
    elif law == "integral":
        core = Zpk([], [0.0], kappa * reference**1.5, name="integral")
    else:
        core = (rational_gain, list(zeros_rad_s), list(poles_rad_s))
    if isinstance(core, tuple):
        # Assemble from roots so that a filter can make an improper core proper.
        k, zeros, poles = core
        if filtered:
            f = low_pass(cutoff)
            k, poles = k * f.gain, [*poles, *f.poles]
        if len(zeros) > len(poles):
            raise ValueError(f"law {law!r} is improper; use '{law}-filter' or add poles")
        core = Zpk(zeros, poles, k, name=law)
    elif filtered:
        core = core * low_pass(cutoff)
    approximated = approximation if law in SQRT_LAWS else None
    return ControlLaw(law, kappa, reference, cutoff, approximated, core)


def beam_m_law(
    law: LawName,
    dt: float,
    *,
    cutoff_rad_s: float = DEFAULT_CUTOFF_RAD_S,
    kh: float = BEAM_M_KH,
) -> Zpk:
    """The discrete controller exactly as BEAM.M builds it (thesis Appendix A), at gain
    factor 1 (BEAM.M's gain factor multiplies it).

    * ``integral``: T z/(z − 1);
    * ``derivative-filter``: (z − 1)/(T z) · Tustin(F) (BEAM.M ignores its gain factor
      here; the loop applies it, so gain 1 reproduces BEAM.M);
    * ``sqrt``: kh·matched(eq. 2.67), the approximation unscaled;
    * ``sqrt-filter``: Tustin(F) · kh·matched(eq. 2.67).
    """
    check_positive(dt, "dt", "s")
    if law.endswith("-filter"):
        check_cutoff_below_nyquist(check_positive(cutoff_rad_s, "cutoff_rad_s", "rad/s"), dt)
    if law not in THESIS_LAWS:
        raise ValueError(f"the thesis convention offers {THESIS_LAWS} (got {law!r})")
    return _beam_m_law(law, dt, cutoff_rad_s, kh)


def _beam_m_law(law: str, dt: float, cutoff_rad_s: float, kh: float = BEAM_M_KH) -> Zpk:
    """:func:`beam_m_law` on checked arguments."""
    if law == "integral":
        return Zpk([0.0], [1.0], dt, dt, name="BEAM.M integral")
    if law == "derivative-filter":
        derivative = Zpk([1.0], [0.0], 1.0 / dt, dt, name="BEAM.M derivative")
        return derivative * _tustin(low_pass(cutoff_rad_s), dt)
    if law in SQRT_LAWS:
        core = _matched(fractional.thesis_sqrt(), dt) * kh
        if law == "sqrt-filter":
            core = _tustin(low_pass(cutoff_rad_s), dt) * core
        return core
    raise AssertionError(law)


def check_cutoff_below_nyquist(cutoff_rad_s: float | None, dt: float) -> None:
    """Refuse a filter cutoff (rad/s) at or above the Nyquist frequency π/dt."""
    nyquist = np.pi / dt
    if cutoff_rad_s is not None and cutoff_rad_s >= nyquist:
        raise ValueError(
            f"cutoff_rad_s = {cutoff_rad_s:g} rad/s is not below the Nyquist frequency "
            f"{nyquist:g} rad/s of dt = {dt:g} s"
        )


def discretize_law(law: ControlLaw, dt: float, method: str = "matched") -> Zpk:
    """Discretize a law: ``"matched"`` (default, eq. 3.18) or ``"tustin"``."""
    check_cutoff_below_nyquist(law.cutoff_rad_s, check_positive(dt, "dt", "s"))
    if method == "matched":
        return matched(law.rational, dt)
    if method == "tustin":
        return tustin(law.rational, dt)
    raise ValueError(f"controller discretization must be 'matched' or 'tustin' (got {method!r})")
