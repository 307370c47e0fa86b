"""Zero-phase filtering of measured records, to separate one mode of a decay from others."""

from __future__ import annotations

import numpy as np

from waveabsorb._checks import shown
from waveabsorb.experiment.records import check_record

MAX_TAPS = 100_001
"""Longest FIR designed: the filter's window spans taps/f_s seconds of every edge."""


def isolate(
    time_s,
    signal,
    *,
    highpass_hz: float | None = None,
    band_hz: tuple[float, float] | None = None,
    numtaps: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Zero-phase FIR high-pass or band-pass of a record; the filter's edge transients
    (``numtaps`` samples at each end) are cut off.

    Parameters
    ----------
    time_s, signal
        The record ``(n,)`` (s and any unit).
    highpass_hz, band_hz
        Exactly one: the high-pass cutoff (Hz) or the pass band (low, high) in Hz.
    numtaps
        FIR length (odd); default an odd number near 4·f_s/f_low (a transition band of about
        a quarter of the lowest cutoff). The window is Hamming (~53 dB stop band, squared by
        the forward-backward application).

    Returns
    -------
    time_s, filtered
        The trimmed time base and the filtered signal, ``(n − 2·numtaps,)`` each.
    """
    from scipy.signal import firwin

    t, x = check_record(time_s, signal)
    if (highpass_hz is None) == (band_hz is None):
        raise ValueError("give exactly one of highpass_hz and band_hz")
    fs = (t.size - 1) / (t[-1] - t[0])
    low = highpass_hz if band_hz is None else band_hz[0]
    cutoffs = [low] if band_hz is None else list(band_hz)
    name = "highpass_hz" if band_hz is None else "band_hz"
    for value in cutoffs:
        number = not isinstance(value, bool) and isinstance(value, int | float | np.number)
        if not (number and np.isfinite(value) and 0 < value < 0.5 * fs):
            raise ValueError(
                f"{name} must lie in (0, Nyquist {0.5 * fs:g} Hz) (got {shown(value)} Hz)"
            )
    if band_hz is not None and not band_hz[0] < band_hz[1]:
        raise ValueError(f"band_hz must be (low, high) with low < high (got {shown(band_hz)})")
    taps = numtaps if numtaps is not None else int(4 * fs / low) | 1
    if taps > MAX_TAPS:
        raise ValueError(
            f"highpass_hz = {low:g} Hz at {fs:g} Hz sampling needs a {taps}-tap FIR (at most "
            f"{MAX_TAPS}): raise the cutoff or decimate the record"
        )
    if taps % 2 == 0 or taps < 3:
        raise ValueError(f"numtaps must be odd and ≥ 3 for a high-pass FIR (got {taps})")
    if 3 * taps >= x.size:
        raise ValueError(
            f"record too short for the FIR filter: {x.size} samples, need more than {3 * taps}"
        )
    b = firwin(taps, cutoffs, pass_zero=False, fs=fs)
    return t[taps:-taps], zero_phase(x, b)[taps:-taps]


def zero_phase(x: np.ndarray, taps: np.ndarray) -> np.ndarray:
    """Forward-backward FIR filtering (the zero-phase |H|² of ``filtfilt``) in O(n log n).

    Filtering with b, reversing, filtering with b again and reversing is one convolution
    with b ⊛ b(−n), centred. Away from the ends (more than ``len(taps) − 1`` samples in)
    this is exactly SciPy's ``filtfilt``, whose edge padding only reaches that far; unlike
    ``filtfilt`` it needs no dense solve for its initial conditions, which grows with the
    square of the FIR length (13 GB at 100 kHz sampling). The ends are for the caller to
    trim.
    """
    from scipy.signal import fftconvolve

    kernel = fftconvolve(taps, taps[::-1])
    return fftconvolve(x, kernel, mode="same")
