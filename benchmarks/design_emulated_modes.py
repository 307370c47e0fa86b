"""Modes 1–3 of a designed loop identified on the emulated experiment, against the linear ζ.

The experiment's decay test identifies mode 1 only. Here the emulated rig (noise and
quantization on, 100 Hz, the designed controller) is driven for 20 minutes by a white
moment at the actuator; H1 from that moment to the A/D record is fitted by
:func:`waveabsorb.estimate_frf` (pole–residue, several pole pairs per band, because the
closed loop has the controller's poles among the beam's), and each mode's fitted pole
nearest the linear loop's is printed beside it, for the nominal beam and two corners.

    python benchmarks/design_emulated_modes.py [CONTROLLER.json]
"""

from __future__ import annotations

import sys

import numpy as np

import waveabsorb as wa
from waveabsorb.controllers.designed import load_controller
from waveabsorb.experiment.emulator import emulate
from waveabsorb.experiment.frf import estimate_frf
from waveabsorb.experiment.rig import build_rig, loop_analysis
from waveabsorb.robust.models import _beam_with

BANDS = (((0.5, 3.0), 2), ((10.0, 26.0), 3), ((36.0, 49.0), 2))
"""Band (Hz) and pole pairs fitted there, per mode."""
RECORD_S = 1200.0
MOMENT_RMS_NM = 0.002


def main() -> None:
    path = sys.argv[1] if len(sys.argv) > 1 else "docs/controllers/fss_order10_max_damping.json"
    designed = load_controller(path)
    beam = wa.fss()
    names = ("youngs_modulus_pa", "lumped_masses[0].mass_kg")
    for e_factor, m_factor in ((1.0, 1.0), (0.85, 0.9), (1.05, 1.1)):
        row = (e_factor * beam.youngs_modulus_pa, m_factor * beam.lumped_masses[0].mass_kg)
        rig = build_rig(_beam_with(beam, names, row), designed=designed)
        rate = rig.hardware.sample_rate_hz
        plant = rig.discrete(rate)
        steps = int(RECORD_S * rate)
        rng = np.random.default_rng(1)
        moment = np.zeros((steps, plant.input_blocks.shape[2]))
        moment[:, 0] = MOMENT_RMS_NM * rng.standard_normal(steps)
        run = emulate(plant, rig.controller("designed", 1.0), rig.hardware, steps,
                      disturbance=moment, rng=rng,
                      sensor_gain_rad_per_v=rig.sensor_gain_rad_per_v,
                      actuator_gain_nm_per_v=rig.actuator_gain_nm_per_v)  # fmt: skip
        time_s = np.arange(steps) / rate
        analysis = loop_analysis(rig, "designed", 1.0)
        first = analysis.first_elastic_mode - 1
        print(f"E × {e_factor}, tip mass × {m_factor} (saturations {run.saturation_events})")
        for k, (band, pairs) in enumerate(BANDS):
            linear = analysis.modes[first + k]
            est = estimate_frf(time_s, moment[:, 0], run.sensor_v, segment_s=200.0,
                               band_hz=band, modes=pairs)  # fmt: skip
            fitted = min(est.modes, key=lambda m: abs(m.frequency_hz - linear.frequency_hz))
            print(
                f"  mode {k + 1}: identified {fitted.frequency_hz:7.3f} Hz ζ "
                f"{fitted.damping_ratio:.4f}   linear {linear.frequency_hz:7.3f} Hz ζ "
                f"{linear.damping_ratio:.4f}   coherence {est.mean_coherence_in_band:.3f}"
            )


if __name__ == "__main__":
    main()
