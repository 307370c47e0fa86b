"""``waveabsorb report``: the whole study of a beam as one self-contained HTML file."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    config_argument,
    disturbance_option,
    echo,
    force_option,
    json_option,
    out_option,
    print_json,
)
from waveabsorb.cli.loop_options import law_options
from waveabsorb.simulate.responses import BEAM_M_DISTURBANCE_HZ

REPORT_FILES = ("report.html", "report.json")
_KEYS_HELP = """\b
JSON keys: beam, run (as 'waveabsorb run --json'), loop (as 'waveabsorb loop --json'),
loop_forced (as 'waveabsorb simulate'), loop_folded_modes, loop_max_stable_gain, exact
(as 'waveabsorb exact'; null where it does not cover the ends), approximation,
absorbed_power (frequency_hz, fraction_kappa_hinf, fraction_kappa_power), experiment
(built-in beam, as 'waveabsorb experiment'); files.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@law_options
@disturbance_option(BEAM_M_DISTURBANCE_HZ, "Disturbance frequency (Hz) of the 0.05 N·m moment.")
@out_option("report.html and report.json", writes=True)
@force_option("report files already in --out")
@json_option  # fmt: skip
def report(config, settings, disturbance_hz, out_dir, force, as_json) -> None:
    """Beam, modes, wave design, approximation, closed loop, forced response, gain trade-off
    and (built-in beam) the thesis' figures and tables, as report.html in --out."""
    from waveabsorb.cli.controller_plant import loop_plant
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.full_report import build_report
    from waveabsorb.report.html import report_html
    from waveabsorb.report.serialize import dumps
    from waveabsorb.report.serialize_report import report_document

    check_outputs(out_dir, REPORT_FILES, force)
    # a controller file's plant; a [modal] config refused
    beam, settings = loop_plant(config, settings, keep_modes=False, command="report")
    built = build_report(beam, settings, disturbance_hz=disturbance_hz)
    document = report_document(built)
    files = {"report.html": report_html(built), "report.json": dumps(document, ensure_ascii=False)}
    written = write_outputs(out_dir, files, force)
    if as_json:
        print_json(document | {"files": written})
        return
    analysis = built.loop.analysis
    verdict = "stable" if analysis.stable else "UNSTABLE: " + ", ".join(analysis.unstable)
    echo(f"{settings.law}, gain {settings.gain:g}: {verdict}")
    echo("report: " + ", ".join(written))
