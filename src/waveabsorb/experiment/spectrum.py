"""The dominant frequency of a record (Hz): the spectrum's peak or the zero crossings.

:func:`frequency_hz` is the public estimate; :func:`spectral_peak` is its spectral core,
which :func:`waveabsorb.experiment.identify.identify_decay` calls with its own argument's
name (``mode_hz``) so that a message names what the caller typed.
"""

from __future__ import annotations

import math

import numpy as np

from waveabsorb._checks import shown
from waveabsorb.experiment.records import check_record


def frequency_hz(
    time_s, signal, *, near_hz: float | None = None, method: str = "spectrum"
) -> float:
    """Dominant frequency (Hz) of a record: ``"spectrum"`` or ``"zero-crossings"``.

    The spectrum is tapered by a falling half-Hann window (a decay's start kept),
    zero-padded ×8, and the peak (the largest, or the largest within ±30 % of
    ``near_hz``) refined by a parabola through the log magnitudes.
    Zero crossings of the de-meaned record are located by linear interpolation; crossings
    closer than a quarter of the median spacing (noise) are merged.
    """
    t, x = check_record(time_s, signal)
    if method == "zero-crossings":
        dt = (t[-1] - t[0]) / (t.size - 1)
        x = x - x.mean()
        sign = np.signbit(x)
        idx = np.flatnonzero(sign[1:] != sign[:-1])
        if idx.size < 3:
            raise ValueError("too few zero crossings to measure a frequency")
        crossings = t[idx] - x[idx] * dt / (x[idx + 1] - x[idx])
        spacing = np.median(np.diff(crossings))
        kept = [crossings[0]]
        for c in crossings[1:]:
            if c - kept[-1] > 0.25 * spacing:
                kept.append(c)
        kept = np.asarray(kept)
        half_periods = np.arange(kept.size)
        slope = np.polyfit(half_periods, kept, 1)[0]
        return float(0.5 / slope)
    if method != "spectrum":
        raise ValueError(f"method must be 'spectrum' or 'zero-crossings' (got {shown(method)})")
    return spectral_peak(t, x, near_hz, "near_hz")


def check_near(near_hz, dt: float, name: str) -> None:
    """A frequency to look near (Hz): a number in (0, Nyquist); ``name`` is its argument."""
    nyquist = 0.5 / dt
    number = not isinstance(near_hz, bool) and isinstance(near_hz, int | float | np.number)
    if not (number and np.isfinite(near_hz) and 0 < near_hz < nyquist):
        raise ValueError(f"{name} must be in (0, Nyquist {nyquist:g} Hz) (got {shown(near_hz)})")


def spectral_peak(t: np.ndarray, x: np.ndarray, near_hz, name: str) -> float:
    """The spectrum's largest peak (Hz), or the largest within ±30 % of ``near_hz``."""
    dt = (t[-1] - t[0]) / (t.size - 1)
    x = x - x.mean()
    n_fft = 8 * 2 ** math.ceil(math.log2(x.size))
    # A falling half-Hann taper: 1 at the start, where a decay is strongest, 0 at the end.
    taper = 0.5 * (1.0 + np.cos(np.pi * np.arange(x.size) / x.size))
    spectrum = np.abs(np.fft.rfft(x * taper, n_fft))
    freqs = np.fft.rfftfreq(n_fft, dt)
    search = np.ones(freqs.size, dtype=bool)
    search[0] = False
    if near_hz is not None:
        check_near(near_hz, dt, name)
        search &= (freqs > 0.7 * near_hz) & (freqs < 1.3 * near_hz)
        if not search.any():
            raise ValueError(
                f"{name} = {shown(near_hz)} Hz is below the record's frequency resolution: no "
                f"spectral line within ±30 % of it (lines are {freqs[1]:.3g} Hz apart; a "
                f"record of {t[-1] - t[0]:.3g} s resolves a mode from about "
                f"{1.0 / (t[-1] - t[0]):.3g} Hz)"
            )
    k = int(np.flatnonzero(search)[np.argmax(spectrum[search])])
    if 0 < k < freqs.size - 1:
        a, b, c = np.log(spectrum[k - 1 : k + 2] + 1e-300)
        offset = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
        return float(freqs[k] + offset * (freqs[1] - freqs[0]))
    return float(freqs[k])
