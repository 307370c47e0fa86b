"""The HTML report: offline (no http(s) URL), every number of ``run --json`` in it, renders in
headless Chromium without a console error, and an unstable design is shown as unstable."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.browser import chromium_page
from waveabsorb.report import figures

URL = re.compile(r"https?://", re.IGNORECASE)


def _numbers(value) -> list[float]:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return []
    if isinstance(value, int | float):
        return [value]
    items = value.values() if isinstance(value, dict) else value
    return [n for item in items for n in _numbers(item)]


def test_run_writes_a_self_contained_report_with_all_its_numbers(run_cli, tmp_path):
    out = tmp_path / "out"
    status, stdout, err = run_cli("run", "--out", str(out), "--json")
    assert status == 0, err
    payload = json.loads(stdout)
    html = (out / "report.html").read_text(encoding="utf-8")
    assert payload["report"] == [str(out / "report.html"), str(out / "report.json")]
    assert not URL.search(html), URL.search(html)
    assert "<script" not in html and "<img" not in html  # figures are inline SVG
    # Each figure once: the user's loop is the main job's √s+filter law, whose Bode, forced
    # response and trade-off section 7 shows (5 report figures + the job's 4).
    assert html.count("<svg") == 9
    assert html.count("This loop is the main job's sqrt-filter law") == 3
    numbers = _numbers({k: v for k, v in payload.items() if k not in ("figures", "report")})
    assert len(numbers) > 50
    missing = [n for n in numbers if json.dumps(n) not in html]
    assert missing == []
    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert report["run"] == {k: v for k, v in payload.items() if k not in ("figures", "report")}
    # The derivative loop is unstable at gain 1: said in red, naming mode 2.
    assert '<span class="unstable">UNSTABLE: mode 2</span>' in html
    assert "derivative-filter — UNSTABLE (mode 2)" in html  # its curves' label
    # The emulated experiment is left to 'waveabsorb report' (run's time budget), and the
    # report says where it is.
    assert "experiment" not in report and "<code>waveabsorb report</code>" in html
    # No 9-digit damping ratio in a table: every table cell has at most 6 significant digits.
    cells = re.findall(r"<td>[-−]?([\d.]+)(?:e[-+]?\d+)?</td>", html)
    digits = [c.replace(".", "").lstrip("0") for c in cells]
    assert len(cells) > 100 and max(len(d) for d in digits) <= 6
    with chromium_page() as (page, errors):
        page.goto((out / "report.html").as_uri())
        page.wait_for_load_state("load")
        assert page.locator("svg").count() == 9
        assert page.title() == "waveabsorb report: fss"
        assert errors == []


def test_report_command_and_an_unstable_design(run_cli, tmp_path):
    status, stdout, err = run_cli(
        "report", "--law", "sqrt-filter", "--gain", "12", "--out", str(tmp_path), "--json"
    )
    assert status == 0, err
    document = json.loads(stdout)
    assert document["loop"]["stable"] is False and document["loop"]["unstable"] == ["mode 2"]
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert not URL.search(html)
    assert "closed, sqrt-filter gain 12 — UNSTABLE (mode 2)" in html  # Bode, forced labels
    assert "unstable: no steady state" in html
    assert html.count("<svg") == 13  # a loop of its own: its three figures; and the card
    # Section 9: the rig's robustness card of sqrt+filter at its 6-dB gain (issue 27).
    assert "9. Robustness card (emulated rig)" in html
    cards = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))["cards"]
    (label,) = cards
    limits = {a["name"]: a for a in cards[label]["limits"]}
    assert label.startswith("sqrt-filter (gain 5.43")
    assert limits["loop_gain_db"]["high"] == pytest.approx(2.29, abs=0.01)
    # The thesis' tables beside the emulated ones (built-in beam).
    for table in ("Table 3", "Table 4", "Table 5", "Fig. 4", "Fig. 9", "Fig. 10"):
        assert table in html
    report = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    assert report["experiment"]["thesis"]["initial_condition"][1]["damping_ratio"] == 3.7e-2
    assert "<td>0.037</td>" in html  # Table 4's √s damping, as printed
    # Its own files are refreshed; a foreign one is not replaced without --force.
    assert run_cli("report", "--out", str(tmp_path))[0] == 0
    (tmp_path / "report.html").write_text("mine", encoding="utf-8")
    status, _, err = run_cli("report", "--out", str(tmp_path))
    assert status == 2 and "--force" in err
    status, _, err = run_cli("report", "--out", str(tmp_path), "--continuous")
    assert status == 2 and err.count("\n") == 1


def test_unstable_series_are_drawn_red_and_labelled():
    t = np.linspace(0, 1, 50)
    label = figures.unstable_label("closed", ["mode 2"])
    svg = figures.time_response_figure(
        t, [("open", np.sin(t)), (label, np.exp(5 * t))], title="x", ylabel="θ (rad)",
        unstable=[label], fmt="svg",
    )  # fmt: skip
    assert "closed — UNSTABLE (mode 2)" in svg
    assert figures.UNSTABLE_COLOR in svg
    plain = figures.time_response_figure(
        t, [("open", np.sin(t)), ("closed", np.exp(5 * t))], title="x", ylabel="θ (rad)",
        fmt="svg",
    )  # fmt: skip
    assert figures.UNSTABLE_COLOR not in plain


def test_the_appendix_is_collapsed_utf8_json_and_escaped(run_cli, tmp_path, monkeypatch):
    from html import unescape

    from waveabsorb.report import html as report_html

    # A string that needs every kind of care: HTML markup, an entity, non-ASCII text.
    probe = "</pre><b>&amp; § σ̄ — κ√s"
    document = report_html.report_document
    monkeypatch.setattr(
        report_html, "report_document", lambda report: document(report) | {"probe": probe}
    )
    status, _, err = run_cli("report", "--out", str(tmp_path))
    assert status == 0, err
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    # Collapsed: one <details>, without the open attribute, and still no script.
    details = re.findall(r"<details\b([^>]*)>", html)
    assert details == [""], details
    assert "<script" not in html
    appendix = re.search(r"<details><summary>.*?</summary><pre>(.*?)</pre></details>", html, re.S)
    assert appendix is not None
    text = appendix.group(1)
    # Escaped for HTML: no raw markup, every "&" starts an entity.
    assert "<" not in text and ">" not in text
    assert not re.search(r"&(?!(?:amp|lt|gt);)", text)
    assert "&lt;/pre&gt;&lt;b&gt;&amp;amp; § σ̄ — κ√s" in text
    # UTF-8, not ASCII escapes: "§" as itself (the thesis' sources cite sections), no \uXXXX.
    assert not re.search(r"\\u[0-9a-fA-F]{4}", text), re.search(r".{30}\\u[0-9a-fA-F]{4}", text)
    assert "§IV" in text
    # The same document as report.json, which the command line writes (its own escaping).
    on_disk = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    assert json.loads(unescape(text)) == on_disk | {"probe": probe}
    with chromium_page() as (page, errors):
        page.goto((tmp_path / "report.html").as_uri())
        page.wait_for_load_state("load")
        assert not page.locator("details pre").is_visible()  # closed on screen
        page.emulate_media(media="print")
        assert not page.locator("details pre").is_visible()  # and left out of a printout
        page.locator("details summary").click()
        assert page.locator("details pre").is_visible()  # a reader opens it
        assert errors == []
