"""``waveabsorb identify``: frequency and damping ratio of a measured free decay."""

from __future__ import annotations

import click

from waveabsorb.cli.common import json_option, print_json, print_table

_KEYS_HELP = """\b
JSON keys: file, frequency_hz, damping_ratio_log_decrement, damping_ratio_envelope,
decay_rate_per_s (1/s), initial_amplitude (the signal's unit), peaks_used, samples,
highpass_hz.
"""


@click.command(epilog=_KEYS_HELP)
@click.argument("record", type=click.Path(dir_okay=False, path_type=str), metavar="FILE.csv")
@click.option(
    "--mode-hz",
    type=float,
    default=None,
    help="Look for the mode near this frequency (Hz) [default: the largest peak].",
)
@click.option(
    "--highpass-hz",
    type=float,
    default=None,
    help="Zero-phase FIR high-pass first (Hz), e.g. 14 for the FSS mode 2.",
)
@json_option  # fmt: skip
def identify(record, mode_hz, highpass_hz, as_json) -> None:
    """Damping ratio of a decaying record (CSV time,signal; header optional) by envelope
    fit and logarithmic decrement (thesis eq. 4.2)."""
    from waveabsorb.experiment.identify import identify_decay
    from waveabsorb.experiment.records import read_record
    from waveabsorb.report.serialize import identify_document

    time_s, signal = read_record(record)
    estimate = identify_decay(time_s, signal, mode_hz=mode_hz, highpass_hz=highpass_hz)
    if as_json:
        print_json(identify_document(record, estimate))
        return
    print_table(
        f"Free decay of {record}",
        ["frequency_hz", "damping_ratio (envelope)", "damping_ratio (log decrement)",
         "decay_rate_per_s", "peaks_used"],
        [(estimate.frequency_hz, estimate.damping_ratio_envelope,
          estimate.damping_ratio_log_decrement, estimate.decay_rate_per_s,
          estimate.peaks_used)],
    )  # fmt: skip
