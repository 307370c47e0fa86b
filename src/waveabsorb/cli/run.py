"""``waveabsorb run``: the main job — the whole pipeline on a beam, summary and figures."""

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
)
from waveabsorb.cli.loop_options import (
    CUTOFF_HELP,
    controller_dt,
    cutoff_option,
    given,
    refuse_resample_alone,
    resample_option,
    ts_option,
)
from waveabsorb.cli.structure import deck_options

_KEYS_HELP = """\b
JSON keys: beam, ts_s, cutoff_rad_s, frequencies_hz, modes_above_nyquist, design (as
'waveabsorb design'), and per law (sqrt-filter, derivative-filter): stable, unstable,
rigid_modes, modes (the first two elastic modes), forced (as 'waveabsorb simulate'),
max_stable_gain, max_stable_mode1_damping; with --controller also 'designed'; figures;
report (report.html and report.json, as 'waveabsorb report').
A structure config: modes (as 'waveabsorb modes'), loop (as 'waveabsorb loop', with
actuators), figures (structure_*.png), report (report.html).
"""


def _steps(as_json: bool):
    """A progress display on stderr (silent with --json or off a terminal)."""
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


@click.command(epilog=_KEYS_HELP)
@config_argument
@out_option("the figures (SVG) and the report (report.html, report.json)", writes=True)
@ts_option()
@cutoff_option(f"{CUTOFF_HELP} (both laws).")
@force_option("figures and report files already in --out")
@controller_file_option
@resample_option()
@deck_options()
@json_option  # fmt: skip
def run(config, out_dir, ts, cutoff, force, controller_file, resample, as_json) -> None:
    """Modes, wave design, √s+filter and derivative+filter loops, Bode, 1-Hz forced
    response and gain trade-off, with figures and the HTML report written to --out."""
    from waveabsorb.cli.structure import refuse_beam_options, structure_of

    structure = structure_of(config)
    if structure is not None:  # a [structure] config: frames and trusses
        from waveabsorb.cli.structure import run_command

        refuse_beam_options(("out_dir", "force", "as_json"))
        return run_command(structure, out_dir, force, as_json)
    from waveabsorb.cli.controller_plant import run_beam
    from waveabsorb.cli.report import REPORT_FILES
    from waveabsorb.loop.setup import LoopSettings
    from waveabsorb.report.figures import standalone_svg
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.full_report import build_report
    from waveabsorb.report.html import report_html
    from waveabsorb.report.main_job import FIGURES
    from waveabsorb.report.serialize import dumps, run_document
    from waveabsorb.report.serialize_report import report_document

    check_outputs(out_dir, (*(f"{name}.svg" for name in FIGURES), *REPORT_FILES), force)
    refuse_resample_alone(controller_file, resample)
    settings = LoopSettings(dt=ts, cutoff_rad_s=cutoff)  # the √s+filter loop, checked early
    designed = None
    if controller_file is not None:
        from waveabsorb.controllers.designed import load_controller

        designed = load_controller(controller_file)
        # Every law of the run at the design's period, unless --ts says otherwise.
        settings = settings.with_(dt=controller_dt(designed, ts, given("ts"), resample))
    beam = run_beam(config, designed)  # a controller file's plant
    with _steps(as_json) as progress:

        def step(text: str) -> None:
            if progress is not None:
                progress.add_task(text, total=None)

        built = build_report(beam, settings, designed=designed, experiment=False, progress=step)
        job = built.job
        files = {f"{name}.svg": standalone_svg(svg) for name, svg in job.figures.items()}
        files["report.html"] = report_html(built)
        files["report.json"] = dumps(report_document(built), ensure_ascii=False)  # a file: UTF-8
        written = write_outputs(out_dir, files, force)
    figures, reports = written[: len(job.figures)], written[len(job.figures) :]
    if as_json:
        print_json(run_document(job) | {"figures": figures, "report": reports})
        return
    _summary(job, figures)
    echo("report: " + ", ".join(reports))


def _summary(job, written: list[str]) -> None:
    design = job.design
    first_law = job.laws[0]
    first = first_law.analysis.first_elastic_mode - 1
    echo(
        f"{job.beam_name}: first elastic mode at "
        f"{first_law.analysis.modes[first].open_loop_frequency_hz:.4g} Hz, "
        f"{job.modes_above_nyquist} of {job.frequencies_hz.size} modes above Nyquist at "
        f"T = {job.dt:g} s"
    )
    echo(
        f"wave design: κ = {design.kappa_hinf:.6g} N·m·s^½/rad (X = {design.x_opt:.6g}, "
        f"σ̄ = {design.sigma_min:.6g})"
    )
    echo(
        f"  absorbs {design.absorbed_fraction_hinf:.3g} of the incident power; the "
        f"power-optimal κ = {design.kappa_power:.4g} absorbs {design.absorbed_fraction_power:.3g}"
    )
    if design.kh_comparison is not None:  # BEAM.M's kh is the FSS beam's
        echo(f"  {design.kh_comparison}")
    names = [law.law for law in job.laws]
    quantities = {
        "stable": [],
        "ζ1 open loop": [],
        "ζ1 closed loop": [],
        "ζ2 closed loop": [],
        "1-Hz reduction (dB)": [],
        "max stable gain": [],
        "ζ1 at the best gain": [],
    }
    for law in job.laws:
        analysis = law.analysis
        k = analysis.first_elastic_mode - 1
        mode1, mode2 = analysis.modes[k], analysis.modes[k + 1]
        gain = law.sweep.max_stable_gain
        for key, value in zip(
            quantities,
            (
                "yes" if analysis.stable else "NO",
                mode1.open_loop_damping_ratio,
                mode1.damping_ratio,
                mode2.damping_ratio,
                law.forced.reduction_db if law.forced.stable else "unstable",
                f"≥ {gain:.4g}" if law.sweep.all_stable else gain,
                law.sweep.max_stable_mode1_damping,
            ),
            strict=True,
        ):
            quantities[key].append(value)
    print_table(
        f"Gain 1 (wave-absorbing design), sensor filter {job.cutoff_rad_s:g} rad/s",
        ["", *names],
        [(key, *values) for key, values in quantities.items()],
        digits=4,
        labels=True,
    )
    echo("ζ1, ζ2: damping ratios of the first two elastic modes; reduction: of the steady")
    echo("1-Hz response; best gain: the stable gain of the sweep that damps mode 1 most")
    echo("figures: " + ", ".join(written))
