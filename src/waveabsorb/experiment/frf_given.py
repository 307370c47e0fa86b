"""The modal fit of a frequency response given as measured (a test's FRF, UFF dataset 58),
not estimated here from a time record: the fit of :mod:`waveabsorb.experiment.frf`, every
point weighted alike (no coherence), with no sampling rate or Welch segments (NaN, 0)."""

from __future__ import annotations

import math

import numpy as np

from waveabsorb.experiment.frf import FrfEstimate, check_modes, fitted_estimate

MIN_POINTS_PER_MODE = 4
"""Fewest frequencies in the band per fitted mode (its pole and residue), beside the
:data:`RESIDUAL_POINTS` of the residual terms all modes share."""
RESIDUAL_POINTS = 2
"""The residual constant and mass line's own frequencies (the fit's 4N + 2)."""


def fit_given_frf(
    frequency_hz: np.ndarray,
    response: np.ndarray,
    *,
    band_hz: tuple[float, float] | None = None,
    modes: int = 2,
    names: tuple[str, str] = ("input", "output"),
    stability_orders: int | None = None,
) -> FrfEstimate:
    """Natural frequencies, damping ratios and residues of a given FRF's resonances.

    Parameters
    ----------
    frequency_hz
        ``(n,)`` ascending frequencies (Hz), ≥ 0.
    response
        ``(n,)`` complex response (output unit per input unit) at them.
    band_hz
        The fitted band (Hz); default: every frequency above 0.
    modes, names, stability_orders
        As for :func:`~waveabsorb.experiment.frf.estimate_frf`.

    Returns
    -------
    FrfEstimate
        ``h1`` is the given response, ``coherence`` 1 everywhere.

    Raises
    ------
    ValueError
        Frequencies not ascending or negative, a non-finite or all-zero response, a band
        outside the frequencies or with too few of them.
    """
    f = np.asarray(frequency_hz, dtype=float)
    h = np.asarray(response, dtype=complex)
    if f.ndim != 1 or h.shape != f.shape or f.size < 2:
        raise ValueError("frequency_hz and response must be equal-length 1-D arrays of 2 or more")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
        raise ValueError("the FRF has a frequency or a value that is not a finite number")
    if f[0] < 0 or np.any(np.diff(f) <= 0):
        raise ValueError("the FRF's frequencies must be ≥ 0 and strictly ascending")
    modes = check_modes(modes)
    low, high = band_hz if band_hz is not None else (float(f[f > 0][0]), float(f[-1]))
    if not (0.0 < low < high and low <= f[-1] and high >= f[0]):
        raise ValueError(f"band_hz must satisfy 0 < low < high within the FRF's "
                         f"{f[0]:g}–{f[-1]:g} Hz (got {low:g}, {high:g})")  # fmt: skip
    inside = (f >= low) & (f <= high)
    # Checked here, not left to the fit: its message would advise a --segment-s a given FRF
    # has not.
    needed = MIN_POINTS_PER_MODE * modes + RESIDUAL_POINTS
    if int(inside.sum()) < needed:
        raise ValueError(
            f"the band {low:g}–{high:g} Hz holds {int(inside.sum())} frequencies: too few "
            f"for {modes} modes (at least {needed}: {MIN_POINTS_PER_MODE} each and "
            f"{RESIDUAL_POINTS} for the residual terms)"
        )
    scale = float(np.max(np.abs(h[inside])))
    if not scale > 0:
        raise ValueError("the FRF is zero in the band: there is no response to fit")
    return fitted_estimate(f, h / scale, np.ones(f.size), (float(low), float(high)),
                           modes, scale, names, math.nan, math.nan, 0,
                           stability_orders)  # fmt: skip
