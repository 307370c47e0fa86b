"""Damping and frequency of a mode from a measured free decay (thesis §IV.B.2).

A record of one decaying mode is x(t) ≈ A₀ e^{−σt} cos(ω_d t + φ) with σ = ζω_n and
ω_d = ω_n √(1 − ζ²). From it:

* :func:`~waveabsorb.experiment.spectrum.frequency_hz` — ω_d/2π from the spectrum (Hann
  window, interpolated peak) or from zero crossings;
* :func:`log_decrement` — eq. 4.2 between two amplitudes, ζ = ln(A₀/A)/(ω_n t), with ω_n
  from the measured ω_d: ζ = δ/√((ω_d t)² + δ²), δ = ln(A₀/A) (exact for the envelope; the
  printed ω_n t form assumes ω_n is known);
* :func:`envelope_fit` — a weighted least-squares line through ln|peak| (or through the
  log of the Hilbert envelope): σ and hence ζ;
* :func:`~waveabsorb.experiment.filters.isolate` — a zero-phase FIR high-pass or
  band-pass to separate a higher mode, as the thesis did with a 14 Hz high-pass for mode 2;
  a linear filter leaves a mode's decay rate unchanged.

:func:`identify_decay` runs all of it; :mod:`waveabsorb.experiment.records` reads and checks
``time,signal`` records.
Every check raises ``ValueError`` naming the problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import shown
from waveabsorb._display import Rows, Summary, num
from waveabsorb.experiment.filters import isolate
from waveabsorb.experiment.records import check_record
from waveabsorb.experiment.spectrum import check_near, frequency_hz, spectral_peak

MIN_CYCLES = 3
"""Fewest cycles of the mode a record must hold."""


PEAK_FLOOR = 0.1
"""The envelope fit stops at the first peak below this fraction of the largest (noise)."""


@dataclass(frozen=True)
class Peaks:
    """Extrema of a record: times (s), signed values (signal units) and signs (±1)."""

    time_s: np.ndarray
    value: np.ndarray
    sign: np.ndarray

    def amplitude(self, offset: float = 0.0) -> np.ndarray:
        """|extremum − offset| for maxima and minima alike."""
        return self.sign * (self.value - offset)


def find_peaks(time_s, signal, frequency: float) -> Peaks:
    """Positive and negative extrema, one per half period, refined by local quadratic fits.

    Each extremum is refined by a least-squares parabola over ±1/8 of a period, which
    averages the noise of several samples (3 at least).
    """
    from scipy.signal import find_peaks as scipy_peaks

    t, x = check_record(time_s, signal)
    dt = (t[-1] - t[0]) / (t.size - 1)
    centred = x - np.median(x)
    per_period = 1.0 / (frequency * dt)
    if per_period < 4:
        raise ValueError(
            f"the mode at {frequency:g} Hz has {per_period:.2g} samples per period (need ≥ 4)"
        )
    half = max(1, round(per_period / 8))
    times, values, signs = [], [], []
    offsets = np.arange(-half, half + 1)
    for sign in (1.0, -1.0):
        idx, _ = scipy_peaks(sign * centred, distance=max(1, int(0.7 * per_period)))
        idx = idx[(idx - half >= 0) & (idx + half < x.size)]
        windows = idx[:, None] + offsets  # (n_peaks, 2·half + 1)
        # All windows' least-squares parabolas at once (normal equations in the scaled
        # abscissa u = τ/(half·dt) ∈ [−1, 1], well conditioned), not one polyfit per peak.
        u = (t[windows] - t[idx][:, None]) / (half * dt)
        vander = np.stack([u**2, u, np.ones_like(u)], axis=-1)
        gram = np.einsum("pki,pkj->pij", vander, vander)
        rhs = np.einsum("pki,pk->pi", vander, sign * x[windows])
        a2, a1, a0 = np.linalg.solve(gram, rhs[..., None])[..., 0].T
        c2, c1 = a2 / (half * dt) ** 2, a1 / (half * dt)
        vertex = np.where(c2 < 0, -c1 / (2 * np.where(c2 < 0, c2, -1.0)), 0.0)
        vertex = np.where(np.abs(vertex) > half * dt, 0.0, vertex)
        times.append(t[idx] + vertex)
        values.append(sign * (a0 + c1 * vertex + c2 * vertex**2))
        signs.append(np.full(idx.size, sign))
    times, values, signs = (np.concatenate(v) for v in (times, values, signs))
    order = np.argsort(times)
    return Peaks(times[order], values[order], signs[order])


def _fit_peaks(
    peaks: Peaks, floor: float, origin_s: float
) -> tuple[float, float, float, np.ndarray]:
    """Weighted line through ln|peak − c| with the offset c estimated alternately.

    For consecutive extrema of opposite sign, x₁ = c + s A and x₂ = c − s r A with
    r = e^{−σ Δt}, so c = (r x₁ + x₂)/(1 + r); three passes settle c and σ.
    Returns (σ, ln A at ``origin_s``, c, kept mask).
    """
    offset = 0.0
    sigma, intercept = 0.0, 0.0
    keep = np.ones(peaks.time_s.size, dtype=bool)
    for _ in range(4):
        amplitude = peaks.amplitude(offset)
        # Peaks up to the first one below the floor: after it the decay is lost in noise.
        keep = np.logical_and.accumulate(amplitude > floor * np.max(amplitude))
        keep |= np.arange(keep.size) < np.argmax(amplitude)
        keep &= amplitude > 0.0  # a peak on the far side of the offset has no logarithm
        if keep.sum() < 4:
            raise ValueError(f"no decay: only {int(keep.sum())} usable peaks in the record")
        times, amp = peaks.time_s[keep], amplitude[keep]
        slope, intercept = np.polyfit(times - origin_s, np.log(amp), 1, w=amp)
        sigma = -float(slope)
        values, signs = peaks.value[keep], peaks.sign[keep]
        pairs = signs[1:] != signs[:-1]
        if not np.any(pairs):
            break
        r = np.exp(-sigma * np.diff(times))[pairs]
        offset = float(np.mean((r * values[:-1][pairs] + values[1:][pairs]) / (1 + r)))
    return sigma, float(intercept), offset, keep


def _zeta(delta: float, duration_s: float, damped_hz: float) -> float:
    """ζ from the log decrement δ over ``duration_s`` at damped frequency ``damped_hz``."""
    phase = 2 * math.pi * damped_hz * duration_s
    return float(delta / math.hypot(phase, delta))


def sinusoid_amplitude(time_s: np.ndarray, signal: np.ndarray, frequency_hz: float) -> float:
    """Least-squares amplitude of a sinusoid of known frequency (Hz), with an offset.

    Parameters
    ----------
    time_s, signal
        Samples ``(n,)``; times in s.
    frequency_hz
        The sinusoid's frequency (Hz).

    Returns
    -------
    float
        The amplitude, in the signal's unit.
    """
    w = 2 * math.pi * frequency_hz
    basis = np.column_stack([np.cos(w * time_s), np.sin(w * time_s), np.ones_like(time_s)])
    coef, *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return float(math.hypot(coef[0], coef[1]))


def _amplitude_at(t: np.ndarray, x: np.ndarray, when: float, frequency: float) -> float:
    """Amplitude of a one-period least-squares sinusoid centred on ``when``."""
    inside = np.abs(t - when) <= 0.5 / frequency
    return sinusoid_amplitude(t[inside] - when, x[inside], frequency)


def log_decrement(
    time_s,
    signal,
    *,
    frequency: float | None = None,
    t0_s: float | None = None,
    t1_s: float | None = None,
) -> float:
    """ζ by eq. 4.2 from the amplitudes at two times (default: one period in from each end).

    Each amplitude is that of a least-squares sinusoid over the period centred on the
    time (an experimentalist's reading of a peak, averaged over one cycle of noise).

    Raises
    ------
    ValueError
        If the amplitude does not decrease between the two times ("no decay").
    """
    t, x = check_record(time_s, signal)
    f = frequency_hz(t, x) if frequency is None else float(frequency)
    period = 1.0 / f
    start = t[0] + period if t0_s is None else float(t0_s)
    end = t[-1] - period if t1_s is None else float(t1_s)
    if not (t[0] + 0.5 * period <= start < end <= t[-1] - 0.5 * period):
        raise ValueError(
            f"t0_s and t1_s must lie half a period inside the record and t0_s < t1_s "
            f"(got {start:g}, {end:g} in [{t[0]:g}, {t[-1]:g}] s)"
        )
    a0 = _amplitude_at(t, x - np.median(x), start, f)
    a1 = _amplitude_at(t, x - np.median(x), end, f)
    if not a1 < a0:
        raise ValueError(f"no decay: the amplitude grows from {a0:.4g} to {a1:.4g}")
    return _zeta(math.log(a0 / a1), end - start, f)


@dataclass(frozen=True)
class EnvelopeFit:
    """ln A(t) = ln A₀ − σ t fitted to a record's envelope.

    ``decay_rate_per_s`` σ is negative for a growing signal; ``damping_ratio`` is
    σ/ω_n with ω_n from the damped frequency.
    """

    frequency_hz: float
    decay_rate_per_s: float
    initial_amplitude: float
    damping_ratio: float
    points: int


def envelope_fit(
    time_s,
    signal,
    *,
    frequency: float | None = None,
    method: str = "peaks",
    floor: float = PEAK_FLOOR,
) -> EnvelopeFit:
    """Least-squares exponential envelope (``method="peaks"`` or ``"hilbert"``).

    With peaks, the line through ln|peak| is weighted by |peak|² (the noise on ln A is
    ~σ_noise/A) and peaks below ``floor`` × the largest are dropped; the damped
    frequency is refined from the peak times (uniformly spaced by half a period for any
    ζ). With the Hilbert envelope, one period is trimmed at each end (edge effects) and
    the same weighting is used. A growing record gives a negative σ (no error here).
    """
    t, x = check_record(time_s, signal)
    f = frequency_hz(t, x) if frequency is None else float(frequency)
    if not (np.isfinite(f) and f > 0):
        raise ValueError(f"frequency must be a positive number in Hz (got {shown(f)})")
    if (t[-1] - t[0]) * f < MIN_CYCLES:
        raise ValueError(
            f"record too short: {(t[-1] - t[0]) * f:.3g} cycles of {f:.4g} Hz "
            f"(need at least {MIN_CYCLES})"
        )
    if method == "peaks":
        peaks = find_peaks(t, x, f)
        sigma, intercept, _, keep = _fit_peaks(peaks, floor, t[0])
        times = peaks.time_s[keep]
        # Peak times are spaced by half a damped period: refine the frequency from them.
        half_index = np.round((times - times[0]) * 2 * f)
        if np.unique(half_index).size == half_index.size and half_index[-1] > 0:
            f = float(0.5 / np.polyfit(half_index, times, 1)[0])
    elif method == "hilbert":
        from scipy.signal import hilbert

        envelope = np.abs(hilbert(x - np.mean(x)))
        inside = (t > t[0] + 1.0 / f) & (t < t[-1] - 1.0 / f)
        times, amplitude = t[inside], envelope[inside]
        keep = amplitude > floor * np.max(amplitude)
        times, amplitude = times[keep], amplitude[keep]
        if times.size < 4:
            raise ValueError("no decay: the envelope vanishes")
        slope, intercept = np.polyfit(times - t[0], np.log(amplitude), 1, w=amplitude)
        sigma = -float(slope)
    else:
        raise ValueError(f"method must be 'peaks' or 'hilbert' (got {shown(method)})")
    omega_d = 2 * math.pi * f
    zeta = sigma / math.hypot(omega_d, sigma)
    return EnvelopeFit(f, sigma, float(np.exp(intercept)), float(zeta), int(keep.sum()))


@dataclass(frozen=True, repr=False)
class DecayEstimate(Summary):
    """The result of :func:`identify_decay` (frequencies in Hz)."""

    frequency_hz: float
    damping_ratio_log_decrement: float
    damping_ratio_envelope: float
    decay_rate_per_s: float
    initial_amplitude: float
    peaks_used: int
    samples: int
    highpass_hz: float | None

    def _summary(self) -> tuple[str, Rows]:
        filtered = "" if self.highpass_hz is None else f", high-passed at {self.highpass_hz:g} Hz"
        return (
            f"DecayEstimate: {num(self.frequency_hz)} Hz, ζ {num(self.damping_ratio_envelope)}",
            [
                (
                    "ζ",
                    f"{num(self.damping_ratio_envelope)} envelope fit, "
                    f"{num(self.damping_ratio_log_decrement)} log decrement",
                ),
                (
                    "decay",
                    f"σ = {num(self.decay_rate_per_s)} 1/s "
                    f"from amplitude {num(self.initial_amplitude)}",
                ),
                ("record", f"{self.samples} samples, {self.peaks_used} peaks used{filtered}"),
            ],
        )


def identify_decay(
    time_s,
    signal,
    *,
    mode_hz: float | None = None,
    highpass_hz: float | None = None,
) -> DecayEstimate:
    """Frequency and damping of a decaying mode: optional FIR high-pass, spectrum peak
    (near ``mode_hz`` if given), envelope fit and log decrement (thesis eq. 4.2).

    Parameters
    ----------
    time_s, signal
        The record ``(n,)``: increasing, evenly sampled times (s) and the measured signal.
    mode_hz
        Look for the mode near this frequency (Hz); default the largest spectral peak.
    highpass_hz
        Zero-phase high-pass cutoff (Hz) applied first, e.g. 14 for the FSS mode 2.

    Returns
    -------
    DecayEstimate

    Raises
    ------
    ValueError
        On a bad record (see :func:`check_record`), too short a record, or no decay.

    Examples
    --------
    >>> import numpy as np, waveabsorb as wa
    >>> t = np.arange(0.0, 30.0, 0.01)
    >>> x = np.exp(-0.004 * 2 * np.pi * t) * np.cos(2 * np.pi * t)
    >>> estimate = wa.identify_decay(t, x)
    >>> round(estimate.frequency_hz, 4), round(estimate.damping_ratio_envelope, 5)
    (1.0, 0.004)
    """
    t, x = check_record(time_s, signal)
    if mode_hz is not None:  # before any filtering: a bad value is refused at once
        check_near(mode_hz, (t[-1] - t[0]) / (t.size - 1), "mode_hz")
    if highpass_hz is not None:
        t, x = isolate(t, x, highpass_hz=highpass_hz)
    # Fit a record of unit scale: damping is scale-free, and LAPACK's least squares fails
    # (with diagnostics on stdout) on values near the ends of double's range.
    scale = float(np.max(np.abs(x)))
    if scale == 0.0:
        raise ValueError("no decay: the signal is zero")
    x = x / scale
    rough = spectral_peak(t, x, mode_hz, "mode_hz")
    fit = envelope_fit(t, x, frequency=rough)
    if highpass_hz is not None and fit.frequency_hz < highpass_hz:
        # What the filter left of a mode it was asked to remove: its damping is not the
        # decay of any mode above the cutoff.
        raise ValueError(
            f"highpass_hz = {highpass_hz:g} Hz leaves no mode above it: the largest peak left "
            f"is at {fit.frequency_hz:.4g} Hz, below the cutoff"
        )
    # A decay must be measurable: at least 1 % amplitude loss over the record.
    if fit.decay_rate_per_s * (t[-1] - t[0]) < 0.01:
        raise ValueError(
            f"no decay: the envelope grows or stays level (rate {fit.decay_rate_per_s:.3g} 1/s "
            f"over {t[-1] - t[0]:.3g} s)"
        )
    # The log decrement between the first and last usable amplitudes of the same record.
    peaks = find_peaks(t, x, fit.frequency_hz)
    _, _, offset, _ = _fit_peaks(peaks, PEAK_FLOOR, t[0])
    amplitude = peaks.amplitude(offset)
    period = 1.0 / fit.frequency_hz
    # Read both amplitudes centred on extrema (same local phase, so the one-period
    # reading's bias for a fast decay cancels in the ratio), a full window inside.
    inside = (peaks.time_s >= t[0] + 0.5 * period) & (peaks.time_s <= t[-1] - 0.5 * period)
    usable = np.flatnonzero(inside & (amplitude > PEAK_FLOOR * np.max(amplitude)))
    if usable.size < 2:
        raise ValueError("no decay: fewer than two usable peaks for the log decrement")
    first, last = float(peaks.time_s[usable[0]]), float(peaks.time_s[usable[-1]])
    zeta_log = log_decrement(t, x, frequency=fit.frequency_hz, t0_s=first, t1_s=last)
    return DecayEstimate(
        frequency_hz=fit.frequency_hz,
        damping_ratio_log_decrement=zeta_log,
        damping_ratio_envelope=fit.damping_ratio,
        decay_rate_per_s=fit.decay_rate_per_s,
        initial_amplitude=fit.initial_amplitude * scale,
        peaks_used=fit.points,
        samples=int(t.size),
        highpass_hz=highpass_hz,
    )
