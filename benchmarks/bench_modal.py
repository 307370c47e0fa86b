"""Modal analysis: waveabsorb's banded shift-invert + factored Rayleigh–Ritz against dense SciPy.

Run: ``python benchmarks/bench_modal.py``. Prints wall times, their ratio, and the error of
mode 1 against the analytic cantilever value (βL = 1.8751040687…), in one run.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from _timing import best_of
from waveabsorb.beam.description import Beam
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis

MODES = 20


def cantilever(elements: int) -> Beam:
    return Beam.uniform(elements)


def main() -> None:
    exact_1 = brentq(lambda x: np.cos(x) + 1 / np.cosh(x), 1.5, 2.2) ** 2

    size = 1500  # the largest mesh at which dense is still a fair few seconds
    fe = assemble(cantilever(size))
    k, m = fe.stiffness_dense(), fe.mass_dense()
    t_dense, eig = best_of(
        lambda: scipy.linalg.eigh(k, m, subset_by_index=[0, MODES - 1], eigvals_only=True), 1
    )
    t_ours, modal = best_of(lambda: modal_analysis(assemble(cantilever(size)), MODES), 3)
    err_dense = abs(np.sqrt(eig[0]) / exact_1 - 1)
    err_ours = abs(modal.natural_frequencies_rad_s[0] / exact_1 - 1)
    print(f"{size} elements ({fe.n_dof} DOF), {MODES} modes")
    print(f"  dense scipy.linalg.eigh : {t_dense * 1e3:9.1f} ms   mode-1 error {err_dense:.1e}")
    print(f"  waveabsorb              : {t_ours * 1e3:9.1f} ms   mode-1 error {err_ours:.1e}")
    print(f"  ratio dense / waveabsorb: {t_dense / t_ours:9.1f}x")

    t_big, modal = best_of(lambda: modal_analysis(assemble(cantilever(10_000)), MODES), 3)
    err_big = abs(modal.natural_frequencies_rad_s[0] / exact_1 - 1)
    print(f"10000 elements (20000 DOF), {MODES} modes, assembly included")
    print(f"  waveabsorb              : {t_big * 1e3:9.1f} ms   mode-1 error {err_big:.1e}")


if __name__ == "__main__":
    main()
