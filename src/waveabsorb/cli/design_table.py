"""What ``waveabsorb design`` prints for a weighted design (its JSON document's rows), and
its ``--pairs`` design of a modal model's pairs."""

from __future__ import annotations

import click

from waveabsorb.cli.common import print_json, print_table

PAIRS_OPTIONS = ("pairs", "vary", "target_modes", "seed", "maxiter", "ts", "cutoff")
"""The options ``design --pairs`` reads (any other typed is refused, not ignored)."""


def print_weighted(document: dict, spec, card, files: list[str], name: str) -> None:
    """Print the weighted design's quantities: the wave design, its fit, the set, the check
    grid, the prediction, the card and the files written."""
    from waveabsorb.cli.card import card_rows

    predicted = document["predicted"]
    rows = [
        ("junction", document["junction"]),
        ("sensor_offset_m", spec.sensor_offset_m),
        ("sigma_bound (per-frequency optimum)", document["sigma_bound"]),
        ("sigma_fit (fitted controller)", document["sigma_fit"]),
        ("fit_order", spec.order),
        ("fit_max_relative_error", document["fit_max_relative_error"]),
        ("objective", spec.objective),
        ("worst damping ratios over the set", ", ".join(
            "—" if z is None else f"{z:.4g}" for z in document["set"]["worst_damping_ratios"])),
        ("check grid: loops, unstable", "—" if document["grid"] is None else
         f"{document['grid']['loops']}, {document['grid']['unstable_loops']}"),
        ("worst damping ratios over the grid", "—" if document["grid"] is None else ", ".join(
            "—" if z is None else f"{z:.4g}" for z in document["grid"]["worst_damping_ratios"])),
        ("predicted stable (set and grid)", predicted["stable"]),
        ("predicted mode1_damping (nominal)", predicted["mode1_damping"]),
        ("predicted gain_margin_db (nominal)", predicted["gain_margin_db"]),
        ("least gain margin (dB): set, grid", f"{document['set']['min_gain_margin_db']}, "
         f"{'—' if document['grid'] is None else document['grid']['min_gain_margin_db']}"),
        ("modes retained (FE model's)", f"{document['set']['modes']['retained']} "
         f"({document['set']['modes']['fe_degrees_of_freedom']})"),
        *card_rows(card),
        ("files", ", ".join(files) or "—"),
    ]  # fmt: skip
    print_table(f"Weighted wave design: {name}", ["quantity", "value"], rows, labels=True)


def pairs_design(config, typed: set[str], options: dict, as_json: bool) -> None:
    """``design MODEL --pairs N``: the pairs' gain factors alone and together
    (:func:`waveabsorb.robust.pairs_design.design_pair_gains`), the loop sampled at ``--ts``
    with each pair's √s+filter at ``--cutoff``."""
    from waveabsorb.config import load_modal
    from waveabsorb.loop.setup import LoopSettings
    from waveabsorb.robust.design_spec import DesignSpec
    from waveabsorb.robust.pairs_design import design_pair_gains

    ignored = ["--" + name.replace("_", "-") for name in sorted(typed - set(PAIRS_OPTIONS))]
    if ignored:
        raise click.UsageError(
            f"--pairs chooses the pairs' gains: {', '.join(ignored)} would be ignored"
        )
    model = load_modal(config)
    if model is None:
        raise click.UsageError("--pairs designs a modal model's pairs: give a [modal] CONFIG")
    if not options["vary"]:
        raise click.UsageError("--pairs needs the set: give --vary NAME=SPEC")
    spec = DesignSpec()
    ts = options["ts"] if "ts" in typed else spec.ts_s
    cutoff = options["cutoff"] if "cutoff" in typed else spec.filter_cutoff_rad_s
    modes = options["target_modes"] if "target_modes" in typed else spec.modes
    seed = options["seed"] if "seed" in typed else spec.seed
    maxiter = options["maxiter"] if "maxiter" in typed else spec.maxiter
    settings = LoopSettings(law="sqrt-filter", dt=ts, cutoff_rad_s=cutoff)
    result = design_pair_gains(model, settings, options["pairs"], tuple(options["vary"]),
                               modes=modes, seed=seed, maxiter=maxiter)  # fmt: skip
    document = {
        "modal": model.name,
        "pairs": [{"input": i, "output": o} for i, o in result.pairs],
        "ts_s": ts, "cutoff_rad_s": cutoff, "target_modes": modes, "models": result.models,
        "independent_factors": result.independent_factors.tolist(),
        "joint_factors": result.joint_factors.tolist(),
        "wave_damping": result.wave_damping,
        "independent_damping": result.independent_damping,
        "joint_damping": result.joint_damping,
    }  # fmt: skip
    if as_json:
        print_json(document)
        return
    rows = [
        ("each pair's wave design (factors 1)", "—", result.wave_damping),
        ("each pair alone, then together",
         ", ".join(f"{f:.4g}" for f in result.independent_factors), result.independent_damping),
        ("together", ", ".join(f"{f:.4g}" for f in result.joint_factors), result.joint_damping),
    ]  # fmt: skip
    print_table(
        f"Pairs of {model.name}: least damping of modes 1..{modes} over {result.models} loops",
        ["gain factors chosen", "factors", "least_damping_ratio"], rows,
    )  # fmt: skip
