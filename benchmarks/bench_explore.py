"""One update of the design explorer against python-control doing the same work.

An update of the 16-mode FSS loop (√s + filter, 100 Hz, zero-order hold): closed-loop
poles matched to the modes, Bode open and closed at 400 points, gain and phase margins,
the 20-s forced response at 1 Hz (and the page's JSON document). The explorer keeps the
modal model and the gain trade-off curve across updates (the trade-off does not depend on
the gain the slider moves); the cold update, which also sweeps 81 gains, is timed too.

Baseline: python-control on the same sampled plant and controller (state space, the
strongest route it offers): ``ct.feedback``, ``ct.poles``, ``ct.frequency_response`` on
the same 400 frequencies (open and closed), ``ct.stability_margins`` and
``ct.forced_response`` on the same record. Its poles are not matched to modes (it has no
notion of them), so the baseline does less than the explorer.

Run: ``python benchmarks/bench_explore.py``. Budget (issue 13): ≤ 50 ms per update.
"""

from __future__ import annotations

import warnings

import numpy as np

from _timing import best_of
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.report.serialize_explore import explore_document
from waveabsorb.simulate.explore import BODE_POINTS, explore_update, trade_off

REPEAT = 30
BUDGET_S = 0.050


def main() -> None:
    import control as ct

    beam = default_beam()
    modal = modal_analysis(assemble(beam))
    settings = LoopSettings(gain=2.0)
    sweep = trade_off(beam, settings, modal)

    def warm_update():
        return explore_document(explore_update(beam, settings, modal=modal, sweep=sweep))

    def cold_update():
        return explore_document(explore_update(beam, settings, modal=modal))

    setup = build_loop(beam, settings, modal)
    dt = settings.dt
    nyquist = np.pi / dt
    omega = np.logspace(np.log10(nyquist) - 3.5, np.log10(nyquist), BODE_POINTS)
    time_s = np.arange(0.0, 20.0 + dt / 2, dt)
    disturbance = 0.05 * np.sin(2 * np.pi * time_s)
    plant = ct.ss(*setup.plant.state_space(), dt)
    plant = plant[0, 0]  # the sensor output, the actuator input
    c = setup.controller
    controller = ct.ss(ct.zpk(c.zeros, c.poles, c.gain, dt))

    def control_update():
        closed = ct.feedback(plant, controller)
        poles = ct.poles(closed)
        open_response = ct.frequency_response(plant, omega)
        closed_response = ct.frequency_response(closed, omega)
        margins = ct.stability_margins(controller * plant)
        response = ct.forced_response(closed, time_s, disturbance)
        return poles, open_response, closed_response, margins, response

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        warm_s, document = best_of(warm_update, REPEAT)
        cold_s, _ = best_of(cold_update, 5)
        control_s, (poles, *_rest) = best_of(control_update, REPEAT)
    radius = float(np.max(np.abs(poles)))
    print(f"16-mode explorer update (poles, Bode {BODE_POINTS} pts, margins, 20-s response)")
    print(f"  waveabsorb, trade-off kept : {1e3 * warm_s:8.2f} ms  (budget {1e3 * BUDGET_S:g} ms)")
    print(f"  waveabsorb, cold (+81-gain trade-off): {1e3 * cold_s:8.2f} ms")
    print(f"  python-control equivalent  : {1e3 * control_s:8.2f} ms")
    print(f"  ratio python-control / waveabsorb (kept): {control_s / warm_s:6.1f}x")
    print(
        f"  spectral radius: waveabsorb {document['spectral_radius']:.12f}, "
        f"python-control {radius:.12f}"
    )
    print("  (best of the runs; on a shared 2-core machine the numbers are noisy)")


if __name__ == "__main__":
    main()
