"""``waveabsorb simulate``: BEAM.M's forced response, open against closed loop."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    disturbance_option,
    force_option,
    json_option,
    print_json,
    print_table,
)
from waveabsorb.cli.loop_options import law_options
from waveabsorb.simulate.responses import BEAM_M_DISTURBANCE_HZ, BEAM_M_DISTURBANCE_NM

_KEYS_HELP = """\b
JSON keys: law, gain, ts_s, delay_s, stable, spectral_radius, disturbance_hz, amplitude_open_rad,
amplitude_closed_rad (steady state; null when unstable), reduction_db, peak_open_rad,
peak_closed_rad, peak_moment_nm (within the 20/f record); with --csv also csv.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@law_options
@disturbance_option(BEAM_M_DISTURBANCE_HZ, "Disturbance frequency f (Hz); record length 20/f.")
@click.option(
    "--amplitude-nm",
    type=float,
    default=BEAM_M_DISTURBANCE_NM,
    show_default=True,
    help="Disturbance moment amplitude (N·m).",
)
@click.option(
    "--csv",
    "csv_path",
    default=None,
    metavar="FILE.csv",
    help="Write the time series to this file.",
)
@force_option("an existing --csv file")
@json_option  # fmt: skip
def simulate(config, settings, disturbance_hz, amplitude_nm, csv_path, force, as_json) -> None:
    """Response of θ to d = A sin(2πft) N·m at the actuator, without and with control."""
    from waveabsorb.cli.controller_plant import loop_plant
    from waveabsorb.loop.setup import build_loop
    from waveabsorb.modal.description import ModalDescription
    from waveabsorb.report.files import check_file, write_atomic
    from waveabsorb.report.serialize import forced_csv, relabelled, simulate_document
    from waveabsorb.simulate.responses import forced_response

    if settings.dt is None:
        raise click.UsageError("simulate needs a sampled loop (drop --continuous)")
    if csv_path is not None:
        check_file(csv_path, force)
    beam, settings = loop_plant(config, settings)  # a controller file's plant
    setup = build_loop(beam, settings)
    response = forced_response(
        setup.plant, setup.controller, disturbance_hz, amplitude_nm=amplitude_nm
    )
    document = simulate_document(settings, response)
    modal = isinstance(beam, ModalDescription)
    units = (beam.input_unit, beam.output_unit) if modal else ("N·m", "rad")
    document = relabelled(document, *units)  # a modal model's units in the keys
    if csv_path is not None:
        document["csv"] = str(write_atomic(csv_path, forced_csv(response, units), force=force))
    if as_json:
        print_json(document)
        return
    print_table(
        f"Forced response at {disturbance_hz:g} Hz ({settings.law}, gain {settings.gain:g})",
        ["quantity", "value"],
        list(document.items()),
    )
