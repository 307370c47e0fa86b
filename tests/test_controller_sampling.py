"""A controller file's design sampling period (issue 23): ``fixed_part.ts_s`` is read and
checked; every command that takes ``--controller`` runs the loop at it unless ``--ts`` is
typed, refuses a typed ``--ts`` that differs (exit 2, one line naming both) unless
``--resample``; the designed controller keeps its file's path and SHA-256.

The real file is the shipped design ``docs/controllers/fss_order10_max_damping.json``
(made at ts_s = 0.01 s); its loop is stable at 0.01 s and unstable at 0.05 s, which is why
the refusal exists. Edited copies in ``tmp_path`` carry the bad and the missing values.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import pytest

import waveabsorb as wa
from waveabsorb.cli.loop_options import controller_dt, settings_from_options
from waveabsorb.controllers.designed import (
    DesignedController,
    controller_from_document,
    load_controller,
)
from waveabsorb.controllers.zpk import Zpk

REAL = Path(__file__).resolve().parents[1] / "docs" / "controllers" / "fss_order10_max_damping.json"
DOCUMENT = json.loads(REAL.read_text(encoding="utf-8"))


def _copy(tmp_path: Path, ts_s=..., *, fixed_part=...) -> str:
    """The real file with ``fixed_part.ts_s`` replaced (or removed: ``None`` for the key,
    ``fixed_part=None`` for the whole block); a replaced period replaces the plant's loop
    period too (``plant.loop.ts_s``, which must agree with it)."""
    document = json.loads(json.dumps(DOCUMENT))
    if fixed_part is None:
        del document["fixed_part"]
    elif ts_s is None:
        del document["fixed_part"]["ts_s"]
    elif ts_s is not ...:
        document["fixed_part"]["ts_s"] = ts_s
        if isinstance(ts_s, float) and 0 < ts_s < 1e6:
            document["plant"]["loop"]["ts_s"] = ts_s
    path = tmp_path / "controller.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    return str(path)


def _assert_refused_naming_both(status: int, err: str, path: str) -> None:
    assert status == 2, err
    assert err.count("\n") == 1, err
    assert "--ts 0.05 s" in err and "ts_s = 0.01 s" in err, err
    assert path in err and "--resample" in err, err


def test_the_real_file_states_its_period():
    designed = load_controller(REAL)
    assert designed.ts_s == 0.01
    assert designed.path == str(REAL) and designed.source == str(REAL)
    assert designed.sha256 == hashlib.sha256(REAL.read_bytes()).hexdigest()


@pytest.mark.parametrize(
    ("command", "extra"),
    [
        ("loop", ()),
        ("simulate", ()),
        ("robust", ("--samples", "2")),
        ("export", ("--target", "json")),
        ("report", ()),
    ],
)
def test_a_typed_ts_that_differs_is_refused(run_cli, tmp_path, command, extra):
    out = tmp_path / "out"
    status, stdout, err = run_cli(
        command, "--controller", str(REAL), "--ts", "0.05", *extra,
        *(("--out", str(out)) if command in ("robust", "export", "report") else ()),
    )  # fmt: skip
    _assert_refused_naming_both(status, err, str(REAL))
    assert stdout == "" and not out.exists()  # refused before any work or file


def test_run_refuses_it_too(run_cli, tmp_path):
    out = tmp_path / "out"
    status, _, err = run_cli("run", "--controller", str(REAL), "--ts", "0.05", "--out", str(out))
    _assert_refused_naming_both(status, err, str(REAL))
    assert not out.exists()


def test_the_experiment_refuses_a_rig_at_another_rate(run_cli, tmp_path):
    preset = Path(wa.__file__).parent / "presets" / "fss.toml"
    config = tmp_path / "rig50.toml"
    config.write_text(
        preset.read_text(encoding="utf-8") + "\n[experiment.hardware]\nsample_rate_hz = 50\n",
        encoding="utf-8",
    )
    status, _, err = run_cli("experiment", str(config), "--controller", str(REAL))
    assert status == 2 and err.count("\n") == 1, err
    assert "0.02 s" in err and "ts_s = 0.01 s" in err and "sample_rate_hz = 50 Hz" in err, err


@pytest.mark.parametrize("command", ["loop", "simulate"])
def test_resample_lets_it_through(run_json, command):
    payload = run_json(command, "--controller", str(REAL), "--ts", "0.05", "--resample")
    assert payload["ts_s"] == 0.05
    if command == "loop":
        assert payload["stable"] is False  # what the refusal guards against


def test_an_untyped_ts_takes_the_files(run_json, tmp_path):
    path = _copy(tmp_path, 0.005)
    assert run_json("loop", "--controller", path)["ts_s"] == 0.005
    assert run_json("loop", "--controller", path, "--ts", "0.005")["ts_s"] == 0.005
    assert run_json("loop", "--controller", str(REAL))["ts_s"] == 0.01
    assert run_json("loop", "--controller", str(REAL), "--ts", "0.01")["stable"] is True


def test_a_continuous_loop_is_no_mismatch(run_json):
    payload = run_json("loop", "--controller", str(REAL), "--continuous")
    assert payload["ts_s"] is None


@pytest.mark.parametrize("fixed_part", [..., None])
def test_a_file_without_ts_behaves_as_before(run_json, tmp_path, fixed_part):
    path = _copy(tmp_path, None, fixed_part=fixed_part)
    assert load_controller(path).ts_s is None
    assert run_json("loop", "--controller", path)["ts_s"] == 0.01  # the default
    assert run_json("loop", "--controller", path, "--ts", "0.05")["ts_s"] == 0.05


@pytest.mark.parametrize("command", ["loop", "run"])
def test_resample_without_a_controller_is_refused(run_cli, command):
    status, _, err = run_cli(command, "--resample")
    assert status == 2 and err.count("\n") == 1, err
    assert "would be ignored" in err and "--resample" in err, err


def test_resample_with_a_continuous_loop_is_refused(run_cli):
    status, _, err = run_cli("loop", "--controller", str(REAL), "--continuous", "--resample")
    assert status == 2 and "would be ignored" in err and "--resample" in err, err


@pytest.mark.parametrize("value", [0, -1, 0.0, "nan", float("nan"), float("inf"), True,
                                   "0.01", None, [0.01], 1e7, 10**400])  # fmt: skip
def test_bad_ts_values_are_refused_naming_the_key(run_cli, tmp_path, value):
    document = json.loads(json.dumps(DOCUMENT))
    document["fixed_part"]["ts_s"] = value
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(document), encoding="utf-8")  # NaN and Infinity as JSON has them
    status, _, err = run_cli("loop", "--controller", str(path))
    assert status == 2 and err.count("\n") == 1, err
    assert "fixed_part.ts_s" in err and str(path) in err, err


def test_a_fixed_part_that_is_no_object_is_refused():
    document = {**DOCUMENT, "fixed_part": [0.01]}
    with pytest.raises(ValueError, match=r"fixed\.json: fixed_part must be an object"):
        controller_from_document(document, "fixed.json")


def test_standard_input_is_hashed_as_read(monkeypatch):
    data = REAL.read_bytes()
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(data)))
    designed = load_controller("-")
    assert designed.path == "-" and designed.source == "standard input"
    assert designed.sha256 == hashlib.sha256(data).hexdigest() and designed.ts_s == 0.01


def test_check_ts_is_the_library_check():
    designed = DesignedController(Zpk([], [-1.0], 1.0), "c.json", ts_s=0.01)
    designed.check_ts(0.01)
    designed.check_ts(0.01 * (1 + 1e-13))  # one period, to rounding
    designed.check_ts(None)  # continuous
    designed.check_ts(0.05, resample=True)
    with pytest.raises(ValueError) as caught:
        designed.check_ts(0.01 * (1 + 1e-9))
    message = str(caught.value)
    assert "ts_s = 0.01 s" in message and "(c.json)" in message and "resample=True" in message
    DesignedController(Zpk([], [-1.0], 1.0), "old.json").check_ts(0.05)  # no ts_s: as before


def test_controller_dt_is_what_run_and_the_loop_commands_use():
    designed = DesignedController(Zpk([], [-1.0], 1.0), "c.json", ts_s=0.005)
    assert controller_dt(designed, 0.01, False, False) == 0.005  # the default gives way
    assert controller_dt(designed, 0.005, True, False) == 0.005
    assert controller_dt(designed, 0.05, True, True) == 0.05
    assert controller_dt(designed, None, False, False) is None
    with pytest.raises(ValueError, match=r"--ts 0\.05 s differs .* ts_s = 0\.005 s"):
        controller_dt(designed, 0.05, True, False)


def test_the_settings_name_the_design_file():
    options = {
        "law": "sqrt-filter", "gain": 1.0, "cutoff": 30.0, "modes": None, "ts": 0.01,
        "continuous": False, "approximation": "oustaloup", "order": 6, "band": "0.1:1000",
        "plant_discretization": "zoh", "convention": "waveabsorb", "zeros": "", "poles": "",
        "controller_file": str(REAL), "resample": False, "delay_s": 0.0,
    }  # fmt: skip
    settings = settings_from_options(options)
    assert settings.law == "designed" and settings.dt == 0.01
    assert settings.controller_source == str(REAL)
    assert settings.controller_sha256 == hashlib.sha256(REAL.read_bytes()).hexdigest()
    # Provenance only: the same loop compares and hashes equal wherever it was read from.
    bare = settings.with_(controller_source="", controller_sha256="")
    assert bare == settings and hash(bare) == hash(settings)
    with pytest.raises(ValueError, match="controller_sha256 must be a string"):
        settings.with_(controller_sha256=1)
