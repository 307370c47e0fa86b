"""``waveabsorb experiment``: the thesis' lab experiment (Chapter IV) on the emulator."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    controller_file_option,
    echo,
    force_option,
    json_option,
    out_option,
    print_json,
    print_table,
    seed_option,
)
from waveabsorb.cli.loop_options import refuse_resample_alone, resample_option

_KEYS_HELP = """\b
JSON keys: beam, hub_inertia_kg_m2, hub_radius_m, sample_rate_hz, elastic_frequencies_hz,
gains, stability_limit_gains, free_decay (mode, frequency_hz, damping_ratio),
initial_condition (law, frequency_hz, damping_ratio, mode2_growing),
initial_condition_gain, initial_condition_derivative_own_gain, initial_condition_linear,
forced_frequency_hz, forced and forced_1hz (law, reduction_db, saturation_events,
max_voltage_step_v), forced_amplitudes and forced_1hz_amplitudes, wheel_torque_amplitude_nm,
thesis (Tables 3-5 as published), figures. With --controller, the law 'designed' (at its
own gain 1) joins initial_condition, initial_condition_linear, forced and forced_1hz.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@out_option("the figures (PNG, thesis Figs. 15–20)")
@force_option("figures already in --out")
@seed_option("the sensor noise")
@controller_file_option
@click.option(
    "--controller-c",
    "compiled",
    is_flag=True,
    help="Run the exported C controllers, compiled by the system compiler ($CC or cc).",
)
@resample_option(
    "With --controller: run the file's C(s) at the rig's sample rate even where it differs "
    "from the file's design ts_s (its digital filter was designed at ts_s)."
)
@json_option  # fmt: skip
def experiment(config, out_dir, force, seed, controller_file, compiled, resample,
               as_json) -> None:  # fmt: skip
    """Free decay, initial-condition and forced responses on the emulated Flexible
    Spacecraft Simulator, next to the thesis' Tables 3, 4 and 5."""
    from waveabsorb.cli.controller_plant import experiment_study
    from waveabsorb.experiment.runs import run_experiment
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import experiment_document
    from waveabsorb.report.study_figures import EXPERIMENT_FIGURES, experiment_pngs

    if out_dir is not None:
        check_outputs(out_dir, EXPERIMENT_FIGURES, force)
    refuse_resample_alone(controller_file, resample)
    designed = None
    if controller_file is not None:
        from waveabsorb.controllers.designed import load_controller

        designed = load_controller(controller_file)
    study = experiment_study(config, designed)  # a controller file's plant
    if designed is not None:  # the rig samples at its own rate: no --ts to follow the file
        hardware = study.experiment.hardware
        designed.check_ts(
            hardware.dt, resample, remedy="--resample",
            what=f"the rig's sampling period {hardware.dt!r} s ([experiment.hardware] "
            f"sample_rate_hz = {hardware.sample_rate_hz:g} Hz)",
        )  # fmt: skip
    result = run_experiment(study.beam, study.experiment, seed=seed, compiled_controller=compiled,
                            designed=designed)  # fmt: skip
    files = []
    if out_dir is not None:
        # Every figure is rendered before the first is written.
        files = write_outputs(out_dir, experiment_pngs(result), force)
    if as_json:
        print_json(experiment_document(result) | {"figures": files})
        return
    _tables(result, files)


def _tables(result, files: list[str]) -> None:
    rig, thesis = result.rig, result.published
    echo(
        f"{rig.beam.name} on a hub (J = {rig.hub_beam.hub_inertia_kg_m2:g} kg·m², R = "
        f"{rig.hub_beam.hub_radius_m:g} m), {rig.hardware.sample_rate_hz:g} Hz; gains "
        "(1 = κ√s): "
        + ", ".join(f"{k} {v:.3g} (limit {rig.stability_limits[k]:.3g})"
                    for k, v in rig.gains.items())
    )  # fmt: skip
    print_table(
        "Free response damping ratios (thesis Table 3)",
        ["mode", "frequency_hz", "damping_ratio", "thesis frequency_hz", "thesis damping_ratio"],
        [(r.mode, r.frequency_hz, r.damping_ratio, t.frequency_hz, t.damping_ratio)
         for r, t in zip(result.free_decay.rows, thesis.free_decay, strict=True)],
    )  # fmt: skip
    released = result.initial_condition
    published = (*thesis.initial_condition, *[None] * len(released.rows))
    rows = [
        (r.law, r.frequency_hz, r.damping_ratio, "yes" if r.mode2_growing else "no",
         "" if t is None else t.frequency_hz, "" if t is None else t.damping_ratio)
        for r, t in zip(released.rows, published[: len(released.rows)], strict=True)
    ]  # fmt: skip
    own = released.own_gain_row
    rows.append(
        (f"derivative-filter @ {released.own_gain:.3g}", own.frequency_hz, own.damping_ratio,
         "yes" if own.mode2_growing else "no", "", "")
    )  # fmt: skip
    print_table(
        f"Damping ratios, initial condition, gain {released.gain:.3g} (thesis Table 4)",
        ["law", "frequency_hz", "damping_ratio", "mode 2 growing", "thesis frequency_hz",
         "thesis damping_ratio"],
        rows,
    )  # fmt: skip
    for run, label in (
        (result.forced, f"{result.forced.frequency_hz:.4g} Hz (mode 1)"),
        (result.forced_1hz, "1 Hz"),
    ):
        print_table(
            f"Controller performance, {label} wheel disturbance (thesis Table 5)",
            ["law", "gain", "initial/final amplitude", "reduction_db", "saturation_events",
             "max_voltage_step_v", "thesis ratio", "thesis reduction_db"],
            [(r.law, a.gain, a.amplitude_ratio, r.reduction_db, r.saturation_events,
              r.max_voltage_step_v, "" if t is None else t.amplitude_ratio,
              "" if t is None else t.reduction_db)
             for r, a, t in zip(run.rows, run.amplitudes,
                                (*thesis.forced, *[None] * len(run.rows))[: len(run.rows)],
                                strict=True)],
        )  # fmt: skip
    if files:
        echo("figures: " + ", ".join(files))
