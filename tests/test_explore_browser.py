"""The explorer in a real browser (headless Chromium): the gain slider past the stability
limit shows the loop unstable and names the mode, and exporting it warns on the page; after
a new sampling period the damping on the page equals ``waveabsorb loop --json`` to the
digits shown."""

from __future__ import annotations

import pytest

import waveabsorb as wa
from tests.browser import chromium_page
from waveabsorb.explore.server import BackgroundServer

SETTLE_MS = 300_000
"""A hang guard, not a time limit: an update takes ~40 ms; a busy machine may take many
times that, and only a page that never settles should fail."""


def _settle(page) -> None:
    page.wait_for_function("document.body.dataset.settled", timeout=SETTLE_MS)


def _page_modes(page) -> dict[int, tuple[str, str]]:
    rows = page.locator("#damping-table tbody tr")
    found = {}
    for k in range(rows.count()):
        row = rows.nth(k)
        found[int(row.get_attribute("data-mode"))] = (
            row.locator("td.damping_ratio").inner_text(),
            row.get_attribute("class") or "",
        )
    return found


def test_explorer_in_chromium(run_json, tmp_path):
    with BackgroundServer(wa.fss()) as url, chromium_page() as (page, errors):
        page.goto(url + "/")
        _settle(page)
        assert page.locator("#verdict").inner_text() == "STABLE"

        # The slider to its top (gain 100): past the √s+filter limit of about 10.9.
        page.locator("#gain-slider").focus()
        page.keyboard.press("End")
        page.wait_for_function(
            "document.getElementById('verdict').textContent.startsWith('UNSTABLE')",
            timeout=SETTLE_MS,
        )
        _settle(page)
        expected = run_json("loop", "--gain", "100")
        assert not expected["stable"]
        verdict = page.locator("#verdict").inner_text()
        assert verdict == "UNSTABLE: " + ", ".join(expected["unstable"])
        assert "mode" in verdict
        shown = _page_modes(page)
        for label in expected["unstable"]:
            assert "unstable" in shown[int(label.split()[1])][1]  # the offending row is red

        # Exporting this unstable loop still saves the file, and the page says so.
        with page.expect_download(timeout=SETTLE_MS) as download:
            page.locator("#export").click()
        assert download.value.suggested_filename == "fss.json"
        page.wait_for_function(
            "document.getElementById('export-status').dataset.stable === 'false'",
            timeout=SETTLE_MS,
        )
        status = page.locator("#export-status")
        assert "UNSTABLE loop" in status.inner_text() and status.is_visible()

        # A new sampling period and a stable gain: the page's damping equals loop --json.
        page.locator("#gain-slider").evaluate(
            "(e) => { e.value = '0.3'; e.dispatchEvent(new Event('input')); }"
        )
        page.locator("#ts_s").fill("0.005")
        page.locator("#ts_s").press("Enter")
        page.wait_for_function(
            "document.body.dataset.settled.includes('ts_s=0.005')", timeout=SETTLE_MS
        )
        gain = page.evaluate("String(Math.pow(10, 0.3))")
        expected = run_json("loop", "--gain", gain, "--ts", "0.005")
        assert expected["stable"] and page.locator("#verdict").inner_text() == "STABLE"
        shown = _page_modes(page)
        assert sorted(shown) == [m["mode"] for m in expected["modes"]]
        for mode in expected["modes"]:
            text = shown[mode["mode"]][0]
            # The page shows four significant digits (toPrecision(4)).
            assert float(text) == float(f"{mode['damping_ratio']:.3e}"), (mode, text)
        assert float(page.locator("#gain-value").inner_text()) == pytest.approx(
            float(gain), rel=5e-4
        )
        shot = tmp_path / "explore.png"
        page.screenshot(path=str(shot), full_page=True)
        print(f"explorer screenshot: {shot}")
        assert shot.stat().st_size > 10_000
        assert errors == [], errors

        # A refused setting: the library's message on the page, no stale verdict.
        page.locator("#ts_s").fill("0")
        page.locator("#ts_s").press("Enter")
        page.wait_for_function(
            "document.getElementById('error').textContent.includes('dt (sampling period)')",
            timeout=SETTLE_MS,
        )
        assert page.locator("#verdict").inner_text().startswith("settings refused")
