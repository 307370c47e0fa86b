"""What storing the coefficients in a precision, and computing with them, does to the
controller and the loop: the quantization report of every export.

It recomputes the controller's poles and zeros from the stored coefficients, its frequency
response and the closed loop, compares them with the design, and adds what the arithmetic
itself can do (:mod:`waveabsorb.export.rounding`) and what the anti-windup guarantees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.export.quantize import StoredController
from waveabsorb.export.rounding import arithmetic_error_bound, zero_input_residue_lsb
from waveabsorb.export.sections import sections_zpk

if TYPE_CHECKING:
    from waveabsorb.loop.setup import LoopSetup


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
    arithmetic_error_bound
        The most the target's arithmetic rounding can move the output (output units) for
        inputs within the input range, unsaturated (:mod:`waveabsorb.export.rounding`).
    zero_input_residue_lsb
        q31: the most |output| can stay above zero, in output LSB, once zero input has
        let the exact response decay (error feedback); NaN for floating point.
    output_bound
        The largest |output| any input can give (output units): input range × ‖h‖₁.
    limit_applied
        The output limit the code applies (``None``: none asked, or never reached).
    antiwindup_contraction
        ρ of the anti-windup (NaN without a limit): after saturation the output error
        to the unsaturated controller's decays at least as ρᵏ.
    recovery_samples_per_decade
        ln 10 / ln(1/ρ): samples for that guaranteed error to fall tenfold (NaN without).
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
    arithmetic_error_bound: float = math.nan
    zero_input_residue_lsb: float = math.nan
    output_bound: float = math.inf
    limit_applied: float | None = None
    antiwindup_contraction: float = math.nan
    recovery_samples_per_decade: float = math.nan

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
    tracking = stored.tracking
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
        arithmetic_error_bound=arithmetic_error_bound(stored),
        zero_input_residue_lsb=(
            zero_input_residue_lsb(stored) if stored.fixed_point is not None else math.nan
        ),
        output_bound=stored.output_bound,
        limit_applied=stored.limit,
        antiwindup_contraction=tracking.contraction if tracking else math.nan,
        recovery_samples_per_decade=tracking.samples_per_decade() if tracking else math.nan,
    )
