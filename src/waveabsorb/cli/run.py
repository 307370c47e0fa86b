"""``waveabsorb run``: the main job — the whole pipeline on a beam, summary and figures."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table

SWEEP_GAINS = (0.0, 40.0, 81)
FIGURES = ("bode.png", "forced_response.png", "gain_sweep.png", "approximation.png")
DISTURBANCE_HZ = 1.0
LAWS = ("sqrt-filter", "derivative-filter")


def _steps(as_json: bool):
    """A progress display on stderr (silent with --json)."""
    import sys
    from contextlib import nullcontext

    if as_json or not sys.stderr.isatty():
        return nullcontext(None)
    from rich.console import Console
    from rich.progress import Progress, SpinnerColumn, TextColumn

    return Progress(
        SpinnerColumn(), TextColumn("{task.description}"), console=Console(stderr=True),
        transient=True,
    )  # fmt: skip


@click.command()
@config_argument
@click.option(
    "--out",
    "out_dir",
    default="waveabsorb-out",
    show_default=True,
    help="Folder for the figures (PNG).",
)
@click.option("--ts", type=float, default=0.01, show_default=True, help="Sampling period T (s).")
@click.option(
    "--cutoff", type=float, default=30.0, show_default=True, help="Sensor filter cutoff (rad/s)."
)
@click.option("--force", is_flag=True, help="Overwrite figures already in --out.")
@json_option  # fmt: skip
def run(config, out_dir, ts, cutoff, force, as_json) -> None:
    """Modes, wave design, √s+filter and derivative+filter loops, Bode, 1-Hz forced
    response and gain trade-off, with figures written to --out."""
    import numpy as np

    from waveabsorb._checks import check_positive
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import default_mode_count, modal_analysis
    from waveabsorb.cli.common import check_outputs, write_outputs
    from waveabsorb.config import load_study
    from waveabsorb.controllers import fractional
    from waveabsorb.loop.frequency import closed_loop_response, plant_response
    from waveabsorb.loop.poles import analyse
    from waveabsorb.loop.setup import LoopSettings, build_loop, modes_above_nyquist
    from waveabsorb.loop.sweep import gain_sweep
    from waveabsorb.report import figures
    from waveabsorb.simulate.responses import forced_response
    from waveabsorb.waves.summary import root_design_summary

    check_positive(ts, "--ts (sampling period)", "s")
    check_positive(cutoff, "--cutoff", "rad/s")
    check_outputs(out_dir, FIGURES, force)
    beam = load_study(config).beam
    report: dict = {"beam": beam.name, "ts_s": ts, "cutoff_rad_s": cutoff}
    pngs: dict[str, bytes] = {}
    with _steps(as_json) as progress:

        def step(text: str) -> None:
            if progress is not None:
                progress.add_task(text, total=None)

        step("modal analysis")
        modal = modal_analysis(assemble(beam))
        n_modes = default_mode_count(modal.n_modes)
        report["frequencies_hz"] = modal.frequencies_hz[:n_modes]
        report["modes_above_nyquist"] = modes_above_nyquist(modal, n_modes, ts)

        step("wave-scattering design")
        design = root_design_summary(beam, points=11)
        report["design"] = design
        kappa = design["kappa_hinf"]

        step("closed loops")
        omega = np.logspace(0, np.log10(np.pi / ts), 400)
        loops = {}
        for law in LAWS:
            settings = LoopSettings(law=law, cutoff_rad_s=cutoff, dt=ts, modes=n_modes)
            setup = build_loop(beam, settings, modal)
            analysis = analyse(setup.plant, setup.controller)
            loops[law] = setup
            first = analysis.first_elastic_mode - 1
            report[law] = {
                "stable": analysis.stable,
                "unstable": list(analysis.unstable),
                "rigid_modes": list(analysis.rigid_modes),
                # The first two elastic modes ("modes 1 and 2" of the thesis).
                "modes": [m.as_dict() for m in analysis.modes[first : first + 2]],
            }
        first = loops[LAWS[0]]
        responses = [("open loop", plant_response(first.plant, omega))]
        responses += [
            (f"closed, {law}", closed_loop_response(s.plant, s.controller, omega))
            for law, s in loops.items()
        ]
        pngs["bode.png"] = figures.bode_figure(
            omega, responses, title=f"θ/M, T = {ts:g} s (thesis Fig. 9)",
            nyquist_rad_s=np.pi / ts,
        )  # fmt: skip

        step(f"{DISTURBANCE_HZ:g}-Hz forced response")
        series = []
        for law, setup in loops.items():
            response = forced_response(setup.plant, setup.controller, DISTURBANCE_HZ)
            report[law]["forced"] = response.summary()
            if not series:
                series.append(("open loop", response.theta_open_rad))
            series.append((f"closed, {law}", response.theta_closed_rad))
        pngs["forced_response.png"] = figures.time_response_figure(
            response.time_s, series, ylabel="θ (rad)",
            title=f"Response to 0.05 sin(2π·{DISTURBANCE_HZ:g}t) N·m (thesis Fig. 10)",
        )  # fmt: skip

        step("gain trade-off")
        gains = np.linspace(*SWEEP_GAINS[:2], SWEEP_GAINS[2])
        curves = []
        for law, setup in loops.items():
            sweep = gain_sweep(setup.plant, setup.controller, gains)
            report[law]["max_stable_gain"] = sweep.max_stable_gain
            report[law]["max_stable_mode1_damping"] = sweep.max_stable_mode1_damping
            curves.append(
                (law, sweep.damping_ratios[:, sweep.first_elastic_mode - 1], sweep.stable)
            )
        pngs["gain_sweep.png"] = figures.sweep_figure(
            gains, curves, title=f"Mode-1 damping vs gain, T = {ts:g} s"
        )

        step("√s approximations")
        w = np.logspace(-4, 5, 600)
        candidates = [
            ("Oustaloup n=6, 0.1–1000 rad/s", fractional.oustaloup(0.5, (0.1, 1e3), 6)),
            ("thesis eq. 2.67 (unscaled)", fractional.thesis_sqrt()),
        ]
        pngs["approximation.png"] = figures.approximation_figure(
            w, [(n, tf.frequency_response(w)) for n, tf in candidates], 0.5,
            title="Rational estimates of √s (thesis Fig. 4)",
        )  # fmt: skip
        report["figures"] = write_outputs(out_dir, pngs, force)

    if as_json:
        print_json(report)
        return
    rows = []
    for law in LAWS:
        entry = report[law]
        mode1 = entry["modes"][0]
        rows.append(
            (
                law,
                "yes" if entry["stable"] else "NO",
                mode1["open_loop_damping_ratio"],
                mode1["damping_ratio"],
                entry["modes"][1]["damping_ratio"],
                entry["forced"]["reduction_db"] if entry["forced"]["stable"] else "unstable",
                entry["max_stable_gain"],
                entry["max_stable_mode1_damping"],
            )
        )
    click.echo(
        f"{beam.name}: first elastic mode at "
        f"{report[LAWS[0]]['modes'][0]['open_loop_frequency_hz']:.4g} Hz, "
        f"{report['modes_above_nyquist']} of {n_modes} modes above Nyquist at T = {ts:g} s"
    )
    click.echo(
        f"wave design: κ = {kappa:.6g} N·m·s^½/rad (X = {design['x_opt']:.6g}, "
        f"σ̄ = {design['sigma_min']:.6g}; BEAM.M kh = {design['kh_beam_m']} is "
        f"{100 * design['kh_relative_difference']:.2f} % lower); absorbs "
        f"{design['absorbed_fraction_hinf']:.3g} of incident power, the power-optimal "
        f"{design['kappa_power']:.4g} absorbs {design['absorbed_fraction_power']:.3g}"
    )
    print_table(
        "Gain 1 (wave-absorbing design), sensor filter "
        f"{cutoff:g} rad/s, 1-Hz disturbance",
        ["law", "stable", "ζ1 open", "ζ1 closed", "ζ2 closed", "1-Hz reduction (dB)",
         "max stable gain", "ζ1 at best stable gain"],
        rows,
    )  # fmt: skip
    click.echo("figures: " + ", ".join(report["figures"]))
