"""The documentation site builds without a single warning (``mkdocs build --strict``), its
docstring tables render as tables, and it works offline: no page loads anything over http(s)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once for this module's tests."""
    site = tmp_path_factory.mktemp("docs") / "site"
    # Material's end-of-life banner is noise in a failure message.
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, f"mkdocs build --strict failed:\n{result.stdout}{result.stderr}"
    return site


def _pages(site: Path) -> list[Path]:
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 20, f"only {len(pages)} pages built"
    return pages


def test_docs_build_strict(site: Path) -> None:

    for page in ("index.html", "tutorial/index.html", "waves/index.html", "api/beam/index.html"):
        assert (site / page).is_file(), f"{page} was not generated"
    beam_api = (site / "api" / "beam" / "index.html").read_text(encoding="utf-8")
    assert "modal_analysis" in beam_api
    waves_api = (site / "api" / "waves" / "index.html").read_text(encoding="utf-8")
    assert "hinf_design" in waves_api


# An RST simple table's rule (``====  ====``), left as text when a docstring is rendered as
# Markdown: the table became a paragraph.
RST_RULE = re.compile(r"^[ \t]*(?:<p>)?={3,}(?:[ \t]+={3,})+[ \t]*(?:</p>)?$", re.MULTILINE)


def test_no_page_shows_a_raw_rst_table(site: Path) -> None:
    raw = [
        f"{page.relative_to(site)}: {match.group().strip()[:40]}"
        for page in _pages(site)
        for match in RST_RULE.finditer(page.read_text(encoding="utf-8"))
    ]
    assert raw == [], "RST tables rendered as text:\n" + "\n".join(raw)


def test_the_rst_check_can_fail() -> None:
    assert RST_RULE.search("<p>==========  ======\n<code>fss</code>  the FSS beam\n")
    assert not RST_RULE.search("<p>a = b</p>\n<h2>x</h2>\n")


def test_the_facade_tables_name_every_public_name(site: Path) -> None:
    import waveabsorb as wa

    page = (site / "api" / "facade" / "index.html").read_text(encoding="utf-8")
    tables = re.findall(r"<table>.*?</table>", page, re.S)
    assert len(tables) == 2, "the docstring's table and the page's table of homes"
    for table in tables:
        cells = re.findall(r"<td>(.*?)</td>", table, re.S)
        named = {n for cell in cells for n in re.findall(r"<code>(?:wa\.)?(\w+)</code>", cell)}
        assert set(wa.__all__) <= named, sorted(set(wa.__all__) - named)


# What a browser fetches by itself when it shows a page (not what a reader may follow).
RESOURCE_ATTRIBUTES = {
    "link": ("href",),
    "script": ("src",),
    "img": ("src", "srcset"),
    "image": ("href", "xlink:href"),
    "source": ("src", "srcset"),
    "iframe": ("src",),
    "embed": ("src",),
    "object": ("data",),
    "video": ("src", "poster"),
    "audio": ("src",),
    "track": ("src",),
    "input": ("src",),
}
REMOTE = re.compile(r"^\s*(?:https?:)?//", re.IGNORECASE)
CSS_REMOTE = re.compile(r"""(?:@import\s*|url\(\s*)['"]?\s*(?:https?:)?//""", re.IGNORECASE)


class _Resources(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.remote: list[str] = []
        self.stylesheets: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = {name: value or "" for name, value in attrs}
        for name in RESOURCE_ATTRIBUTES.get(tag, ()):
            if REMOTE.match(values.get(name, "")):
                self.remote.append(f"<{tag} {name}={values[name]!r}>")
        if CSS_REMOTE.search(values.get("style", "")):
            self.remote.append(f"<{tag} style={values['style']!r}>")
        if tag == "link" and "stylesheet" in values.get("rel", "").split():
            self.stylesheets.append(values.get("href", ""))
        self._in_style = tag == "style"

    def handle_endtag(self, tag: str) -> None:
        self._in_style = False

    def handle_data(self, data: str) -> None:
        if self._in_style and CSS_REMOTE.search(data):
            self.remote.append(f"<style>{CSS_REMOTE.search(data).group()}")


def _remote_resources(page: Path, site: Path) -> list[str]:
    parser = _Resources()
    parser.feed(page.read_text(encoding="utf-8"))
    found = list(parser.remote)
    for href in parser.stylesheets:
        local = (page.parent / href.split("?")[0]).resolve()
        if not REMOTE.match(href) and local.is_file():
            css = local.read_text(encoding="utf-8", errors="replace")
            found += [f"{href}: {m.group()}" for m in CSS_REMOTE.finditer(css)]
    return [f"{page.relative_to(site)}: {item}" for item in found]


def test_the_site_loads_nothing_over_http(site: Path) -> None:
    pages = _pages(site)
    remote = [item for page in pages for item in _remote_resources(page, site)]
    assert remote == [], f"{len(remote)} remote resources, e.g.:\n" + "\n".join(remote[:10])


def test_the_http_check_can_fail(tmp_path: Path) -> None:
    page = tmp_path / "page.html"
    (tmp_path / "local.css").write_text("@import url('https://example.org/x.css');")
    page.write_text(
        '<link rel="stylesheet" href="https://fonts.googleapis.com/css?family=Roboto">'
        '<link rel="stylesheet" href="local.css"><script src="//cdn.example.org/x.js"></script>'
        '<div style="background: url(http://example.org/a.png)"></div>'
        "<style>@font-face { src: url('https://example.org/f.woff2'); }</style>"
        '<a href="https://example.org">a link is not a resource</a><img src="images/a.png">'
    )
    assert len(_remote_resources(page, tmp_path)) == 5


def test_tutorial_python_block_prints_what_it_says(tmp_path: Path, monkeypatch, capsys) -> None:
    """Section 8 of the tutorial, run on its own beam file: each print matches its comment."""
    import re

    text = (REPO_ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    toml = next(b for b in re.findall(r"```toml\n(.*?)```", text, re.S) if "[beam]" in b)
    code = re.findall(r"```python\n(.*?)```", text.split("## 8. From Python")[1], re.S)[0]
    (tmp_path / "mybeam.toml").write_text(toml, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "tutorial.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    promised = [line.split("#", 1)[1].strip() for line in code.splitlines() if "print(" in line]
    assert printed == promised
