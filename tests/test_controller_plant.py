"""The controller file carries its plant (issue 27, part 4).

``design --out`` embeds the config it read (text and SHA-256) and the loop it built from it
(the beam on the experiment's hub, every mode, ZOH at ts_s); every command given the file
and no config analyses that plant and says so; another config is analysed as asked, with a
warning naming both; a tampered block is refused; a file without one works as before.

The shipped ``docs/controllers/fss_order10_max_damping.json`` had its block added afterwards
(from the built-in preset it was designed on, without re-running the design): the issue's
acceptance is that the loop rebuilt from it is the one its ``predicted`` block records.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from waveabsorb.cli import main
from waveabsorb.config import preset_text
from waveabsorb.controllers.designed import load_controller

DOCS = Path(__file__).resolve().parents[1] / "docs" / "controllers"
REAL = DOCS / "fss_order10_max_damping.json"
DOCUMENT = json.loads(REAL.read_text(encoding="utf-8"))
HUB = (
    preset_text("fss")
    .replace('root = "clamped"', 'root = "hub"\nhub_inertia_kg_m2 = 10.0\nhub_radius_m = 0.3')
    .replace('name = "fss"', 'name = "fss-on-its-hub"')
)
"""The design's plant written out as a config: the FSS beam with a hub root (the experiment's
default hub, J = 10 kg·m², R = 0.3 m), under another name: the same physical beam."""


def _write(tmp_path: Path, document: dict, name: str = "controller.json") -> str:
    path = tmp_path / name
    path.write_text(json.dumps(document), encoding="utf-8")
    return str(path)


def _hub_config(tmp_path: Path) -> str:
    path = tmp_path / "hub.toml"
    path.write_text(HUB, encoding="utf-8")
    return str(path)


def _elastic(payload: dict) -> list[float]:
    rigid = set(payload["rigid_modes"])
    return [m["damping_ratio"] for m in payload["modes"] if m["mode"] not in rigid]


@pytest.fixture(scope="module")
def designed_file(tmp_path_factory):
    """A quick design (order 4, the default config): the same call as test_design_cli's."""
    folder = tmp_path_factory.mktemp("design")
    assert main(["design", "--fit-order", "4", "--check-points", "0", "--out", str(folder)]) == 0
    return folder / "controller.json"


def test_the_shipped_file_analyses_the_hub_beam_it_was_designed_for(run_cli):
    """The issue's acceptance: ``loop --controller FILE --json`` closes the loop on the hub
    beam and agrees with the file's ``predicted`` block (0.0843, 6.08 dB, stable)."""
    status, out, err = run_cli("loop", "--controller", str(REAL), "--json")
    assert status == 0, err
    payload = json.loads(out)
    predicted = DOCUMENT["predicted"]
    assert payload["stable"] is predicted["stable"] is True
    assert payload["rigid_modes"] == [1]  # the hub's rotation: the beam is on its hub
    assert len(payload["modes"]) == DOCUMENT["plant"]["loop"]["modes"] == 17
    assert _elastic(payload)[0] == pytest.approx(predicted["mode1_damping"], rel=1e-9)
    assert round(_elastic(payload)[0], 4) == 0.0843
    assert payload["gain_margin_db"] == pytest.approx(predicted["gain_margin_db"], rel=1e-6)
    assert round(payload["gain_margin_db"], 2) == 6.08
    plant = DOCUMENT["plant"]
    assert payload["plant"] == {
        "source": "controller file", "name": "fss", "mount": "hub", "config": "preset:fss",
        "sha256": plant["sha256"],
    }  # fmt: skip
    assert err.count("\n") == 1 and err.startswith("waveabsorb: plant: fss on the experiment's hub")
    assert "from the controller file" in err and plant["sha256"][:12] in err
    assert "all 17 modes" in err


def test_the_shipped_files_blocks_are_the_preset_they_were_designed_on():
    for path in sorted(DOCS.glob("*.json")):
        plant = load_controller(path).plant
        assert plant is not None, path
        assert plant.config_toml == preset_text("fss") and plant.source == "preset:fss"
        assert plant.sha256 == hashlib.sha256(plant.config_toml.encode()).hexdigest()
        assert (plant.mount, plant.ts_s, plant.modes, plant.delay_s) == ("hub", 0.01, 17, 0.0)
        # A block added to an older file says how; a design's own block has no such note.
        assert not plant.added or "afterwards" in plant.added, path


def test_a_design_writes_its_plant(designed_file):
    document = json.loads(designed_file.read_text(encoding="utf-8"))
    block = document["plant"]
    assert block["config_toml"] == preset_text("fss") and block["source"] == "preset:fss"
    assert block["sha256"] == hashlib.sha256(block["config_toml"].encode()).hexdigest()
    assert block["name"] == "fss" and block["mount"] == "hub" and "added" not in block
    assert block["loop"] == {
        "ts_s": 0.01, "plant_discretization": "zoh", "modes": 17, "delay_s": 0.0,
        "input": "actuator", "output": "sensor",
    }  # fmt: skip
    plant = load_controller(designed_file).plant
    assert plant.modes == 17 and plant.added == ""


def test_a_design_from_a_config_file_embeds_its_exact_text(run_cli, tmp_path):
    config = tmp_path / "mine.toml"
    text = "# my lab's beam, as measured\n" + preset_text("fss").replace(
        'name = "fss"', 'name = "lab"'
    )
    config.write_text(text, encoding="utf-8")
    status, _, err = run_cli("design", str(config), "--fit-order", "2", "--check-points", "0",
                             "--out", str(tmp_path / "d"))  # fmt: skip
    assert status == 0, err
    plant = load_controller(tmp_path / "d" / "controller.json").plant
    assert plant.config_toml == text and plant.source == str(config)
    assert plant.name == "lab" and plant.sha256 == hashlib.sha256(text.encode()).hexdigest()


def test_no_config_is_the_same_loop_as_the_plant_given_as_a_config(run_cli, tmp_path):
    """Without a config the file's plant; with a config of the same beam (another name,
    other text), the very same numbers and no warning."""
    path = str(REAL)
    status, alone, err_alone = run_cli("loop", "--controller", path, "--json")
    assert status == 0, err_alone
    status, given, err_given = run_cli("loop", _hub_config(tmp_path), "--controller", path,
                                       "--json")  # fmt: skip
    assert status == 0 and err_given == "", err_given
    alone, given = json.loads(alone), json.loads(given)
    assert alone.pop("plant")["source"] == "controller file"
    assert given.pop("plant")["source"] == "config, the controller file's plant"
    assert alone == given
    # simulate follows the same plant
    status, sim_alone, err = run_cli("simulate", "--controller", path, "--json")
    assert status == 0 and "plant: fss on the experiment's hub" in err, err
    status, sim_given, err = run_cli("simulate", _hub_config(tmp_path), "--controller", path,
                                     "--json")  # fmt: skip
    assert status == 0 and err == "", err
    assert json.loads(sim_alone) == json.loads(sim_given)


def test_another_config_is_analysed_with_a_warning_naming_both(run_cli, designed_file):
    """The built-in (clamped) FSS beam is not the design's plant (the beam on its hub)."""
    path = str(designed_file)
    status, out, err = run_cli("loop", "preset:fss", "--controller", path, "--json")
    assert status == 0, err
    assert err.count("\n") == 1 and err.startswith("waveabsorb: warning: the beam of preset:fss")
    assert "(fss, clamped root) differs from the plant" in err and path in err
    assert "fss on the experiment's hub" in err and "analysing preset:fss's" in err
    payload = json.loads(out)
    assert payload["rigid_modes"] == [] and len(payload["modes"]) == 16  # the clamped beam
    assert payload["plant"]["source"] == "config, not the controller file's plant"
    # the same loop as the clamped beam's with the same controller and no plant to compare
    document = json.loads(designed_file.read_text(encoding="utf-8"))
    del document["plant"]
    old_file = _write(designed_file.parent, document, "old.json")
    status, old, _ = run_cli("loop", "preset:fss", "--controller", old_file, "--json")
    old = json.loads(old)
    assert old.pop("plant")["source"] == "unknown"
    del payload["plant"]
    assert payload == old


def test_run_and_experiment_take_the_files_plant(designed_file):
    """run analyses the hub beam (its own 16 of 17 modes, said so); experiment's study is the
    embedded config (the rig: the design's loop)."""
    from waveabsorb.cli.controller_plant import experiment_study, run_beam

    designed = load_controller(designed_file)
    beam = run_beam(None, designed)
    assert beam.root == "hub" and beam.hub_inertia_kg_m2 == 10.0
    study = experiment_study(None, designed)
    assert study.beam.root == "clamped" and study.beam.name == "fss"  # the rig mounts it
    assert experiment_study("preset:fss", designed) == study  # the same plant: no warning


def test_run_says_which_plant_and_how_many_modes(run_cli, designed_file, tmp_path):
    status, _, err = run_cli("run", "--controller", str(designed_file), "--out", str(tmp_path),
                             "--json")  # fmt: skip
    assert status == 0, err
    assert "plant: fss on the experiment's hub" in err and "16 of its 17 modes" in err


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda p: p.update(config_toml=p["config_toml"].replace("71e9", "70e9")),
         "plant.config_toml does not match plant.sha256"),
        (lambda p: p.update(sha256="0" * 64), "plant.config_toml does not match plant.sha256"),
        (lambda p: p.update(sha256="not a hash"), "plant.sha256 must be 64 lowercase hex"),
        (lambda p: p.update(config_toml=(t := "[beam]\nname = 3\n"),
                            sha256=hashlib.sha256(t.encode()).hexdigest()),
         ": plant.config_toml: beam."),  # the config loader's own check, naming the key
        (lambda p: p.update(config_toml=(t := "[beam\n"),
                            sha256=hashlib.sha256(t.encode()).hexdigest()),
         ": plant.config_toml: malformed TOML"),
        (lambda p: p.update(name="other"), "plant.name = 'other' is not the beam of"),
        (lambda p: p.update(mount="wall"), "plant.mount must be one of"),
        (lambda p: p.update(hub="x"), "plant.hub is not a key of plant"),
        (lambda p: p["loop"].update(modes=0), "plant.loop.modes must be a positive integer"),
        (lambda p: p["loop"].update(ts_s=0.02), "plant.loop.ts_s = 0.02 s differs from"),
        (lambda p: p["loop"].update(plant_discretization="tustin"),
         "plant.loop.plant_discretization must be 'zoh'"),
        (lambda p: p["loop"].pop("delay_s"), "plant.loop.delay_s is missing"),
    ],
)  # fmt: skip
def test_a_bad_plant_block_is_refused_naming_the_key(run_cli, tmp_path, change, needle):
    document = json.loads(json.dumps(DOCUMENT))
    change(document["plant"])
    path = _write(tmp_path, document)
    for args in (("loop", "--controller", path), ("loop", "preset:fss", "--controller", path)):
        status, out, err = run_cli(*args)
        assert status == 2 and out == "", err
        assert err.count("\n") == 1 and needle in err and path in err, err


def test_a_file_without_a_plant_works_as_before_and_says_the_plant_is_unknown(run_cli, tmp_path):
    document = json.loads(json.dumps(DOCUMENT))
    del document["plant"]
    path = _write(tmp_path, document)
    assert load_controller(path).plant is None
    status, out, err = run_cli("loop", "--controller", path, "--json")
    assert status == 0, err
    assert err.count("\n") == 1 and "plant: unknown" in err
    assert "analysing the built-in FSS beam (clamped root)" in err
    payload = json.loads(out)
    assert payload["rigid_modes"] == [] and payload["plant"] == {"source": "unknown"}
    status, clamped, _ = run_cli("loop", "preset:fss", "--controller", path, "--json")
    assert json.loads(clamped)["modes"] == payload["modes"]  # the built-in beam, as today


def test_a_loop_retains_more_than_16_modes_when_the_model_has_them(run_cli, tmp_path):
    status, out, err = run_cli("loop", _hub_config(tmp_path), "--modes", "17", "--json")
    assert status == 0, err
    assert len(json.loads(out)["modes"]) == 17
    status, _, err = run_cli("loop", "--modes", "17")  # the clamped beam has 16 DOFs
    assert status == 2 and "--modes must be an integer in 1..16 (got 17)" in err
