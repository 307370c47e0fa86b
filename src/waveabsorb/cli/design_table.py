"""The table ``waveabsorb design`` prints for a weighted design (its JSON document's rows)."""

from __future__ import annotations

from waveabsorb.cli.common import print_table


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
