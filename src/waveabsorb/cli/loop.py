"""``waveabsorb loop``: closed-loop poles, damping per mode, margins, gain sweep."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    json_option,
    parse_range,
    print_json,
    print_table,
    write_outputs,
)
from waveabsorb.cli.loop_options import law_options

MAX_SWEEP_POINTS = 10_000


def loop_report(beam, settings, sweep: tuple[float, float, float] | None = None) -> dict:
    """The ``loop`` command's result as a JSON-ready dict (also used by ``run``)."""
    import numpy as np

    from waveabsorb.loop.frequency import margins
    from waveabsorb.loop.poles import analyse
    from waveabsorb.loop.setup import build_loop, modes_above_nyquist
    from waveabsorb.loop.sweep import gain_sweep

    setup = build_loop(beam, settings)
    analysis = analyse(setup.plant, setup.controller)
    margin = margins(setup.plant, setup.controller)
    report = {
        "law": settings.law,
        "gain": settings.gain,
        "convention": settings.convention,
        "ts_s": settings.dt,
        "plant_discretization": (
            None if settings.dt is None
            else "tustin" if settings.convention == "thesis" else settings.plant_discretization
        ),
        "kappa_nm_s05_per_rad": setup.law.kappa_nm_s05_per_rad if setup.law else None,
        "controller_order": setup.controller.order,
        "stable": analysis.stable,
        "unstable": list(analysis.unstable),
        "rigid_modes": list(analysis.rigid_modes),
        "spectral_radius": analysis.spectral_radius,
        "modes": [m.as_dict() for m in analysis.modes],
        "gain_margin_db": margin.gain_margin_db,
        "phase_margin_deg": margin.phase_margin_deg,
        "phase_crossover_rad_s": margin.phase_crossover_rad_s,
        "gain_crossover_rad_s": margin.gain_crossover_rad_s,
    }  # fmt: skip
    if settings.dt is not None:
        n_modes = setup.continuous_plant.n_modes
        report["modes_above_nyquist"] = modes_above_nyquist(setup.modal, n_modes, settings.dt)
    if sweep is not None:
        low, high, count = sweep
        if not (2 <= count <= MAX_SWEEP_POINTS) or int(count) != count or not 0 <= low < high:
            raise ValueError(
                f"--gain-sweep must be LO:HI:COUNT with 0 <= LO < HI and 2 <= COUNT <= "
                f"{MAX_SWEEP_POINTS} (got {low:g}:{high:g}:{count:g})"
            )
        base = build_loop(beam, settings.with_(gain=1.0))
        result = gain_sweep(base.plant, base.controller, np.linspace(low, high, int(count)))
        report["sweep"] = [
            {"gain": float(g), "stable": bool(s), "damping_ratios": list(map(float, d))}
            for g, s, d in zip(result.gains, result.stable, result.damping_ratios, strict=True)
        ]
        report["max_stable_gain"] = result.max_stable_gain
        report["max_stable_mode1_damping"] = result.max_stable_mode1_damping
        report["all_sweep_gains_stable"] = result.all_stable
    return report


def bode_png(beam, settings) -> bytes:
    """Open- and closed-loop θ/M up to Nyquist (thesis Fig. 9), as PNG bytes."""
    import numpy as np

    from waveabsorb.loop.frequency import closed_loop_response, plant_response
    from waveabsorb.loop.setup import build_loop
    from waveabsorb.report.figures import bode_figure

    setup = build_loop(beam, settings)
    top = np.pi / settings.dt if settings.dt else 10 * setup.modal.natural_frequencies_rad_s[-1]
    omega = np.logspace(np.log10(top) - 3.5, np.log10(top), 600)
    responses = [
        ("open loop", plant_response(setup.plant, omega)),
        (f"closed, {settings.law} gain {settings.gain:g}",
         closed_loop_response(setup.plant, setup.controller, omega)),
    ]  # fmt: skip
    title = f"θ/M, T = {settings.dt:g} s" if settings.dt else "θ/M, continuous"
    nyquist = np.pi / settings.dt if settings.dt else None
    return bode_figure(omega, responses, title=title, nyquist_rad_s=nyquist)


@click.command()
@config_argument
@law_options
@click.option(
    "--gain-sweep",
    default=None,
    metavar="LO:HI:COUNT",
    help="Also sweep the gain factor over LO..HI.",
)
@click.option(
    "--out",
    "out_dir",
    default=None,
    help="Write the open/closed-loop Bode plot (bode.png) into this folder.",
)
@click.option("--force", is_flag=True, help="Overwrite an existing bode.png.")
@json_option  # fmt: skip
def loop(config, settings, gain_sweep, out_dir, force, as_json) -> None:
    """Close M = −C θ around the beam and report poles, damping and margins."""
    from waveabsorb.config import load_study

    beam = load_study(config).beam
    sweep = parse_range(gain_sweep, "--gain-sweep", 3) if gain_sweep else None
    report = loop_report(beam, settings, sweep)
    if out_dir:
        report["figures"] = write_outputs(out_dir, {"bode.png": bode_png(beam, settings)}, force)
    if as_json:
        print_json(report)
        return
    verdict = "stable" if report["stable"] else "UNSTABLE: " + ", ".join(report["unstable"])
    title = f"{settings.law}, gain {settings.gain:g} ({settings.convention}) — {verdict}"
    rows = [
        (m["mode"], m["open_loop_frequency_hz"], m["frequency_hz"],
         m["open_loop_damping_ratio"], m["damping_ratio"])
        for m in report["modes"]
    ]  # fmt: skip
    print_table(
        title,
        ["mode", "open_frequency_hz", "frequency_hz", "open_damping_ratio", "damping_ratio"],
        rows,
    )
    click.echo(
        f"gain margin {report['gain_margin_db']:.3g} dB, "
        f"phase margin {report['phase_margin_deg']:.3g} deg"
    )
    if sweep is not None:
        click.echo(
            f"largest stable gain {report['max_stable_gain']:.4g}; "
            f"largest stable mode-1 damping {report['max_stable_mode1_damping']:.4g}"
        )
