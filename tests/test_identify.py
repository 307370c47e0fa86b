"""Damping identification on synthetic decays generated here from the analytic decaying
cosine x = A e^{−ζω_n t} cos(ω_n√(1−ζ²) t + φ) (independent of the code under test)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from waveabsorb.experiment.filters import isolate, zero_phase
from waveabsorb.experiment.identify import (
    envelope_fit,
    frequency_hz,
    identify_decay,
    log_decrement,
)
from waveabsorb.experiment.records import read_record


def decay(t, amplitude, f_hz, zeta, phase=0.3):
    wn = 2 * np.pi * f_hz
    return amplitude * np.exp(-zeta * wn * t) * np.cos(wn * np.sqrt(1 - zeta**2) * t + phase)


def synthetic(zeta, f_hz, noise, seed):
    # A record to ~3 % of the start or 400 cycles, 40 samples per period, white noise.
    duration = min(3.5 / (zeta * 2 * np.pi * f_hz), 400 / f_hz)
    t = np.arange(0.0, duration, 1.0 / (40 * f_hz))
    rng = np.random.default_rng(seed)
    return t, decay(t, 1.0, f_hz, zeta) + noise * rng.standard_normal(t.size)


CASES = list(itertools.product([1e-3, 1e-2, 0.1], [0.5, 5.0, 50.0]))


@pytest.mark.parametrize(("zeta", "f_hz"), CASES)
def test_log_decrement_and_envelope_within_2_and_1_percent_with_noise(zeta, f_hz):
    t, x = synthetic(zeta, f_hz, noise=0.002, seed=int(1e4 * zeta + f_hz))
    estimate = identify_decay(t, x)
    assert abs(estimate.damping_ratio_log_decrement / zeta - 1) < 0.02
    assert abs(estimate.damping_ratio_envelope / zeta - 1) < 0.01
    damped = f_hz * np.sqrt(1 - zeta**2)
    assert abs(estimate.frequency_hz / damped - 1) < 2e-3


def test_noise_free_decrement_is_eq_4_2_exactly():
    # Two amplitudes read at peaks: ζ = δ/√((ω_d t)² + δ²) is exact for the envelope.
    t = np.arange(0.0, 20.0, 1e-3)
    x = decay(t, 2.0, 2.0, 0.02, phase=0.0)
    zeta = log_decrement(t, x, frequency=2.0 * np.sqrt(1 - 0.02**2), t0_s=1.0, t1_s=6.0)
    # Not on the peaks, so only the one-period reading's small bias remains.
    assert abs(zeta / 0.02 - 1) < 5e-3
    fit = envelope_fit(t, x)
    assert abs(fit.damping_ratio / 0.02 - 1) < 1e-3
    assert abs(fit.initial_amplitude / 2.0 - 1) < 0.02


def test_hilbert_envelope_and_zero_crossings():
    t = np.arange(0.0, 40.0, 0.005)
    x = decay(t, 1.0, 3.0, 0.005) + 0.001 * np.random.default_rng(5).standard_normal(t.size)
    fit = envelope_fit(t, x, method="hilbert")
    assert abs(fit.damping_ratio / 0.005 - 1) < 0.02
    crossing = frequency_hz(t, x, method="zero-crossings")
    assert abs(crossing / (3.0 * np.sqrt(1 - 0.005**2)) - 1) < 1e-3


@pytest.mark.parametrize(("zeta2", "seed"), [(0.0039, 0), (0.01, 1), (0.03, 2)])
def test_two_mode_record_fir_highpass_recovers_mode_2(zeta2, seed):
    # The thesis' mode-2 procedure: 500 Hz record, 14 Hz high-pass FIR (thesis §IV.B.2).
    t = np.arange(0.0, 30.0, 1 / 500)
    rng = np.random.default_rng(seed)
    x = decay(t, 1.0, 0.95, 0.0037, 0.2) + decay(t, 0.2, 17.0, zeta2, 1.0)
    x = x + 0.002 * rng.standard_normal(t.size)
    estimate = identify_decay(t, x, highpass_hz=14.0, mode_hz=17.0)
    assert abs(estimate.damping_ratio_envelope / zeta2 - 1) < 0.05
    assert abs(estimate.frequency_hz / 17.0 - 1) < 2e-3
    # Without the filter the same record gives mode 1.
    first = identify_decay(t, x)
    assert abs(first.frequency_hz / 0.95 - 1) < 1e-3
    assert abs(first.damping_ratio_envelope / 0.0037 - 1) < 0.05
    # The filter removes mode 1: the filtered record has no 0.95 Hz content left.
    tf, xf = isolate(t, x, highpass_hz=14.0)
    slow = np.abs(np.mean(xf * np.exp(-2j * np.pi * 0.95 * tf)))
    assert slow < 1e-4


def test_bad_records_raise_clear_errors(tmp_path):
    t = np.arange(0.0, 10.0, 0.01)
    x = decay(t, 1.0, 1.0, 0.01)
    with pytest.raises(ValueError, match="NaN"):
        identify_decay(t, np.where(t > 5, np.nan, x))
    with pytest.raises(ValueError, match="strictly increasing"):
        identify_decay(t[::-1], x)
    with pytest.raises(ValueError, match="too short"):
        identify_decay(t[:10], x[:10])
    with pytest.raises(ValueError, match="no decay"):
        identify_decay(t, np.cos(2 * np.pi * t) * np.exp(0.05 * t))
    with pytest.raises(ValueError, match="no decay"):
        identify_decay(t, np.ones_like(t))
    single = tmp_path / "single.csv"
    single.write_text("time\n0\n1\n2\n")
    with pytest.raises(ValueError, match="two columns"):
        read_record(single)
    good = tmp_path / "good.csv"
    good.write_text("\n".join(f"{a},{b}" for a, b in zip(t, x, strict=True)))
    tt, xx = read_record(good)
    np.testing.assert_array_equal(tt, t)
    with_header = tmp_path / "header.csv"
    with_header.write_text("time_s,theta\n" + good.read_text())
    np.testing.assert_array_equal(read_record(with_header)[1], xx)


def test_fft_zero_phase_filter_equals_filtfilt_away_from_the_ends():
    from scipy.signal import filtfilt, firwin

    rng = np.random.default_rng(5)
    x = rng.standard_normal(4000)
    b = firwin(141, 14.0, pass_zero=False, fs=500.0)
    ours = zero_phase(x, b)
    theirs = filtfilt(b, [1.0], x)  # SciPy's forward-backward filter, padded at the ends
    inner = slice(141, -141)
    np.testing.assert_allclose(ours[inner], theirs[inner], rtol=0, atol=1e-12)
    assert np.max(np.abs(ours[:20] - theirs[:20])) > 1e-6  # the ends differ: the check can fail
