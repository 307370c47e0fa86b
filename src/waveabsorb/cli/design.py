"""``waveabsorb design``: the H∞ wave-absorbing gain at the beam root, and the power optimum."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table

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
    from waveabsorb.config import load_study
    from waveabsorb.waves.summary import root_design_summary

    beam = load_study(config).beam
    payload = root_design_summary(beam, fmin_hz=fmin_hz, fmax_hz=fmax_hz, points=points)
    if as_json:
        print_json(payload)
        return
    rows = [(key, "—" if value is None else value) for key, value in payload.items()]
    print_table(f"H∞ wave-absorbing design: {beam.name}", ["quantity", "value"], rows)
