"""``waveabsorb frf``: H1, coherence and modal fit of a measured input/output record."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    echo,
    force_option,
    json_option,
    out_option,
    parse_range,
    print_json,
    print_table,
    renamed_option,
)

_KEYS_HELP = """\b
JSON keys: file, input, output, sample_rate_hz, segment_s, segments, band_hz, modes (mode,
frequency_hz, damping_ratio, residue_real, residue_imag), mean_coherence_in_band,
fit_relative_error, residual_constant, residual_mass_line, stability (order, frequency_hz,
damping_ratio, stable), frequency_hz, h1_real, h1_imag, coherence, figures.
"""
FIGURE = "frf.png"
CHART = "stability.png"


@click.command(epilog=_KEYS_HELP)
@click.argument("record", type=click.Path(dir_okay=False, path_type=str), metavar="FILE.csv")
@click.option(
    "--input", "input_name", required=True, metavar="COL", help="Column of the excitation (force…)."
)
@click.option(
    "--output", "output_name", required=True, metavar="COL", help="Column of the response."
)
@click.option(
    "--segment-s", type=float, default=None, help="Welch segment (s) [default: record/8]."
)
@click.option(
    "--band-hz",
    "band",
    default=None,
    metavar="LO:HI",
    help="Fitted band LO:HI (Hz) [default: all].",
)
@renamed_option("--band", "--band-hz")
@click.option(
    "--modes", type=int, default=2, show_default=True,
    help="Modes N of the fit: the resonances in the band.",
)  # fmt: skip
@click.option(
    "--stability", "stability", type=int, default=None, metavar="N",
    help=f"Also fit 1…N pole pairs: a stability chart ({CHART} with --out, JSON 'stability').",
)  # fmt: skip
@out_option(f"{FIGURE} (and {CHART} with --stability)")
@force_option("figures already in --out")
@json_option  # fmt: skip
def frf(
    record, input_name, output_name, segment_s, band, modes, stability, out_dir, force, as_json
):
    """H1 frequency response and coherence (Welch), and natural frequencies, damping
    ratios and residues of the resonances in a band (least-squares pole-residue fit).
    FILE.csv has a header row; its first column is time (s)."""
    from waveabsorb.experiment.frf import estimate_frf, read_columns
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize_calibration import frf_document

    if input_name == output_name:  # H1 would be 1 at every frequency: no response measured
        raise click.UsageError(
            f"--input and --output name the same column {input_name!r}: the response of a "
            "column to itself is 1"
        )
    band_hz = parse_range(band, "--band-hz", 2) if band is not None else None
    names = [FIGURE] + ([CHART] if stability is not None else [])
    if out_dir is not None:
        check_outputs(out_dir, names, force)
    time_s, x, y = read_columns(record, (input_name, output_name))
    estimate = estimate_frf(
        time_s, x, y, segment_s=segment_s, band_hz=band_hz, modes=modes,
        names=(input_name, output_name), stability_orders=stability,
    )  # fmt: skip
    files = []
    if out_dir is not None:
        from waveabsorb.report.figures import frf_figure, stability_figure

        png = frf_figure(
            estimate.frequency_hz, estimate.h1, estimate.fitted, estimate.coherence,
            title=f"{output_name}/{input_name}: H1 and modal fit",
            modes_hz=[m.frequency_hz for m in estimate.modes],
        )  # fmt: skip
        pngs = {FIGURE: png}
        if stability is not None:
            pngs[CHART] = stability_figure(
                estimate.frequency_hz, estimate.h1,
                [(o.order, o.frequency_hz, o.stable) for o in estimate.stability],
                title=f"{output_name}/{input_name}: stability chart",
            )  # fmt: skip
        files = write_outputs(out_dir, pngs, force)
    if as_json:
        print_json(frf_document(record, estimate, files))
        return
    print_table(
        f"Modes of {output_name}/{input_name} in {estimate.band_hz[0]:g}–"
        f"{estimate.band_hz[1]:g} Hz ({estimate.segments} segments of {estimate.segment_s:g} s)",
        ["mode", "frequency_hz", "damping_ratio", "residue_real", "residue_imag"],
        [(m.mode, m.frequency_hz, m.damping_ratio, m.residue_real, m.residue_imag)
         for m in estimate.modes],
    )  # fmt: skip
    echo(
        f"mean coherence in band {estimate.mean_coherence_in_band:.3f}, fit error "
        f"{estimate.fit_relative_error:.3g}" + (f"; figure: {', '.join(files)}" if files else "")
    )
