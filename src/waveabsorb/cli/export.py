"""``waveabsorb export``: the loop's digital controller as C99, JSON or Python."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    echo,
    force_option,
    json_option,
    out_option,
    print_json,
    print_table,
)
from waveabsorb.cli.loop_options import law_options
from waveabsorb.export.quantize import PRECISIONS
from waveabsorb.export.targets import TARGETS, check_options


def _limit_rows(report) -> list[tuple]:
    rows = []
    if report.precision == "q31":
        rows.append(("zero input leaves |output| at most (LSB)", "", report.zero_input_residue_lsb))
    if report.limit_applied is not None:
        rows += [
            ("output limit applied", "", report.limit_applied),
            ("anti-windup contraction rho", "", report.antiwindup_contraction),
            ("recovery: samples per decade", "", report.recovery_samples_per_decade),
        ]
    return rows


_KEYS_HELP = """\b
JSON keys: target, precision, files, sections, sample_period_s, input_unit, output_unit,
saturation, input_range, test_vector (input, output), quantization (max_pole_shift, max_zero_shift,
max_pole_radius, max_magnitude_error_db, controller_stable, loop_stable_design,
loop_stable, mode1_damping_design, mode1_damping, arithmetic_error_bound,
zero_input_residue_lsb, output_bound, limit_applied, antiwindup_contraction,
recovery_samples_per_decade).
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@law_options
@click.option(
    "--target", type=click.Choice(TARGETS), default="c", show_default=True, help="What to write."
)
@click.option(
    "--precision",
    type=click.Choice(PRECISIONS),
    default="float64",
    show_default=True,
    help="Arithmetic of the target.",
)
@click.option(
    "--saturation-v",
    "saturation",
    type=float,
    default=None,
    help="Output limit ± (output units; volts with --transducers), with anti-windup.",
)
@click.option(
    "--transducers",
    is_flag=True,
    help="Sensor volts in, actuator volts out (the beam's patch gains) instead of rad, N·m.",
)
@click.option(
    "--input-range",
    type=float,
    default=None,
    help="Input range ± (input units): inputs beyond are clipped; q31's full scale "
    "[default: the ±10 V A/D].",
)
@click.option(
    "--name",
    default=None,
    metavar="NAME",
    help="Symbol prefix and file name [default: the beam's].",
)
@out_option("the exported files", writes=True)
@force_option(
    "files already in --out, and export a loop that is unstable (as designed or as stored)"
)
@json_option
def export(
    config, settings, target, precision, saturation, transducers, input_range, name, out_dir,
    force, as_json,
) -> None:  # fmt: skip
    """Export the discrete controller of the loop (law, √s approximation, filter, gain)
    as second-order sections, with a quantization report and a test vector."""
    from waveabsorb.cli.controller_plant import loop_plant
    from waveabsorb.export.targets import export_controller
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import export_document

    if settings.dt is None:
        raise click.UsageError("export needs a sampled loop (drop --continuous)")
    check_options(saturation=saturation, input_range=input_range, precision=precision,
                  name=name, target=target)  # fmt: skip
    beam, settings = loop_plant(config, settings, command="export")  # a controller file's plant
    exported = export_controller(
        beam, settings, target=target, precision=precision, saturation=saturation,
        transducers=transducers, input_range=input_range, name=name,
    )  # fmt: skip
    check_outputs(out_dir, exported.files, force)
    report = exported.report
    if not report.loop_stable_design and not force:
        raise ValueError(
            f"the loop is unstable as designed (law {settings.law}, gain {settings.gain:g}, "
            f"T = {settings.dt:g} s"
            + (f", computation delay {settings.delay_s:g} s" if settings.delay_s else "")
            + "), before any quantization: its controller would drive the "
            "structure unstable; pass --force to export it anyway"
        )
    if report.verdict_changed and not force:
        what = (
            "the stored controller is unstable"
            if not report.controller_stable
            else "the loop turns unstable"
        )
        raise ValueError(
            f"precision {precision}: {what} with the coefficients as stored (largest pole "
            f"|z| = {report.max_pole_radius:.9g}); export in a wider precision, or pass --force"
        )
    written = write_outputs(out_dir, exported.files, force)
    if as_json:
        print_json(export_document(exported) | {"files": written})
        return
    print_table(
        f"Quantization report, {precision}",
        ["quantity", "design", "stored"],
        [
            ("loop stable", report.loop_stable_design, report.loop_stable),
            ("mode-1 damping ratio", report.mode1_damping_design, report.mode1_damping),
            ("largest pole |z|", "", report.max_pole_radius),
            ("largest pole shift", "", report.max_pole_shift),
            ("largest zero shift", "", report.max_zero_shift),
            ("worst magnitude error (dB)", "", report.max_magnitude_error_db),
            ("arithmetic rounding, at most (output units)", "", report.arithmetic_error_bound),
            ("largest |output| for inputs in range", "", report.output_bound),
            *_limit_rows(report),
        ],
    )
    echo("files: " + ", ".join(written))
