"""Emulator speed: the compiled (Numba) lab loop against a plain-Python per-sample loop.

16-mode ZOH plant of the FSS beam, the 8th-order √s+filter controller (6 Oustaloup pairs
+ 2-pole filter), noise, 12-bit quantization and the D/A/amplifier saturations on.
Run: ``python benchmarks/bench_emulator.py``.
"""

from __future__ import annotations

import time

import numpy as np

from waveabsorb.config import default_beam
from waveabsorb.controllers.realtime import DiscreteController
from waveabsorb.experiment.emulator import band_limited_noise, emulate, warm_up
from waveabsorb.experiment.hardware import Hardware
from waveabsorb.loop.setup import LoopSettings, build_loop

SG, AG = -1.378e-4, 0.01675


def python_loop(plant, controller, hw, steps, x0, noise):
    """The same chain, one sample at a time, with NumPy products and the realtime object."""
    a, b, _, _ = plant.state_space()
    c = plant.output[0]
    lsb = hw.adc_lsb_v
    x = x0.copy()
    controller.reset()
    volts = np.empty(steps)
    for k in range(steps):
        v = min(max(c @ x / SG + noise[k], -hw.adc_range_v), hw.adc_range_v)
        v = np.floor(v / lsb + 0.5) * lsb
        u = controller.step(v * SG)
        dac = min(max(-u / (AG * hw.amplifier_gain), -hw.dac_limit_v), hw.dac_limit_v)
        amp = min(max(dac * hw.amplifier_gain, -hw.amplifier_limit_v), hw.amplifier_limit_v)
        volts[k] = amp
        x = a @ x + b[:, 0] * (amp * AG)
    return volts


def main() -> None:
    setup = build_loop(default_beam(), LoopSettings(law="sqrt-filter", gain=5.0, modes=16))
    controller = DiscreteController.from_zpk(setup.controller)
    hw = Hardware(sensor_gain_rad_per_v=SG, actuator_gain_nm_per_v=AG)
    x0 = np.zeros(2 * setup.plant.n_modes)
    x0[0] = 5e-4
    warm_up()
    steps = 2_000_000
    start = time.perf_counter()
    emulate(setup.plant, controller, hw, steps, initial_state=x0)
    compiled = time.perf_counter() - start
    py_steps = 20_000
    noise = band_limited_noise(py_steps, hw.noise_rms_v, hw.noise_bandwidth_hz, hw.dt,
                               np.random.default_rng(0))  # fmt: skip
    start = time.perf_counter()
    python_loop(setup.plant, controller, hw, py_steps, x0, noise)
    plain = time.perf_counter() - start
    rate_c, rate_p = steps / compiled, py_steps / plain
    print(f"plant: {setup.plant.n_modes} modes; controller order {controller.order}")
    print(f"plain-Python loop : {rate_p:12,.0f} steps/s ({py_steps:,} steps in {plain:.3f} s)")
    print(f"Numba emulator    : {rate_c:12,.0f} steps/s ({steps:,} steps in {compiled:.3f} s,"
          " noise generation included)")  # fmt: skip
    print(f"ratio             : {rate_c / rate_p:12,.0f}x")


if __name__ == "__main__":
    main()
