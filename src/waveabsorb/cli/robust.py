"""``waveabsorb robust``: will it work on the real structure? Monte Carlo or a design map."""

from __future__ import annotations

import re

import click
from click.core import ParameterSource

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
invalid_reasons (reason: designs it refused), figures.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@law_options
@click.option(
    "--vary",
    "vary",
    multiple=True,
    metavar="NAME=SPEC",
    help="An uncertain parameter, each given once: ±5%, LOW:HIGH, normal(M,SD), lognormal(MED,SD).",
)
@click.option("--samples", type=int, default=1000, show_default=True, help="Designs drawn.")
@click.option(
    "--sampling",
    type=click.Choice(SAMPLINGS),
    default="mc",
    show_default=True,
    help="Sampled points: Monte Carlo, Latin hypercube, Sobol, or vertices (the box's 2^d "
    "corners of uniform parameters, then Sobol points up to --samples; P(unstable) is then "
    "the fraction of those points, not a probability).",
)
@renamed_option("--method", "--sampling", click.Choice(SAMPLINGS))
@seed_option("the sampled points")
@click.option(
    "--grid",
    "grid",
    multiple=True,
    metavar="NAME=LO:HI:COUNT",
    help="Instead of sampling: a design map over one or two parameters, each given once "
    "(not with --vary or any sampling option).",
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
    gain margin quantiles, the worst design and a local search from it. --grid draws a
    design map over its own points instead (not with --vary, --samples, --sampling or
    --seed). A study whose designs all fail to build is an error (status 2)."""
    from waveabsorb.cli.controller_plant import loop_plant
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import robust_document
    from waveabsorb.report.study_figures import robust_pngs
    from waveabsorb.robust.campaign import reasons_text, run_campaign
    from waveabsorb.robust.uncertainty import check_unique, parse_grid, parse_uncertain

    context = click.get_current_context()
    if grid:
        typed = [option for name, option in _SAMPLING_OPTIONS
                 if context.get_parameter_source(name) is ParameterSource.COMMANDLINE]  # fmt: skip
        if typed:
            raise click.UsageError(
                f"--grid draws a design map over its own points: {', '.join(typed)} "
                f"{'is' if len(typed) == 1 else 'are'} for sampling; give --grid or --vary, "
                "not both"
            )
    if settings.dt is None:
        raise click.UsageError("robust needs a sampled loop (drop --continuous)")
    beam, settings = loop_plant(config, settings, keep_modes=False)  # a controller file's plant
    loop = {"gain": settings.gain, "cutoff_rad_s": settings.cutoff_rad_s, "ts_s": settings.dt,
            "delay_s": settings.delay_s}  # fmt: skip
    try:
        uncertain, axes = (), None
        if grid:
            axes = tuple(parse_grid(text, beam, loop) for text in grid)
            check_unique((name for name, _ in axes), "grid")
            if len(axes) > 2:
                raise ValueError("grid: at most two parameters (a map)")
        else:
            texts = vary
            from waveabsorb.modal.description import ModalDescription

            if isinstance(beam, ModalDescription):  # NAME is NAME[k] for every mode k
                from waveabsorb.robust.modal_parameters import expand_per_mode

                texts = [one for text in vary for one in expand_per_mode(text, beam)]
            uncertain = tuple(parse_uncertain(text, beam, loop) for text in texts)
            check_unique((u.name for u in uncertain), "vary")
            if not uncertain:
                raise ValueError("vary: give at least one --vary NAME=SPEC (or a --grid)")
        names = [u.name for u in uncertain] or [name for name, _ in axes]
        if "cutoff_rad_s" in names and not settings.law.endswith("-filter"):
            where = (
                " (the controller file's filter is in the file)"
                if (settings.law == "designed")
                else ""
            )
            raise ValueError(  # every design would be the same: a study of nothing
                f"{'grid' if grid else 'vary'} cutoff_rad_s: law {settings.law} has no filter "
                f"whose cutoff could vary{where}"
            )
        check_outputs(out_dir, ["samples.parquet", "study.json", *_figures(names, axes)], force)
        summary = run_campaign(
            beam, settings, uncertain, samples=samples, method=sampling, seed=seed,
            scheduler=scheduler, folder=out_dir, resume=resume, force=force, grid=axes,
            chunk_size=chunk, outputs=lambda s: robust_pngs(s, uncertain, axes),
            write=lambda folder, files: write_outputs(folder, files, force),
        )  # fmt: skip
    except ValueError as exc:
        raise click.UsageError(_as_typed(str(exc))) from None
    document = robust_document(summary) | {"figures": list(summary.figures)}
    if as_json:
        print_json(document)
        return
    low, high = summary.probability_unstable_ci
    echo(
        f"{summary.valid} of {summary.samples} designs evaluated; P(unstable) = "
        f"{summary.probability_unstable:.4g} (95 %: {low:.4g} to {high:.4g})"
    )
    if summary.valid < summary.samples:
        echo(
            f"{summary.samples - summary.valid} designs could not be built and are not counted "
            f"({_as_typed(reasons_text(summary.invalid_reasons))}); each reason is in the "
            "results' reason column"
        )
    print_table(
        "Damping ratio per mode",
        ["mode", "q05", "q50", "q95"],
        [(m, q["q05"], q["q50"], q["q95"]) for m, q in summary.damping_quantiles.items()],
    )
    if summary.worst is not None:
        worst = summary.worst
        values = ", ".join(f"{k} = {v:.6g}" for k, v in worst.parameters.items())
        echo(f"worst design: {values} (min ζ {worst.min_damping_ratio:.4g})")
    echo("results: " + summary.results_path + "; figures: " + ", ".join(summary.figures))


_SAMPLING_OPTIONS = (("vary", "--vary"), ("samples", "--samples"), ("sampling", "--sampling"),
                     ("seed", "--seed"))  # fmt: skip
#: The library's names at the start of its messages, and this command's options for them.
_LEADS = {"vary": "--vary", "grid": "--grid", "samples": "--samples", "method": "--sampling",
          "seed": "--seed", "scheduler": "--scheduler", "chunk_size": "--chunk",
          "resume": "--resume"}  # fmt: skip
_LEAD = re.compile(rf"^({'|'.join(_LEADS)})\b")


def _as_typed(message: str) -> str:
    """A library message naming this command's option as typed (``--grid``, ``--chunk``),
    the parameter names after it as written (``cutoff_rad_s``), and plain numbers."""
    from waveabsorb.robust.uncertainty import plain_numbers

    return plain_numbers(_LEAD.sub(lambda m: _LEADS[m.group(1)], message, count=1))


def _figures(names, axes) -> list[str]:
    """The figures :func:`robust_pngs` draws for these parameters (checked before the work)."""
    figures = ["damping_histograms.png"]
    if "gain" in names and axes is None:
        figures.append("p_unstable_vs_gain.png")
    if axes is not None and len(axes) == 2:
        figures.append("design_map.png")
    return figures
