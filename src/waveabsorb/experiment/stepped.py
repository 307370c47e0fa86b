"""The lab loop with a controller that only offers ``step``: the exported C controller,
compiled and loaded, in place of the Python one (:mod:`waveabsorb.experiment.emulator`).

The same chain per sample as the compiled kernel (sensor volts with noise, A/D clip and
mid-tread codes, the controller, D/A and amplifier clips with their counts, the held moment,
the exact ZOH plant), written plainly in Python around the external ``step``: a foreign
function cannot be called from inside the Numba kernel without compiling a kernel per
library. Its records equal the kernel's to rounding (a test checks 1e-12 on the thesis'
runs); it runs at roughly 10⁵ samples/s, ample for the experiment's 10⁴–10⁵-sample runs.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np


class Stepper(Protocol):
    """A controller the loop can only step: u = C(z)·e per sample (M = −u is applied)."""

    dt: float

    def reset(self) -> None: ...

    def step(self, e: float) -> float: ...


def run_stepped(
    a, b, c, controller: Stepper, dist, noise, x0, *, sensor_gain, actuator_gain, amp_gain,
    adc_range, lsb, quantize, dac_limit, amp_limit, control_from, moment_column=None,
):  # fmt: skip
    """Step the loop; returns the records, the clip counts, the largest voltage step and the
    final plant state (``a, b, c`` the discrete plant's full matrices; ``moment_column``,
    when given, the moment's own column of a delayed plant's B, ``b`` then the undelayed
    disturbances')."""
    steps = dist.shape[0]
    n_out = c.shape[0]
    y = np.empty((steps, n_out))
    v_meas = np.empty(steps)
    v_amp = np.empty(steps)
    moment = np.empty(steps)
    counts = [0, 0, 0]
    code_lo, code_hi = (-adc_range / lsb, adc_range / lsb - 1.0) if quantize else (0.0, 0.0)
    x = np.array(x0, dtype=float)
    previous = max_step = 0.0
    controller.reset()
    for k in range(steps):
        outputs = c @ x
        y[k] = outputs
        v = outputs[0] / sensor_gain + noise[k]
        if v > adc_range or v < -adc_range:
            counts[0] += 1
        if quantize:
            v = min(max(math.floor(v / lsb + 0.5), code_lo), code_hi) * lsb
        else:
            v = min(max(v, -adc_range), adc_range)
        v_meas[k] = v
        u = controller.step(v * sensor_gain) if k >= control_from else 0.0
        volts = -u / (actuator_gain * amp_gain)
        if volts > dac_limit or volts < -dac_limit:
            counts[1] += 1
            volts = math.copysign(dac_limit, volts)
        volts *= amp_gain
        if volts > amp_limit or volts < -amp_limit:
            counts[2] += 1
            volts = math.copysign(amp_limit, volts)
        v_amp[k] = volts
        if k > 0:
            max_step = max(max_step, abs(volts - previous))
        previous = volts
        m = volts * actuator_gain
        moment[k] = m
        if moment_column is not None:
            x = a @ x + b @ dist[k] + moment_column * m
            continue
        inputs = dist[k].copy()
        inputs[0] += m
        x = a @ x + b @ inputs
    return y, v_meas, v_amp, moment, counts, max_step, x
