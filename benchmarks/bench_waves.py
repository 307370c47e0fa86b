"""Segment propagation over a frequency sweep: per-frequency ``scipy.linalg.expm`` vs waveabsorb.

Baseline: for each ω, ``P⁻¹ expm(A L) P`` (the transfer form, the textbook way). waveabsorb:
:func:`waveabsorb.waves.segment_scattering`, vectorized over ω, in the decaying form. Both run
here on the same sweep at moderate ``|s|L`` (where the baseline is still finite), and the
baseline's overflow is shown at high frequency, where waveabsorb stays bounded.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.linalg import expm

from waveabsorb.config import default_beam
from waveabsorb.waves import WaveMedium, segment_scattering, state_matrix, wave_basis


def baseline(s: np.ndarray, length: float, medium: WaveMedium) -> np.ndarray:
    out = np.empty((s.size, 4, 4), dtype=complex)
    a, p = state_matrix(s, medium), wave_basis(s, medium)
    for i in range(s.size):
        out[i] = np.linalg.solve(p[i], expm(a[i] * length) @ p[i])
    return out


def main() -> None:
    medium = WaveMedium.from_beam(default_beam())
    length = 1.0
    s = 1j * np.geomspace(1.0, 200.0, 5000)
    t0 = time.perf_counter()
    ref = baseline(s, length, medium)
    t1 = time.perf_counter()
    fast = segment_scattering(s, length, medium)
    t2 = time.perf_counter()
    # compare the outgoing block (the baseline's transfer form holds it directly)
    error = np.max(np.abs(fast[:, 2:, 2:] - ref[:, 2:, 2:]))
    print(f"{s.size} frequencies, L = {length} m")
    print(f"  baseline (expm per frequency): {t1 - t0:.3f} s")
    print(f"  waveabsorb segment_scattering: {t2 - t1:.4f} s")
    print(f"  ratio: {(t1 - t0) / (t2 - t1):.0f}x, max difference {error:.1e}")
    high = np.array([1j * 1e6])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        blown = baseline(high, 100.0, medium)
    print(
        f"  |s| = 1e6 rad/s, L = 100 m: baseline finite: {bool(np.all(np.isfinite(blown)))}, "
        f"waveabsorb max |entry| = {np.max(np.abs(segment_scattering(high, 100.0, medium))):.3f}"
    )


if __name__ == "__main__":
    main()
