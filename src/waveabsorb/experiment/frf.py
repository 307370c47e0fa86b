"""Frequency-response estimation from a measured input/output record, and its modal fit.

* H1 = P_xy/P_xx and the coherence γ² = |P_xy|²/(P_xx P_yy) by Welch averaging
  (:func:`scipy.signal.csd`, :func:`scipy.signal.welch`: Hann segments, half overlap, mean
  removed). H1 is unbiased by noise on the output; noise on the input biases it low.
* The resonances in a band: natural frequency, damping ratio and residue of each mode by
  the least-squares rational fit in pole-residue form of
  :mod:`waveabsorb.experiment.rational_fit`, weighted by the coherence.

The record is a CSV file with a header row naming its columns; the first column is time
(s), uniformly sampled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from waveabsorb._checks import read_input_text, shown
from waveabsorb._display import Rows, Summary, count, num
from waveabsorb.experiment.rational_fit import PoleResidueFit, vector_fit
from waveabsorb.experiment.records import MAX_RECORD_BYTES, MAX_RECORD_ROWS, check_record

MIN_SEGMENTS = 4
"""Welch segments at least: fewer gives a coherence of ~1 whatever the noise."""
DEFAULT_SEGMENTS = 8
MIN_SEGMENT_SAMPLES = 16
"""Samples of a Welch segment at least: fewer resolve nothing (a 16-point spectrum has 9
lines)."""
MAX_RESPONSE_RATIO = 1e150
"""Largest ratio of the output's to the input's peak amplitude (and its inverse): H1 and the
fit's residues (H·rad/s) and mass line (H·rad²/s²) are that ratio times their unit-scale
values, which keeps them normal double-precision numbers."""
MAX_MODES = 20
STABLE_FREQUENCY = 0.01
STABLE_DAMPING = 0.05
"""A pole is stable at order n when order n − 1 has one within 1 % in frequency and 5 % in
damping ratio (the usual stability-chart tolerances)."""


@dataclass(frozen=True)
class StabilityOrder:
    """The poles of the fit with ``order`` pole pairs: frequency (Hz), damping ratio, and
    whether each is stable (reproduced by the order below)."""

    order: int
    frequency_hz: tuple[float, ...]
    damping_ratio: tuple[float, ...]
    stable: tuple[bool, ...]


@dataclass(frozen=True)
class FittedMode:
    """One fitted resonance: the pole p = −ζωₙ + jωₙ√(1 − ζ²) and its residue r (the
    response's unit per input unit × rad/s)."""

    mode: int
    frequency_hz: float
    damping_ratio: float
    residue_real: float
    residue_imag: float


@dataclass(frozen=True, repr=False)
class FrfEstimate(Summary):
    """H1, coherence and the modal fit of a record.

    Attributes
    ----------
    frequency_hz, h1, coherence
        Welch frequencies (Hz) from 0 to Nyquist, H1 (output unit per input unit) and γ²,
        each ``(nfreq,)``.
    band_hz
        The fitted band (Hz).
    fitted
        The fitted model's response on ``frequency_hz`` inside the band (NaN outside).
    modes
        The fitted resonances, ascending.
    segment_s, segments
        Welch segment length (s) and the number of averaged segments.
    mean_coherence_in_band, fit_relative_error
        Mean γ² in the band; ‖H1 − fit‖/‖H1‖ over the band (coherence-weighted).
    """

    input_name: str
    output_name: str
    sample_rate_hz: float
    frequency_hz: np.ndarray
    h1: np.ndarray
    coherence: np.ndarray
    band_hz: tuple[float, float]
    fitted: np.ndarray
    modes: tuple[FittedMode, ...]
    segment_s: float
    segments: int
    mean_coherence_in_band: float
    fit_relative_error: float
    model: PoleResidueFit
    stability: tuple[StabilityOrder, ...] = ()

    def _summary(self) -> tuple[str, Rows]:
        low, high = self.band_hz
        head = (
            f"FrfEstimate {self.output_name}/{self.input_name}: {count(len(self.modes), 'mode')} "
            f"fitted in {num(low)}–{num(high)} Hz"
        )
        rows = [
            (f"mode {m.mode}", f"{num(m.frequency_hz)} Hz, ζ {num(m.damping_ratio)}")
            for m in self.modes[:4]
        ]
        if len(self.modes) > 4:
            rows.append(("", f"… {len(self.modes) - 4} more in .modes"))
        rows += [
            ("fit", f"relative error {num(self.fit_relative_error)}, mean γ² "
                    f"{num(self.mean_coherence_in_band)} in the band"),
            ("Welch", f"{self.segments} segments of {self.segment_s:g} s at "
                      f"{self.sample_rate_hz:g} Hz (.frequency_hz, .h1, .coherence)"),
        ]  # fmt: skip
        return head, rows


def read_columns(path: str | Path, names: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """Time (the first column, s) and the named columns of a CSV record with a header row.

    Raises
    ------
    ValueError
        No header, an unknown column (the file's columns are listed), a cell that is not a
        number (its line is named), or a record :func:`check_record` refuses.
    """
    text, source = read_input_text(path, MAX_RECORD_BYTES, "record file")
    lines = [line for line in text.splitlines() if line.strip()]
    if len(lines) < 2:
        raise ValueError(f"{source}: needs a header row and data rows")
    header = [cell.strip() for cell in lines[0].split(",")]
    if all(_is_number(cell) for cell in header):
        raise ValueError(f"{source}: the first row must name the columns (e.g. time,force,tip)")
    for name in names:
        if name not in header[1:]:
            raise ValueError(f"{source}: no column {name!r} (columns: {', '.join(header[1:])})")
    if len(lines) - 1 > MAX_RECORD_ROWS:
        raise ValueError(f"{source}: more than {MAX_RECORD_ROWS} rows (decimate the record)")
    wanted = [0, *(header.index(name) for name in names)]
    try:
        data = np.loadtxt(lines[1:], delimiter=",", usecols=wanted, ndmin=2, comments=None)
    except ValueError:
        for number, line in enumerate(lines[1:], start=2):
            cells = line.split(",")
            try:
                [float(cells[k]) for k in wanted]
            except (ValueError, IndexError):
                raise ValueError(
                    f"{source}: line {number} is not numbers ({line[:40]!r})"
                ) from None
        raise
    columns = [data[:, k] for k in range(data.shape[1])]
    for k, column in enumerate(columns[1:], start=1):
        try:
            check_record(columns[0], column)
        except ValueError as exc:
            raise ValueError(f"{source}: column {header[wanted[k]]!r}: {exc}") from None
    return tuple(columns)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def estimate_frf(
    time_s: np.ndarray,
    input_signal: np.ndarray,
    output_signal: np.ndarray,
    *,
    segment_s: float | None = None,
    band_hz: tuple[float, float] | None = None,
    modes: int = 2,
    names: tuple[str, str] = ("input", "output"),
    stability_orders: int | None = None,
) -> FrfEstimate:
    """H1, coherence and a modal fit of the resonances in a band.

    Parameters
    ----------
    time_s, input_signal, output_signal
        The record, ``(n,)`` each, uniformly sampled.
    segment_s
        Welch segment length (s); default: an eighth of the record. The frequency
        resolution is 1/segment_s Hz: take several points per half-power bandwidth 2ζf.
    band_hz
        (low, high) band of the fit (Hz); default: from the second bin to 0.8 × Nyquist.
    modes
        Number of resonances (pole pairs) in the band.
    stability_orders
        Also fit 1 … this many pole pairs and mark the poles each order reproduces from the
        one below (a stability chart: physical modes stay, computational ones wander).

    Returns
    -------
    FrfEstimate

    Examples
    --------
    A 5 Hz resonance (ζ = 0.02) driven by white noise, discretized by the bilinear map,
    which moves the pole to 2f_s·atan(πf/f_s)/2π = 4.959 Hz:

    >>> import numpy as np, waveabsorb as wa
    >>> from scipy.signal import bilinear, lfilter
    >>> fs, w = 100.0, 2 * np.pi * 5.0
    >>> b, a = bilinear([1.0], [1.0, 2 * 0.02 * w, w**2], fs)
    >>> u = np.random.default_rng(0).standard_normal(20000)
    >>> est = wa.estimate_frf(np.arange(u.size) / fs, u, lfilter(b, a, u), segment_s=40.0,
    ...                       band_hz=(2.0, 10.0), modes=1)
    >>> round(est.modes[0].frequency_hz, 3), round(est.modes[0].damping_ratio, 3)
    (4.959, 0.02)
    """
    from scipy.signal import csd, welch

    t, x = check_record(time_s, input_signal)
    _, y = check_record(time_s, output_signal)
    rate = 1.0 / float(np.mean(np.diff(t)))
    duration = t[-1] - t[0]
    modes = check_modes(modes)
    if segment_s is None:
        segment_s = duration / DEFAULT_SEGMENTS
    per_segment, segments = _check_segment(segment_s, t.size, rate)
    # Welch and the fit run on the record scaled to unit amplitude (H1's value is the ratio
    # of the scales times the unit-scale one): a record of any amplitude gives the same
    # answer, and LAPACK never sees values near the ends of double's range (where its least
    # squares fails, printing diagnostics on stdout).
    x_scale, y_scale = float(np.max(np.abs(x))), float(np.max(np.abs(y)))
    ratio = _response_scale(y_scale, x_scale, names)
    options = dict(fs=rate, window="hann", nperseg=per_segment, noverlap=per_segment // 2)
    frequency, pxy = csd(x / x_scale, y / y_scale, **options)
    _, pxx = welch(x / x_scale, **options)
    _, pyy = welch(y / y_scale, **options)
    if not np.all(pxx[1:] > 0.0):
        raise ValueError(f"the input {names[0]!r} has no power at some frequencies")
    with np.errstate(divide="ignore", invalid="ignore"):
        unit_h1 = pxy / pxx
        coherence = np.where(pxx * pyy > 0.0, np.abs(pxy) ** 2 / (pxx * pyy), 0.0)
    nyquist = rate / 2.0
    if band_hz is None:
        band_hz = (float(frequency[1]), 0.8 * nyquist)
    low, high = (float(v) for v in band_hz)
    if not (0.0 < low < high <= nyquist):
        raise ValueError(
            f"band_hz must satisfy 0 < low < high ≤ Nyquist = {nyquist:g} Hz "
            f"(got {shown(tuple(band_hz))})"
        )
    return fitted_estimate(
        frequency, unit_h1, coherence, (low, high), modes, ratio, names, rate,
        per_segment / rate, segments, stability_orders,
    )  # fmt: skip


def check_modes(modes) -> int:
    """The fit's number of resonances ``modes``, checked: 1 … :data:`MAX_MODES`."""
    if (
        isinstance(modes, bool)
        or not isinstance(modes, int | np.integer)
        or not (1 <= modes <= MAX_MODES)
    ):
        raise ValueError(f"modes must be an integer in 1..{MAX_MODES} (got {shown(modes)})")
    return int(modes)


def fitted_estimate(
    frequency: np.ndarray,
    unit_h: np.ndarray,
    coherence: np.ndarray,
    band_hz: tuple[float, float],
    modes: int,
    ratio: float,
    names: tuple[str, str],
    rate: float,
    segment_s: float,
    segments: int,
    stability_orders: int | None,
) -> FrfEstimate:
    """The modal fit of a frequency response ``unit_h`` (scaled to unit amplitude; ``ratio``
    restores its unit) in ``band_hz``, weighted by ``coherence``: an H1 estimate's, or an
    FRF given as it was measured (:func:`waveabsorb.experiment.frf_given.fit_given_frf`)."""
    low, high = band_hz
    inside = (frequency >= low) & (frequency <= high)
    omega = 2.0 * np.pi * frequency[inside]
    unit_model = vector_fit(omega, unit_h[inside], modes, weights=coherence[inside])
    h1 = unit_h * ratio
    model = PoleResidueFit(
        unit_model.poles_rad_s, unit_model.residues * ratio, unit_model.constant * ratio,
        unit_model.mass_line * ratio,
    )  # fmt: skip
    fitted = np.full(frequency.shape, np.nan + 0j)
    fitted[inside] = unit_model.evaluate(omega) * ratio
    weight = np.sqrt(coherence[inside])
    error = np.linalg.norm(weight * (unit_h[inside] - unit_model.evaluate(omega))) / (
        np.linalg.norm(weight * unit_h[inside])
    )
    numbers = (h1[1:], model.residues, model.constant, model.mass_line, fitted[inside])
    if not all(np.all(np.isfinite(v)) for v in numbers):
        raise ValueError(
            f"{names[1]!r}/{names[0]!r}: H1 or its fit is not a finite number (the input has "
            f"next to no power at some frequencies, or the columns' amplitude ratio {ratio:.3g} "
            "is extreme)"
        )
    found = []
    for k, (pole, residue) in enumerate(zip(model.poles_rad_s, model.residues, strict=True)):
        wn = abs(pole)
        found.append(
            FittedMode(
                k + 1,
                float(wn / (2 * np.pi)),
                float(-pole.real / wn),
                float(residue.real),
                float(residue.imag),
            )
        )
    return FrfEstimate(
        input_name=names[0],
        output_name=names[1],
        sample_rate_hz=rate,
        frequency_hz=frequency,
        h1=h1,
        coherence=coherence,
        band_hz=(low, high),
        fitted=fitted,
        modes=tuple(found),
        segment_s=segment_s,
        segments=segments,
        mean_coherence_in_band=float(np.mean(coherence[inside])),
        fit_relative_error=float(error),
        model=model,
        stability=_stability(omega, h1[inside], coherence[inside], stability_orders),
    )


def _check_segment(segment_s, samples: int, rate: float) -> tuple[int, int]:
    """Samples per Welch segment and the number of half-overlapping segments, or a message
    that says which way ``segment_s`` is wrong and by how much."""
    number = not isinstance(segment_s, bool) and isinstance(segment_s, int | float | np.number)
    if not (number and np.isfinite(segment_s) and segment_s > 0.0):
        raise ValueError(f"segment_s must be a positive number of seconds (got {shown(segment_s)})")
    # The longest segment that leaves MIN_SEGMENTS: (n − L) // (L // 2) + 1 ≥ MIN_SEGMENTS.
    longest = 2 * samples // (MIN_SEGMENTS + 1)
    while (
        longest > MIN_SEGMENT_SAMPLES and (samples - longest) // (longest // 2) + 1 < MIN_SEGMENTS
    ):
        longest -= 1
    if longest < MIN_SEGMENT_SAMPLES or (samples - longest) // (longest // 2) + 1 < MIN_SEGMENTS:
        raise ValueError(
            f"the record is too short for a Welch estimate: {samples} samples (need at least "
            f"{MIN_SEGMENTS} half-overlapping segments of {MIN_SEGMENT_SAMPLES} samples)"
        )
    low_s, high_s = MIN_SEGMENT_SAMPLES / rate, longest / rate
    per_segment = round(min(segment_s * rate, samples + 1.0))
    if per_segment < MIN_SEGMENT_SAMPLES:
        raise ValueError(
            f"segment_s = {shown(segment_s)} s is too short: a segment needs at least "
            f"{MIN_SEGMENT_SAMPLES} samples, {low_s:.4g} s at {rate:.4g} Hz (at most "
            f"{high_s:.4g} s in this record)"
        )
    segments = (samples - per_segment) // (per_segment // 2) + 1 if per_segment <= samples else 0
    if segments < MIN_SEGMENTS:
        raise ValueError(
            f"segment_s = {shown(segment_s)} s is too long: Welch averaging needs at least "
            f"{MIN_SEGMENTS} half-overlapping segments, and the record holds {max(segments, 0)} "
            f"of that length; at most {high_s:.4g} s (at least {low_s:.4g} s)"
        )
    return int(per_segment), int(segments)


def _response_scale(y_scale: float, x_scale: float, names: tuple[str, str]) -> float:
    """The ratio of the output's peak amplitude to the input's, within 1/R … R
    (R = :data:`MAX_RESPONSE_RATIO`)."""
    with np.errstate(over="ignore", under="ignore"):
        ratio = y_scale / x_scale
    if not (1.0 / MAX_RESPONSE_RATIO <= ratio <= MAX_RESPONSE_RATIO):
        raise ValueError(
            f"the output {names[1]!r} peaks at {y_scale:.3g} and the input {names[0]!r} at "
            f"{x_scale:.3g}: their ratio must lie within 1e±{math.log10(MAX_RESPONSE_RATIO):.0f} "
            "(H1 and its fit would leave double precision; rescale a column)"
        )
    return ratio


def _stability(omega, h, weights, orders: int | None) -> tuple[StabilityOrder, ...]:
    """Fits of 1 … ``orders`` pole pairs, each pole marked stable against the order below."""
    if orders is None:
        return ()
    if (
        isinstance(orders, bool)
        or not isinstance(orders, int | np.integer)
        or not (1 <= orders <= MAX_MODES)
    ):
        raise ValueError(
            f"stability_orders must be an integer in 1..{MAX_MODES} (got {shown(orders)})"
        )
    found: list[StabilityOrder] = []
    previous_f, previous_z = np.zeros(0), np.zeros(0)
    for order in range(1, int(orders) + 1):
        if omega.size < 4 * order + 2:
            break
        poles = vector_fit(omega, h, order, weights=weights).poles_rad_s
        f = np.abs(poles) / (2 * np.pi)
        z = -poles.real / np.abs(poles)
        stable = [
            bool(np.any((np.abs(previous_f / fk - 1) < STABLE_FREQUENCY)
                        & (np.abs(previous_z / zk - 1) < STABLE_DAMPING)))
            for fk, zk in zip(f, z, strict=True)
        ]  # fmt: skip
        found.append(StabilityOrder(order, tuple(map(float, f)), tuple(map(float, z)),
                                    tuple(stable)))  # fmt: skip
        previous_f, previous_z = f, z
    return tuple(found)
