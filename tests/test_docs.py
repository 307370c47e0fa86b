"""The documentation site builds without a single warning (``mkdocs build --strict``)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def test_docs_build_strict(tmp_path: Path) -> None:
    site = tmp_path / "site"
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

    for page in ("index.html", "tutorial/index.html", "waves/index.html", "api/beam/index.html"):
        assert (site / page).is_file(), f"{page} was not generated"
    beam_api = (site / "api" / "beam" / "index.html").read_text(encoding="utf-8")
    assert "modal_analysis" in beam_api
    waves_api = (site / "api" / "waves" / "index.html").read_text(encoding="utf-8")
    assert "hinf_design" in waves_api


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
