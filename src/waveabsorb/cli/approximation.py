"""``waveabsorb approximation``: rational approximations of s^α and their error (Fig. 4)."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    force_option,
    json_option,
    out_option,
    parse_range,
    print_json,
    print_table,
)
from waveabsorb.cli.loop_options import band_option, order_option

_KEYS_HELP = """\b
JSON keys: alpha, band_rad_s, approximations (approximation, order,
max_magnitude_error_db, max_phase_error_deg); with --out also figures.
"""


@click.command(epilog=_KEYS_HELP)
@click.option("--alpha", type=float, default=0.5, show_default=True, help="Exponent α in (0, 1).")
@band_option()
@order_option()
@out_option("approximation.png")
@force_option("an existing approximation.png")
@json_option  # fmt: skip
def approximation(alpha, band, order, out_dir, force, as_json) -> None:
    """Magnitude (dB) and phase (deg) error of Oustaloup, refined Oustaloup and eq. 2.67."""
    from waveabsorb.controllers.fractional import compare_approximations
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import approximation_document
    from waveabsorb.report.study_figures import APPROXIMATION, approximation_png

    band_rad_s = parse_range(band, "--band", 2)
    if out_dir is not None:
        check_outputs(out_dir, (APPROXIMATION,), force)
    rows = compare_approximations(alpha, band_rad_s, order)
    document = approximation_document(alpha, band_rad_s, rows)
    if out_dir is not None:
        png = approximation_png(alpha, band_rad_s, rows)
        document["figures"] = write_outputs(out_dir, {APPROXIMATION: png}, force)
    if as_json:
        print_json(document)
        return
    print_table(
        f"Approximations of s^{alpha:g} over [{band_rad_s[0]:g}, {band_rad_s[1]:g}] rad/s",
        ["approximation", "order", "max_magnitude_error_db", "max_phase_error_deg"],
        [tuple(r.values()) for r in document["approximations"]],
    )
