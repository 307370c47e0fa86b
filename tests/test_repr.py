"""Result objects print as short summaries (a few lines, the key numbers with their units)
and show a small escaped HTML table in a notebook (``_repr_html_``)."""

from __future__ import annotations

import dataclasses
from html.parser import HTMLParser
from typing import ClassVar

import numpy as np
import pytest

import waveabsorb as wa

MAX_LINES = 12
MAX_LINE_CHARS = 120
MAX_CHARS = 1200


@pytest.fixture(scope="module")
def fss_results():
    """One of every printed result, from the FSS beam (about 2 s)."""
    from waveabsorb.beam.exact import exact_modes
    from waveabsorb.simulate.responses import initial_condition_response

    beam = wa.fss()
    settings = wa.LoopSettings()
    setup = wa.build_loop(beam, settings)
    time_s = np.arange(0.0, 20.0, 0.01)
    decay = np.exp(-0.02 * time_s) * np.cos(2 * np.pi * time_s)
    experiment = wa.run_experiment(beam)
    state = np.zeros(2 * setup.plant.n_modes)
    state[1] = 1.0
    return {
        "LoopAnalysis": wa.analyse(setup.plant, setup.controller),
        "LoopSetup": setup,
        "Margins": wa.margins(setup.plant, setup.controller),
        "SweepResult": wa.gain_sweep(setup.plant, setup.unit_controller, [0.5, 1.0, 5.0, 20.0]),
        "LoopStudy": wa.loop_study(beam, settings, gains=[0.5, 1.0, 2.0]),
        "ForcedResponse": wa.forced_response(setup.plant, setup.controller, 1.0),
        "InitialConditionResponse": initial_condition_response(
            setup.plant, setup.controller, state, 2.0
        ),
        "ModalModel": setup.modal,
        "FEModel": setup.modal.fe,
        "ExactBeam": wa.exact_beam(beam),
        "ExactModes": exact_modes(wa.exact_beam(beam), 4),
        "ControlLaw": setup.law,
        "Zpk": setup.controller,
        "ModalPlant": setup.plant.continuous,
        "DiscreteModalPlant": setup.plant,
        "TruncationReport": wa.truncation_report(beam, 4, law=setup.law),
        "RootDesign": wa.design(beam, points=3),
        "DecayEstimate": wa.identify_decay(time_s, decay),
        "ExportedController": wa.export_controller(beam, settings, target="json"),
        "ExperimentResult": experiment,
        "EmulatorResult": next(iter(experiment.free_decay.records.values())),
        "MainJob": (job := wa.main_job(beam)),
        "LawResult": job.laws[1],
    }


NAMES = [
    "LoopAnalysis", "LoopSetup", "Margins", "SweepResult", "LoopStudy", "ForcedResponse",
    "InitialConditionResponse", "ModalModel", "FEModel", "ExactBeam", "ExactModes",
    "ControlLaw", "Zpk", "ModalPlant", "DiscreteModalPlant", "TruncationReport", "RootDesign",
    "DecayEstimate", "ExportedController", "ExperimentResult", "EmulatorResult", "MainJob",
    "LawResult",
]  # fmt: skip


@pytest.mark.parametrize("name", NAMES)
def test_repr_is_a_short_summary(fss_results, name):
    result = fss_results[name]
    text = repr(result)
    lines = text.splitlines()
    assert type(result).__name__ == name
    assert lines[0].startswith(name), lines[0]
    assert 1 <= len(lines) <= MAX_LINES, text
    assert len(text) <= MAX_CHARS, text
    assert all(len(line) <= MAX_LINE_CHARS for line in lines), text
    assert "array(" not in text and "[[" not in text, text  # no array dumped
    assert str(result) == text


@pytest.mark.parametrize("name", NAMES)
def test_results_stay_frozen_dataclasses(fss_results, name):
    result = fss_results[name]
    assert dataclasses.is_dataclass(result)
    field = dataclasses.fields(result)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(result, field, None)


def test_loop_analysis_names_its_key_numbers(fss_results):
    analysis = fss_results["LoopAnalysis"]
    text = repr(analysis)
    mode1 = analysis.modes[0]
    assert text.startswith("LoopAnalysis: stable, T = 0.01 s, 16 modes")
    assert f"mode 1: {mode1.open_loop_frequency_hz:.4g} → {mode1.frequency_hz:.4g} Hz" in text
    assert f"ζ 0.0036 → {mode1.damping_ratio:.4g}" in text  # 0.007103
    assert "0.007103" in text
    assert "12 more in .modes" in text


def test_an_unstable_loop_says_so_and_names_the_mode(fss_results):
    setup = fss_results["LoopSetup"]
    text = repr(wa.analyse(setup.plant, setup.controller, 20.0))
    assert text.startswith("LoopAnalysis: UNSTABLE")
    assert "unstable: mode 2" in text


def test_the_other_summaries_name_their_key_numbers(fss_results):
    m = fss_results["Margins"]
    assert f"gain {m.gain_margin_db:.4g} dB" in repr(m) and "rad/s" in repr(m)
    sweep = fss_results["SweepResult"]
    assert f"max stable gain: {sweep.max_stable_gain:.4g}" in repr(sweep)
    assert f"{sweep.max_stable_mode1_damping:.4g}" in repr(sweep)
    forced = fss_results["ForcedResponse"]
    assert f"reduction {forced.reduction_db:.4g} dB" in repr(forced)
    modal = fss_results["ModalModel"]
    assert "16 modes" in repr(modal) and "1.013" in repr(modal) and "Hz" in repr(modal)
    design = fss_results["RootDesign"]
    assert "κ = 0.186209 N·m·s^½/rad" in repr(design)
    assert "κ is 1.79 % above BEAM.M's kh = 0.182926" in repr(design)
    assert "κ = 0.186209 N·m·s^½/rad" in repr(fss_results["ControlLaw"])
    assert "T = 0.01 s" in repr(fss_results["Zpk"])
    assert "13 above the Nyquist 50 Hz" in repr(fss_results["DiscreteModalPlant"])
    assert "(thesis 0.0037)" in repr(fss_results["ExperimentResult"])
    job = fss_results["MainJob"]
    assert "16 (13 above Nyquist)" in repr(job) and "0.186209 N·m·s^½/rad" in repr(job)
    derivative = job.laws[1].analysis.modes[1].damping_ratio
    assert "UNSTABLE (mode 2); ζ1 0.0036 → " in repr(fss_results["LawResult"])
    assert f"ζ2 → {derivative:.4g}" in repr(job)  # the negative ζ, not hidden


class _Checker(HTMLParser):
    ALLOWED: ClassVar[set[str]] = {"table", "caption", "b", "tbody", "tr", "th", "td"}

    def __init__(self):
        super().__init__()
        self.open: list[str] = []
        self.tags: set[str] = set()
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        self.open.append(tag)

    def handle_endtag(self, tag):
        assert self.open and self.open.pop() == tag, f"</{tag}> closes nothing open"

    def handle_data(self, data):
        self.text.append(data)


def _check_html(markup: str) -> _Checker:
    checker = _Checker()
    checker.feed(markup)
    checker.close()
    assert checker.open == [], f"unclosed tags {checker.open}"
    assert checker.tags <= _Checker.ALLOWED, checker.tags
    assert markup.startswith("<table") and markup.endswith("</table>")
    return checker


@pytest.mark.parametrize("name", NAMES)
def test_repr_html_is_a_small_valid_table(fss_results, name):
    result = fss_results[name]
    markup = result._repr_html_()
    checker = _check_html(markup)
    assert len(markup) < 6 * MAX_CHARS
    assert "".join(checker.text).startswith(name)


def test_repr_html_escapes_every_text():
    name = '<script>alert("x")</script> & co'
    beam = wa.fss().model_copy(update={"name": name})
    for result in (wa.design(beam, points=3), wa.modal_analysis(beam)):
        markup = result._repr_html_()
        assert "<script>" not in markup
        assert "&lt;script&gt;" in markup and "&amp; co" in markup
        checker = _check_html(markup)
        assert name in "".join(checker.text)  # the reader sees the name as it is


def test_repr_keeps_a_name_on_one_line():
    beam = wa.fss().model_copy(update={"name": "two"})
    design = dataclasses.replace(wa.design(beam, points=3), beam="two\nlines")
    head = repr(design).splitlines()[0]
    assert head == r"RootDesign of two\nlines: κ = 0.186209 N·m·s^½/rad (closed-form)"
