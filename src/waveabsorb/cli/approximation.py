"""``waveabsorb approximation``: rational approximations of s^α and their error (Fig. 4)."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    json_option,
    parse_range,
    print_json,
    print_table,
    write_outputs,
)


@click.command()
@click.option("--alpha", type=float, default=0.5, show_default=True, help="Exponent α in (0, 1).")
@click.option("--band", default="0.1:1000", show_default=True, help="Band LO:HI (rad/s).")
@click.option("--order", type=int, default=6, show_default=True, help="Zero/pole pairs.")
@click.option("--out", "out_dir", default=None, help="Write approximation.png into this folder.")
@click.option("--force", is_flag=True, help="Overwrite existing figures.")
@json_option  # fmt: skip
def approximation(alpha, band, order, out_dir, force, as_json) -> None:
    """Magnitude (dB) and phase (deg) error of Oustaloup, refined Oustaloup and eq. 2.67."""
    import numpy as np

    from waveabsorb.controllers import fractional

    low, high = parse_range(band, "--band", 2)
    candidates = [
        ("oustaloup", fractional.oustaloup(alpha, (low, high), order)),
        ("refined-oustaloup", fractional.oustaloup(alpha, (low, high), order, refined=True)),
    ]
    if alpha == 0.5:
        scaled = fractional.scale_to_centre(
            fractional.thesis_sqrt(), 0.5, fractional.THESIS_BAND_RAD_S
        )
        candidates.append(("thesis-eq-2.67-scaled", scaled))
    rows = []
    for name, tf in candidates:
        error = fractional.approximation_error(tf, alpha, (low, high))
        rows.append(
            {
                "approximation": name,
                "order": tf.order,
                "max_magnitude_error_db": error.max_magnitude_error_db,
                "max_phase_error_deg": error.max_phase_error_deg,
            }
        )
    payload = {"alpha": alpha, "band_rad_s": [low, high], "approximations": rows}
    if out_dir:
        from waveabsorb.report.figures import approximation_figure

        omega = np.logspace(np.log10(low) - 2, np.log10(high) + 2, 600)
        png = approximation_figure(
            omega,
            [(name, tf.frequency_response(omega)) for name, tf in candidates],
            alpha,
            title=f"Rational approximations of s^{alpha:g} (band {low:g}–{high:g} rad/s)",
        )
        payload["figures"] = write_outputs(out_dir, {"approximation.png": png}, force)
    if as_json:
        print_json(payload)
        return
    print_table(
        f"Approximations of s^{alpha:g} over [{low:g}, {high:g}] rad/s",
        ["approximation", "order", "max_magnitude_error_db", "max_phase_error_deg"],
        [tuple(r.values()) for r in rows],
    )
