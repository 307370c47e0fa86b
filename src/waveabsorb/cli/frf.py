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
@click.argument("record", type=click.Path(dir_okay=False, path_type=str), metavar="FILE")
@click.option(
    "--input", "input_name", default=None, metavar="COL",
    help="Column of the excitation (force…); a UFF file's reference point NODE:DIR.",
)  # fmt: skip
@click.option(
    "--output", "output_name", default=None, metavar="COL",
    help="Column of the response; a UFF file's response point NODE:DIR.",
)  # fmt: skip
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
    FILE is a CSV record with a header row, its first column time (s), --input and
    --output naming its columns; or a UFF file (.uff, .unv) of measured FRFs (dataset 58),
    fitted as given, --input/--output choosing one by its points."""
    from waveabsorb.experiment.frf import estimate_frf, read_columns
    from waveabsorb.io.modal_files import is_modal_file
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize_calibration import frf_document

    uff = is_modal_file(record) and not record.lower().endswith(".csv")
    if not uff and (input_name is None or output_name is None):
        raise click.UsageError("a CSV record needs --input and --output (its columns)")
    if input_name == output_name and not uff:  # H1 would be 1: no response measured
        raise click.UsageError(
            f"--input and --output name the same column {input_name!r}: the response of a "
            "column to itself is 1"
        )
    band_hz = parse_range(band, "--band-hz", 2) if band is not None else None
    names = [FIGURE] + ([CHART] if stability is not None else [])
    if out_dir is not None:
        check_outputs(out_dir, names, force)
    if uff:
        from waveabsorb.experiment.frf_given import fit_given_frf
        from waveabsorb.io.modal_files import read_uff_frf

        if segment_s is not None:
            raise click.UsageError("--segment-s is the Welch segment of a time record; a UFF "
                                   "file's FRF is fitted as given")  # fmt: skip
        frequency, response, input_name, output_name = read_uff_frf(record, input_name, output_name)
        estimate = fit_given_frf(frequency, response, band_hz=band_hz, modes=modes,
                                 names=(input_name, output_name),
                                 stability_orders=stability)  # fmt: skip
    else:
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
    how = (
        "(the FRF as given)"
        if uff
        else (f"({estimate.segments} segments of {estimate.segment_s:g} s)")
    )
    print_table(
        f"Modes of {output_name}/{input_name} in {estimate.band_hz[0]:g}–"
        f"{estimate.band_hz[1]:g} Hz {how}",
        ["mode", "frequency_hz", "damping_ratio", "residue_real", "residue_imag"],
        [(m.mode, m.frequency_hz, m.damping_ratio, m.residue_real, m.residue_imag)
         for m in estimate.modes],
    )  # fmt: skip
    echo(
        f"mean coherence in band {estimate.mean_coherence_in_band:.3f}, fit error "
        f"{estimate.fit_relative_error:.3g}" + (f"; figure: {', '.join(files)}" if files else "")
    )
