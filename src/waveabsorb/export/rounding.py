"""What the target's arithmetic rounding can do to the output: a bound, for the report.

Rounding is an error injected at each node a section computes (its output y and its two
new states); the cascade is linear, so the output's deviation from exact arithmetic with
the stored coefficients is the sum of those errors, each filtered from its node to the
output: through the section's own recursion 1/A_k(z) and every section after it (a state's
error reaches y one or two samples later, which changes no L1 norm).

* Floating point: each node's error is at most u·|result| (u the unit roundoff) per
  operation, three operations a node, with |result| ≤ (1 + Σ|coefficients|)·M_k and M_k the
  section's largest signal for inputs within ±R.
* q31 with error feedback: a node's error is a first difference of its kept bits,
  e_k = ρ_{k−1} − ρ_k with 0 ≤ ρ < 1 LSB, so the output error is at most
  Σ ‖(1 − z⁻¹)·g_node‖₁ LSB_node — bounded without the near-integrators' DC gain, which is
  why zero input returns to within a few LSB (plain rounding would be Σ ½‖g_node‖₁ LSB).
"""

from __future__ import annotations

import math

import numpy as np

from waveabsorb.export.quantize import L1_MAX_SAMPLES, Q31, StoredController


def _chains(sos: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Per section, the cascade from an error at its nodes to the output, and its radius."""
    chains = []
    for k in range(sos.shape[0]):
        chain = np.vstack([[1.0, 0.0, 0.0, 1.0, *sos[k, 4:]], sos[k + 1 :]])
        radius = max(float(np.max(np.abs(np.roots([1.0, *row[4:]])))) for row in chain)
        chains.append((chain, radius))
    return chains


def _impulse(chain: np.ndarray, radius: float) -> np.ndarray:
    from scipy.signal import sosfilt

    decay = -math.log(radius) if radius > 0.0 else math.inf
    impulse = np.zeros(int(min(L1_MAX_SAMPLES, max(4096, math.ceil(60.0 / decay)))))
    impulse[0] = 1.0
    return sosfilt(chain, impulse)


def node_error_gains(sos: np.ndarray, differenced: bool = False) -> np.ndarray:
    """Per section, the L1 gain from an error at one of its nodes to the output,
    ``(n_sections,)``; ``differenced``: of the error's first difference (error feedback).
    Infinite for a section with a pole on or outside the unit circle."""
    gains = []
    for chain, radius in _chains(np.asarray(sos, dtype=float)):
        if radius >= 1.0:
            gains.append(math.inf)
            continue
        h = _impulse(chain, radius)
        if differenced:
            h = np.diff(h, prepend=0.0)
        tail = float(np.max(np.abs(h[-64:]))) * radius / (1.0 - radius) if radius else 0.0
        gains.append(float(np.sum(np.abs(h))) + tail)
    return np.array(gains)


def arithmetic_error_bound(stored: StoredController) -> float:
    """The largest output error (output units) the target's arithmetic rounding can add to
    the stored coefficients' exact response, for inputs within ±R and an unsaturated
    output; ``inf`` without an input range (the signals are then unbounded)."""
    sos = stored.effective_sos
    fixed = stored.fixed_point
    if fixed is not None:
        gains = node_error_gains(sos, differenced=True)
        lsb = np.array(fixed.scales) / Q31
        return float(np.sum(3.0 * lsb * gains))
    if stored.input_range is None:
        return math.inf
    from waveabsorb.export.quantize import node_bounds

    unit = 2.0**-24 if stored.precision == "float32" else 2.0**-53
    gains = node_error_gains(sos)
    if not np.all(np.isfinite(gains)):
        return math.inf  # a pole on or outside the unit circle: no bound
    signals = node_bounds(sos) * stored.input_range
    inputs = np.concatenate([[stored.input_range], signals[:-1]])
    total = 0.0
    for k, gain in enumerate(gains):
        coefficients = float(np.sum(np.abs(sos[k, [0, 1, 2, 4, 5]])))
        largest = max(inputs[k], signals[k])
        total += 3 * 2 * unit * (1.0 + coefficients) * largest * gain
    return float(total)


def zero_input_residue_lsb(stored: StoredController) -> float:
    """q31: the bound on |output| (in output LSB) once the exact response to zero input has
    decayed: Σ ‖(1 − z⁻¹)·g_node‖₁ in the output's LSB (error feedback)."""
    fixed = stored.fixed_point
    if fixed is None:
        raise ValueError("zero_input_residue_lsb is for the q31 precision")
    gains = node_error_gains(stored.effective_sos, differenced=True)
    ratios = np.array(fixed.scales) / fixed.output_scale
    return float(np.sum(3.0 * ratios * gains))
