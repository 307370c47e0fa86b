"""The root-junction design of a beam in one call: H∞ gain, optimum, power fractions.

This is what ``waveabsorb design`` prints and ``waveabsorb run`` summarizes.
"""

from __future__ import annotations

import numpy as np

from waveabsorb.beam.description import Beam
from waveabsorb.waves.basis import WaveMedium
from waveabsorb.waves.design import hinf_design
from waveabsorb.waves.gain import KH_BEAM_M, kappa_hinf
from waveabsorb.waves.junction import root_junction
from waveabsorb.waves.power import absorbed_fraction, power_optimal_gain

MAX_POINTS = 1000
"""Design frequencies accepted (each is one small optimization)."""


def root_design_summary(
    beam: Beam, *, fmin_hz: float = 0.1, fmax_hz: float = 1000.0, points: int = 21
) -> dict:
    """Design the controller at the beam's root junction over a log grid of frequencies.

    Returns
    -------
    dict
        ``kappa_hinf`` (N·m·s^½/rad), ``kappa_hinf_closed_form``, ``controller_exponent``,
        ``x_opt``, ``sigma_min``, ``absorbed_fraction_hinf``, ``kappa_power``
        (N·m·s^½/rad), ``absorbed_fraction_power``, ``kappa_power_over_kappa_hinf``,
        ``kh_beam_m`` (N·m·s^½/rad), ``kh_relative_difference``, and the grid.
    """
    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise ValueError(f"--points must be at least 1 (got {points}): the frequency grid is empty")
    if points > MAX_POINTS:
        raise ValueError(f"--points must be at most {MAX_POINTS} (got {points})")
    if not (0.0 < fmin_hz <= fmax_hz):
        raise ValueError(f"need 0 < --fmin-hz <= --fmax-hz (got {fmin_hz}, {fmax_hz})")
    medium = WaveMedium.from_beam(beam)
    junction = root_junction(beam.root)
    omega = 2.0 * np.pi * np.geomspace(fmin_hz, fmax_hz, points)
    result = hinf_design(junction, medium, omega)
    exponent = 0.5 if points < 2 else float(result.exponent[0, 0])
    if points < 2:
        kappa = float((result.controller[0, 0, 0] / np.sqrt(1j * omega[0])).real)
    else:
        kappa = float(result.coefficient[0, 0])

    def family(z: np.ndarray) -> np.ndarray:
        return np.asarray(z, dtype=complex) ** exponent

    fraction_hinf = absorbed_fraction(junction, medium, omega, lambda z: kappa * family(z))
    power = power_optimal_gain(junction, medium, omega, family)
    closed_form = kappa_hinf(beam) if beam.root in ("clamped", "pinned", "hub") else None
    payload = {
        "beam": beam.name,
        "junction": junction.name,
        "frequency_min_hz": fmin_hz,
        "frequency_max_hz": fmax_hz,
        "points": points,
        "kappa_hinf": kappa,
        "kappa_hinf_closed_form": closed_form,
        "controller_exponent": exponent,
        "x_opt": float(np.median(result.loop_gain[:, 0, 0].real)),
        "sigma_min": result.sigma_max,
        "absorbed_fraction_hinf": float(np.min(fraction_hinf)),
        "kappa_power": power.kappa,
        "absorbed_fraction_power": power.worst_fraction,
        "kappa_power_over_kappa_hinf": power.kappa / kappa,
        "kh_beam_m": KH_BEAM_M,
        "kh_relative_difference": (kappa - KH_BEAM_M) / KH_BEAM_M,
    }
    return payload
