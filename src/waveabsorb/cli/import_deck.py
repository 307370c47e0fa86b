"""``waveabsorb import``: a NASTRAN deck → the structure config (TOML) it describes."""

from __future__ import annotations

import sys

import click

from waveabsorb.cli.common import echo, force_option, json_option, print_json, warn
from waveabsorb.cli.structure import actuators_from_option, ignore_unsupported_option

_KEYS_HELP = """\b
JSON keys: structure, nodes, members, bars, lumped_masses, actuators, supports
({NODE: clamped|pinned}), ignored ({CARD: count}), toml_file (its path, or null);
without --toml also toml (the text).
"""


@click.command("import", epilog=_KEYS_HELP)
@click.argument("deck", type=click.Path(dir_okay=False, path_type=str), metavar="FILE.bdf")
@click.option(
    "--toml", "toml_file", default=None, metavar="FILE.toml",
    help="Write the structure config to this file [default: print it on stdout].",
)  # fmt: skip
@actuators_from_option
@ignore_unsupported_option
@force_option("an existing --toml file")
@json_option
def import_deck(deck, toml_file, actuators_file, ignore_unsupported, force, as_json) -> None:
    """Read the NASTRAN bulk data deck FILE.bdf (.bdf, .dat or .nas: GRID, CBAR, CBEAM,
    PBAR, PBARL, PBEAM, MAT1, CONM2, SPC1, SPC, GRDSET, CORD2R; SI units) and print or
    write the equivalent structure config: one member per chain of bars between joints
    (docs/structures.md, "NASTRAN import"). Every structure command also takes the deck
    itself as its CONFIG."""
    from waveabsorb.config import load_deck
    from waveabsorb.io import is_deck
    from waveabsorb.report.files import check_file, write_atomic
    from waveabsorb.structure.write import structure_toml

    if not is_deck(deck):
        raise click.BadParameter(
            f"{deck!r} is not a .bdf, .dat or .nas file", param_hint="FILE.bdf"
        )
    if toml_file is not None:
        check_file(toml_file, force)
    loaded = load_deck(deck, actuators=actuators_file, ignore_unsupported=ignore_unsupported)
    if loaded.ignored:
        warn(f"{deck}: ignored unsupported cards: "
             + ", ".join(f"{name} ({count})" for name, count in loaded.ignored))  # fmt: skip
    structure = loaded.structure
    comment = f"imported by waveabsorb from {deck} ({loaded.bars} bars)"
    if loaded.ignored:
        comment += "\nignored: " + ", ".join(name for name, _ in loaded.ignored)
    text = structure_toml(structure, comment)
    written = None if toml_file is None else str(write_atomic(toml_file, text, force=force))
    if as_json:
        document = {
            "structure": structure.name,
            "nodes": len(structure.nodes),
            "members": len(structure.members),
            "bars": loaded.bars,
            "lumped_masses": len(structure.lumped_masses),
            "actuators": len(structure.actuators),
            "supports": {n.id: n.support for n in structure.nodes if n.support != "free"},
            "ignored": dict(loaded.ignored),
            "toml_file": written,
        }
        print_json(document if written else {**document, "toml": text})
        return
    if written is None:
        sys.stdout.write(text)
        return
    echo(
        f"{written}: {len(structure.nodes)} nodes, {len(structure.members)} members from "
        f"{loaded.bars} bars, {len(structure.lumped_masses)} lumped masses"
    )
