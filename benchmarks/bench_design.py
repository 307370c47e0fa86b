"""The per-frequency scattering optimum: Nelder–Mead at every frequency vs the weighted design.

Baseline: :func:`waveabsorb.waves.hinf_design`, a simplex search of σ̄(Qᴴ S_cl) at every
frequency (continued from the previous one) — what a user had before. waveabsorb:
:func:`waveabsorb.waves.weighted.weighted_design` with unit weights and no fixed part, which
starts from the Frobenius optimum (a linear least squares) and, where the stacked matrix has
one row (the thesis junction), needs nothing more. Same grid, same answer (κ√s to 1e-6).
Also the noncollocated junction (FSS offset), where the search is still run.
"""

from __future__ import annotations

import numpy as np

from _timing import best_of
from waveabsorb.config import default_beam
from waveabsorb.waves import WaveMedium, hinf_design, kappa_hinf, thesis_junction
from waveabsorb.waves.weighted import Weight, weighted_design


def main() -> None:
    beam = default_beam()
    medium = WaveMedium.from_beam(beam)
    junction = thesis_junction("angle")
    omega = 2 * np.pi * np.geomspace(0.3, 40.0, 200)
    t_base, base = best_of(lambda: hinf_design(junction, medium, omega), 3)
    t_new, new = best_of(lambda: weighted_design(junction, medium, omega), 3)
    ideal = kappa_hinf(beam) * np.sqrt(1j * omega)
    err_base = np.max(np.abs(base.controller[:, 0, 0] / ideal - 1))
    err_new = np.max(np.abs(new.total[:, 0, 0] / ideal - 1))
    print(f"{omega.size} frequencies, thesis junction (angle sensor)")
    print(f"  baseline hinf_design (Nelder-Mead):  {t_base:.3f} s, max |C/κ√s − 1| {err_base:.1e}")
    print(f"  weighted_design (least-squares start): {t_new:.4f} s, max |C/κ√s − 1| {err_new:.1e}")
    print(f"  ratio: {t_base / t_new:.0f}x")
    effort = Weight(0.3)
    t_eff, _ = best_of(lambda: weighted_design(junction, medium, omega[:40], effort=effort), 1)
    print(f"  with an effort weight (2×2 σ̄, search refined), 40 frequencies: {t_eff:.2f} s")


if __name__ == "__main__":
    main()
