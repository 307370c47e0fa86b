"""``waveabsorb modes``: natural frequencies (and mode shapes) of the finite-element beam."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table
from waveabsorb.cli.structure import deck_options

_KEYS_HELP = """\b
JSON keys: beam, frequencies_hz; with --shapes also node_positions_m and mode_shapes
(mode, displacement_m_per_sqrt_kg, rotation_rad_per_sqrt_kg).
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option("--count", type=int, default=None, help="Number of modes [default: all, at most 16].")
@click.option("--shapes", is_flag=True, help="Include mass-normalized mode shapes.")
@deck_options()
@json_option
def modes(config: str | None, count: int | None, shapes: bool, as_json: bool) -> None:
    """Natural frequencies of the beam in CONFIG (default: the built-in FSS beam)."""
    from waveabsorb.cli.structure import refuse_beam_options, structure_of

    structure = structure_of(config)
    if structure is not None:  # a [structure] config: frames and trusses
        from waveabsorb.cli.structure import modes_command

        refuse_beam_options(("count", "as_json"))
        return modes_command(structure, count, as_json)
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import default_mode_count, modal_analysis
    from waveabsorb.config import load_study
    from waveabsorb.report.serialize import modes_document

    beam = load_study(config).beam
    fe = assemble(beam)
    if count is None:
        count = default_mode_count(fe.n_dof)
    modal = modal_analysis(fe, count)
    if as_json:
        print_json(modes_document(beam, modal, shapes))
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
