"""``waveabsorb design``: the H∞ wave-absorbing gain at the beam root, and the power optimum."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table

#: BEAM.M's hard-coded gain (Strong 1994, Appendix A), N·m·s^½/rad.
KH_BEAM_M = 0.182926

_KEYS_HELP = """\b
Keys (dimensionless unless a unit is given):
  kappa_hinf                      numerical H∞ gain κ of M = −κ√s θ (N·m·s^½/rad)
  kappa_hinf_closed_form          (√2/3)(EI)^¾(ρA)^¼, eq. 2.66 (N·m·s^½/rad)
  controller_exponent             fitted α of C = κ s^α (½ for a moment actuator)
  x_opt                           optimal loop gain X (eq. 2.57; ½ for the thesis junction)
  sigma_min                       min over H of sup_ω σ̄(S_cl) (1/√2 for the thesis junction)
  absorbed_fraction_hinf          incident power absorbed with κ_hinf (worst over the band)
  kappa_power                     gain maximizing the absorbed fraction (N·m·s^½/rad)
  absorbed_fraction_power         fraction absorbed at kappa_power
  kh_beam_m                       BEAM.M's kh = 0.182926 (N·m·s^½/rad)
  kh_relative_difference          (kappa_hinf − kh)/kh
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option(
    "--fmin-hz", type=float, default=0.1, show_default=True, help="Lowest design frequency."
)
@click.option(
    "--fmax-hz", type=float, default=1000.0, show_default=True, help="Highest design frequency."
)
@click.option(
    "--points", type=int, default=21, show_default=True, help="Design frequencies (log-spaced)."
)
@json_option
def design(config: str | None, fmin_hz: float, fmax_hz: float, points: int, as_json: bool) -> None:
    """H∞ wave-absorbing design at the root of the beam in CONFIG (default: the FSS beam).

    A clamped or pinned root with the root moment actuator is the thesis junction (pinned root
    driven by the moment); a free root is driven by the moment alone; a guided root holds the
    rotation, so a moment actuator cannot act there (error).
    """
    import numpy as np

    from waveabsorb.config import load_study
    from waveabsorb.waves import (
        WaveMedium,
        hinf_design,
        kappa_hinf,
        power_optimal_gain,
        root_junction,
    )
    from waveabsorb.waves.power import absorbed_fraction

    if points < 1:
        raise ValueError(f"--points must be at least 1 (got {points}): the frequency grid is empty")
    if not (0.0 < fmin_hz <= fmax_hz):
        raise ValueError(f"need 0 < --fmin-hz <= --fmax-hz (got {fmin_hz}, {fmax_hz})")
    beam = load_study(config).beam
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
    closed_form = kappa_hinf(beam) if beam.root in ("clamped", "pinned") else None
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
    if as_json:
        print_json(payload)
        return
    rows = [(key, "—" if value is None else value) for key, value in payload.items()]
    print_table(f"H∞ wave-absorbing design: {beam.name}", ["quantity", "value"], rows)
