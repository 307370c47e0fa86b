"""A 3-parameter calibration of the FSS beam from 4 natural frequencies: waveabsorb vs baselines.

Run: ``python benchmarks/bench_calibrate.py``. Parameters: E, the tip mass and its rotary
inertia; "measurements": the exact model at E × 0.97, m × 1.05, J × 0.93 with 0.1 % noise.
waveabsorb fits on exact-model frequencies (Wittrick–Williams + Brent, no mesh error). The
baselines run the same :func:`scipy.optimize.least_squares` (same start, bounds, log
parameters, step) on finite-element frequencies from waveabsorb's modal analysis (the SVD
of the stiffness factor: a plain ``eigh`` of the assembled K of the fine mesh gets mode 1
only to ~1e-4, which spoils the finite-difference Jacobian): on the config's 8-element mesh
(fast, but its mode 4 is 0.3 % high, which biases the fit), and on a mesh refined 8× (64
elements), whose mesh error is below the noise. Times are best of 3, on a shared machine.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

import _timing
from waveabsorb.beam.description import Beam
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.calibrate.fit import DIFF_STEP, calibrate, model_frequencies_hz
from waveabsorb.calibrate.measured import MeasuredMode
from waveabsorb.calibrate.parameters import beam_data, with_values
from waveabsorb.config import default_beam

NAMES = ["youngs_modulus_pa", "lumped_masses[0].mass_kg", "lumped_masses[0].rotary_inertia_kg_m2"]
FACTORS = np.array([0.97, 1.05, 0.93])


def refined(beam: Beam, split: int) -> Beam:
    data = beam_data(beam)
    data["element_lengths_m"] = [h / split for h in beam.lengths_m for _ in range(split)]
    data["lumped_masses"] = [m | {"node": m["node"] * split} for m in data["lumped_masses"]]
    data["patch"] = data["patch"] | {"end_node": split * data["patch"]["end_node"]}
    return Beam.model_validate(data)


def fe_calibration(beam: Beam, measured, start) -> np.ndarray:
    data = beam_data(beam)
    target = np.array([m.frequency_hz for m in measured])

    def residuals(x):
        fe = assemble(with_values(data, dict(zip(NAMES, start * np.exp(x), strict=True))))
        omega = modal_analysis(fe, count=target.size).natural_frequencies_rad_s
        return omega / (2 * np.pi) / target - 1.0

    bounds = (np.full(3, -np.log(100.0)), np.full(3, np.log(100.0)))
    solution = least_squares(residuals, np.zeros(3), bounds=bounds, method="trf",
                             diff_step=DIFF_STEP)  # fmt: skip
    return start * np.exp(solution.x)


def main() -> None:
    beam = default_beam()
    start = np.array([71e9, 0.4672, 2.0436e-4])
    true = start * FACTORS
    truth = with_values(beam_data(beam), dict(zip(NAMES, true, strict=True)))
    rng = np.random.default_rng(0)
    measured = [
        MeasuredMode(i + 1, float(f * (1 + 1e-3 * rng.standard_normal())), None, 1.0)
        for i, f in enumerate(model_frequencies_hz(truth, 4))
    ]
    t_exact, result = _timing.best_of(
        lambda: calibrate(beam, measured, NAMES, noise_percent=0.1), 3
    )
    exact = np.array([p.value for p in result.parameters])
    fine = refined(beam, 8)
    rows = [("waveabsorb (exact model)", t_exact, exact)]
    for label, model in (("FE, 8 elements", beam), ("FE, 64 elements", fine)):
        t, values = _timing.best_of(lambda model=model: fe_calibration(model, measured, start), 3)
        rows.append((label, t, values))
    print(f"3-parameter calibration of the FSS beam from 4 frequencies ({result.evaluations} "
          "model evaluations in waveabsorb)")  # fmt: skip
    for label, t, values in rows:
        error = np.max(np.abs(values / true - 1.0)) * 100
        print(f"  {label:28s} {t * 1e3:8.1f} ms   worst parameter error {error:.3f} %  "
              f"(time ratio to waveabsorb {t / t_exact:.2f})")  # fmt: skip
    print(f"  acceptance: waveabsorb < 5 s: {'yes' if t_exact < 5.0 else 'NO'}")


if __name__ == "__main__":
    main()
