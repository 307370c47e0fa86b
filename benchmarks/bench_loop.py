"""The BEAM.M chain through python-control and through waveabsorb, in one run.

Chain: 16-mode plant → Tustin → matched √s controller → feedback → 200-point Bode →
20-s forced response at 1 Hz (100 Hz sampling). Both routes start from the same modal
data (frequencies, damping, participation). Prints each route's time (best of N, in
process, imports excluded), the ratio, and the closed-loop spectral radius each route
computes (the true loop is stable: max |z| < 1).

Run: ``python benchmarks/bench_loop.py``.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from _timing import best_of
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam
from waveabsorb.controllers.laws import discretize_law, make_law
from waveabsorb.loop.frequency import closed_loop_response
from waveabsorb.plant.modal import modal_plant
from waveabsorb.plant.sampled import discretize_plant
from waveabsorb.simulate.responses import forced_response

DT = 0.01
MODES = 16
OMEGA = np.logspace(0, np.log10(600), 200)  # BEAM.M's Bode grid (rad/s)
REPEAT = 20


def main() -> None:
    import_start = time.perf_counter()
    import control

    import_control_s = time.perf_counter() - import_start
    beam = default_beam()
    modal = modal_analysis(assemble(beam))
    law = make_law(beam, "sqrt")
    time_s = np.arange(0.0, 20.0 + DT / 2, DT)
    disturbance = 0.05 * np.sin(2 * np.pi * 1.0 * time_s)

    def waveabsorb_chain():
        plant = discretize_plant(modal_plant(modal, MODES), DT, "tustin")
        controller = discretize_law(law, DT)
        bode = closed_loop_response(plant, controller, OMEGA)
        response = forced_response(plant, controller, 1.0)  # closes the loop, checks poles
        return response.spectral_radius, bode, response

    plant_c = modal_plant(modal, MODES)

    def control_tf_chain():
        g = None
        for w, z, b, c in zip(
            plant_c.natural_frequencies_rad_s,
            plant_c.damping_ratios,
            plant_c.modal_input[:, 0],
            plant_c.modal_output[0],
            strict=True,
        ):
            section = control.tf([b * c], [1.0, 2 * z * w, w * w])
            g = section if g is None else control.parallel(g, section)
        gd = control.sample_system(g, DT, "tustin")
        cd = control.sample_system(
            control.zpk(law.rational.zeros, law.rational.poles, law.rational.gain), DT, "matched"
        )
        closed = control.feedback(gd, cd)
        bode = closed(np.exp(1j * OMEGA * DT))
        response = control.forced_response(closed, time_s, disturbance)
        return np.max(np.abs(closed.poles())), bode, response

    def control_ss_chain():
        plant = control.ss(*plant_c.state_space())
        gd = control.sample_system(plant, DT, "tustin")
        cd = control.sample_system(
            control.zpk(law.rational.zeros, law.rational.poles, law.rational.gain), DT, "matched"
        )
        closed = control.feedback(gd, control.tf2ss(cd))
        bode = closed(np.exp(1j * OMEGA * DT))
        response = control.forced_response(closed, time_s, disturbance)
        return np.max(np.abs(closed.poles())), bode, response

    t_ours, ours = best_of(waveabsorb_chain, REPEAT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_tf, tf_result = best_of(control_tf_chain, REPEAT)
        t_ss, ss_result = best_of(control_ss_chain, REPEAT)
    print(f"python-control {control.__version__}; import control: {import_control_s:.2f} s")
    print(f"{'route':34s} {'time (ms)':>10s} {'max |z|':>10s}")
    print(f"{'waveabsorb (modal state space)':34s} {t_ours * 1e3:10.2f} {ours[0]:10.6f}")
    print(f"{'python-control, transfer functions':34s} {t_tf * 1e3:10.2f} {tf_result[0]:10.6f}")
    print(f"{'python-control, state space':34s} {t_ss * 1e3:10.2f} {ss_result[0]:10.6f}")
    print(f"ratio tf / waveabsorb: {t_tf / t_ours:.1f}x;  ss / waveabsorb: {t_ss / t_ours:.1f}x")


if __name__ == "__main__":
    main()
