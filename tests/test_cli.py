"""The command line: the acceptance numbers through --json, start-up weight, usage errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from tests.references.published import APPENDIX_B_HZ


def test_modes_json_reproduces_appendix_b(run_json):
    payload = run_json("modes", "--count", "16")
    np.testing.assert_allclose(payload["frequencies_hz"], APPENDIX_B_HZ, rtol=1e-9)
    assert "mode_shapes" not in payload


def test_modes_shapes(run_json):
    payload = run_json("modes", "--count", "3", "--shapes")
    assert len(payload["mode_shapes"]) == 3
    first = payload["mode_shapes"][0]
    assert first["mode"] == 1
    assert len(first["displacement_m_per_sqrt_kg"]) == len(payload["node_positions_m"]) == 9
    assert first["displacement_m_per_sqrt_kg"][0] == 0.0  # clamped root
    # Each printed shape is a mass-normalized eigenvector of the FE model: Kφ = ω²Mφ.
    from waveabsorb.beam.fe import assemble
    from waveabsorb.config import default_beam

    fe = assemble(default_beam())
    k, m = fe.stiffness_dense(), fe.mass_dense()
    for row, f_hz in zip(payload["mode_shapes"], payload["frequencies_hz"], strict=True):
        full = np.ravel(
            np.column_stack([row["displacement_m_per_sqrt_kg"], row["rotation_rad_per_sqrt_kg"]])
        )
        phi = full[fe.free_dofs]
        assert phi @ m @ phi == pytest.approx(1.0, rel=1e-10)
        omega2 = (2 * np.pi * f_hz) ** 2
        residual = k @ phi - omega2 * (m @ phi)
        assert np.linalg.norm(residual) < 1e-8 * omega2 * np.linalg.norm(m @ phi)


def test_modes_table(run_cli):
    status, out, _ = run_cli("modes", "--count", "2")
    assert status == 0 and "frequency_hz" in out and "17.753" in out


def test_usage_errors_are_one_line(run_cli):
    for args in (["modes", "--bogus"], ["modes", "--count", "x"], ["nosuch"]):
        status, _, err = run_cli(*args)
        assert status == 2, args
        assert err.count("\n") == 1 and err.startswith("waveabsorb: error:"), err


def test_every_command_documents_json_and_its_options_in_plain_text(run_cli):
    from waveabsorb.cli import cli

    for name, command in cli.commands.items():
        status, out, err = run_cli(name, "--help")
        assert status == 0, err
        assert "--json" in out, name
        assert "``" not in out and ":func:" not in out, f"{name}: RST markup in help"
        if name != "preset":
            assert "JSON keys" in out, f"{name}: its help lists no JSON keys"
        for param in command.params:
            if getattr(param, "hidden", False):  # an old spelling (tests/test_cli_vocabulary.py)
                continue
            for option in param.opts:
                if option.startswith("--"):
                    assert option in out, f"{name} --help does not show {option}"


def test_readme_documents_every_option_of_every_command():
    import re
    from pathlib import Path

    from waveabsorb.cli import cli

    readme = (Path(__file__).parents[1] / "README.md").read_text()
    rows = {
        m.group(1): m.group(0)
        for m in re.finditer(r"^\| `waveabsorb (\w+)[^|]*\|[^\n]*$", readme, re.M)
    }
    assert set(rows) == set(cli.commands), sorted(set(cli.commands) ^ set(rows))
    # "[law options as for loop]" stands for the shared law options of the loop row.
    rows = {
        n: r + (rows["loop"] if "law options as for loop" in r else "") for n, r in rows.items()
    }
    for name, command in cli.commands.items():
        for param in command.params:
            long = [o for o in param.opts if o.startswith("--")]
            if long and param.name != "help" and not getattr(param, "hidden", False):
                assert any(o in rows[name] for o in long), f"README: {name} {long[0]}"


def test_import_is_light_and_console_script_works():
    code = (
        "import sys, waveabsorb, waveabsorb.cli, waveabsorb.plant, waveabsorb.config;"
        "heavy = [m for m in ('matplotlib', 'control', 'scipy.signal', 'numba')"
        " if m in sys.modules];"
        "print(heavy)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"
    result = subprocess.run(
        [sys.executable, "-m", "waveabsorb", "modes", "--count", "1", "--json"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert '"frequencies_hz"' in result.stdout
