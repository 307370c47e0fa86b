"""``waveabsorb exact``: the exact (non-truncated) beam against its FE model, open/closed loop."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    echo,
    force_option,
    json_option,
    out_option,
    parse_range,
    print_json,
    print_table,
)
from waveabsorb.cli.loop_options import (
    approximation_option,
    band_option,
    cutoff_option,
    law_option,
    order_option,
)
from waveabsorb.cli.structure import deck_options
from waveabsorb.controllers.laws import SQRT_LAWS

_KEYS_HELP = """\b
JSON keys: beam, frequencies_hz (exact), fe_frequencies_hz, relative_error, fe_mode (the FE
mode of the same shape, by MAC), fe_modes_retained; with --gain also law, gain,
kappa_nm_s05_per_rad, cutoff_rad_s, approximation, controller_order and closed_loop rows
(mode, frequency_hz, damping_exact, damping_rational, damping_truncated,
frequency_rational_hz, frequency_truncated_hz, open_loop_frequency_hz, open_loop_damping,
fe_mode, residual_exact, residual_rational); with --out also figures.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option("--count", type=int, default=8, show_default=True, help="Number of modes.")
@click.option(
    "--gain",
    type=float,
    default=None,
    help="Gain factor (1 = κ√s): close the loop with it and report the damping of each mode "
    "[default: open loop only].",
)
@law_option(SQRT_LAWS, "Control law of the closed loop (the √s laws).")
@cutoff_option()
@approximation_option()
@order_option()
@band_option()
@out_option("exact_bode.png (exact vs truncated Bode)")
@force_option("an existing figure")
@deck_options()
@json_option
def exact(config, count, gain, law, cutoff, approximation, order, band, out_dir, force, as_json):
    """Exact natural frequencies of the beam in CONFIG, the error of its FE mesh, and with
    --gain the closed-loop damping of each mode: exact plant + ideal law, exact plant +
    rational approximation, truncated FE plant + rational approximation.

    The exact model treats every element as a uniform Euler–Bernoulli segment (no
    truncation); the FE model is the configured Hermite mesh (for the FSS beam, BEAM.M).
    Both use the same Rayleigh damping (fitted to the beam's ζ at modes 1 and 6).
    """
    from waveabsorb.cli.structure import refuse_beam_options, structure_of

    structure = structure_of(config)
    if structure is not None:  # a [structure] config: frames and trusses
        from waveabsorb.cli.structure import modes_command

        refuse_beam_options(("count", "as_json"))
        return modes_command(structure, count, as_json)
    from waveabsorb.config import load_study
    from waveabsorb.loop.truncation import truncation_report
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import exact_document
    from waveabsorb.report.study_figures import EXACT_BODE, exact_bode_png

    band_rad_s = parse_range(band, "--band", 2)
    if out_dir is not None:
        check_outputs(out_dir, (EXACT_BODE,), force)
    beam = load_study(config).beam
    control = None
    if gain is not None:
        from waveabsorb.controllers.laws import make_law

        control = make_law(
            beam,
            law,
            cutoff_rad_s=cutoff,
            approximation=approximation,
            order=order,
            band_rad_s=band_rad_s,
        )
    report = truncation_report(beam, count, control, 1.0 if gain is None else gain)
    document = exact_document(report)
    if out_dir is not None:
        document["figures"] = write_outputs(
            out_dir, {EXACT_BODE: exact_bode_png(beam, report)}, force
        )
    if as_json:
        print_json(document)
        return
    _print(report, document.get("figures"))


def _print(report, figures: list[str] | None) -> None:
    import numpy as np

    rows = [
        (k + 1, f, g, e)
        for k, (f, g, e) in enumerate(
            zip(report.frequencies_hz, report.fe_frequencies_hz, report.relative_error,
                strict=True)
        )
    ]  # fmt: skip
    print_table(
        f"Exact vs finite-element natural frequencies: {report.beam_name}",
        ["mode", "frequency_hz", "fe_frequency_hz", "relative_error"],
        rows,
    )
    if report.law is not None:

        def zeta(poles):
            return -poles.real / np.abs(poles)

        rows = [
            (k + 1, abs(a) / (2 * np.pi), za, zb, zc, int(m) or "-")
            for k, (a, za, zb, zc, m) in enumerate(
                zip(report.poles_exact, zeta(report.poles_exact), zeta(report.poles_rational),
                    zeta(report.poles_truncated), report.fe_mode, strict=True)
            )
        ]  # fmt: skip
        print_table(
            f"Closed-loop damping, {report.law.law} gain {report.gain:g}",
            ["mode", "frequency_hz", "damping_exact", "damping_rational", "damping_truncated",
             "fe_mode"],
            rows,
        )  # fmt: skip
    if figures:
        echo("figures: " + ", ".join(figures))
