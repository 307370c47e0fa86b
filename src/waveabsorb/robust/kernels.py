"""The compiled loop response a campaign's gain margins read (importing this module loads
Numba).

A campaign spends most of each design in its gain margin: the loop gain L = C·G at the
6000 points of :func:`~waveabsorb.loop.frequency.search_grid`, then at the crossings'
refinement steps. NumPy evaluates the modal sum through a dozen (points × modes)
temporaries; one compiled pass over the points, modes and controller roots computes the
same sums in the same order without them (about 8× less time for the grid). The margins
themselves come from the library's :func:`~waveabsorb.loop.frequency.margins_of`, so a
campaign and ``waveabsorb loop`` find the same crossings.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _sampled_loop_gain(omega, dt, p11, p12, p21, p22, slope, offset, d, zeros, poles, k):
    # The modal sum in real arithmetic, num·conj(det)/|det|², so the mode loop vectorizes;
    # NumPy's complex division (the reference) scales for overflow, which a unit-circle z
    # and a stable Φ never need.
    out = np.empty(omega.size, dtype=np.complex128)
    q = p12 * p21
    for i in range(omega.size):
        x, y = np.cos(omega[i] * dt), np.sin(omega[i] * dt)
        re, im = 0.0, 0.0
        for m in range(p11.size):
            ar, br = x - p11[m], x - p22[m]
            det_re = ar * br - y * y - q[m]
            det_im = y * (ar + br)
            num_re, num_im = slope[m] * x + offset[m], slope[m] * y
            scale = 1.0 / (det_re * det_re + det_im * det_im)
            re += (num_re * det_re + num_im * det_im) * scale
            im += (num_im * det_re - num_re * det_im) * scale
        # The controller as one quotient of its factors' products (one complex division,
        # not one per pole): on the unit circle each factor of a sampled controller is
        # at most |z| + |root|, far from overflow.
        z = complex(x, y)
        num, den = k + 0.0j, 1.0 + 0.0j
        for zero in zeros:
            num *= z - zero
        for pole in poles:
            den *= z - pole
        out[i] = num * complex(re + d.real, im + d.imag) / den
    return out


def loop_gain_function(plant, controller):
    """``gain(omega_rad_s) -> L(e^{jωT})`` for a sampled SISO modal plant and a discrete
    controller, compiled; any other loop gets :func:`~waveabsorb.loop.frequency.loop_gain`.

    Parameters
    ----------
    plant
        A :class:`~waveabsorb.plant.sampled.DiscreteModalPlant` (or any plant).
    controller
        A :class:`~waveabsorb.controllers.zpk.Zpk`.

    Returns
    -------
    callable
        Maps a float array of frequencies (rad/s) to the complex loop gain, same shape.
    """
    from waveabsorb.loop.frequency import loop_gain

    sections = getattr(plant, "siso_sections", None)
    if sections is None or controller.dt is None or controller.dt != plant.dt:
        return lambda omega: loop_gain(plant, controller, omega)
    d = complex(plant.feedthrough[0, 0])
    zeros = np.asarray(controller.zeros, dtype=np.complex128)
    poles = np.asarray(controller.poles, dtype=np.complex128)

    def gain(omega):
        omega = np.ascontiguousarray(omega, dtype=float)
        return _sampled_loop_gain(omega, plant.dt, *sections, d, zeros, poles, controller.gain)

    return gain
