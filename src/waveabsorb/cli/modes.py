"""``waveabsorb modes``: natural frequencies (and mode shapes) of the finite-element beam."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    force_option,
    json_option,
    print_json,
    print_table,
)
from waveabsorb.cli.structure import deck_options

_KEYS_HELP = """\b
JSON keys: beam, frequencies_hz; with --shapes also node_positions_m and mode_shapes
(mode, displacement_m_per_sqrt_kg, rotation_rad_per_sqrt_kg); with --modal-out also
modal_out (the file written). A [modal] model: modal, frequencies_hz, damping_ratios,
inputs, outputs, input_unit, output_unit.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option("--count", type=int, default=None, help="Number of modes [default: all, at most 16].")
@click.option("--shapes", is_flag=True, help="Include mass-normalized mode shapes.")
@click.option(
    "--modal-out",
    "modal_out",
    default=None,
    metavar="FILE.toml",
    help="Write the modal model ([modal]) to this file: a beam's at its patch (actuator → "
    "sensor, the --count modes); a structure's at its actuators (every FE mode, each "
    "joint's own κ).",
)
@force_option("an existing --modal-out file")
@deck_options()
@json_option
def modes(config, count, shapes, modal_out, force, as_json) -> None:
    """Natural frequencies of the beam in CONFIG (default: the built-in FSS beam)."""
    from waveabsorb.cli.structure import refuse_beam_options, structure_of
    from waveabsorb.config import load_modal

    structure = structure_of(config)
    if structure is not None:  # a [structure] config: frames and trusses
        from waveabsorb.cli.structure import modes_command

        refuse_beam_options(("count", "as_json", "modal_out", "force"))
        if modal_out is not None:  # its FE modes at its joints, each joint's own κ
            return _structure_modal_out(structure, count, modal_out, force, as_json)
        return modes_command(structure, count, as_json)
    model = load_modal(config)
    if model is not None:  # a [modal] config: its modes as given
        refuse_beam_options(("as_json",), "a modal model (its modes are given)")
        return _modal_modes(model, as_json)
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import default_mode_count, modal_analysis
    from waveabsorb.config import load_study
    from waveabsorb.report.serialize import modes_document

    beam = load_study(config).beam
    fe = assemble(beam)
    if count is None:
        count = default_mode_count(fe.n_dof)
    modal = modal_analysis(fe, count)
    document = modes_document(beam, modal, shapes)
    if modal_out is not None:
        from waveabsorb.modal.parse import modal_toml
        from waveabsorb.plant.described import beam_description
        from waveabsorb.report.files import check_file, write_atomic

        check_file(modal_out, force)
        text = modal_toml(beam_description(beam, modal, modal.n_modes))
        document["modal_out"] = str(write_atomic(modal_out, text, force=force))
    if as_json:
        print_json(document)
        return
    rows = [
        (i + 1, f, w)
        for i, (f, w) in enumerate(
            zip(modal.frequencies_hz, modal.natural_frequencies_rad_s, strict=True)
        )
    ]
    print_table(f"Natural frequencies: {beam.name}", ["mode", "frequency_hz", "omega_rad_s"], rows)
    if shapes:
        displacement, _ = modal.node_shapes()
        columns = ["node", "x_m"] + [f"mode {i + 1} w" for i in range(modal.n_modes)]
        shape_rows = [
            (node, x, *displacement[node]) for node, x in enumerate(beam.node_positions_m)
        ]
        print_table("Mode shapes (displacement, m/√kg)", columns, shape_rows)
    if modal_out is not None:
        click.echo(f"modal model: {document['modal_out']}")


def _modal_modes(model, as_json: bool) -> None:
    """The modes of a [modal] model, as given."""
    document = {
        "modal": model.name,
        "frequencies_hz": model.frequencies_hz.tolist(),
        "damping_ratios": model.damping_ratios.tolist(),
        "inputs": list(model.inputs),
        "outputs": list(model.outputs),
        "input_unit": model.input_unit,
        "output_unit": model.output_unit,
    }
    if as_json:
        print_json(document)
        return
    rows = [(i + 1, m.frequency_hz, m.damping_ratio) for i, m in enumerate(model.modes)]
    print_table(
        f"Modes of modal model {model.name}: inputs {', '.join(model.inputs)} "
        f"({model.input_unit}), outputs {', '.join(model.outputs)} ({model.output_unit})",
        ["mode", "frequency_hz", "damping_ratio"],
        rows,
    )


def _structure_modal_out(structure, count, path, force, as_json) -> None:
    """``modes STRUCTURE --modal-out FILE``: the structure's modal model, written."""
    from waveabsorb.modal.parse import modal_toml
    from waveabsorb.report.files import check_file, write_atomic
    from waveabsorb.structure.modal_export import structure_modal_model

    check_file(path, force)
    model = structure_modal_model(structure, 10 if count is None else count)
    written = str(write_atomic(path, modal_toml(model), force=force))
    if as_json:
        print_json({"structure": structure.name, "modes": model.n_modes,
                    "inputs": list(model.inputs),
                    "kappa_nm_s05_per_rad": list(model.kappa_nm_s05_per_rad),
                    "modal_out": written})  # fmt: skip
        return
    kappas = ", ".join(f"{k:.4g}" for k in model.kappa_nm_s05_per_rad)
    click.echo(f"{written}: {model.n_modes} FE modes at {', '.join(model.inputs)} (κ {kappas} "
               "N·m·s^½/rad)")  # fmt: skip
