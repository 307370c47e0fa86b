"""Emulator speed: waveabsorb's compiled lab loop against the other ways to run it, in one run.

One case for every route: the FSS beam's 16-mode ZOH plant at 100 Hz, the 8th-order
√s+filter controller (6 Oustaloup pairs + a 2-pole filter, gain 5), and the hardware
chain with noise, 12-bit quantization and the D/A and amplifier limits on. Routes:

(a) a plain-Python per-sample loop (NumPy products, the real-time controller object), timed
    on a short run and reported per step;
(b) ``scipy.signal.dlsim`` of the equivalent *linear* closed loop (40 states): no noise,
    quantization or saturation, so it does less than the lab loop; it is the strongest
    library baseline there is for the linear part;
(c) a straightforward Numba loop over the same dense 40×40 closed-loop matrix (linear too);
(d) the previous waveabsorb kernel (a copy is kept below): the controller as a dense 8×8
    product, per-mode data in interleaved 3-D arrays, the output sum on the serial path;
(e) the current kernel (``kernels.run_loop``) and the full ``emulate()`` (noise generation
    and set-up included).

Numba routes are compiled before timing; each time is the best of several repetitions.
The kernels' records are compared too (new against previous). Run:
``python benchmarks/bench_emulator.py``.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.signal import dlsim

from _timing import best_of
from waveabsorb.config import default_beam
from waveabsorb.controllers.realtime import DiscreteController
from waveabsorb.experiment.emulator import band_limited_noise, emulate, warm_up
from waveabsorb.experiment.hardware import Hardware
from waveabsorb.experiment.kernels import cascade_layout, plant_layout, run_loop
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.setup import LoopSettings, build_loop

SG, AG = -1.378e-4, 0.01675
STEPS = 2_000_000  # compiled routes
LINEAR_STEPS = 400_000  # the dense Numba loop
PYTHON_STEPS = 20_000  # plain Python and dlsim, reported per step
REPEAT = 7
SLOW_REPEAT = 3


def python_loop(plant, zpk, hw, steps, x0, noise):
    """The same chain, one sample at a time, with NumPy products and the realtime object."""
    a, b, _, _ = plant.state_space()
    c = plant.output[0]
    lsb = hw.adc_lsb_v
    x = x0.copy()
    controller = DiscreteController.from_zpk(zpk)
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


@njit
def dense_loop(a, b, c, d, x0, u, y):  # pragma: no cover - compiled
    """x ← A x + B u, y = C x + D u with dense products: the textbook compiled loop."""
    x = x0.copy()
    x_new = np.empty_like(x)
    for k in range(u.size):
        for o in range(c.shape[0]):
            acc = d[o, 0] * u[k]
            for j in range(x.size):
                acc += c[o, j] * x[j]
            y[k, o] = acc
        for i in range(x.size):
            acc = b[i, 0] * u[k]
            for j in range(x.size):
                acc += a[i, j] * x[j]
            x_new[i] = acc
        x, x_new = x_new, x
    return x


def kernel_runs(plant, controller, hw, steps, x0, noise):
    # The repository root is on the path once _timing is imported (above).
    from tests.references.previous_emulator import previous_kernel

    """Callables running the previous and the current kernel as ``emulate`` feeds them
    (fresh state each call); each returns its records ``[v_meas, v_amp, moment, y, counts]``
    (shared buffers, overwritten by the next call)."""
    n_modes, lsb = plant.n_modes, hw.adc_lsb_v
    a, b, c, d = controller.matrices()
    ac, bc, cc, dc = np.ascontiguousarray(a), b[:, 0].copy(), c[0].copy(), float(d[0, 0])
    dist, xc0 = np.zeros((steps, 1)), controller.state
    limits = (hw.amplifier_gain, hw.adc_range_v, lsb, True, hw.dac_limit_v, hw.amplifier_limit_v)
    records = [np.empty(steps) for _ in range(3)] + [np.empty((steps, 1)), np.zeros(3, np.int64)]
    v_meas, v_amp, moment, y, counts = records
    blocks = (np.ascontiguousarray(plant.blocks), np.ascontiguousarray(plant.input_blocks),
              np.ascontiguousarray(plant.output.reshape(1, n_modes, 2)))  # fmt: skip
    phi, h, gamma, cout, g_out, now, past = plant_layout(
        plant.blocks, plant.input_blocks, plant.output
    )
    layout = cascade_layout(ac, bc, cc)
    active = np.zeros(0, dtype=np.int64)

    def previous():
        counts[:] = 0
        x = x0.reshape(n_modes, 2).copy()
        previous_kernel(*blocks, ac, bc, cc, dc, x, xc0, dist, noise, SG, AG, *limits, 0,
                        y, v_meas, v_amp, moment, counts)  # fmt: skip
        return records

    def current():
        counts[:] = 0
        x = np.zeros((2, phi.shape[1]))
        x[:, :n_modes] = x0.reshape(n_modes, 2).T
        run_loop(phi, h, gamma, cout, g_out, now, past, active, *layout, ac, bc, cc, dc, x[0],
                 x[1], xc0, dist, noise, SG, AG, *limits, 0, y, v_meas, v_amp, moment,
                 counts)  # fmt: skip
        return records

    return previous, current


def main() -> None:
    setup = build_loop(default_beam(), LoopSettings(law="sqrt-filter", gain=5.0, modes=16))
    plant, zpk = setup.plant, setup.controller
    controller = DiscreteController.from_zpk(zpk)
    hw = Hardware(sensor_gain_rad_per_v=SG, actuator_gain_nm_per_v=AG)
    x0 = np.zeros(2 * plant.n_modes)
    x0[0] = 5e-4
    noise = band_limited_noise(STEPS, hw.noise_rms_v, hw.noise_bandwidth_hz, hw.dt,
                               np.random.default_rng(0))  # fmt: skip
    loop = close_loop(plant, zpk)
    x0_loop = np.concatenate([x0, np.zeros(loop.a.shape[0] - x0.size)])
    u = 1e-3 * np.random.default_rng(1).standard_normal(LINEAR_STEPS)
    y_linear = np.empty((LINEAR_STEPS, loop.c.shape[0]))
    previous, current = kernel_runs(plant, controller, hw, STEPS, x0, noise)

    warm_up()  # compile (or load) and run every Numba route once before timing
    dense_loop(loop.a, loop.b, loop.c, loop.d, x0_loop, u[:10], y_linear[:10])
    for run_kernel in kernel_runs(plant, controller, hw, 10, x0, noise[:10]):
        run_kernel()
    rates = {}

    def timed(label, func, steps, repeat):
        seconds, result = best_of(func, repeat)
        rates[label] = steps / seconds
        return result

    timed("(a) plain-Python loop", lambda: python_loop(plant, zpk, hw, PYTHON_STEPS, x0, noise),
          PYTHON_STEPS, SLOW_REPEAT)  # fmt: skip
    timed("(b) scipy.signal.dlsim, linear loop", lambda: dlsim(
        (loop.a, loop.b, loop.c, loop.d, loop.dt), u[:PYTHON_STEPS], x0=x0_loop),
        PYTHON_STEPS, SLOW_REPEAT)  # fmt: skip
    timed("(c) Numba dense 40×40 loop, linear", lambda: dense_loop(
        loop.a, loop.b, loop.c, loop.d, x0_loop, u, y_linear), LINEAR_STEPS, REPEAT)  # fmt: skip
    timed("(d) previous waveabsorb kernel", previous, STEPS, REPEAT)
    old = [r.copy() for r in previous()]
    timed("(e) waveabsorb kernel (run_loop)", current, STEPS, REPEAT)
    new = [r.copy() for r in current()]
    run = timed("(e) waveabsorb emulate()", lambda: emulate(plant, controller, hw, STEPS,
                initial_state=x0), STEPS, REPEAT)  # fmt: skip

    kernel, full = rates["(e) waveabsorb kernel (run_loop)"], rates["(e) waveabsorb emulate()"]
    print(f"case: {plant.n_modes}-mode ZOH plant (dt = {plant.dt:g} s), controller order "
          f"{controller.order} (closed loop {loop.a.shape[0]} states), {hw.adc_bits}-bit A/D, "
          f"noise {hw.noise_rms_v:g} V rms, D/A ±{hw.dac_limit_v:g} V, amplifier "
          f"±{hw.amplifier_limit_v:g} V")  # fmt: skip
    print(f"{'route':38s} {'steps/s':>12s} {'ns/step':>9s} {'kernel is':>10s} {'emulate is':>11s}")
    for label, rate in rates.items():
        print(f"{label:38s} {rate:12,.0f} {1e9 / rate:9.1f} {kernel / rate:9.1f}x "
              f"{full / rate:10.1f}x")  # fmt: skip
    print("(b) and (c) run the linear loop only: no noise, quantization or saturation.")
    lsb = hw.adc_lsb_v
    flips = int(np.sum(np.round(new[0] / lsb) != np.round(old[0] / lsb)))
    worst = {
        name: np.max(np.abs(n - o)) / np.max(np.abs(o))
        for name, n, o in zip(("amplifier V", "moment", "θ"), new[1:4], old[1:4], strict=True)
    }
    print(f"kernel vs previous kernel over {STEPS:,} steps: max relative difference "
          + ", ".join(f"{name} {value:.1e}" for name, value in worst.items())
          + f"; A/D codes differing: {flips}; clips (A/D, D/A, amplifier): "
          f"{new[4].tolist()} vs {old[4].tolist()}")  # fmt: skip
    same = np.array_equal(run.actuator_v, new[1]) and np.array_equal(run.outputs, new[3])
    print(f"emulate() records identical to the kernel's: {same}")


if __name__ == "__main__":
    main()
