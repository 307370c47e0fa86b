"""The noncollocated junction: actuator at the root station, sensor a distance ``d`` outboard.

The thesis (Ch. V) treats the FSS patch's sensor and actuator, whose centres are
:data:`FSS_SENSOR_OFFSET_M` apart, as collocated. Here the actuator keeps acting through the
junction's boundary rows at ``x = 0`` and the wave amplitudes ``a`` (incoming) and ``b``
(outgoing) stay referred to ``x = 0``, so ``S`` and ``B`` are those of the collocated
junction; the sensor reads the state at ``x = d`` instead, carried there by the propagation
``V(d) = e^{Ā d} V(0)`` of :func:`~waveabsorb.waves.basis.propagation_matrix`::

    y = C_d · P · e^{Ā d} · [a; b],   b = S a + B u
    T = C_d P e^{Ā d} [I; S],         G = C_d P e^{Ā d} [0; B]

(``C_d`` the sensor rows, divided by ``s`` for displacement-type sensors). With ``d = 0``
this is :func:`~waveabsorb.waves.junction.four_block` exactly. The test suite checks it
against a direct boundary-value solution (the ODE's matrix exponential, the boundary rows
and the incoming amplitudes solved together) at many complex ``s``.

:func:`offset_analysis` applies the collocated design κ√s to the offset sensor and finds the
frequency above which the junction reflects more power than arrives (``|r| > 1``): there the
"absorber" feeds the waves, and a lightly damped mode in that band is driven unstable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb.waves.basis import WaveMedium, check_s, propagation_matrix, wave_basis
from waveabsorb.waves.junction import FourBlock, Junction, four_block

FSS_SENSOR_OFFSET_M = 1.96 * 0.0254
"""Distance (m) between the centres of the FSS patch's sensor and actuator (1.96 in)."""


def check_offset(offset_m: float, element_length_m: float | None = None) -> float:
    """A sensor offset (m): finite, ≥ 0 and, if given, not longer than the patch element."""
    if isinstance(offset_m, bool) or not isinstance(offset_m, int | float | np.floating):
        raise ValueError(f"sensor_offset_m must be a number (got {offset_m!r})")
    value = float(offset_m)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"sensor_offset_m must be finite and non-negative (got {offset_m!r})")
    if element_length_m is not None and value > element_length_m:
        raise ValueError(
            f"sensor_offset_m = {value:g} m is longer than the patch element "
            f"({element_length_m:g} m): the sensor must sit on the element the actuator drives"
        )
    return value


def offset_four_block(
    junction: Junction, s: complex | np.ndarray, medium: WaveMedium, offset_m: float
) -> FourBlock:
    """Four-block matrices with the sensors ``offset_m`` (m) outboard of the actuator.

    Parameters
    ----------
    junction
        The collocated junction (boundary rows, actuators and sensor rows).
    s
        Laplace variables (rad/s), ``(n,)``.
    medium
        EI and ρA.
    offset_m
        Sensor station ``d ≥ 0`` (m); 0 is the collocated junction.

    Returns
    -------
    FourBlock
        ``S, B`` as collocated; ``T, G`` of the sensor at ``x = d`` (module docstring).
    """
    d = check_offset(offset_m)
    blocks = four_block(junction, s, medium)
    if d == 0.0:
        return blocks
    s = check_s(s)
    carried = wave_basis(s, medium) @ propagation_matrix(s, d, medium)  # Y(d) = P e^{Ād} V(0)
    integrate = np.where(
        np.asarray(junction.integrated, dtype=bool)[None, :], 1.0 / s[:, None], 1.0
    )
    rows = (integrate[:, :, None] * junction.sensor_rows[None, :, :]) @ carried
    incoming, outgoing = rows[:, :, :2], rows[:, :, 2:]
    return FourBlock(
        s=blocks.s,
        S=blocks.S,
        B=blocks.B,
        T=incoming + outgoing @ blocks.S,
        G=outgoing @ blocks.B,
    )


@dataclass(frozen=True)
class OffsetAnalysis:
    """What the collocated κ√s does when the sensor really sits ``offset_m`` outboard.

    Attributes
    ----------
    offset_m
        Sensor offset (m).
    omega_rad_s
        Analysis grid (rad/s), ``(n,)``.
    reflection_collocated, reflection_offset
        Power-wave reflection ``r(ω)`` with the sensor collocated and offset, ``(n,)``.
    sensor_phase_deg
        Phase (deg) of the offset loop's actuator-to-sensor response ``G`` relative to the
        collocated one's (first actuator and sensor): the lag the propagation over ``d``
        adds to the loop, ``(n,)``. (The response to an incoming wave with the actuator off
        is a standing wave, real up to sign: it carries no such phase.)
    active_frequency_hz
        Lowest grid frequency (Hz) where ``|r| > 1`` (the junction puts power into the
        waves), refined between grid points; ``None`` if it absorbs on the whole grid.
    phase_at_active_deg
        ``sensor_phase_deg`` there (``None`` with no such frequency).
    """

    offset_m: float
    omega_rad_s: np.ndarray
    reflection_collocated: np.ndarray
    reflection_offset: np.ndarray
    sensor_phase_deg: np.ndarray
    active_frequency_hz: float | None
    phase_at_active_deg: float | None


def offset_analysis(
    junction: Junction,
    medium: WaveMedium,
    kappa: float,
    offset_m: float,
    omega_rad_s: np.ndarray,
) -> OffsetAnalysis:
    """Apply the collocated ``C = κ√s`` to the offset sensor; find where it turns active.

    Parameters
    ----------
    junction
        A one-actuator, one-sensor junction (e.g. the thesis junction).
    medium
        EI and ρA.
    kappa
        Gain of ``C(s) = κ√s`` (N·m·s^½/rad for a moment from an angle).
    offset_m
        Sensor offset (m), > 0 for anything to change.
    omega_rad_s
        Increasing positive grid (rad/s), ``(n,)``.
    """
    from scipy.optimize import brentq

    from waveabsorb.waves.design import check_omega
    from waveabsorb.waves.power import half_differentiator, reflection_coefficient

    omega = check_omega(omega_rad_s)
    if np.any(np.diff(omega) <= 0):
        raise ValueError("omega_rad_s must be increasing")
    d = check_offset(offset_m)
    controller = half_differentiator(kappa)
    r0 = reflection_coefficient(junction, medium, omega, controller)
    r1 = reflection_coefficient(junction, medium, omega, controller, offset_m=d)
    s = 1j * omega
    g0 = four_block(junction, s, medium).G[:, 0, 0]
    g1 = offset_four_block(junction, s, medium, d).G[:, 0, 0]
    phase = np.degrees(np.unwrap(np.angle(g1 / g0)))
    excess = np.abs(r1) - 1.0
    active = np.flatnonzero(excess > 0.0)
    if active.size == 0:
        return OffsetAnalysis(d, omega, r0, r1, phase, None, None)
    i = int(active[0])
    if i == 0:
        w = float(omega[0])
    else:

        def gap(x: float) -> float:
            return float(np.abs(reflection_coefficient(junction, medium, x, controller,
                                                       offset_m=d)[0]) - 1.0)  # fmt: skip

        w = brentq(gap, float(omega[i - 1]), float(omega[i]), xtol=1e-10, rtol=1e-12)
    phase_w = float(np.interp(w, omega, phase))
    return OffsetAnalysis(d, omega, r0, r1, phase, w / (2 * math.pi), phase_w)
