"""The exact model of ``preset:truss3d-100`` (900 members, 1,800 joint DOFs): the
Wittrick–Williams count on the band against the dense eigenvalues, and its first 50 modes.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_structure3d_exact.py [--runs N]``.

* One count J(ω) at 50 frequencies (what every bisection round of the mode search asks):
  the dense route, ``numpy.linalg.eigvalsh`` of the 50 real 1,800² matrices (LAPACK, the
  strongest general baseline), against ``ldl_pivots`` on the band (half-bandwidth 29 after
  reverse Cuthill–McKee); both counts must be equal.
* The first 50 natural frequencies by :func:`~waveabsorb.structure.exact_modes.natural_frequencies`
  (the band route; the dense one would take ~100 such counts).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from _timing import best_of
from waveabsorb.structure.banded import ldl_pivots
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.presets import structure_preset


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1)
    runs = parser.parse_args().runs
    frame = exact_frame(structure_preset("truss3d-100"))
    omega = np.geomspace(0.3, 150.0, 50)
    print(f"truss3d-100: {frame.n_dof} joint DOFs, half-bandwidth {frame.band.bandwidth}")

    def dense():
        import waveabsorb.structure.exact as exact

        limit, exact.MAX_DOFS = exact.MAX_DOFS, 10**9  # the dense route, for the baseline
        try:
            matrix = frame.dynamic_stiffness(1j * omega).real
        finally:
            exact.MAX_DOFS = limit
        return (np.linalg.eigvalsh(matrix) < 0).sum(axis=1)

    def band():
        return (ldl_pivots(frame.band_stiffness(omega)) < 0).sum(axis=1)

    t_dense, counts_dense = best_of(dense, runs)
    t_band, counts_band = best_of(band, runs)
    print(f"one count at 50 frequencies: dense eigvalsh {t_dense:.2f} s, band LDLT "
          f"{t_band:.3f} s, ratio {t_dense / t_band:.0f}x, counts equal: "
          f"{bool(np.array_equal(counts_dense, counts_band))}")  # fmt: skip
    start = time.perf_counter()
    omega_n = natural_frequencies(frame, 50)
    elapsed = time.perf_counter() - start
    print(f"first 50 exact modes: {elapsed:.1f} s "
          f"({omega_n[0] / (2 * np.pi):.4f} … {omega_n[-1] / (2 * np.pi):.3f} Hz)")  # fmt: skip


if __name__ == "__main__":
    main()
