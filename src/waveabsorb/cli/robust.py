"""``waveabsorb robust``: will it work on the real structure? Monte Carlo or a design map."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    echo,
    force_option,
    json_option,
    out_option,
    print_json,
    print_table,
    renamed_option,
    scheduler_option,
    seed_option,
)
from waveabsorb.cli.loop_options import law_options
from waveabsorb.robust.sampling import METHODS as SAMPLINGS

_KEYS_HELP = """\b
JSON keys: samples, valid, probability_unstable, probability_unstable_ci ([low, high], 95 %),
damping_quantiles (per mode: q05, q50, q95), gain_margin_db_quantiles, worst and
worst_refined (parameters, min_damping_ratio, mode1_damping_ratio, stable), results_path,
figures.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@law_options
@click.option(
    "--vary",
    "vary",
    multiple=True,
    metavar="NAME=SPEC",
    help="An uncertain parameter: ±5%, LOW:HIGH, normal(M,SD), lognormal(MED,SD).",
)
@click.option("--samples", type=int, default=1000, show_default=True, help="Designs drawn.")
@click.option(
    "--sampling",
    type=click.Choice(SAMPLINGS),
    default="mc",
    show_default=True,
    help="Sampled points: Monte Carlo, Latin hypercube or Sobol.",
)
@renamed_option("--method", "--sampling", click.Choice(SAMPLINGS))
@seed_option("the sampled points")
@click.option(
    "--grid",
    "grid",
    multiple=True,
    metavar="NAME=LO:HI:COUNT",
    help="Instead of sampling: a design map over one or two parameters.",
)
@scheduler_option("processes")
@click.option(
    "--chunk",
    type=click.IntRange(1, 10_000),
    default=50,
    show_default=True,
    help="Designs per Dask task.",
)
@out_option("the Parquet results, the study record and the figures", writes=True)
@click.option("--resume", is_flag=True, help="Continue the interrupted study in --out.")
@force_option("a study already in --out")
@json_option
def robust(
    config, settings, vary, samples, sampling, seed, grid, scheduler, chunk, out_dir, resume,
    force, as_json,
) -> None:  # fmt: skip
    """Sample uncertain beam, controller and loop parameters through to each design's closed
    loop (Dask), and summarize: P(unstable) with its 95 % interval, damping per mode and
    gain margin quantiles, the worst design and a local search from it."""
    import numpy as np

    from waveabsorb.config import load_study
    from waveabsorb.report.files import write_outputs
    from waveabsorb.report.serialize import robust_document
    from waveabsorb.report.study_figures import robust_pngs
    from waveabsorb.robust.campaign import run_campaign
    from waveabsorb.robust.uncertainty import parse_uncertain

    if settings.dt is None:
        raise click.UsageError("robust needs a sampled loop (drop --continuous)")
    beam = load_study(config).beam
    loop = {"gain": settings.gain, "cutoff_rad_s": settings.cutoff_rad_s, "ts_s": settings.dt,
            "delay_s": 0.0}  # fmt: skip
    uncertain = tuple(parse_uncertain(text, beam, loop) for text in vary)
    axes = None
    if grid:
        axes = []
        for text in grid:
            name, _, spec = text.partition("=")
            parse_uncertain(f"{name}={spec.rsplit(':', 1)[0]}", beam, loop)  # name and range
            try:
                low, high, count = (float(v) for v in spec.split(":"))
            except ValueError:
                raise ValueError(f"grid must be NAME=LO:HI:COUNT (got {text!r})") from None
            if not (count.is_integer() and 2 <= count <= 200):
                raise ValueError(f"grid {name}: COUNT must be 2..200 (got {count:g})")
            axes.append((name.strip(), np.linspace(low, high, int(count))))
        if len(axes) > 2:
            raise ValueError("grid: at most two parameters (a map)")
        axes = tuple(axes)
    elif not uncertain:
        raise ValueError("vary: give at least one --vary NAME=SPEC (or a --grid)")
    summary = run_campaign(
        beam, settings, uncertain, samples=samples, method=sampling, seed=seed,
        scheduler=scheduler, folder=out_dir, resume=resume, force=force, grid=axes,
        chunk_size=chunk,
    )  # fmt: skip
    figures = write_outputs(out_dir, robust_pngs(summary, uncertain, axes), True)
    document = robust_document(summary) | {"figures": figures}
    if as_json:
        print_json(document)
        return
    low, high = summary.probability_unstable_ci
    echo(
        f"{summary.valid} of {summary.samples} designs evaluated; P(unstable) = "
        f"{summary.probability_unstable:.4g} (95 %: {low:.4g} to {high:.4g})"
    )
    print_table(
        "Damping ratio per mode",
        ["mode", "q05", "q50", "q95"],
        [(m, q["q05"], q["q50"], q["q95"]) for m, q in summary.damping_quantiles.items()],
    )
    if summary.worst is not None:
        worst = summary.worst
        echo(f"worst design: {worst.parameters} (min ζ {worst.min_damping_ratio:.4g})")
    echo("results: " + summary.results_path + "; figures: " + ", ".join(figures))
