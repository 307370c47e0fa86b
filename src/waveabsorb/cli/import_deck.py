"""``waveabsorb import``: a NASTRAN deck → the structure config (TOML) it describes; a modes
file (UFF dataset 55, a CSV of modes) → the modal model ([modal] TOML) it holds."""

from __future__ import annotations

import sys

import click

from waveabsorb.cli.common import echo, force_option, json_option, print_json, warn
from waveabsorb.cli.structure import actuators_from_option, ignore_unsupported_option
from waveabsorb.modal.description import INPUT_UNITS, OUTPUT_UNITS

_KEYS_HELP = """\b
JSON keys: structure, nodes, members, bars, lumped_masses, actuators, supports
({NODE: clamped|pinned}), ignored ({CARD: count}), toml_file (its path, or null);
without --toml also toml (the text). A modes file: modal, modes, frequencies_hz, inputs,
outputs, input_unit, output_unit, toml_file (or toml).
"""


@click.command("import", epilog=_KEYS_HELP)
@click.argument("deck", type=click.Path(dir_okay=False, path_type=str), metavar="FILE")
@click.option(
    "--toml", "toml_file", default=None, metavar="FILE.toml",
    help="Write the config to this file [default: print it on stdout].",
)  # fmt: skip
@actuators_from_option
@ignore_unsupported_option
@click.option(
    "--inputs", default=None, metavar="NODE:DIR,…",
    help="A UFF file's actuator points (DIR: x, y, z, rx, ry, rz), e.g. 12:z.",
)  # fmt: skip
@click.option(
    "--outputs", default=None, metavar="NODE:DIR,…",
    help="A UFF file's sensor points [default: the --inputs, collocated].",
)  # fmt: skip
@click.option("--input-unit", default="N", show_default=True,
              type=click.Choice(INPUT_UNITS), help="A modes file's input unit.")  # fmt: skip
@click.option("--output-unit", default="m", show_default=True,
              type=click.Choice(OUTPUT_UNITS), help="A modes file's output unit.")  # fmt: skip
@force_option("an existing --toml file")
@json_option
def import_deck(
    deck, toml_file, actuators_file, ignore_unsupported, inputs, outputs, input_unit,
    output_unit, force, as_json,
) -> None:  # fmt: skip
    """Read FILE and print or write the config it describes.

    \b
    A NASTRAN bulk data deck (.bdf, .dat or .nas: GRID, CBAR, CBEAM, PBAR, PBARL, PBEAM,
    MAT1, CONM2, SPC1, SPC, GRDSET, CORD2R; SI units) → the structure config: one member
    per chain of bars between joints (docs/structures.md, "NASTRAN import"); every
    structure command also takes the deck itself as its CONFIG.
    A modes file → the modal model ([modal]; docs/modal.md): UFF dataset 55 normal modes
    (.unv, .uff) at the --inputs and --outputs points, or a CSV of
    frequency_hz,damping_ratio,residue (one input, one output)."""
    from waveabsorb.io.modal_files import is_modal_file

    if is_modal_file(deck):
        if actuators_file is not None or ignore_unsupported:
            raise click.UsageError("--actuators-from and --ignore-unsupported apply to a "
                                   "NASTRAN deck, not to a modes file")  # fmt: skip
        return _import_modes(deck, toml_file, inputs, outputs, input_unit, output_unit, force,
                             as_json)  # fmt: skip
    for flag, value in (("--inputs", inputs), ("--outputs", outputs)):
        if value is not None:
            raise click.UsageError(f"{flag} applies to a UFF modes file (.unv, .uff)")
    from waveabsorb.config import load_deck
    from waveabsorb.io import is_deck
    from waveabsorb.report.files import check_file, write_atomic
    from waveabsorb.structure.write import structure_toml

    if not is_deck(deck):
        raise click.BadParameter(
            f"{deck!r} is not a NASTRAN deck (.bdf, .dat, .nas) nor a modes file (.unv, .uff, "
            ".csv)",
            param_hint="FILE",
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
    else:
        document = None
    _emit(document, text, written, f"{written}: {len(structure.nodes)} nodes, "
          f"{len(structure.members)} members from {loaded.bars} bars, "
          f"{len(structure.lumped_masses)} lumped masses")  # fmt: skip


def _emit(document: dict | None, text: str, written: str | None, line: str) -> None:
    """Print an import's JSON ``document`` (with the TOML ``text`` unless it was
    ``written``), or the text itself, or the one ``line`` saying what was written."""
    if document is not None:
        print_json(document if written else {**document, "toml": text})
    elif written is None:
        sys.stdout.write(text)
    else:
        echo(line)


def _points(text: str | None, flag: str) -> tuple[str, ...] | None:
    if text is None:
        return None
    points = tuple(p.strip() for p in text.split(",") if p.strip())
    if not points:
        raise click.BadParameter("give at least one NODE:DIR point", param_hint=flag)
    return points


def _import_modes(path, toml_file, inputs, outputs, input_unit, output_unit, force, as_json):
    """A modes file → its [modal] TOML (printed, or written to ``toml_file``)."""
    from pathlib import PurePath

    from waveabsorb.io.modal_files import read_modal_csv, read_uff_modes
    from waveabsorb.modal.parse import modal_toml
    from waveabsorb.report.files import check_file, write_atomic

    if toml_file is not None:
        check_file(toml_file, force)
    if PurePath(path).suffix.lower() == ".csv":
        for flag, value in (("--inputs", inputs), ("--outputs", outputs)):
            if value is not None:
                raise click.UsageError(f"{flag} applies to a UFF file: a modes CSV has one "
                                       "input and one output")  # fmt: skip
        model = read_modal_csv(path, input_unit=input_unit, output_unit=output_unit)
    else:
        points_in = _points(inputs, "--inputs")
        if points_in is None:
            raise click.UsageError("a UFF modes file needs --inputs NODE:DIR,… (the actuators)")
        points_out = _points(outputs, "--outputs") or points_in
        model = read_uff_modes(path, points_in, points_out, input_unit=input_unit,
                               output_unit=output_unit)  # fmt: skip
    text = modal_toml(model)
    written = None if toml_file is None else str(write_atomic(toml_file, text, force=force))
    if as_json:
        document = {
            "modal": model.name,
            "modes": model.n_modes,
            "frequencies_hz": model.frequencies_hz.tolist(),
            "inputs": list(model.inputs),
            "outputs": list(model.outputs),
            "input_unit": model.input_unit,
            "output_unit": model.output_unit,
            "toml_file": written,
        }
    else:
        document = None
    f = model.frequencies_hz
    _emit(document, text, written, f"{written}: {model.n_modes} modes ({f[0]:.4g} … "
          f"{f[-1]:.4g} Hz), inputs {', '.join(model.inputs)}, outputs "
          f"{', '.join(model.outputs)}")  # fmt: skip
