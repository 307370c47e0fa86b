"""``waveabsorb loop``: closed-loop poles, damping per mode, margins, gain sweep."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    echo,
    force_option,
    json_option,
    out_option,
    parse_range,
    print_json,
    print_table,
)
from waveabsorb.cli.loop_options import law_options
from waveabsorb.cli.structure import deck_options

_KEYS_HELP = """\b
JSON keys: law, gain, convention, ts_s, delay_s, plant_discretization, kappa_nm_s05_per_rad,
controller_order, stable, unstable, rigid_modes, spectral_radius, modes (mode,
frequency_hz, damping_ratio, open_loop_frequency_hz, open_loop_damping_ratio),
gain_margin_db, phase_margin_deg, phase_crossover_rad_s, gain_crossover_rad_s,
modes_above_nyquist (sampled loops); with --gain-sweep also sweep (gain, stable,
damping_ratios), max_stable_gain, max_stable_mode1_damping, all_sweep_gains_stable;
with --out also figures; with --controller also plant (source: controller file, or
config; name, mount, config, sha256 of the plant the file was designed for).
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@law_options
@click.option(
    "--gain-sweep",
    default=None,
    metavar="LO:HI:COUNT",
    help="Also sweep the gain factor over LO..HI (COUNT gains).",
)
@click.option(
    "--pairs",
    type=int,
    default=None,
    metavar="N",
    help="A modal model: close its first N (input k, output k) pairs, each with the loop's "
    "controller (decentralized; no margins) [default: one loop].",
)
@out_option("the open/closed-loop Bode plot (bode.png)")
@force_option("an existing bode.png")
@deck_options()
@json_option  # fmt: skip
def loop(config, settings, gain_sweep, pairs, out_dir, force, as_json) -> None:
    """Close M = −C θ around the beam and report poles, damping and margins."""
    from waveabsorb.cli.structure import refuse_beam_options, structure_of

    structure = structure_of(config)
    if structure is not None:  # a [structure] config: frames and trusses
        from waveabsorb.cli.structure import loop_command, typed_ts

        refuse_beam_options(("out_dir", "force", "as_json", "ts"))
        return loop_command(structure, 10, out_dir, force, as_json, typed_ts())
    from waveabsorb.cli.controller_plant import loop_plant, plant_field
    from waveabsorb.loop.study import loop_study, sweep_gains
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import loop_document
    from waveabsorb.report.study_figures import LOOP_BODE, loop_bode_png

    gains = sweep_gains(*parse_range(gain_sweep, "--gain-sweep", 3)) if gain_sweep else None
    if out_dir is not None:
        check_outputs(out_dir, (LOOP_BODE,), force)
    beam, settings = loop_plant(config, settings)  # a controller file's plant
    if pairs is not None:
        return _pairs(beam, settings, pairs, (gain_sweep, out_dir), as_json)
    study = loop_study(beam, settings, gains=gains)
    document = loop_document(study) | plant_field()
    if out_dir is not None:
        document["figures"] = write_outputs(out_dir, {LOOP_BODE: loop_bode_png(study.setup)}, force)
    if as_json:
        print_json(document)
        return
    analysis = study.analysis
    verdict = "stable" if analysis.stable else "UNSTABLE: " + ", ".join(analysis.unstable)
    title = f"{settings.law}, gain {settings.gain:g} ({settings.convention}) — {verdict}"
    rows = [
        (m.mode, m.open_loop_frequency_hz, m.frequency_hz, m.open_loop_damping_ratio,
         m.damping_ratio)
        for m in analysis.modes
    ]  # fmt: skip
    print_table(
        title,
        ["mode", "open_frequency_hz", "frequency_hz", "open_damping_ratio", "damping_ratio"],
        rows,
    )
    margin = study.margins
    echo(
        f"gain margin {margin.gain_margin_db:.3g} dB, "
        f"phase margin {margin.phase_margin_deg:.3g} deg"
    )
    if study.sweep is not None:
        bound = "≥ " if study.sweep.all_stable else ""  # every gain of the sweep is stable
        echo(
            f"largest stable gain {bound}{study.sweep.max_stable_gain:.4g}; "
            f"largest stable mode-1 damping {study.sweep.max_stable_mode1_damping:.4g}"
        )
    if out_dir is not None:
        echo("figures: " + ", ".join(document["figures"]))


def _pairs(model, settings, pairs: int, refused, as_json: bool) -> None:
    """``--pairs N``: the decentralized loop of a modal model's first N pairs."""
    from waveabsorb.cli.controller_plant import plant_field
    from waveabsorb.loop.pairs import pair_loop
    from waveabsorb.modal.description import ModalDescription
    from waveabsorb.report.serialize import pairs_document

    if not isinstance(model, ModalDescription):
        raise click.UsageError("--pairs closes a modal model's pairs; a beam has one patch")
    if any(value is not None for value in refused):
        raise click.UsageError("--pairs gives poles and damping; --gain-sweep and --out (the "
                               "Bode plot) are a single loop's")  # fmt: skip
    paired = pair_loop(model, settings, pairs)
    document = pairs_document(settings, paired) | plant_field()
    if as_json:
        print_json(document)
        return
    analysis = paired.analysis
    verdict = "stable" if analysis.stable else "UNSTABLE: " + ", ".join(analysis.unstable)
    names = ", ".join(f"{i}→{o}" for i, o in paired.pairs)
    print_table(
        f"{settings.law}, gain {settings.gain:g}, {len(paired.pairs)} pairs ({names}) — "
        f"{verdict}",
        ["mode", "open_frequency_hz", "frequency_hz", "open_damping_ratio", "damping_ratio"],
        [(m.mode, m.open_loop_frequency_hz, m.frequency_hz, m.open_loop_damping_ratio,
          m.damping_ratio) for m in analysis.modes],
    )  # fmt: skip
