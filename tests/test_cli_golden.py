"""Behaviour is unchanged: every command prints the numbers recorded on main before the
package was reshaped (``tests/references/cli_golden.json``, made by
``tests/references/record_cli_golden.py`` at commit 63c3485)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.references.record_cli_golden import COMMANDS, run_command

GOLDEN = json.loads((Path(__file__).parent / "references" / "cli_golden.json").read_text())
RELATIVE = 1e-9
#: Keys whose values are paths into a temporary folder: compared by file name only.
PATH_KEYS = {"figures", "file", "csv"}


def _names(paths) -> list[str]:
    return [Path(p).name for p in (paths if isinstance(paths, list) else [paths])]


def assert_same(new, old, where: str) -> None:
    if isinstance(old, dict):
        assert isinstance(new, dict), where
        assert sorted(new) == sorted(old), f"{where}: keys {sorted(new)} != {sorted(old)}"
        for key in old:
            if key in PATH_KEYS:
                names = [
                    Path(p).name for p in (old[key] if isinstance(old[key], list) else [old[key]])
                ]
                got = [
                    Path(p).name for p in (new[key] if isinstance(new[key], list) else [new[key]])
                ]
                assert got == names, f"{where}.{key}"
                continue
            assert_same(new[key], old[key], f"{where}.{key}")
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), f"{where}: length"
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            assert_same(a, b, f"{where}[{i}]")
    elif isinstance(old, bool) or old is None or isinstance(old, str):
        assert new == old, f"{where}: {new!r} != {old!r}"
    else:
        assert isinstance(new, int | float) and not isinstance(new, bool), where
        assert math.isclose(new, old, rel_tol=RELATIVE, abs_tol=1e-300), (
            f"{where}: {new!r} != {old!r}"
        )


@pytest.mark.parametrize(("name", "argv"), COMMANDS, ids=[c[0] for c in COMMANDS])
def test_command_prints_the_recorded_numbers(name, argv, tmp_path):
    assert GOLDEN[name]["argv"] == list(argv)
    assert_same(run_command(argv, tmp_path), GOLDEN[name]["output"], name)
