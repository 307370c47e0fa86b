"""``waveabsorb exact``: the exact (non-truncated) beam against its FE model, open/closed loop."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    json_option,
    parse_range,
    print_json,
    print_table,
    write_outputs,
)

FIGURE = "exact_bode.png"


@click.command()
@config_argument
@click.option("--count", type=int, default=8, show_default=True, help="Number of modes.")
@click.option(
    "--gain",
    type=float,
    default=None,
    help="Close the loop with this gain factor (1 = κ√s) and report damping.",
)
@click.option(
    "--law",
    type=click.Choice(["sqrt", "sqrt-filter"]),
    default="sqrt",
    show_default=True,
    help="Control law of the closed loop.",
)
@click.option(
    "--cutoff",
    type=float,
    default=30.0,
    show_default=True,
    help="Low-pass cutoff (rad/s) of sqrt-filter.",
)
@click.option(
    "--approximation",
    type=click.Choice(["oustaloup", "refined-oustaloup", "thesis"]),
    default="oustaloup",
    show_default=True,
    help="Rational √s approximation.",
)
@click.option(
    "--order",
    type=int,
    default=6,
    show_default=True,
    help="Zero/pole pairs of the Oustaloup approximation.",
)
@click.option(
    "--band", default="0.1:1000", show_default=True, help="Approximation band LO:HI (rad/s)."
)
@click.option(
    "--out",
    "out_dir",
    default=None,
    help=f"Write {FIGURE} (exact vs truncated Bode) into this folder.",
)
@click.option("--force", is_flag=True, help="Overwrite an existing figure.")
@json_option
def exact(
    config: str | None,
    count: int,
    gain: float | None,
    law: str,
    cutoff: float,
    approximation: str,
    order: int,
    band: str,
    out_dir: str | None,
    force: bool,
    as_json: bool,
) -> None:
    """Exact natural frequencies of the beam in CONFIG, the error of its FE mesh, and with
    --gain the closed-loop damping of each mode: exact plant + ideal law, exact plant +
    rational approximation, truncated FE plant + rational approximation.

    The exact model treats every element as a uniform Euler–Bernoulli segment (no
    truncation); the FE model is the configured Hermite mesh (for the FSS beam, BEAM.M).
    Both use the same Rayleigh damping (fitted to the beam's ζ at modes 1 and 6).
    """
    from waveabsorb.config import load_study
    from waveabsorb.loop.truncation import truncation_report

    if count < 1:
        raise ValueError(f"--count must be a positive integer (got {count})")
    beam = load_study(config).beam
    control = None
    if gain is not None:
        from waveabsorb.controllers.laws import make_law

        control = make_law(
            beam,
            law,
            gain,
            cutoff_rad_s=cutoff,
            approximation=approximation,
            order=order,
            band_rad_s=parse_range(band, "--band", 2),
        )
    report = truncation_report(beam, count, control)
    payload = {
        "beam": beam.name,
        "frequencies_hz": report.frequencies_hz,
        "fe_frequencies_hz": report.fe_frequencies_hz,
        "relative_error": report.relative_error,
        "fe_mode": [int(k) or None for k in report.fe_mode],
        "fe_modes_retained": report.fe_modes_retained,
    }
    if control is not None:
        payload |= {
            "law": law,
            "gain": gain,
            "kappa_nm_s05_per_rad": control.kappa_nm_s05_per_rad,
            "cutoff_rad_s": control.cutoff_rad_s,
            "approximation": approximation,
            "controller_order": control.rational.order,
            "closed_loop": report.closed_loop_rows(),
        }
    if out_dir is not None:
        png = _bode_png(beam, report, control)
        payload["figures"] = write_outputs(out_dir, {FIGURE: png}, force)
    if as_json:
        print_json(payload)
        return
    _print(beam.name, payload, report)


def _bode_png(beam, report, control) -> bytes:
    """The exact vs truncated Bode figure as PNG bytes."""
    import numpy as np

    from waveabsorb.loop.truncation import comparison_responses
    from waveabsorb.report.figures import bode_figure

    omega_n = 2 * np.pi * report.frequencies_hz
    omega = np.logspace(np.log10(omega_n[0] / 5), np.log10(omega_n[-1] * 2), 4000)
    curves = comparison_responses(beam, omega, control, fe_modes=report.fe_modes_retained)
    title = f"{beam.name}: exact vs truncated (θ per N·m)"
    if control is not None:
        title += f", {control.law} gain {control.gain:g}"
    return bode_figure(omega, curves, title=title)


def _print(name: str, payload: dict, report) -> None:
    rows = [
        (k + 1, f, g, e)
        for k, (f, g, e) in enumerate(
            zip(payload["frequencies_hz"], payload["fe_frequencies_hz"], report.relative_error,
                strict=True)
        )
    ]  # fmt: skip
    print_table(
        f"Exact vs finite-element natural frequencies: {name}",
        ["mode", "frequency_hz", "fe_frequency_hz", "relative_error"],
        rows,
    )
    if "closed_loop" in payload:
        rows = [
            (r["mode"], r["frequency_hz"], r["damping_exact"], r["damping_rational"],
             r["damping_truncated"], r["fe_mode"] or "-")
            for r in payload["closed_loop"]
        ]  # fmt: skip
        print_table(
            f"Closed-loop damping, {payload['law']} gain {payload['gain']:g}",
            ["mode", "frequency_hz", "damping_exact", "damping_rational", "damping_truncated",
             "fe_mode"],
            rows,
        )  # fmt: skip
    if "figures" in payload:
        click.echo("figures: " + ", ".join(payload["figures"]))
