"""FRF estimation and modal fit on a record simulated from a known two-mode system.

Reference: the system's own poles (5 Hz, ζ 2 %; 12 Hz, ζ 1 %), the record made by exact
zero-order-hold discretization (scipy.signal.cont2discrete) driven by white noise, with
white noise of 5 % of the output's RMS added to the output."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.signal import cont2discrete, dlsim

from waveabsorb.experiment.frf import estimate_frf
from waveabsorb.experiment.rational_fit import vector_fit

FREQUENCIES_HZ = np.array([5.0, 12.0])
DAMPING = np.array([0.02, 0.01])
RATE_HZ = 100.0


def _record(seed: int = 0, duration_s: float = 400.0, noise: float = 0.05):
    w = 2 * np.pi * FREQUENCIES_HZ
    a = np.zeros((4, 4))
    b = np.zeros((4, 1))
    c = np.zeros((1, 4))
    for k, phi in enumerate((1.0, -0.7)):
        a[2 * k, 2 * k + 1] = 1.0
        a[2 * k + 1, 2 * k] = -(w[k] ** 2)
        a[2 * k + 1, 2 * k + 1] = -2 * DAMPING[k] * w[k]
        b[2 * k + 1, 0] = phi
        c[0, 2 * k] = phi
    ad, bd, cd, dd, _ = cont2discrete((a, b, c, np.zeros((1, 1))), 1 / RATE_HZ, "zoh")
    rng = np.random.default_rng(seed)
    n = int(duration_s * RATE_HZ)
    u = rng.standard_normal(n)
    _, y, _ = dlsim((ad, bd, cd, dd, 1 / RATE_HZ), u)
    y = y[:, 0] + noise * np.std(y) * rng.standard_normal(n)
    return np.arange(n) / RATE_HZ, u, y


@pytest.mark.parametrize("seed", [0, 1])
def test_two_modes_recovered(seed):
    t, u, y = _record(seed)
    estimate = estimate_frf(t, u, y, segment_s=40.0, band_hz=(2.0, 20.0), modes=2)
    found_f = np.array([m.frequency_hz for m in estimate.modes])
    found_z = np.array([m.damping_ratio for m in estimate.modes])
    np.testing.assert_allclose(found_f, FREQUENCIES_HZ, rtol=0.005)
    np.testing.assert_allclose(found_z, DAMPING, rtol=0.10)
    # Residue of mode k: φ²/(p − p̄) = −jφ²/(2ω_d).
    imag = np.array([m.residue_imag for m in estimate.modes])
    expected = -np.array([1.0, 0.49]) / (2 * 2 * np.pi * FREQUENCIES_HZ)
    np.testing.assert_allclose(imag, expected, rtol=0.1)
    assert 0.5 < estimate.mean_coherence_in_band < 1.0
    assert estimate.fit_relative_error < 0.1


def test_stability_chart_keeps_the_physical_poles():
    t, u, y = _record(0)
    estimate = estimate_frf(t, u, y, segment_s=40.0, band_hz=(2.0, 20.0), stability_orders=5)
    assert [o.order for o in estimate.stability] == [1, 2, 3, 4, 5]
    for order in estimate.stability[2:]:  # from order 3 on, both modes are stable poles
        f = np.array(order.frequency_hz)
        stable = np.array(order.stable)
        for true in FREQUENCIES_HZ:
            near = np.abs(f / true - 1.0) < 0.005
            assert np.any(near & stable), (order.order, true)


def test_coherence_falls_with_noise():
    t, u, y = _record(0, noise=0.05)
    _, _, noisy = _record(0, noise=1.0)
    clean = estimate_frf(t, u, y, segment_s=40.0, band_hz=(2.0, 20.0))
    dirty = estimate_frf(t, u, noisy, segment_s=40.0, band_hz=(2.0, 20.0))
    assert dirty.mean_coherence_in_band < clean.mean_coherence_in_band - 0.2


def test_vector_fit_is_exact_on_a_modal_sum():
    omega = np.linspace(1.0, 100.0, 400)
    poles = np.array([-0.3 + 20j, -1.0 + 60j])
    residues = np.array([0.5 - 2j, -1 + 0.3j])
    s = 1j * omega
    h = residues / (s[:, None] - poles) + np.conj(residues) / (s[:, None] - np.conj(poles))
    h = h.sum(axis=1) + 0.01 + 5.0 / s**2
    fit = vector_fit(omega, h, 2)
    np.testing.assert_allclose(fit.poles_rad_s, poles, rtol=1e-8)
    np.testing.assert_allclose(fit.residues, residues, rtol=1e-6)
    np.testing.assert_allclose(fit.evaluate(omega), h, rtol=1e-6)


def test_cli(run_cli, tmp_path):
    t, u, y = _record(0)
    path = tmp_path / "record.csv"
    rows = "\n".join(f"{a:.6f},{b:.9g},{c:.9g}" for a, b, c in zip(t, u, y, strict=True))
    path.write_text("time_s,force,tip\n" + rows + "\n")
    out = tmp_path / "figs"
    status, stdout, stderr = run_cli(
        "frf", str(path), "--input", "force", "--output", "tip", "--segment-s", "40",
        "--band-hz", "2:20", "--stability", "3", "--out", str(out), "--json",
    )  # fmt: skip
    assert status == 0, stderr
    doc = json.loads(stdout)
    assert [round(m["frequency_hz"], 1) for m in doc["modes"]] == [5.0, 12.0]
    assert doc["mean_coherence_in_band"] > 0.5 and len(doc["coherence"]) == len(doc["h1_real"])
    assert (out / "frf.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "stability.png").read_bytes()[:4] == b"\x89PNG"
    assert [o["order"] for o in doc["stability"]] == [1, 2, 3]
    status, _, stderr = run_cli("frf", str(path), "--input", "force", "--output", "velocity")
    assert status == 2 and "no column 'velocity' (columns: force, tip)" in stderr
    status, _, stderr = run_cli("frf", str(path), "--input", "force", "--output", "tip",
                                "--segment-s", "300")  # fmt: skip
    assert status == 2 and "--segment-s" in stderr
