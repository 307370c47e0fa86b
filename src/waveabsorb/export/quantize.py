"""Coefficients as a target stores them, and what storing them does to the loop.

* ``float64`` and ``float32``: each coefficient rounded to the format.
* ``q31``: fixed point. The input is a fraction of a stated input range R; each section
  works in its own full scale U_k, a power of two chosen so that **no internal node — the
  section's output and both its states — can overflow for any input with |x| ≤ R**: the
  largest value a node can take is R times the L1 norm (Σ|h|) of the impulse response from
  the controller's input to that node, the tight bound for arbitrary bounded inputs.
  Section k's numerator is scaled by U_{k−1}/U_k, so a section's output is already in its
  own scale; each section's coefficients are integers with as many fractional bits (at most
  30) as its largest coefficient leaves.

:mod:`waveabsorb.export.fidelity` reports what storing them does to the controller and the
loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import shown
from waveabsorb.export.antiwindup import Tracking, tracking_gains
from waveabsorb.export.reference import Q31_MAX, f32
from waveabsorb.export.sections import ControllerSections, check_scale

PRECISIONS: tuple[str, ...] = ("float64", "float32", "q31")
Q31 = 2.0**31
MAX_FRAC = 30
"""Fractional bits of a q31 coefficient at most: three 61-bit products sum in 64 bits."""
MAX_TRACKING_FRAC = 62
"""Fractional bits of a q31 anti-windup gain at most: a 64-bit floor shift."""
L1_MAX_SAMPLES = 1 << 21
"""Impulse-response samples summed for an L1 norm; the tail beyond is bounded geometrically."""


@dataclass(frozen=True)
class FixedPoint:
    """The q31 realization: integer coefficients and the scales they work in.

    Attributes
    ----------
    coefficients
        Per section the integers ``(b0, b1, b2, a1, a2)``.
    fracs
        Per section the fractional bits of its coefficients.
    input_scale
        R: the input full scale (input units); |input| ≤ R is guaranteed not to overflow.
    scales
        U_k: each section's full scale (output units for the last).
    """

    coefficients: tuple[tuple[int, int, int, int, int], ...]
    fracs: tuple[int, ...]
    input_scale: float
    scales: tuple[float, ...]

    @property
    def output_scale(self) -> float:
        """Full scale of the output (output units)."""
        return self.scales[-1]

    def limit_code(self, saturation: float | None) -> int | None:
        """The output limit as a Q31 code (``None`` for none). :func:`store` passes only a
        limit the output can reach, which is below the output's full scale; a larger one
        would never bind and is the largest code (the ratio is not formed then: it can
        exceed double's range)."""
        if saturation is None:
            return None
        if saturation >= self.output_scale:
            return Q31_MAX
        return min(Q31_MAX, round(saturation / self.output_scale * Q31))

    def input_factor(self) -> float:
        """f32(2³¹/R): the float32 wrapper's input → Q31 code factor."""
        return f32(Q31 / self.input_scale)

    def output_factor(self) -> float:
        """f32(U/2³¹): the float32 wrapper's Q31 code → output factor."""
        return f32(self.output_scale / Q31)


@dataclass(frozen=True)
class StoredController:
    """An exported controller in one precision.

    Attributes
    ----------
    precision
        ``"float64"``, ``"float32"`` or ``"q31"``.
    sections
        The design (float64 sections).
    effective_sos
        The sections the stored coefficients implement, as float64 ``(n, 6)``.
    fixed_point
        The integer realization for ``q31``, else ``None``.
    input_range
        R: inputs beyond ±R are clipped (input units); ``None``: no clipping.
    output_bound
        R·‖h‖₁: the largest |output| any input can give (output units); inf without R.
    limit
        The output limit the code applies: ``sections.saturation`` when the output can
        reach it, else ``None`` (a limit at or above ``output_bound`` never binds).
    tracking
        The anti-windup gains and their recovery guarantee, with ``limit``; else ``None``.
    tracking_stored
        The gains as the target stores them, per section two entries: floats of the
        target's type, or ``(integer, fractional bits)`` for q31.
    """

    precision: str
    sections: ControllerSections
    effective_sos: np.ndarray
    fixed_point: FixedPoint | None = None
    input_range: float | None = None
    output_bound: float = math.inf
    limit: float | None = None
    tracking: Tracking | None = None
    tracking_stored: tuple = ()


def store(
    sections: ControllerSections, precision: str, input_range: float | None = None
) -> StoredController:
    """The controller's coefficients as a target in ``precision`` stores them.

    Parameters
    ----------
    sections
        The exported design.
    precision
        One of :data:`PRECISIONS`.
    input_range
        R, the largest |input| the target sees (input units), in
        :data:`~waveabsorb.export.sections.EXPORT_SCALE`; required for ``q31``, ignored
        otherwise.

    Returns
    -------
    StoredController
    """
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS} (got {shown(precision)})")
    sos = sections.sos
    if input_range is not None:
        input_range = check_scale(input_range, "input_range", "input full scale")
    elif precision == "q31":
        raise ValueError("input_range must be given for q31: the input full scale")
    fixed = None
    if precision == "float64":
        effective = sos.copy()
    elif precision == "float32":
        effective = sos.astype(np.float32).astype(float)
        input_range = None if input_range is None else f32(input_range)
    else:
        fixed = _fixed_point(sos, input_range)
        effective = _effective(fixed)
    bound = math.inf if input_range is None else input_range * output_l1(effective)
    limit = sections.saturation
    if limit is not None and limit >= bound:
        limit = None  # never reached: no saturation code (the header says why)
    if fixed is not None and limit is not None and fixed.limit_code(limit) == 0:
        raise ValueError(
            f"saturation = {shown(limit)} is below the q31 output's resolution "
            f"({fixed.output_scale / Q31:.3g}, its full scale / 2³¹): the output would be "
            "held at zero"
        )
    tracking, stored_gains = None, ()
    if limit is not None:
        exact = tracking_gains(effective).gains
        gains, stored_gains = _stored_gains(exact, precision, fixed)
        tracking = tracking_gains(effective, gains)
        if precision == "float32":
            limit = f32(limit)
    return StoredController(
        precision, sections, effective, fixed, input_range, bound, limit, tracking,
        stored_gains,
    )  # fmt: skip


def _stored_gains(exact: np.ndarray, precision: str, fixed: FixedPoint | None):
    """The tracking gains as the target stores them, and the float64 gains they implement.

    q31: state j of section k is in codes of U_k, the excess in codes of the output's U,
    so its gain is K·U/U_k, stored as an integer of at most 2³⁰ with its fractional bits."""
    if precision == "float64":
        pairs = exact.reshape(-1, 2)
        return exact.copy(), tuple((float(a), float(b)) for a, b in pairs)
    if precision == "float32":
        rounded = np.array([f32(v) for v in exact])
        return rounded, tuple((float(a), float(b)) for a, b in rounded.reshape(-1, 2))
    effective, stored = [], []
    for index, value in enumerate(exact):
        ratio = fixed.output_scale / fixed.scales[index // 2]
        scaled = value * ratio
        frac = 30 - math.ceil(math.log2(abs(scaled))) if scaled != 0.0 else 30
        frac = min(MAX_TRACKING_FRAC, max(1, frac))
        code = max(-(2**30), min(2**30, round(scaled * 2.0**frac)))
        stored.append((int(code), int(frac)))
        effective.append(code * 2.0**-frac / ratio)
    pairs = tuple((stored[2 * k], stored[2 * k + 1]) for k in range(len(stored) // 2))
    return np.array(effective), pairs


def output_l1(sos: np.ndarray) -> float:
    """‖h‖₁ of the cascade's impulse response: the largest |output| per unit input bound."""
    from scipy.signal import sosfilt

    radius = _radius(sos)
    if radius >= 1.0:
        return math.inf
    impulse = np.zeros(_l1_length(radius))
    impulse[0] = 1.0
    return _l1(sosfilt(np.asarray(sos, dtype=float), impulse), radius)


def _radius(sos: np.ndarray) -> float:
    return max((float(np.max(np.abs(np.roots([1.0, a1, a2])))) for *_, a1, a2 in sos), default=0.0)


def _l1_length(radius: float) -> int:
    # Poles at z = 0 (a pole far left of the s-plane maps to e^(pT) = 0) decay at once.
    decay = -math.log(radius) if radius > 0.0 else math.inf
    return int(min(L1_MAX_SAMPLES, max(256, math.ceil(60.0 / max(decay, 1e-12)))))


def _l1(h: np.ndarray, radius: float) -> float:
    """Σ|h| of an impulse response, with a geometric bound on the tail beyond its end."""
    total = float(np.sum(np.abs(h)))
    if radius < 1.0 and h.size:
        tail = float(np.max(np.abs(h[-64:]))) * radius / (1.0 - radius)
        total += tail
    return total


def node_bounds(sos: np.ndarray) -> np.ndarray:
    """Per section, the L1 norm from the cascade's input to its output and its two
    states (the largest node magnitude per unit input bound), ``(n_sections,)``."""
    from scipy.signal import sosfilt

    radius = _radius(sos)
    if radius >= 1.0:
        raise ValueError("the controller has a pole on or outside the unit circle: no bounded "
                         "fixed-point scaling exists (export it in floating point)")  # fmt: skip
    impulse = np.zeros(_l1_length(radius))
    impulse[0] = 1.0
    x = impulse
    bounds = []
    for b0, b1, b2, _, a1, a2 in sos:
        y = sosfilt(np.array([[b0, b1, b2, 1.0, a1, a2]]), x)
        s1 = b2 * x - a2 * y  # state 1 after each sample
        s0 = np.empty_like(y)
        s0[:-1] = y[1:] - b0 * x[1:]  # state 0 after each sample
        s0[-1] = 0.0
        bounds.append(max(_l1(y, radius), _l1(s0, radius), _l1(s1, radius)))
        x = y
    return np.array(bounds)


def _fixed_point(sos: np.ndarray, input_range: float) -> FixedPoint:
    bounds = node_bounds(sos) * input_range
    # Each section's scale: the next power of two above its nodes' bound (a 1 % margin
    # for the rounding the fixed-point arithmetic adds on top of the exact bound).
    scales = [2.0 ** math.ceil(math.log2(max(b * 1.01, 1e-300))) for b in bounds]
    coefficients, fracs = [], []
    previous = input_range
    for (b0, b1, b2, _, a1, a2), scale in zip(sos, scales, strict=True):
        values = (b0 * previous / scale, b1 * previous / scale, b2 * previous / scale, a1, a2)
        largest = max(abs(v) for v in values)
        frac = MAX_FRAC - max(0, math.ceil(math.log2(largest)) if largest > 0 else 0)
        frac = min(MAX_FRAC, frac)
        if frac < 1:
            raise ValueError(
                f"a q31 section's coefficient is {largest:.3g} (scaled): more than 2^29, it leaves "
                "no fractional bit; export in floating point"
            )
        coefficients.append(tuple(round(v * 2.0**frac) for v in values))
        fracs.append(frac)
        previous = scale
    return FixedPoint(tuple(coefficients), tuple(fracs), input_range, tuple(scales))


def _effective(fixed: FixedPoint) -> np.ndarray:
    """The float64 sections the integer coefficients implement (scales undone)."""
    rows = []
    previous = fixed.input_scale
    for (b0, b1, b2, a1, a2), frac, scale in zip(
        fixed.coefficients, fixed.fracs, fixed.scales, strict=True
    ):
        unit = 2.0**-frac
        undo = scale / previous
        rows.append(
            [b0 * unit * undo, b1 * unit * undo, b2 * unit * undo, 1.0, a1 * unit, a2 * unit]
        )
        previous = scale
    return np.array(rows)
