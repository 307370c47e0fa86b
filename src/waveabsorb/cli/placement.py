"""``placement``: which joints of a structure to control — every set (exhaustive) or one
joint at a time (greedy), each set's loop exact or FE-modal; the estimate and progress bar."""

from __future__ import annotations

import contextlib

import click

from waveabsorb.cli.common import (
    config_argument,
    json_option,
    parse_direction,
    print_json,
    print_table,
    scheduler_option,
)
from waveabsorb.cli.structure import deck_options, structure_of

_PLACEMENT_KEYS = """\b
JSON keys: modes, search, model, modes_kept, placements (nodes, min_damping, damping per
mode), best first (greedy: the chosen set, then the set after each earlier step).
"""


@click.command(epilog=_PLACEMENT_KEYS)
@config_argument
@click.option(
    "--candidates", required=True, metavar="N1,N2,…",
    help="Comma-separated joint node ids to try, each once.",
)  # fmt: skip
@click.option("--actuators", type=int, default=2, show_default=True, help="Joints to control.")
@click.option(
    "--count", type=int, default=5, show_default=True, help="Number of modes to damp (the first N)."
)
@click.option(
    "--kind", type=click.Choice(["moment", "force"]), default="moment", show_default=True,
    help="Actuator at each joint.",
)  # fmt: skip
@click.option(
    "--moment-axis", "axis", metavar="AX,AY,AZ", default=None,
    help="A 3-D structure's moment direction (global), for every candidate.",
)  # fmt: skip
@click.option(
    "--search", "method", type=click.Choice(["exhaustive", "greedy"]), default="exhaustive",
    show_default=True,
    help="Every set of --actuators joints, or one joint at a time (greedy: at each step the "
    "joint whose addition scores best; n + (n−1) + … sets).",
)  # fmt: skip
@click.option(
    "--model", type=click.Choice(["exact", "fe"]), default="exact", show_default=True,
    help="Model of the closed loop each set is scored by: exact (no truncation; on the band "
    "beyond 300 joint DOFs) or the FE model's lowest --modes modes, found once for the study.",
)  # fmt: skip
@click.option(
    "--modes", type=int, default=None,
    help="Retained modes N of the FE plant, with --model fe [default: 20, at least --count]; "
    "the modes above are left out.",
)  # fmt: skip
@scheduler_option("serial")
@deck_options(actuators=False)
@json_option
def placement(
    config, candidates, actuators, count, kind, axis, method, model, modes, scheduler, as_json
) -> None:
    """Which joints of the structure in CONFIG to control, each set designed joint by joint
    and ranked by the smallest closed-loop damping of the first --count modes: every set of
    --actuators joints among --candidates (--search exhaustive, at most 1,000 sets;
    docs/limits.md), or one joint at a time (--search greedy); each set's loop exact
    (--model exact) or FE-modal (--model fe).

    Once the first set is done, an estimate of the whole study's time is printed on stderr
    (greedy: a lower bound, its sets grow); on a terminal a progress bar follows it."""
    from waveabsorb.report.serialize_structure import placement_document
    from waveabsorb.structure.study import fe_modes_kept, placement_study

    structure = structure_of(config)
    if structure is None:
        raise click.UsageError("placement needs a structure config ([structure] table)")
    nodes = [c.strip() for c in candidates.split(",")]
    if "" in nodes and any(nodes):  # "T1,,T2" or "T1,": an id left out, not dropped in silence
        raise click.BadParameter(
            f"{candidates!r} has an empty item: give node ids separated by single commas",
            param_hint="--candidates",
        )
    nodes = [n for n in nodes if n]
    direction = None if axis is None else parse_direction(axis, "--moment-axis")
    if direction is None and kind == "moment" and structure.is_spatial:
        raise click.UsageError(
            f"{structure.name!r} is 3-D: give its moment actuators' direction, --moment-axis "
            "AX,AY,AZ (or --kind force)"
        )
    if modes is not None and model != "fe":
        raise click.UsageError("--modes applies to --model fe (the exact loop keeps every mode)")
    with _placement_progress(as_json, greedy=method == "greedy") as progress:
        results = placement_study(
            structure, nodes, actuators, count, kind=kind, scheduler=scheduler, progress=progress,
            axis=direction, method=method, model=model, modes=modes,
        )  # fmt: skip
    kept = fe_modes_kept(structure, count, modes) if model == "fe" else None
    document = placement_document(results, count, search=method, model=model, modes_kept=kept)
    if as_json:
        print_json(document)
        return
    rows = [(", ".join(p.nodes), p.score, *p.damping) for p in results]
    columns = ["joints", "min_damping"] + [f"mode {k + 1}" for k in range(count)]
    title = "placements, best first" if method == "exhaustive" else (
        "greedy placement: the chosen set, then each earlier step")  # fmt: skip
    model_text = "exact loop" if model == "exact" else f"FE loop, {kept} modes kept"
    print_table(f"{structure.name}: {title} ({model_text})", columns, rows)


def duration_text(seconds: float) -> str:
    """A duration as a person reads it: ``0.42 s``, ``38 s``, ``7.8 min``, ``2.1 h``."""
    if seconds < 10:
        return f"{seconds:.2g} s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.2g} min"
    return f"{seconds / 3600:.2g} h"


@contextlib.contextmanager
def _placement_progress(as_json: bool, greedy: bool = False):
    """The study's ``progress``: the estimate line on stderr once the first placement is
    timed, and a rich progress bar on stderr, only on a terminal and never with --json
    (stdout keeps the one JSON document or the table). ``greedy``: the estimate is a lower
    bound (each step's sets have one joint more than the last's)."""
    import sys
    import time

    from waveabsorb.structure.study import estimate_s

    bar = None
    state: dict = {}

    def progress(done: int, total: int, workers: int) -> None:
        nonlocal bar
        if done == 0:
            state["start"] = time.perf_counter()
            return
        if done == 1 and total > 1:
            first = time.perf_counter() - state["start"]
            guess = estimate_s(first, total, workers)
            what = "greedy evaluations" if greedy else "placements"
            about = "at least" if greedy else "about"
            click.echo(
                f"waveabsorb: placement: {total:,} {what}; the first took "
                f"{duration_text(first)}: {about} {duration_text(guess)} in all",
                err=True,
            )
            if not as_json and sys.stderr.isatty():
                from rich.console import Console
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TextColumn,
                    TimeRemainingColumn,
                )

                bar = Progress(
                    TextColumn("placements"), BarColumn(), MofNCompleteColumn(),
                    TimeRemainingColumn(), console=Console(stderr=True), transient=True,
                )  # fmt: skip
                bar.start()
                state["task"] = bar.add_task("placements", total=total, completed=1)
        if bar is not None:
            bar.update(state["task"], completed=done)

    try:
        yield progress
    finally:
        if bar is not None:
            bar.stop()
