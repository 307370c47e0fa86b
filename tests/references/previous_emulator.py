"""The emulator's kernel as it was before it was rebuilt on the dependency chain: the
reference the new kernel must reproduce (tests) and the baseline it is timed against
(benchmarks)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit
def _previous_clip(value, limit, counts, index):
    if value > limit:
        counts[index] += 1
        return limit
    if value < -limit:
        counts[index] += 1
        return -limit
    return value


@njit
def previous_kernel(
    phi, gamma, cout, ac, bc, cc, dc, x0, xc0, dist, noise, sensor_gain, actuator_gain,
    amp_gain, adc_range, lsb, quantize, dac_limit, amp_limit, control_from,
    y_out, v_meas, v_amp, moment, counts,
):  # fmt: skip
    n_modes, n_in, n_out, n_c = phi.shape[0], gamma.shape[2], cout.shape[0], ac.shape[0]
    x = x0.copy()
    xc = xc0.copy()
    xc_new = np.empty(n_c)
    to_volts = 1.0 / (actuator_gain * amp_gain)
    previous = 0.0
    max_step = 0.0
    code_lo = -adc_range / lsb if lsb > 0.0 else 0.0
    code_hi = adc_range / lsb - 1.0 if lsb > 0.0 else 0.0
    for k in range(dist.shape[0]):
        for o in range(n_out):
            acc = 0.0
            for i in range(n_modes):
                acc += cout[o, i, 0] * x[i, 0] + cout[o, i, 1] * x[i, 1]
            y_out[k, o] = acc
        v = y_out[k, 0] / sensor_gain + noise[k]
        v = _previous_clip(v, adc_range, counts, 0)
        if quantize:
            code = math.floor(v / lsb + 0.5)
            code = min(max(code, code_lo), code_hi)
            v = code * lsb
        v_meas[k] = v
        e = v * sensor_gain
        u = 0.0
        if k >= control_from:
            u = dc * e
            for i in range(n_c):
                u += cc[i] * xc[i]
            for i in range(n_c):
                acc = bc[i] * e
                for j in range(n_c):
                    acc += ac[i, j] * xc[j]
                xc_new[i] = acc
            for i in range(n_c):
                xc[i] = xc_new[i]
        volts = _previous_clip(-u * to_volts, dac_limit, counts, 1)
        volts = _previous_clip(volts * amp_gain, amp_limit, counts, 2)
        v_amp[k] = volts
        if k > 0 and abs(volts - previous) > max_step:
            max_step = abs(volts - previous)
        previous = volts
        m = volts * actuator_gain
        moment[k] = m
        for i in range(n_modes):
            f0 = gamma[i, 0, 0] * m
            f1 = gamma[i, 1, 0] * m
            for j in range(n_in):
                f0 += gamma[i, 0, j] * dist[k, j]
                f1 += gamma[i, 1, j] * dist[k, j]
            a0 = phi[i, 0, 0] * x[i, 0] + phi[i, 0, 1] * x[i, 1] + f0
            a1 = phi[i, 1, 0] * x[i, 0] + phi[i, 1, 1] * x[i, 1] + f1
            x[i, 0] = a0
            x[i, 1] = a1
    return max_step, x, xc
