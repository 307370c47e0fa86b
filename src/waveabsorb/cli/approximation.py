"""``waveabsorb approximation``: rational approximations of s^α and their error (Fig. 4)."""

from __future__ import annotations

import click

from waveabsorb.cli.common import json_option, parse_range, print_json, print_table
from waveabsorb.controllers.fractional import DEFAULT_BAND_RAD_S, DEFAULT_ORDER

_KEYS_HELP = """\b
JSON keys: alpha, band_rad_s, approximations (approximation, order,
max_magnitude_error_db, max_phase_error_deg); with --out also figures.
"""


@click.command(epilog=_KEYS_HELP)
@click.option("--alpha", type=float, default=0.5, show_default=True, help="Exponent α in (0, 1).")
@click.option(
    "--band",
    default=f"{DEFAULT_BAND_RAD_S[0]:g}:{DEFAULT_BAND_RAD_S[1]:g}",
    show_default=True,
    help="Band LO:HI (rad/s).",
)
@click.option(
    "--order", type=int, default=DEFAULT_ORDER, show_default=True, help="Zero/pole pairs."
)
@click.option("--out", "out_dir", default=None, help="Write approximation.png into this folder.")
@click.option("--force", is_flag=True, help="Overwrite existing figures.")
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
