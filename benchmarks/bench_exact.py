"""Exact frequency response of the FSS beam at 100,000 frequencies: waveabsorb vs a baseline.

Run: ``python benchmarks/bench_exact.py``. The baseline is the straightforward way to get
the same numbers: a Python loop over frequencies that builds each segment's dynamic
stiffness by a 4×4 solve (F W⁻¹ in the wave basis) and solves the dense global system.
waveabsorb evaluates closed-form segment matrices for all frequencies at once and solves
in batches. Both run here, in one process; the two answers are compared too.
"""

from __future__ import annotations

import time

import numpy as np

from waveabsorb.beam.exact import exact_beam
from waveabsorb.beam.exact_segment import wave_numbers
from waveabsorb.config import default_beam

N_FREQ = 100_000
N_BASELINE = 2_000  # the loop is timed on a subset and scaled


def baseline(model, omega: np.ndarray) -> np.ndarray:
    ei, rho_a = model.flexural_rigidity_n_m2, model.linear_density_kg_m
    h = model.segment_lengths_m
    n = model.n_dof
    load, _ = model.signal_vector("actuator")
    free = np.setdiff1d(np.arange(n), model.constrained_dofs)
    out = np.empty(omega.size, dtype=complex)
    for i, w in enumerate(omega):
        d = np.zeros((n, n), dtype=complex)
        for k, length in enumerate(h):
            (z1,), (z2,) = wave_numbers(np.array([w**2 * rho_a * length**4 / ei]))
            e1, e2 = np.exp(-z1), np.exp(-z2)
            c = np.array([-z1, z1, -z2, z2])
            v0, v1 = np.array([1, e1, 1, e2]), np.array([e1, 1, e2, 1])
            wm = np.array([v0, c * v0, v1, c * v1])
            fm = np.array([c**3 * v0, -(c**2) * v0, -(c**3) * v1, c**2 * v1])
            seg = np.linalg.solve(wm.T, fm.T).T
            scale = np.array([1.0, length, 1.0, length])
            seg = ei / length**3 * scale[:, None] * seg * scale[None, :]
            d[2 * k : 2 * k + 4, 2 * k : 2 * k + 4] += seg
        lumped = np.column_stack([model.node_mass_kg, model.node_inertia_kg_m2]).ravel()
        d[np.arange(n), np.arange(n)] -= w**2 * lumped
        x = np.linalg.solve(d[np.ix_(free, free)], load[free])
        out[i] = load[free] @ x
    return out


def main() -> None:
    model = exact_beam(default_beam(), damping="none")
    omega = np.logspace(-1, 5, N_FREQ)
    model.frequency_response(omega[:10])  # warm-up
    times = []
    for _ in range(3):
        start = time.perf_counter()
        ours = model.frequency_response(omega)[:, 0, 0]
        times.append(time.perf_counter() - start)
    t_ours = min(times)
    subset = omega[:: N_FREQ // N_BASELINE]
    start = time.perf_counter()
    reference = baseline(model, subset)
    t_base = (time.perf_counter() - start) * N_FREQ / subset.size
    error = np.abs(ours[:: N_FREQ // N_BASELINE] - reference) / np.abs(reference)
    print(f"FSS beam, {model.n_nodes} nodes, {N_FREQ} frequencies 0.1 … 1e5 rad/s")
    print(
        f"  baseline (python loop, 4×4 solves) : {t_base * 1e3:9.1f} ms (scaled from {subset.size})"
    )
    print(f"  waveabsorb (batched closed form)   : {t_ours * 1e3:9.1f} ms")
    print(f"  ratio baseline / waveabsorb        : {t_base / t_ours:9.1f}x")
    print(f"  all finite: {bool(np.all(np.isfinite(ours)))}, max rel. difference {error.max():.1e}")


if __name__ == "__main__":
    main()
