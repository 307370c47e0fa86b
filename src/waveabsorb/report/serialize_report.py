"""``report.json``: the numbers of the HTML report (:mod:`waveabsorb.report.full_report`).

It holds ``run`` (exactly ``waveabsorb run --json``'s document without the file list),
``loop`` (``waveabsorb loop --json`` of the report's loop), its forced response, the beam
against the exact model, the approximation errors, the absorbed power against frequency
and, for the built-in beam, the emulated experiment beside the thesis.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from waveabsorb.report.serialize import (
    Document,
    approximation_document,
    exact_document,
    experiment_document,
    forced_document,
    jsonable,
    loop_document,
    run_document,
)

if TYPE_CHECKING:
    from waveabsorb.report.full_report import Report


def report_document(report: Report) -> Document:
    """The report's numbers, full precision."""
    loop = report.loop
    settings = loop.settings
    document: Document = {
        "beam": report.beam_name,
        "run": run_document(report.job),
        "loop": loop_document(report.study),
        "loop_forced": forced_document(loop.forced),
        "loop_folded_modes": list(loop.folded_modes),
        "loop_max_stable_gain": loop.sweep.max_stable_gain,
        "exact": None if report.truncation is None else exact_document(report.truncation),
        "approximation": approximation_document(0.5, settings.band_rad_s, report.approximations),
        "absorbed_power": {
            "frequency_hz": report.power_frequency_hz,
            "fraction_kappa_hinf": report.absorbed_hinf,
            "fraction_kappa_power": report.absorbed_power,
        },
    }
    if report.experiment is not None:
        document["experiment"] = experiment_document(report.experiment)
    if report.cards is not None:
        from waveabsorb.report.serialize_design import card_document

        document["cards"] = {label: card_document(c) for label, c in report.cards.items()}
    return jsonable(document)
