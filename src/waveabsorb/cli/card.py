"""``waveabsorb card``: a design's robustness card on the emulated rig."""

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
)

AXES = ("youngs_modulus_factor", "tip_mass_factor", "sample_period_factor", "loop_gain_db",
        "delay_periods")  # fmt: skip
LAWS = ("sqrt-filter", "derivative-filter")
CARD_JSON, CARD_SVG = "card.json", "card.svg"

_KEYS_HELP = """\b
JSON keys: dt_s, set (parameters, loops), designs (label, limits (name, nominal, low,
high, searched, bounded_low, bounded_high)); with --out also files.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option("--controller", "controller_file", default=None, metavar="FILE.json",
              help="A designed controller ('waveabsorb design --out'), carded beside the "
              "--compare-law laws.")  # fmt: skip
@click.option("--compare-law", "laws", multiple=True, type=click.Choice(LAWS),
              help="A law of the experiment, at its 6-dB gain, carded beside the controller "
              "(repeat) [default: sqrt-filter].")  # fmt: skip
@click.option("--vary", multiple=True, metavar="NAME=SPEC",
              help="An uncertain parameter of the set every axis value must be stable on "
              "[default: E×[0.85,1.05], tip mass×[0.9,1.1]].")  # fmt: skip
@click.option("--check-points", "points", type=int, default=2, show_default=True,
              help="Check grid over the set's box: values per --vary parameter (2: its "
              "corners), with the nominal.")  # fmt: skip
@click.option(
    "--axis",
    "axes",
    multiple=True,
    type=click.Choice(AXES),
    help="An axis to search (repeat) [default: all].",
)
@out_option("card.json and card.svg (the intervals side by side)")
@force_option("card.json and card.svg in --out")
@json_option
def card(config, controller_file, laws, vary, points, axes, out_dir, force, as_json) -> None:
    """Stability limits along Young's modulus, tip mass, the sampling clock, the loop gain
    and a computation delay, each over every loop of the design set, for each design."""
    from waveabsorb.cli.controller_plant import experiment_study
    from waveabsorb.controllers.designed import load_controller
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import dumps, jsonable
    from waveabsorb.report.serialize_design import card_document
    from waveabsorb.robust.card import experiment_cards

    if out_dir is not None:
        check_outputs(out_dir, (CARD_JSON, CARD_SVG), force)
    designed = None if controller_file is None else load_controller(controller_file)
    study = experiment_study(config, designed)  # a controller file's plant (its rig)
    dt = study.experiment.hardware.dt
    if designed is not None:
        designed.check_ts(dt, what=f"the rig's sampling period {dt!r} s", remedy="another rig")
    cards = experiment_cards(
        study.beam, designed, study.experiment, tuple(laws) or ("sqrt-filter",),
        axes=tuple(axes) or None, vary=tuple(vary) or None, points=points,
    )  # fmt: skip
    if designed is not None:  # the controller first, the laws it is compared with after
        cards = {designed.source: cards.pop(designed.source), **cards}
    first = next(iter(cards.values()))
    document = {
        "dt_s": dt,
        "set": {"parameters": list(first.set_names), "loops": jsonable(first.set_values)},
        "designs": [{"label": label, "limits": card_document(c)["limits"]}
                    for label, c in cards.items()],
    }  # fmt: skip
    if out_dir is not None:
        from waveabsorb.report.card_figure import card_figure
        from waveabsorb.report.figures import standalone_svg

        files = {CARD_JSON: dumps(document), CARD_SVG: standalone_svg(card_figure(cards))}
        document["files"] = write_outputs(out_dir, files, force)
    if as_json:
        print_json(document)
        return
    for label, c in cards.items():
        print_table(
            f"{label}: stable intervals over {_loops(first)} of the set",
            ["axis", "nominal", "stable from", "stable to"],
            [(a.name, a.nominal, _end(a.low, a.bounded_low), _end(a.high, a.bounded_high))
             for a in c.limits],
        )  # fmt: skip
    if out_dir is not None:
        echo("files: " + ", ".join(document["files"]))


def _end(value: float, bounded: bool) -> str:
    from waveabsorb.robust.card import end_text

    return end_text(value, bounded, f"{value:.4g}")


def _loops(card) -> str:
    count = 1 if card.set_values is None else len(card.set_values)
    return f"{count} loop" + ("s" if count != 1 else "")


def card_rows(card) -> list[tuple[str, str]]:
    """A card's axes as (label, "low … high") rows for a table, ``[]`` without a card."""
    if card is None:
        return []
    return [(f"card: {a.name} stable", f"{_end(a.low, a.bounded_low)} … "
             f"{_end(a.high, a.bounded_high)}") for a in card.limits]  # fmt: skip
