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

:func:`quantization_report` recomputes the controller's poles and zeros from the stored
coefficients, its frequency response and the closed loop, and compares them with the
design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._checks import shown
from waveabsorb.export.reference import Q31_MAX
from waveabsorb.export.sections import ControllerSections, check_scale, sections_zpk

if TYPE_CHECKING:
    from waveabsorb.loop.setup import LoopSetup

PRECISIONS: tuple[str, ...] = ("float64", "float32", "q31")
Q31 = 2.0**31
MAX_FRAC = 30
"""Fractional bits of a q31 coefficient at most: three 61-bit products sum in 64 bits."""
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
        """The output limit as a Q31 code (``None`` for none): a limit at or above the full
        scale never binds, so it is the largest code (the ratio is not formed then: it can
        exceed double's range)."""
        if saturation is None:
            return None
        if saturation >= self.output_scale:
            return Q31_MAX
        return min(Q31_MAX, round(saturation / self.output_scale * Q31))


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
    """

    precision: str
    sections: ControllerSections
    effective_sos: np.ndarray
    fixed_point: FixedPoint | None = None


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
    if precision == "float64":
        return StoredController(precision, sections, sos.copy())
    if precision == "float32":
        return StoredController(precision, sections, sos.astype(np.float32).astype(float))
    if input_range is None:
        raise ValueError("input_range must be given for q31: the input full scale")
    fixed = _fixed_point(sos, check_scale(input_range, "input_range", "input full scale"))
    limit = sections.saturation
    if limit is not None and fixed.limit_code(limit) == 0:
        raise ValueError(
            f"saturation = {shown(limit)} is below the q31 output's resolution "
            f"({fixed.output_scale / Q31:.3g}, its full scale / 2³¹): the output would be "
            "held at zero"
        )
    return StoredController(precision, sections, _effective(fixed), fixed)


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

    radius = max(
        (float(np.max(np.abs(np.roots([1.0, a1, a2])))) for *_, a1, a2 in sos), default=0.0
    )
    if radius >= 1.0:
        raise ValueError("the controller has a pole on or outside the unit circle: no bounded "
                         "fixed-point scaling exists (export it in floating point)")  # fmt: skip
    # Poles at z = 0 (a pole far left of the s-plane maps to e^(pT) = 0) decay at once.
    decay = -math.log(radius) if radius > 0.0 else math.inf
    length = int(min(L1_MAX_SAMPLES, max(256, math.ceil(60.0 / max(decay, 1e-12)))))
    impulse = np.zeros(length)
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


# The report ------------------------------------------------------------------------------


@dataclass(frozen=True)
class QuantizationReport:
    """What storing the coefficients in a precision does to the controller and the loop.

    Attributes
    ----------
    precision
        The precision reported on.
    max_pole_shift, max_zero_shift
        Largest |Δz| of a controller pole or zero (z-plane, dimensionless).
    max_pole_radius
        Largest |z| of the stored controller's poles.
    max_magnitude_error_db
        Worst |20 log10(|C_stored| / |C|)| from 1e-3 to 0.5 of the Nyquist frequency (dB);
        above, the discretized filter's zeros at z = −1 make any relative error unbounded.
    controller_stable
        Every stored pole strictly inside the unit circle.
    loop_stable_design, loop_stable
        The closed loop's verdict with the designed and with the stored controller.
    mode1_damping_design, mode1_damping
        The first elastic mode's damping ratio in both loops.
    """

    precision: str
    max_pole_shift: float
    max_zero_shift: float
    max_pole_radius: float
    max_magnitude_error_db: float
    controller_stable: bool
    loop_stable_design: bool
    loop_stable: bool
    mode1_damping_design: float
    mode1_damping: float

    @property
    def verdict_changed(self) -> bool:
        """The stored controller is unstable, or it turns a stable loop unstable."""
        return not self.controller_stable or (self.loop_stable_design and not self.loop_stable)


def _matched_shift(design: np.ndarray, stored: np.ndarray) -> float:
    """Largest distance of each designed root to its (one-to-one, nearest-first) match."""
    if design.size == 0:
        return 0.0
    cost = np.abs(design[:, None] - stored[None, :])
    shift, used_rows, used_cols = 0.0, set(), set()
    for flat in np.argsort(cost, axis=None):
        i, j = divmod(int(flat), stored.size)
        if i not in used_rows and j not in used_cols:
            used_rows.add(i)
            used_cols.add(j)
            shift = max(shift, float(cost[i, j]))
    return shift


def quantization_report(stored: StoredController, setup: LoopSetup) -> QuantizationReport:
    """Controller roots, frequency response and closed loop with the stored coefficients.

    Parameters
    ----------
    stored
        The controller in a precision (:func:`store`).
    setup
        The loop it was exported from.

    Returns
    -------
    QuantizationReport
    """
    from waveabsorb.loop.poles import analyse

    dt = stored.sections.dt_s
    design = sections_zpk(stored.sections.sos, dt)
    quantized = sections_zpk(stored.effective_sos, dt)
    nyquist = math.pi / dt
    omega = np.geomspace(1e-3 * nyquist, 0.5 * nyquist, 2000)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(quantized.frequency_response(omega)) / np.abs(
            design.frequency_response(omega)
        )
    error_db = float(np.max(np.abs(20 * np.log10(ratio))))
    # The exported sections are scale·C (scale = −1, or with the transducers); the loop is
    # closed with C itself.
    loop_design = analyse(setup.plant, setup.controller)
    loop_stored = analyse(setup.plant, quantized * (1.0 / stored.sections.scale))
    first = loop_design.first_elastic_mode - 1
    radius = float(np.max(np.abs(quantized.poles))) if quantized.poles.size else 0.0
    return QuantizationReport(
        precision=stored.precision,
        max_pole_shift=_matched_shift(design.poles, quantized.poles),
        max_zero_shift=_matched_shift(design.zeros, quantized.zeros),
        max_pole_radius=radius,
        max_magnitude_error_db=error_db if math.isfinite(error_db) else math.inf,
        controller_stable=radius < 1.0,
        loop_stable_design=loop_design.stable,
        loop_stable=loop_stored.stable,
        mode1_damping_design=loop_design.modes[first].damping_ratio,
        mode1_damping=loop_stored.modes[first].damping_ratio,
    )
