"""``waveabsorb design``: the H∞ wave-absorbing gain at the beam root, and the power optimum."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table
from waveabsorb.waves.summary import (
    DEFAULT_FMAX_HZ,
    DEFAULT_FMIN_HZ,
    DEFAULT_POINTS,
    METHODS,
)

_KEYS_HELP = """\b
JSON keys (dimensionless unless a unit is given):
  beam, junction, frequency_min_hz, frequency_max_hz, points   the design grid
  method                          closed-form (eq. 2.66, evaluated on the grid) or numerical
  kappa_hinf                      H∞ gain κ of M = −κ√s θ (N·m·s^½/rad)
  kappa_hinf_closed_form          (√2/3)(EI)^¾(ρA)^¼, eq. 2.66 (N·m·s^½/rad)
  controller_exponent             α of C = κ s^α (½ for a moment actuator)
  x_opt                           loop gain X (eq. 2.57; ½ for the thesis junction)
  sigma_min                       sup over ω of σ̄(S_cl) (1/√2 for the thesis junction)
  absorbed_fraction_hinf          incident power absorbed with κ_hinf (worst over the grid)
  kappa_power                     gain maximizing the absorbed fraction (N·m·s^½/rad)
  absorbed_fraction_power         fraction absorbed at kappa_power
  kappa_power_over_kappa_hinf     their ratio (3 for the thesis junction)
  kh_beam_m                       BEAM.M's kh = 0.182926 (N·m·s^½/rad)
  kh_relative_difference          (kappa_hinf − kh)/kh
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option(
    "--fmin-hz",
    type=float,
    default=DEFAULT_FMIN_HZ,
    show_default=True,
    help="Lowest design frequency (Hz).",
)
@click.option(
    "--fmax-hz",
    type=float,
    default=DEFAULT_FMAX_HZ,
    show_default=True,
    help="Highest design frequency (Hz).",
)
@click.option(
    "--points",
    type=int,
    default=DEFAULT_POINTS,
    show_default=True,
    help="Design frequencies (log-spaced).",
)
@click.option(
    "--method",
    type=click.Choice(METHODS),
    default="auto",
    show_default=True,
    help="auto: the closed form where the junction has one, else the numerical design.",
)
@json_option
def design(config, fmin_hz, fmax_hz, points, method, as_json) -> None:
    """H∞ wave-absorbing design at the root of the beam in CONFIG (default: the FSS beam).

    A clamped, pinned or hub root with the root moment actuator is the thesis junction
    (closed form, eq. 2.66); a free root is driven by the moment alone; a guided root holds
    the rotation, so a moment actuator cannot act there (error).
    """
    from waveabsorb.cli.structure import refuse_beam_options, structure_of

    structure = structure_of(config)
    if structure is not None:  # a [structure] config: one design per controlled joint
        from waveabsorb.cli.structure import design_command, typed

        refuse_beam_options(("fmin_hz", "fmax_hz", "as_json"))
        return design_command(structure, (typed("fmin_hz"), typed("fmax_hz")), as_json)
    from waveabsorb.config import load_study
    from waveabsorb.report.serialize import design_document
    from waveabsorb.waves.summary import root_design

    beam = load_study(config).beam
    result = root_design(beam, fmin_hz=fmin_hz, fmax_hz=fmax_hz, points=points, method=method)
    document = design_document(result)
    if as_json:
        print_json(document)
        return
    rows = [(key, "—" if value is None else value) for key, value in document.items()]
    print_table(f"H∞ wave-absorbing design: {beam.name}", ["quantity", "value"], rows)
