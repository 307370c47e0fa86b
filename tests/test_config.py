"""Config files, presets and the errors a user sees for bad ones (via the CLI)."""

from __future__ import annotations

import pytest

from waveabsorb.config import ConfigError, default_beam, load_study, parse_study, preset_text

BASE = """
[beam]
youngs_modulus_pa = 70e9
second_moment_m4 = 1e-11
mass_per_length_kg_m = 0.1
length_m = 0.6
elements = 6
"""


def write(tmp_path, text):
    path = tmp_path / "beam.toml"
    path.write_text(text)
    return str(path)


def test_preset_round_trips(run_cli, tmp_path):
    status, out, _ = run_cli("preset", "fss")
    assert status == 0
    assert load_study(write(tmp_path, out)).beam == default_beam()
    assert parse_study(preset_text("fss")).beam.n_elements == 8


def test_alternative_forms_are_equivalent():
    a = parse_study(BASE).beam
    b = parse_study(
        BASE.replace("mass_per_length_kg_m = 0.1", "density_kg_m3 = 2000\narea_m2 = 5e-5")
    ).beam
    c = parse_study(
        BASE.replace(
            "length_m = 0.6\nelements = 6", "element_lengths_m = [0.1,0.1,0.1,0.1,0.1,0.1]"
        )
    ).beam
    assert a.linear_density_kg_m == pytest.approx(b.linear_density_kg_m)
    assert a.lengths_m.tolist() == pytest.approx(c.lengths_m.tolist())


MESH = "length_m = 0.6\nelements = 6"

BAD_CONFIGS = [
    (BASE + "colour = 'red'\n", "beam.colour"),
    ("[beem]\nx = 1\n", "beem"),
    (
        BASE.replace(MESH, "element_lengths_m = [0.1, -0.2]"),
        "element_lengths_m.1",
    ),
    (
        BASE.replace(MESH, "element_lengths_m = [0.1, 0.0]"),
        "element_lengths_m.1",
    ),
    (BASE.replace("length_m = 0.6", "length_m = -0.6"), "length_m"),
    (BASE.replace("youngs_modulus_pa = 70e9", "youngs_modulus_pa = nan"), "youngs_modulus_pa"),
    (BASE.replace("second_moment_m4 = 1e-11", "second_moment_m4 = inf"), "second_moment_m4"),
    (BASE + "[[beam.lumped_masses]]\nnode = 7\nmass_kg = 1.0\n", "lumped_masses.0.node = 7"),
    (BASE + "[beam.patch]\nstart_node = 5\nend_node = 9\n", "patch.end_node = 9"),
    (BASE + "[beam.patch]\nstart_node = 2\nend_node = 1\n", "patch.end_node"),
    (BASE + "damping_ratio = 1.5\n", "damping_ratio"),
    (BASE.replace("mass_per_length_kg_m = 0.1", ""), "mass_per_length_kg_m"),
    (BASE + "root = 'welded'\n", "beam.root"),
    ("[beam\nyoungs_modulus_pa = 1", "malformed TOML"),
]


@pytest.mark.parametrize(("text", "expected"), BAD_CONFIGS)
def test_bad_config_is_one_line_naming_the_field(run_cli, tmp_path, text, expected):
    path = write(tmp_path, text)
    status, out, err = run_cli("modes", path)
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("waveabsorb: error: ")
    assert expected in err
    assert "Traceback" not in err
    with pytest.raises(ConfigError):
        load_study(path)


def test_missing_file_and_too_many_modes(run_cli, tmp_path):
    status, _, err = run_cli("modes", str(tmp_path / "nope.toml"))
    assert status == 2 and "config file not found" in err and err.count("\n") == 1
    status, _, err = run_cli("modes", "--count", "17")
    assert status == 2 and "count = 17" in err and "16 degrees of freedom" in err


def test_unknown_preset(run_cli):
    status, _, err = run_cli("preset", "nosuch")
    assert status == 2 and "unknown preset 'nosuch'" in err
