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
