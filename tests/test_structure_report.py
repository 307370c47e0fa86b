"""``run`` on a structure writes report.html: self-contained (inline SVG, no script, no URL),
its tables the JSON's numbers as rounded on the page, written all-or-nothing and never over
a user's file without --force; a 3-D structure with actuators and a planar one without."""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from html.parser import HTMLParser

import pytest

from tests.browser import chromium_page
from tests.test_structure3d import BOX
from tests.test_structure3d import _tripod as tripod_frame
from tests.test_structure3d_loop import _write
from tests.test_structure_cli import LFRAME
from waveabsorb.cli import main
from waveabsorb.structure.description import Actuator, Structure


class _Page(HTMLParser):
    """Sections (by ``<h2>``) with their tables' cell texts and figures' captions and
    ``<svg>`` sizes; every tag seen; the appendix's text."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.sections: dict[str, dict] = {}
        self.appendix = ""
        self._section: dict | None = None
        self._text: list[str] | None = None
        self._row: list[str] | None = None
        self._where: str | None = None
        self._svg_depth = 0

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "svg":
            if self._svg_depth == 0:
                self._section["figures"].append({"svg": 0, "caption": ""})
            self._svg_depth += 1
        if self._svg_depth:
            self._section["figures"][-1]["svg"] += 1
            return
        if tag in ("h2", "td", "th", "figcaption", "pre"):
            self._where, self._text = tag, []
        elif tag == "table":
            self._section["tables"].append([])
        elif tag == "tr":
            self._row = []

    def handle_endtag(self, tag):
        if tag == "svg":
            self._svg_depth -= 1
            return
        if self._svg_depth or tag != self._where:
            if tag == "tr" and self._row is not None:
                self._section["tables"][-1].append(self._row)
                self._row = None
            return
        text = "".join(self._text).strip()
        if tag == "h2":
            self._section = self.sections[text] = {"tables": [], "figures": [], "text": ""}
        elif tag in ("td", "th"):
            self._row.append(text)
        elif tag == "figcaption":
            self._section["figures"][-1]["caption"] = text
        elif tag == "pre":
            self.appendix = "".join(self._text)
        self._where = self._text = None

    def handle_data(self, data):
        if self._text is not None and not self._svg_depth:
            self._text.append(data)
        elif self._section is not None and not self._svg_depth:
            self._section["text"] += data


def _page(html: str) -> _Page:
    page = _Page()
    page.feed(html)
    page.close()
    return page


def _run(*args: str) -> tuple[int, str, str]:
    """The command line in-process (module fixtures cannot use capsys)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(list(args))
    return status, out.getvalue(), err.getvalue()


def _tripod() -> Structure:
    """The 3-D tripod of test_structure3d (4 elements a member) with a moment actuator about
    y and an active strut at its free joint: about 2 s of work."""
    base = tripod_frame(elements=4, section=BOX)
    actuators = (Actuator("J", "J-T", axis=(0.0, 1.0, 0.0)), Actuator("J", "A-J", kind="force"))
    return Structure(base.name, base.nodes, base.members, base.lumped_masses, actuators)


@pytest.fixture(scope="module")
def tripod_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tripod")
    config = folder / "tripod.toml"
    _write(config, _tripod())
    out = folder / "out"
    status, stdout, err = _run("run", str(config), "--out", str(out), "--json")
    assert status == 0, err
    return config, out, json.loads(stdout)


def _zeta(value: float) -> str:
    """A damping ratio as the page's tables show it (3 significant digits)."""
    return f"{value:.3g}"


def test_a_3d_structures_report_holds_its_mode_shapes_and_the_jsons_damping(tripod_run):
    _, out, document = tripod_run
    assert document["report"] == [str(out / "report.html")]
    assert document["figures"] == [str(out / "structure_modes.png"),
                                   str(out / "structure_damping.png")]  # fmt: skip
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "http" not in html.lower()  # no link, no namespace URL: nothing to fetch
    page = _page(html)
    assert "script" not in page.tags and "img" not in page.tags and "link" not in page.tags
    summary = dict(page.sections["1. The structure"]["tables"][0][1:])
    assert summary["model"] == "3-D (space frame)"
    assert summary["joint DOFs (exact model)"] == str(document["modes"]["structure"]["joint_dofs"])
    (shapes,) = page.sections["2. Natural frequencies and mode shapes"]["figures"]
    assert "□ controlled joints, ▲ supports" in shapes["caption"]
    assert shapes["svg"] > 100  # an inline drawing, not an empty placeholder
    assert "tripod: FE mode shapes" in html  # the figure's title, as SVG text
    loop = document["loop"]
    section = page.sections["4. The closed loop"]
    (table,) = section["tables"]
    header, rows = table[0], table[1:]
    assert header[:5] == ["mode", "f open (Hz)", "f closed (Hz)", "ζ exact", "ζ FE"]
    assert [r[3] for r in rows] == [_zeta(m["damping_exact"]) for m in loop["closed_loop"]]
    assert [r[4] for r in rows] == [_zeta(m["damping_fe"]) for m in loop["closed_loop"]]
    assert rows[0][5] == ", ".join(
        f"{key} {share:.2g}" for key, share in loop["closed_loop"][0]["power_share"].items()
    )
    assert list(loop["closed_loop"][0]["power_share"]) == ["J", "J#2"]  # two at one joint
    assert "exact model: stable" in section["text"]
    assert f"FE model ({loop['fe_modes']} FE modes kept): stable" in section["text"]
    (damping,) = section["figures"]
    assert damping["svg"] > 10 and "ζ" in damping["caption"]
    controllers = page.sections["3. The joint controllers"]["tables"][0][1:]
    assert [row[:3] for row in controllers] == [["J", "J-T", "moment"], ["J#2", "A-J", "force"]]
    assert controllers[0][4] == "N·m·s^0.5/rad" and controllers[1][4] == "N·s/m"
    shown = {k: v for k, v in document.items() if k not in ("figures", "report")}
    assert json.loads(page.appendix) == shown  # every number, in full precision


def test_a_second_run_refuses_to_replace_a_users_edit_and_changes_nothing(tripod_run, tmp_path):
    config, first, _ = tripod_run
    out = tmp_path / "out"
    shutil.copytree(first, out)  # the manifest too: the first run's own files
    (out / "report.html").write_text("the user's notes", encoding="utf-8")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    status, stdout, err = _run("run", str(config), "--out", str(out))
    assert status == 2 and stdout == ""
    assert err.count("\n") == 1 and "report.html" in err and "--force" in err, err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_the_report_renders_in_a_browser_without_console_errors(tripod_run):
    _, out, _ = tripod_run
    with chromium_page() as (page, errors):
        page.goto((out / "report.html").as_uri())
        page.wait_for_load_state("load")
        assert page.locator("figure svg").count() == 2
        assert page.title() == "waveabsorb report: tripod"
        assert errors == []


def test_a_planar_structure_without_actuators_gets_its_report(tmp_path, run_cli):
    config = tmp_path / "frame.toml"
    config.write_text(LFRAME.split("[[structure.actuators]]")[0], encoding="utf-8")
    out = tmp_path / "out"
    status, stdout, err = run_cli("run", str(config), "--out", str(out))
    assert status == 0, err
    assert f"report: {out / 'report.html'}" in stdout
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "report.html",
        "structure_modes.png",
    ]
    html = (out / "report.html").read_text(encoding="utf-8")
    page = _page(html)
    assert "http" not in html.lower() and "script" not in page.tags
    assert dict(page.sections["1. The structure"]["tables"][0][1:])["model"] == "planar"
    (shapes,) = page.sections["2. Natural frequencies and mode shapes"]["figures"]
    assert shapes["svg"] > 100 and "▲ supports" in shapes["caption"]
    assert "No [[structure.actuators]]" in html and "4. The closed loop" not in page.sections
    modes = json.loads(page.appendix)["modes"]["modes"]
    table = page.sections["2. Natural frequencies and mode shapes"]["tables"][0][1:]
    assert [row[1] for row in table] == [f"{m['frequency_hz']:.4g}" for m in modes]
