"""``waveabsorb simulate``: BEAM.M's forced response, open against closed loop."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table
from waveabsorb.cli.loop_options import law_options


@click.command()
@config_argument
@law_options
@click.option(
    "--disturbance-hz",
    type=float,
    default=1.0,
    show_default=True,
    help="Disturbance frequency f (Hz); record length 20/f.",
)
@click.option(
    "--amplitude-nm",
    type=float,
    default=0.05,
    show_default=True,
    help="Disturbance moment amplitude (N·m).",
)
@click.option("--csv", "csv_path", default=None, help="Write the time series to this CSV file.")
@click.option("--force", is_flag=True, help="Overwrite an existing CSV file.")
@json_option  # fmt: skip
def simulate(config, settings, disturbance_hz, amplitude_nm, csv_path, force, as_json) -> None:
    """Response of θ to d = A sin(2πft) N·m at the actuator, without and with control."""
    from waveabsorb.config import load_study
    from waveabsorb.loop.setup import build_loop
    from waveabsorb.report.files import write_atomic
    from waveabsorb.simulate.responses import forced_response

    if settings.dt is None:
        raise click.UsageError("simulate needs a sampled loop (drop --continuous)")
    beam = load_study(config).beam
    setup = build_loop(beam, settings)
    response = forced_response(
        setup.plant, setup.controller, disturbance_hz, amplitude_nm=amplitude_nm
    )
    summary = {"law": settings.law, "gain": settings.gain, "ts_s": settings.dt}
    summary |= response.summary()
    if csv_path:
        summary["csv"] = str(write_atomic(csv_path, response.csv_text(), force=force))
    if as_json:
        print_json(summary)
        return
    print_table(
        f"Forced response at {disturbance_hz:g} Hz ({settings.law}, gain {settings.gain:g})",
        ["quantity", "value"],
        [(k, v) for k, v in summary.items()],
    )
