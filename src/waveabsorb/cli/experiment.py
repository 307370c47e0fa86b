"""``waveabsorb experiment``: the thesis' lab experiment (Chapter IV) on the emulator."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table


def _figures(result: dict) -> dict[str, bytes]:
    """PNG figures in the style of thesis Figs. 15–20 (sensor volts against time)."""
    from waveabsorb.report import figures

    free = result["free_decay_extra"]["records"]
    ic = result["initial_condition_extra"]["records"]
    forced = result["forced_extra"]["records"]
    from waveabsorb.experiment.identify import isolate

    two = free["mode2"]
    t2, v2 = isolate(two.time_s, two.sensor_v, highpass_hz=14.0)
    on = result["forced_extra"]["switch_on_s"]
    f_hz = result["forced_frequency_hz"]
    pngs = {
        "fig15_free_decay_mode1.png": figures.time_response_figure(
            free["mode1"].time_s, [("sensor", free["mode1"].sensor_v)],
            title="Free response, mode 1 (thesis Fig. 15)", ylabel="sensor (V)"),
        "fig16_free_decay_mode2.png": figures.time_response_figure(
            t2, [("sensor, 14 Hz high-pass FIR", v2)],
            title="Free response, mode 2, 500 Hz (thesis Fig. 16)", ylabel="sensor (V)"),
        "fig17_initial_condition_sqrt.png": figures.time_response_figure(
            ic["sqrt-filter"].time_s, [("√s + filter", ic["sqrt-filter"].sensor_v)],
            title="Initial-condition response, H∞ (√s) control (thesis Fig. 17)",
            ylabel="sensor (V)"),
        "fig18_initial_condition_derivative.png": figures.time_response_figure(
            ic["derivative-filter"].time_s,
            [("derivative + filter, √s gain", ic["derivative-filter"].sensor_v),
             ("derivative + filter, own gain", ic["derivative-filter (own gain)"].sensor_v)],
            title="Initial-condition response, derivative control (thesis Fig. 18)",
            ylabel="sensor (V)"),
        "fig19_forced_sqrt.png": figures.time_response_figure(
            forced["sqrt-filter"].time_s, [("√s + filter", forced["sqrt-filter"].sensor_v)],
            title=f"Forced response {f_hz:.3g} Hz, H∞ control on at {on:g} s (thesis Fig. 19)",
            ylabel="sensor (V)"),
        "fig20_forced_derivative.png": figures.time_response_figure(
            forced["derivative-filter"].time_s,
            [("derivative + filter", forced["derivative-filter"].sensor_v)],
            title=f"Forced response {f_hz:.3g} Hz, derivative on at {on:g} s (thesis Fig. 20)",
            ylabel="sensor (V)"),
    }  # fmt: skip
    assert tuple(pngs) == FIGURES
    return pngs


FIGURES = (
    "fig15_free_decay_mode1.png",
    "fig16_free_decay_mode2.png",
    "fig17_initial_condition_sqrt.png",
    "fig18_initial_condition_derivative.png",
    "fig19_forced_sqrt.png",
    "fig20_forced_derivative.png",
)


@click.command()
@config_argument
@click.option(
    "--out",
    "out_dir",
    default=None,
    help="Folder for the figures (PNG, thesis Figs. 15–20) [default: none written].",
)
@click.option("--force", is_flag=True, help="Overwrite figures already in --out.")
@click.option(
    "--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Sensor-noise seed."
)
@json_option  # fmt: skip
def experiment(config, out_dir, force, seed, as_json) -> None:
    """Free decay, initial-condition and forced responses on the emulated Flexible
    Spacecraft Simulator, next to the thesis' Tables 3, 4 and 5."""
    from waveabsorb.cli.common import check_outputs, write_outputs
    from waveabsorb.config import load_study
    from waveabsorb.experiment.published import PUBLISHED
    from waveabsorb.experiment.runs import run_experiment

    if out_dir is not None:
        check_outputs(out_dir, FIGURES, force)
    study = load_study(config)
    result = run_experiment(study.beam, study.experiment, seed=seed)
    rig = result["rig"]
    files = []
    if out_dir is not None:
        # Every figure is rendered before the first is written (write_outputs is atomic).
        files = write_outputs(out_dir, _figures(result), force)
    ic_extra = result["initial_condition_extra"]
    own = ic_extra["derivative_own_gain"]
    payload = {
        "beam": study.beam.name,
        "hub_inertia_kg_m2": rig.hub_beam.hub_inertia_kg_m2,
        "hub_radius_m": rig.hub_beam.hub_radius_m,
        "sample_rate_hz": rig.hardware.sample_rate_hz,
        "elastic_frequencies_hz": rig.elastic_frequencies_hz[:3],
        "gains": dict(rig.gains),
        "stability_limit_gains": dict(rig.stability_limits),
        "free_decay": result["free_decay"],
        "initial_condition": result["initial_condition"],
        "initial_condition_gain": ic_extra["gain"],
        "initial_condition_derivative_own_gain": own,
        "initial_condition_linear": ic_extra["linear"],
        "forced_frequency_hz": result["forced_frequency_hz"],
        "forced": result["forced"],
        "forced_amplitudes": result["forced_extra"]["amplitudes"],
        "forced_1hz": result["forced_1hz"],
        "forced_1hz_amplitudes": result["forced_1hz_extra"]["amplitudes"],
        "wheel_torque_amplitude_nm": result["forced_extra"]["torque_amplitude_nm"],
        "thesis": PUBLISHED,
        "figures": files,
    }
    if as_json:
        print_json(payload)
        return
    _tables(payload)


def _tables(p: dict) -> None:
    thesis = p["thesis"]
    click.echo(
        f"{p['beam']} on a hub (J = {p['hub_inertia_kg_m2']:g} kg·m², R = "
        f"{p['hub_radius_m']:g} m), {p['sample_rate_hz']:g} Hz; gains (1 = κ√s): "
        + ", ".join(f"{k} {v:.3g} (limit {p['stability_limit_gains'][k]:.3g})"
                    for k, v in p["gains"].items())
    )  # fmt: skip
    print_table(
        "Free response damping ratios (thesis Table 3)",
        ["mode", "frequency_hz", "damping_ratio", "thesis frequency_hz", "thesis damping_ratio"],
        [(r["mode"], r["frequency_hz"], r["damping_ratio"], t["frequency_hz"], t["damping_ratio"])
         for r, t in zip(p["free_decay"], thesis["free_decay"], strict=True)],
    )  # fmt: skip
    rows = [
        (
            r["law"],
            r["frequency_hz"],
            r["damping_ratio"],
            "yes" if r["mode2_growing"] else "no",
            t["frequency_hz"],
            t["damping_ratio"],
        )
        for r, t in zip(p["initial_condition"], thesis["initial_condition"], strict=True)
    ]
    own = p["initial_condition_derivative_own_gain"]
    rows.append(
        (
            f"derivative-filter @ {own['gain']:.3g}",
            own["frequency_hz"],
            own["damping_ratio"],
            "yes" if own["mode2_growing"] else "no",
            "",
            "",
        )
    )
    print_table(
        f"Damping ratios, initial condition, gain {p['initial_condition_gain']:.3g} "
        "(thesis Table 4)",
        [
            "law",
            "frequency_hz",
            "damping_ratio",
            "mode 2 growing",
            "thesis frequency_hz",
            "thesis damping_ratio",
        ],
        rows,
    )
    for key, amp_key, label in (
        ("forced", "forced_amplitudes", f"{p['forced_frequency_hz']:.4g} Hz (mode 1)"),
        ("forced_1hz", "forced_1hz_amplitudes", "1 Hz"),
    ):
        print_table(
            f"Controller performance, {label} wheel disturbance (thesis Table 5)",
            ["law", "gain", "initial/final amplitude", "reduction_db", "saturation_events",
             "max_voltage_step_v", "thesis ratio", "thesis reduction_db"],
            [(r["law"], a["gain"], a["amplitude_ratio"], r["reduction_db"],
              r["saturation_events"], r["max_voltage_step_v"], t["amplitude_ratio"],
              t["reduction_db"])
             for r, a, t in zip(p[key], p[amp_key], thesis["forced"], strict=True)],
        )  # fmt: skip
    if p["figures"]:
        click.echo("figures: " + ", ".join(p["figures"]))
