"""A structure's modal model as a plant (issue 22): the [modal] config, its importers (UFF
dataset 55 with pyuff, a CSV of residues), and the loop on it.

References are independent of the code under test: the beam route (FE → modal analysis →
plant) for the round trip, a residue sum written here for the plant's response, and
pyuff's own writer (its file's fixed-format numbers, parsed here) for the UFF reader.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import waveabsorb as wa
from waveabsorb.io.modal_files import read_modal_csv, read_uff_modes
from waveabsorb.loop.study import loop_study
from waveabsorb.modal.description import ModalDescription, Mode, WaveMedium
from waveabsorb.modal.parse import modal_toml, parse_modal
from waveabsorb.plant.described import beam_description, described_plant

SETTINGS = [
    wa.LoopSettings(),
    wa.LoopSettings(law="derivative-filter"),
    wa.LoopSettings(law="sqrt", dt=None, gain=3.0),
    wa.LoopSettings(delay_s=0.004, gain=2.0),
    wa.LoopSettings(modes=6, plant_discretization="tustin"),
]


def _numbers(document, prefix=""):
    """Every number of a JSON document by its key path (strings and booleans apart)."""
    if isinstance(document, dict):
        for key, value in document.items():
            yield from _numbers(value, f"{prefix}.{key}")
    elif isinstance(document, list):
        for k, value in enumerate(document):
            yield from _numbers(value, f"{prefix}[{k}]")
    elif isinstance(document, int | float) and not isinstance(document, bool):
        yield prefix, float(document)
    else:
        yield prefix, document


def _agree(a: dict, b: dict, tol: float = 1e-9) -> None:
    left, right = dict(_numbers(a)), dict(_numbers(b))
    assert left.keys() == right.keys()
    for key, x in left.items():
        y = right[key]
        if isinstance(x, float) and isinstance(y, float):
            if math.isinf(x) or math.isnan(x):
                assert x == y or (math.isnan(x) and math.isnan(y)), key
            else:
                assert abs(x - y) <= tol * max(1.0, abs(x)), (key, x, y)
        else:
            assert x == y, key


@pytest.fixture(scope="module")
def fss_model():
    return parse_modal(tomllib.loads(modal_toml(beam_description(wa.fss())))["modal"])


def test_written_model_reads_back_bit_for_bit(fss_model):
    again = parse_modal(tomllib.loads(modal_toml(fss_model))["modal"])
    assert again == fss_model
    assert fss_model.wave_medium.flexural_rigidity_n_m2 == wa.fss().flexural_rigidity_n_m2


@pytest.mark.parametrize("settings", SETTINGS, ids=lambda s: f"{s.law}-{s.dt}-{s.delay_s}")
def test_fss_loop_through_its_modal_model_equals_the_beam_route(fss_model, settings):
    beam = loop_study(wa.fss(), settings)
    modal = loop_study(fss_model, settings)
    assert beam.analysis.stable == modal.analysis.stable
    for a, b in zip(beam.analysis.modes, modal.analysis.modes, strict=True):
        assert abs(a.frequency_hz - b.frequency_hz) <= 1e-9 * a.frequency_hz
        assert abs(a.damping_ratio - b.damping_ratio) <= 1e-9
    assert beam.margins.gain_margin_db == pytest.approx(modal.margins.gain_margin_db, abs=1e-9)
    assert beam.margins.phase_margin_deg == pytest.approx(modal.margins.phase_margin_deg,
                                                          abs=1e-9)  # fmt: skip


def test_cli_round_trip_loop_and_simulate(tmp_path, run_cli, run_json):
    path = tmp_path / "fss.toml"
    status, _, err = run_cli("modes", "--modal-out", str(path))
    assert status == 0, err
    for command in (["loop"], ["loop", "--law", "derivative-filter", "--gain-sweep", "0:4:5"],
                    ["simulate"], ["loop", "--continuous", "--law", "sqrt"]):  # fmt: skip
        _agree(run_json(*command), run_json(*command, str(path)))
    # All or nothing: the file is not replaced without --force.
    status, _, err = run_cli("modes", "--modal-out", str(path))
    assert status == 2 and "exists" in err and err.count("\n") == 1
    assert run_json("modes", str(path))["frequencies_hz"] == pytest.approx(
        run_json("modes")["frequencies_hz"], rel=1e-12
    )


def _two_mode(**changes) -> ModalDescription:
    parts = dict(
        name="boom",
        inputs=("patch",),
        outputs=("gauge", "tip"),
        modes=(Mode(3.0, 0.002, (0.03,), (0.03, 0.5)), Mode(11.0, 0.01, (-0.02,), (0.04, 0.1))),
        input_unit="N",
        output_unit="m",
    )
    return ModalDescription(**(parts | changes))


def test_plant_is_the_residue_sum():
    model = _two_mode(modes=(Mode(11.0, 0.01, (-0.02,), (0.04, 0.1)),
                             Mode(3.0, 0.002, (0.03,), (0.03, 0.5))))  # fmt: skip
    assert model.frequencies_hz.tolist() == [3.0, 11.0]  # kept in ascending frequency
    plant = described_plant(model)
    s = 1j * np.array([1.0, 18.0, 70.0, 300.0])
    expected = np.zeros((s.size, 2), complex)
    for f, zeta, b, c in ((3.0, 0.002, 0.03, (0.03, 0.5)), (11.0, 0.01, -0.02, (0.04, 0.1))):
        w = 2 * np.pi * f
        expected += np.outer(1 / (s**2 + 2 * zeta * w * s + w**2), np.array(c) * b)
    np.testing.assert_allclose(plant.evaluate(s)[:, :, 0], expected, rtol=1e-13)
    rate = described_plant(_two_mode(output_unit="m/s"))
    np.testing.assert_allclose(rate.evaluate(s)[:, :, 0], s[:, None] * expected, rtol=1e-13)
    # The loop closes the first output onto the first input; "sensor" names it.
    one = described_plant(model, inputs=("actuator",), outputs=("sensor",))
    np.testing.assert_allclose(one.evaluate(s)[:, 0, 0], expected[:, 0], rtol=1e-13)


def test_loop_without_a_wave_medium_takes_a_rational_law_only():
    model = _two_mode()
    with pytest.raises(ValueError, match=r"needs κ from the wave medium"):
        loop_study(model, wa.LoopSettings())
    rational = wa.LoopSettings(law="rational", zeros_rad_s=(0.0,), poles_rad_s=(-200.0,),
                               rational_gain=50.0)  # fmt: skip
    study = loop_study(model, rational)
    assert study.analysis.stable
    assert min(m.damping_ratio for m in study.analysis.modes) > 0.002
    medium = _two_mode(wave_medium=WaveMedium(2.0, 0.5))
    law = loop_study(medium, wa.LoopSettings()).setup.law
    assert law.kappa_nm_s05_per_rad == pytest.approx(math.sqrt(2) / 3 * 2**0.75 * 0.5**0.25)
    with pytest.raises(ValueError, match="convention 'thesis'"):
        loop_study(medium, wa.LoopSettings(convention="thesis", law="sqrt"))


BAD = [
    ({"modes": [{"frequency_hz": -1.0}]}, r"modal\.modes\[0\]\.frequency_hz = -1"),
    ({"modes": [{"damping_ratio": 1.0}]}, r"modal\.modes\[0\]\.damping_ratio = 1 must be"),
    ({"modes": [{"input_gains": [1.0, 2.0]}]}, r"input_gains has 2 value\(s\) for 1 inputs"),
    ({"modes": [{"output_gains": []}]}, r"output_gains has 0 value\(s\) for 1 outputs"),
    ({"modes": [{"output_gains": [float("nan")]}]}, r"output_gains\[0\] must be finite"),
    ({"modes": [{"shape": 1}]}, r"modal\.modes\[0\]: unknown key 'shape'"),
    ({"modes": []}, r"at least one mode"),
    ({"inputs": ["a", "a"]}, r"'a' is named twice"),
    ({"output_unit": "m/s²"}, r"acceleration outputs"),
    ({"input_unit": "lbf"}, r"modal\.input_unit must be one of"),
    ({"colour": "red"}, r"modal: unknown key 'colour'"),
    ({"wave_medium": {"flexural_rigidity_n_m2": 0.0, "linear_density_kg_m": 1.0}},
     r"flexural_rigidity_n_m2 must be in \(0"),
]  # fmt: skip


def _table(change: dict) -> dict:
    mode = {"frequency_hz": 3.0, "damping_ratio": 0.002, "input_gains": [0.03],
            "output_gains": [0.03]}  # fmt: skip
    table = {"name": "b", "inputs": ["p"], "outputs": ["g"], "modes": [mode]}
    if "modes" in change:
        table["modes"] = [mode | m for m in change["modes"]]
    return table | {k: v for k, v in change.items() if k != "modes"}


@pytest.mark.parametrize(("change", "message"), BAD, ids=[m for _, m in BAD])
def test_bad_model_is_refused_naming_the_key(change, message):
    with pytest.raises(ValueError, match=message):
        parse_modal(_table(change))


@pytest.mark.parametrize(("change", "message"), BAD[:3], ids=[m for _, m in BAD[:3]])
def test_bad_model_on_the_command_line_is_one_line(tmp_path, run_cli, change, message):
    import tomli_w

    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps({"modal": _table(change)}))
    for command in ("loop", "modes", "simulate"):
        status, out, err = run_cli(command, str(path))
        assert status == 2 and out == "" and err.count("\n") == 1, err
        assert str(path) in err


def test_commands_without_modal_models_refuse_in_one_line(tmp_path, run_cli):
    path = tmp_path / "m.toml"
    path.write_text(modal_toml(_two_mode()))
    for command in (["design"], ["export"], ["report"], ["exact"], ["modes", "--shapes"]):
        status, _, err = run_cli(command[0], str(path), *command[1:])
        assert status == 2 and err.count("\n") == 1, (command, err)
        assert "modal" in err, (command, err)
    # robust takes it, and names the parameters a modal model has
    status, _, err = run_cli("robust", str(path), "--vary", "youngs_modulus_pa=±5%")
    assert status == 2 and "unknown parameter 'youngs_modulus_pa'" in err
    assert "frequency_hz" in err and "NAME[k] (k = 1…2)" in err


def test_csv_of_residues(tmp_path, run_cli):
    path = tmp_path / "boom.csv"
    path.write_text("frequency_hz,damping_ratio,residue\n11,0.01,-4e-4\n3.016,0.002,9e-4\n")
    model = read_modal_csv(path)
    assert model.name == "boom" and model.frequencies_hz.tolist() == [3.016, 11.0]
    residues = model.output_gains[0] * model.input_gains[:, 0]
    np.testing.assert_allclose(residues, [9e-4, -4e-4], rtol=1e-15)
    toml = tmp_path / "boom.toml"
    status, _, err = run_cli("import", str(path), "--toml", str(toml))
    assert status == 0, err
    assert parse_modal(tomllib.loads(toml.read_text())["modal"]) == model
    for text, message in (
        ("frequency_hz,damping\n1,0.1\n", "no column 'damping_ratio'"),
        ("frequency_hz,damping_ratio,residue\n1,x,2\n", "row 2 must give three numbers"),
        ("frequency_hz,damping_ratio,residue\n1,0.01,2\n-2,0.01,1\n", "row 3.frequency_hz"),
        ("frequency_hz,damping_ratio,residue\n1,1.5,2\n", "row 2.damping_ratio = 1.5"),
    ):
        path.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_modal_csv(path)
        status, out, err = run_cli("import", str(path))
        assert status == 2 and out == "" and err.count("\n") == 1 and message in err, err


def _write_uff55(path: Path, shapes, freqs, damping, masses, analysis_type=2):
    import pyuff

    uff = pyuff.UFF(str(path))
    for i, (shape, f, z, m) in enumerate(zip(shapes, freqs, damping, masses, strict=True)):
        if analysis_type == 3:  # complex modes: an eigenvalue, modal A and B, complex shapes
            w = 2 * np.pi * f
            kind = {"eig": complex(-z * w, w * np.sqrt(1 - z * z)), "modal_a": 1.0 + 0j,
                    "modal_b": 1.0 + 0j, "data_type": 5}  # fmt: skip
            shape = shape * (1 + 0.1j)
        else:
            kind = {"modal_m": m, "freq": f, "modal_damp_vis": z, "modal_damp_his": 0.0,
                    "data_type": 2}  # fmt: skip
        data = pyuff.prepare_55(
            model_type=1, id1="NONE", id2="NONE", id3="NONE", id4="NONE", id5="NONE",
            analysis_type=analysis_type, data_ch=2, spec_data_type=8,
            r1=shape[:, 0], r2=shape[:, 1], r3=shape[:, 2], n_data_per_node=3,
            node_nums=[1, 2, 3, 4], load_case=1, mode_n=i + 1, **kind,
        )  # fmt: skip
        uff.write_sets(data, "add")


def _fixed_format_values(path: Path) -> list[float]:
    """The numbers of a UFF 55 file's records as written (E-format fields, parsed here)."""
    values = []
    for line in path.read_text().splitlines():
        if "e" in line.lower() and "NONE" not in line:
            values += [float(field) for field in line.split()]
    return values


def test_uff55_written_by_pyuff_reads_back_what_the_file_holds(tmp_path, run_cli):
    rng = np.random.default_rng(7)
    shapes = rng.normal(size=(3, 4, 3))
    freqs, damping, masses = [3.016, 10.5, 22.25], [0.002, 0.004, 0.02], [2.0, 0.5, 0.0]
    path = tmp_path / "boom.unv"
    _write_uff55(path, shapes, freqs, damping, masses)
    model = read_uff_modes(path, ("2:y",), ("4:z", "1:x"))
    # Each mode's record 8 (f, modal mass, ζ, ζ_hysteretic) then 4 nodes × 3 values.
    held = np.array(_fixed_format_values(path)).reshape(3, 4 + 12)
    f_held, m_held, z_held = held[:, 0], held[:, 1], held[:, 2]
    shape_held = held[:, 4:].reshape(3, 4, 3)
    scale = np.where(m_held > 0, 1 / np.sqrt(np.where(m_held > 0, m_held, 1)), 1.0)
    np.testing.assert_allclose(model.frequencies_hz, f_held, rtol=1e-12)
    np.testing.assert_allclose(model.damping_ratios, z_held, rtol=1e-12)
    np.testing.assert_allclose(model.input_gains[:, 0], shape_held[:, 1, 1] * scale, rtol=1e-12)
    np.testing.assert_allclose(model.output_gains[0], shape_held[:, 3, 2] * scale, rtol=1e-12)
    np.testing.assert_allclose(model.output_gains[1], shape_held[:, 0, 0] * scale, rtol=1e-12)
    # and the file holds the written numbers to its format's six digits
    np.testing.assert_allclose(shape_held, shapes, rtol=1e-5)
    toml = tmp_path / "boom.toml"
    status, out, err = run_cli("import", str(path), "--inputs", "2:y", "--toml", str(toml))
    assert status == 0, err
    collocated = parse_modal(tomllib.loads(toml.read_text())["modal"])
    assert collocated.outputs == ("2:y",)
    np.testing.assert_array_equal(collocated.output_gains[0], collocated.input_gains[:, 0])
    status, out, err = run_cli("loop", str(toml), "--law", "rational", "--zeros", "0",
                               "--poles", "-300", "--gain", "30", "--json")  # fmt: skip
    assert status == 0, err
    assert json.loads(out)["stable"]


def test_uff_files_that_are_not_normal_modes_are_refused(tmp_path, run_cli):
    import pyuff

    path = tmp_path / "frf.uff"
    frf = pyuff.prepare_58(
        binary=0, func_type=4, rsp_node=1, rsp_dir=3, ref_node=1, ref_dir=3,
        data=np.ones(8, complex), x=np.arange(8.0), id1="FRF", rsp_ent_name="pt",
        ref_ent_name="pt", abscissa_spacing=1, abscissa_spec_data_type=18,
        ordinate_spec_data_type=12, orddenom_spec_data_type=13,
    )  # fmt: skip
    pyuff.UFF(str(path)).write_sets(frf, "add")
    complex_modes = tmp_path / "complex.unv"
    shapes = np.ones((1, 4, 3))
    _write_uff55(complex_modes, shapes, [3.0], [0.01], [1.0], analysis_type=3)
    garbage = tmp_path / "garbage.unv"
    garbage.write_bytes(b"\x00\x01 not a uff\n    -1\n  55\n")
    modes = tmp_path / "modes.unv"
    _write_uff55(modes, shapes, [3.0], [0.01], [1.0])
    truncated = tmp_path / "truncated.unv"
    truncated.write_text("\n".join(modes.read_text().splitlines()[:9]) + "\n    -1\n")
    cases = [
        (path, ("1:z",), "dataset 1 is UFF dataset 58"),
        (garbage, ("1:z",), "no UFF dataset in the file"),
        (truncated, ("1:z",), "not a readable UFF file"),
        (modes, ("9:z",), "no response z at node 9"),
        (modes, ("1:q",), "must be NODE:DIR"),
    ]
    for file, points, message in cases:
        with pytest.raises(ValueError, match=message):
            read_uff_modes(file, points, points)
        status, out, err = run_cli("import", str(file), "--inputs", points[0])
        assert status == 2 and out == "" and err.count("\n") == 1 and message in err, err
    try:
        read_uff_modes(complex_modes, ("1:z",), ("1:z",))
    except ValueError as exc:
        assert "analysis type 3" in str(exc) or "complex" in str(exc)
    else:  # pragma: no cover - pyuff wrote a complex dataset that reads as real
        pytest.fail("complex modes were read as normal modes")
    status, _, err = run_cli("import", str(modes))
    assert status == 2 and "--inputs" in err


def _parquet(folder: Path) -> dict:
    import pyarrow.parquet as pq

    return pq.read_table(folder / "samples.parquet").to_pydict()


def test_robust_campaign_through_the_modal_model_equals_the_beam_route(tmp_path, run_cli):
    """The same draws (one seed, the same dimensions) on the FSS beam and its modal model:
    the beam's damping_ratio is every mode's, damping_ratio[all] of the modal model."""
    path = tmp_path / "fss.toml"
    assert run_cli("modes", "--modal-out", str(path))[0] == 0
    common = ["--vary", "gain=0.5:4", "--vary", "delay_s=0:0.004", "--samples", "12",
              "--sampling", "lhs", "--scheduler", "serial"]  # fmt: skip
    runs = {}
    for route, config, damping in (("beam", [], "damping_ratio"),
                                   ("modal", [str(path)], "damping_ratio[all]")):  # fmt: skip
        out = tmp_path / route
        status, _, err = run_cli("robust", *config, *common, "--vary",
                                 f"{damping}=0.001:0.01", "--out", str(out))  # fmt: skip
        assert status == 0, err
        runs[route] = _parquet(out)
    beam, modal = runs["beam"], runs["modal"]
    modal["damping_ratio"] = modal.pop("damping_ratio[all]")
    assert beam.keys() == modal.keys() and all(beam["valid"])
    for key, column in beam.items():
        if isinstance(column[0], float):
            np.testing.assert_allclose(modal[key], column, rtol=1e-9, atol=1e-12, err_msg=key)
        else:
            assert modal[key] == column, key


def test_robust_on_a_modal_model_varies_every_mode(tmp_path, run_cli):
    path = tmp_path / "m.toml"
    path.write_text(modal_toml(_two_mode()))
    rational = ["--law", "rational", "--zeros", "0", "--poles", "-300", "--gain", "30"]
    out = tmp_path / "out"
    status, _, err = run_cli("robust", str(path), *rational, "--vary", "frequency_hz=±20%",
                             "--vary", "residue_scale[2]=0.5:1.5", "--vary",
                             "frequency_scale=±1%", "--samples", "16", "--scheduler",
                             "serial", "--sampling", "vertices", "--out", str(out))  # fmt: skip
    assert status == 0, err
    table = _parquet(out)
    f1, f2 = np.array(table["frequency_hz[1]"]), np.array(table["frequency_hz[2]"])
    # every vertex of the four-dimensional box, each mode about its own nominal
    assert sorted(set(np.round(f1, 9))) == [2.4, 3.6]
    assert sorted(set(np.round(f2, 9))) == [8.8, 13.2]
    assert sorted(set(np.round(table["residue_scale[2]"], 9))) == [0.5, 1.5]
    # each sample's open-loop mode 1 is its own frequency × the shared factor
    scaled = f1 * np.array(table["frequency_scale"])
    np.testing.assert_allclose(table["frequency_hz_mode_1"], scaled, rtol=2e-3)
    for bad, message in (
        ("frequency_hz=2:4", "one interval for every mode"),
        ("frequency_hz[3]=±5%", "unknown parameter 'frequency_hz[3]'"),
        ("damping_ratio=0.001:1", "must be < 1"),
        ("damping_ratio[all]=±5%", "damping ratios differ"),
        ("residue_scale=-1:1", "must be > 0"),
    ):
        status, _, err = run_cli("robust", str(path), *rational, "--vary", bad, "--scheduler",
                                 "serial", "--out", str(tmp_path / "x"))  # fmt: skip
        assert status == 2 and err.count("\n") == 1 and message in err, (bad, err)


def test_design_through_the_modal_model_equals_the_beam_route(tmp_path, run_cli):
    """The FSS beam on the experiment's hub (the design set's loop) and its modal model
    (every mode, the hub's rigid rotation at 0 Hz included): the same seed gives the same
    controller file, byte for byte apart from the plant it records."""
    from waveabsorb.config import load_study
    from waveabsorb.experiment.rig import hub_variant
    from waveabsorb.report.serialize_calibration import study_toml

    study = load_study(None)
    hub = study.model_copy(update={"beam": hub_variant(study.beam, study.experiment)})
    beam_config = tmp_path / "hub.toml"
    beam_config.write_text(study_toml(hub, "the FSS beam on the experiment's hub"))
    modal_config = tmp_path / "hub_modal.toml"
    status, _, err = run_cli("modes", str(beam_config), "--count", "17",
                             "--modal-out", str(modal_config))  # fmt: skip
    assert status == 0, err
    model = parse_modal(tomllib.loads(modal_config.read_text())["modal"])
    assert model.n_modes == 17 and model.frequencies_hz[0] == 0.0
    common = ["--objective", "max-damping", "--maxiter", "3", "--popsize", "6",
              "--refine-runs", "1", "--refine-rounds", "1", "--check-points", "3"]  # fmt: skip
    files = {}
    for route, config, vary in (
        ("beam", beam_config, ["--vary", "damping_ratio=0.002:0.005"]),
        ("modal", modal_config, ["--vary", "damping_ratio[all]=0.002:0.005"]),
    ):
        out = tmp_path / route
        status, _, err = run_cli("design", str(config), *common, *vary, "--out", str(out))
        assert status == 0, err
        files[route] = json.loads((out / "controller.json").read_text())
    beam, modal = files["beam"], files["modal"]
    assert beam["plant"]["mount"] == "hub" and modal["plant"]["mount"] == "modal"
    assert "card" in beam and "card" not in modal  # the card's axes are a beam's
    for document in (beam, modal):
        for key in ("plant", "card"):
            document.pop(key, None)
        document["set"]["modes"].pop("fe_degrees_of_freedom")
        document["set"]["modes"].pop("note")
    # The set's parameter is the beam's damping_ratio, the model's damping_ratio[all]:
    text = json.dumps(modal).replace("damping_ratio[all]", "damping_ratio")
    text = text.replace('"kind": "modal"', '"kind": "beam"')  # what the set's parameter is
    assert json.loads(text) == beam
    _controller_file_of_a_modal_design(tmp_path / "modal" / "controller.json", modal_config,
                                       run_cli)  # fmt: skip


def _controller_file_of_a_modal_design(controller: Path, config: Path, run_cli) -> None:
    """A controller file designed on a modal model: without CONFIG the commands analyse the
    model it embeds (one line says so), with the same model as CONFIG silently the same,
    with another modal model with a warning; beam-only commands refuse it in one line."""
    runs = {}
    for name, args in (("file", []), ("same", [str(config)])):
        status, out, err = run_cli("loop", *args, "--controller", str(controller), "--json")
        assert status == 0, err
        runs[name] = (json.loads(out), err)
    (alone, note), (given, quiet) = runs["file"], runs["same"]
    assert "the modal model fss, from the controller file" in note and quiet == ""
    alone.pop("plant"), given.pop("plant")
    assert alone == given
    other = config.with_name("other.toml")
    text = config.read_text().replace("damping_ratio = 0.0036", "damping_ratio = 0.004")
    other.write_text(text)
    status, _, err = run_cli("loop", str(other), "--controller", str(controller), "--json")
    assert status == 0 and "is not the plant" in err
    for command in ("export", "run", "report"):
        status, out, err = run_cli(command, "--controller", str(controller))
        assert status == 2 and err.count("\n") == 1 and "modal model 'fss'" in err, err


# Bad input found by a campaign against the modal paths: each was a traceback ("internal
# error"), a silent misreading, or a message that named the wrong thing.


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"modes": [{"frequency_hz": 10**400}]}, r"modal\.modes\[0\]\.frequency_hz"),
        ({"modes": [{"damping_ratio": -(10**400)}]}, r"modal\.modes\[0\]\.damping_ratio"),
        ({"modes": [{"input_gains": [10**400]}]}, r"modal\.modes\[0\]\.input_gains\[0\]"),
        ({"wave_medium": {"flexural_rigidity_n_m2": 10**400, "linear_density_kg_m": 1.0}},
         r"modal\.wave_medium\.flexural_rigidity_n_m2"),
    ],
)  # fmt: skip
def test_integers_beyond_a_double_are_refused_naming_the_key(change, key):
    with pytest.raises(ValueError, match=key + " must be finite"):
        parse_modal(_table(change))


def test_huge_toml_integers_on_the_command_line_are_one_line(tmp_path, run_cli):
    import tomli_w

    text = tomli_w.dumps({"modal": _table({})})
    for digits, message in ((400, "frequency_hz must be finite"), (5000, "4,300 digits")):
        path = tmp_path / f"huge{digits}.toml"
        path.write_text(text.replace("frequency_hz = 3.0", f"frequency_hz = 1{'0' * digits}"))
        for command in ("loop", "modes", "simulate"):
            status, out, err = run_cli(command, str(path))
            assert status == 2 and out == "" and err.count("\n") == 1, err
            assert message in err and str(path) in err and "internal error" not in err, err


def test_a_loop_pair_without_residues_is_refused(tmp_path, run_cli):
    # mode 1 has no input gain, mode 2 no gain at the gauge: nothing from patch to gauge
    zero = _two_mode(
        modes=(Mode(3.0, 0.01, (0.0,), (0.2, 0.5)), Mode(9.0, 0.01, (0.1,), (0.0, 1.0)))
    )
    rational = wa.LoopSettings(law="rational", poles_rad_s=(-60.0,), rational_gain=1.0)
    with pytest.raises(ValueError, match="every residue from input 'patch' to output 'gauge'"):
        loop_study(zero, rational)
    # the tip sees mode 2, so a loop closed there is analysed
    tip = wa.LoopSettings(law="rational", poles_rad_s=(-60.0,), rational_gain=1.0, outputs=("tip",))
    assert loop_study(zero, tip).analysis.stable
    path = tmp_path / "zero.toml"
    path.write_text(modal_toml(_two_mode(modes=(Mode(3.0, 0.01, (0.0,), (0.0, 0.0)),),
                                         wave_medium=WaveMedium(1.0, 1.0))))  # fmt: skip
    for command in ("loop", "simulate"):  # simulate's reduction was 0/0: ZeroDivisionError
        status, out, err = run_cli(command, str(path))
        assert status == 2 and out == "" and err.count("\n") == 1, err
        assert "every residue" in err and "internal error" not in err, err


def test_uff_files_cut_short_or_with_bad_records_are_refused(tmp_path, run_cli):
    shapes = np.full((3, 4, 3), 0.1)
    modes = tmp_path / "modes.unv"
    _write_uff55(modes, shapes, [3.0, 10.0, 20.0], [0.01, 0.02, 0.03], [1.0, 1.0, 0.0])
    assert read_uff_modes(modes, ("2:y",), ("2:y",)).n_modes == 3
    text = modes.read_text()
    cut = tmp_path / "cut.unv"  # pyuff read the first two modes of it, and said nothing
    cut.write_text(text[: len(text) - 30])
    negative = tmp_path / "negative.unv"
    _write_uff55(negative, shapes[:1], [3.0], [0.01], [-1.0])
    overdamped = tmp_path / "overdamped.unv"
    _write_uff55(overdamped, shapes[:1], [3.0], [1.0], [1.0])
    cases = [
        (cut, "truncated"),
        (negative, "dataset 1 has modal mass -1"),
        (overdamped, f"{overdamped}: dataset 1.damping_ratio = 1 must be in [0, 1)"),
    ]
    for file, message in cases:
        with pytest.raises(ValueError, match=re.escape(message)):
            read_uff_modes(file, ("2:y",), ("2:y",))
        toml = tmp_path / f"{file.stem}.toml"
        status, out, err = run_cli("import", str(file), "--inputs", "2:y", "--toml", str(toml))
        assert status == 2 and out == "" and err.count("\n") == 1 and message in err, err
        assert not toml.exists()


def test_csv_without_modes_or_with_a_column_twice_is_refused(tmp_path, run_cli):
    for text, message in (
        ("frequency_hz,damping_ratio,residue\n\n", "a header and no mode"),
        ("frequency_hz,frequency_hz,damping_ratio,residue\n3,4,0.01,1e-3\n",
         "names column 'frequency_hz' twice"),
    ):  # fmt: skip
        path = tmp_path / "modes.csv"
        path.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_modal_csv(path)
        status, out, err = run_cli("import", str(path))
        assert status == 2 and out == "" and err.count("\n") == 1 and message in err, err
        assert str(path) in err


def test_noncollocated_modal_plant_designed_robustly_and_checked_independently(tmp_path, run_cli):
    """Issue 22's acceptance: a sensor with the opposite sign to the actuator in mode 2,
    designed over frequencies ±20 % and damping in [0.0002, 0.02] (each mode its own: a
    four-dimensional box). The design's claimed worst case (its set and its 5⁴ grid) is then
    checked by the campaign — another code path (one loop built and analysed per sample,
    not the design's batched set evaluation) — on the box's 16 vertices and 512 Sobol
    points: every loop stable, none less damped than claimed, the least gain margin the
    claimed one."""
    import pyarrow.parquet as pq

    model = beam_description(wa.fss(), None, 2)
    second = model.modes[1]
    flipped = Mode(second.frequency_hz, second.damping_ratio, second.input_gains,
                   (-second.output_gains[0],))  # fmt: skip
    noncollocated = (model.modes[0], flipped)
    config = tmp_path / "nc.toml"
    config.write_text(modal_toml(ModalDescription(
        "noncollocated", model.inputs, model.outputs, noncollocated, model.input_unit,
        model.output_unit, model.wave_medium,
    )))  # fmt: skip
    box = ["--vary", "frequency_hz=±20%", "--vary", "damping_ratio=0.0002:0.02"]
    status, out, err = run_cli(
        "design", str(config), "--objective", "max-damping", *box, "--damping-target",
        "0.01,0.005", "--target-modes", "2", "--maxiter", "3", "--popsize", "6",
        "--refine-runs", "1", "--refine-rounds", "1", "--check-points", "5", "--out",
        str(tmp_path / "design"), "--json",
    )  # fmt: skip
    assert status == 0, err
    design = json.loads(out)
    assert design["predicted"]["stable"] and design["grid"]["loops"] == 5**4
    claimed = np.minimum(design["set"]["worst_damping_ratios"],
                         design["grid"]["worst_damping_ratios"])  # fmt: skip
    margin = min(design["set"]["min_gain_margin_db"], design["grid"]["min_gain_margin_db"])
    assert np.all(claimed > 0.0002)  # both modes damped beyond the box's least open loop
    status, _, err = run_cli(
        "robust", str(config), "--controller", str(tmp_path / "design" / "controller.json"),
        *box, "--sampling", "vertices", "--samples", "528", "--scheduler", "serial", "--out",
        str(tmp_path / "check"),
    )  # fmt: skip
    assert status == 0, err
    table = pq.read_table(tmp_path / "check" / "samples.parquet").to_pydict()
    assert all(table["valid"]) and all(table["stable"])
    found = np.array([min(table[f"damping_ratio_mode_{k}"]) for k in (1, 2)])
    assert np.all(found >= claimed * (1 - 1e-9)), (found, claimed)
    assert min(table["gain_margin_db"]) >= margin - 1e-3


def test_frf_of_a_modal_model_written_as_uff58_is_fitted_back(tmp_path, run_cli):
    """A three-mode model's FRF (the residue sum, here), written by pyuff as dataset 58 in
    double precision, read back to what the file holds and fitted by ``frf``: the modes
    within 0.1 % in frequency and 5 % in damping (issue 22's acceptance)."""
    import pyuff

    model = ModalDescription(
        "boom", ("p",), ("g",),
        (Mode(3.016, 0.002, (0.03,), (0.03,)), Mode(9.42, 0.01, (0.02,), (-0.025,)),
         Mode(18.8, 0.02, (0.015,), (0.01,))),
        "N", "m",
    )  # fmt: skip
    frequency = np.linspace(0.5, 30.0, 3000)
    response = described_plant(model).frequency_response(2 * np.pi * frequency)[:, 0, 0]
    path = tmp_path / "boom.uff"
    frf = pyuff.prepare_58(
        binary=0, func_type=4, rsp_node=4, rsp_dir=3, ref_node=2, ref_dir=3, data=response,
        x=frequency, id1="FRF", rsp_ent_name="g", ref_ent_name="p", abscissa_spacing=1,
        abscissa_spec_data_type=18, ordinate_spec_data_type=12, orddenom_spec_data_type=13,
        ord_data_type=6,
    )  # fmt: skip
    pyuff.UFF(str(path)).write_sets(frf, "add")
    from waveabsorb.io.modal_files import read_uff_frf

    f_read, h_read, ref, rsp = read_uff_frf(path)
    assert (ref, rsp) == ("2:z", "4:z")
    # An even abscissa is its start and increment, written %13.5e (six digits): the file's
    # frequencies are those; the values, %20.11e, hold twelve digits.
    step = float(f"{frequency[1] - frequency[0]:.5e}")
    held = float(f"{frequency[0]:.5e}") + step * np.arange(frequency.size)
    np.testing.assert_allclose(f_read, held, rtol=1e-12)
    np.testing.assert_allclose(h_read, response, rtol=5e-11, atol=5e-12 * np.abs(response).max())
    status, out, err = run_cli("frf", str(path), "--modes", "3", "--json")
    assert status == 0, err
    fitted = json.loads(out)["modes"]
    for mode, got in zip(model.modes, fitted, strict=True):
        assert abs(got["frequency_hz"] / mode.frequency_hz - 1) < 1e-3, got
        assert abs(got["damping_ratio"] / mode.damping_ratio - 1) < 0.05, got
    for args, message in (
        (["--input", "9:z"], "no FRF from --input 9:z"),
        (["--segment-s", "4"], "--segment-s is the Welch segment"),
    ):
        status, _, err = run_cli("frf", str(path), *args)
        assert status == 2 and err.count("\n") == 1 and message in err, err
    modes_file = tmp_path / "modes.unv"
    _write_uff55(modes_file, np.ones((1, 4, 3)), [3.0], [0.01], [1.0])
    status, _, err = run_cli("frf", str(modes_file))
    assert status == 2 and "dataset 1 is UFF dataset 55" in err


TWO_PAIRS = ModalDescription(
    "two-pairs", ("a1", "a2"), ("s1", "s2"),
    (Mode(1.0, 0.003, (0.5, 0.2), (0.5, 0.2)), Mode(4.0, 0.003, (0.4, -0.6), (0.4, -0.6)),
     Mode(9.0, 0.003, (0.3, 0.5), (0.3, 0.5))),
    wave_medium=WaveMedium(1.5, 0.4),
)  # fmt: skip


@pytest.mark.parametrize("dt", [None, 0.01], ids=["continuous", "sampled"])
def test_decentralized_pairs_equal_python_control_mimo_feedback(dt):
    """Two collocated pairs, each with the loop's controller: the closed-loop poles against
    python-control's own MIMO ``feedback`` of the plant with the two controllers appended
    (an independent assembly), and one pair against the single loop."""
    import control

    from waveabsorb.loop.pairs import pair_loop
    from waveabsorb.plant.sampled import discretize_plant

    settings = wa.LoopSettings(dt=dt, gain=3.0)
    paired = pair_loop(TWO_PAIRS, settings, 2)
    setup = loop_study(TWO_PAIRS, settings).setup
    plant = described_plant(TWO_PAIRS)
    if dt is not None:
        plant = discretize_plant(plant, dt)
    p = control.ss(*plant.state_space(), dt=0 if dt is None else dt)
    c = control.ss(*setup.controller.state_space(), dt=0 if dt is None else dt)
    reference = np.linalg.eigvals(control.feedback(p, control.append(c, c), sign=-1).A)
    ours = paired.analysis.poles
    assert ours.size == reference.size
    for pole in reference:  # each reference pole has one of ours beside it
        assert np.min(np.abs(ours - pole)) <= 1e-9 * max(1.0, abs(pole))
    one = pair_loop(TWO_PAIRS, settings, 1).analysis
    single = loop_study(TWO_PAIRS, settings).analysis
    np.testing.assert_allclose([m.damping_ratio for m in one.modes],
                               [m.damping_ratio for m in single.modes], atol=1e-12)  # fmt: skip
    # the second pair adds its damping to mode 1, which both pairs see with one sign
    assert paired.analysis.modes[0].damping_ratio > one.modes[0].damping_ratio


def test_pairs_on_the_command_line(tmp_path, run_cli):
    path = tmp_path / "two.toml"
    path.write_text(modal_toml(TWO_PAIRS))
    status, out, err = run_cli("loop", str(path), "--pairs", "2", "--json")
    assert status == 0, err
    document = json.loads(out)
    assert document["pairs"] == [{"input": "a1", "output": "s1"}, {"input": "a2", "output": "s2"}]
    assert len(document["modes"]) == 3 and "gain_margin_db" not in document
    for args, message in (
        (["--pairs", "3"], "pairs must be an integer in 1..2"),
        (["--pairs", "2", "--gain-sweep", "0:2:3"], "--gain-sweep and --out"),
    ):
        status, out, err = run_cli("loop", str(path), *args)
        assert status == 2 and out == "" and err.count("\n") == 1 and message in err, err
    status, _, err = run_cli("loop", "--pairs", "2")
    assert status == 2 and "a beam has one patch" in err


def test_verified_phase_crossing_margin_equals_the_eigenvalue_search():
    """The check grid's gain margins (the phase crossings' least 1/|L| > 1, verified by a
    stable loop just below and an unstable one just above) against the exhaustive
    eigenvalue search (121 gains and bisection to 1e-9) on the 64 corners of a 12-mode
    modal box, some of whose loops are unstable."""
    from waveabsorb.loop.setup import build_loop
    from waveabsorb.robust.members import member_controller
    from waveabsorb.robust.models import box_check, discrete_controller
    from waveabsorb.robust.set_evaluation import VERIFY_STEP, _margin_db

    model = beam_description(wa.fss(), None, 12)
    vary = tuple(f"frequency_hz[{k}]=±20%" for k in (1, 2, 3)) + tuple(
        f"damping_ratio[{k}]=0.0002:0.02" for k in (1, 2, 3)
    )
    grid = box_check(model, vary, 0.01, 2).grid
    controller = discrete_controller(build_loop(model, wa.LoopSettings(dt=None)).controller,
                                     0.01)  # fmt: skip
    fast, exact = [], []
    for plant in grid.plants:
        c = member_controller(controller, plant)
        fast.append(_margin_db(plant, c, 1.0, True))
        exact.append(_margin_db(plant, c, 1.0, False))
    fast, exact = np.array(fast), np.array(exact)
    assert np.array_equal(np.isnan(fast), np.isnan(exact)) and np.isnan(exact).any()
    finite = np.isfinite(exact)
    assert finite.sum() > 30
    step_db = 20 * np.log10(1 + VERIFY_STEP)
    assert np.max(np.abs(fast[finite] - exact[finite])) <= step_db + 1e-9


# A second campaign (bad2): a shared factor allowed to reach 0, rigid modes as --vary
# dimensions, a given FRF's point count left to a fit that advised --segment-s, and a
# controller file's broken embedded model taken for "another model".


def test_frequency_scale_reaching_zero_is_refused(tmp_path, run_cli):
    """frequency_scale is open at 0 (every mode at 0 Hz is no structure): 0:2 was taken,
    its vertex at 0 left as a design that could not be built."""
    from waveabsorb.robust.uncertainty import parse_uncertain

    model = _two_mode()
    with pytest.raises(ValueError, match=r"frequency_scale must be > 0"):
        parse_uncertain("frequency_scale=0:2", model, {})
    path = tmp_path / "m.toml"
    path.write_text(modal_toml(model))
    status, out, err = run_cli("robust", str(path), "--law", "rational", "--zeros", "0",
                               "--poles", "-300", "--gain", "30", "--vary",
                               "frequency_scale=0:2", "--sampling", "vertices", "--scheduler",
                               "serial", "--out", str(tmp_path / "out"))  # fmt: skip
    assert status == 2 and out == "" and err.count("\n") == 1, err
    assert "frequency_scale must be > 0" in err and not (tmp_path / "out").exists()


def test_per_mode_names_skip_rigid_modes_where_they_are_no_parameter():
    """frequency_hz=±P% on a model with a rigid mode was refused (±P% of 0 Hz is no range),
    and damping_ratio gave the rigid mode a dimension no loop feels (2ζω = 0)."""
    from waveabsorb.robust.modal_parameters import expand_per_mode

    model = _two_mode(modes=(Mode(0.0, 0.0, (0.03,), (0.03, 0.5)),
                             *_two_mode().modes))  # fmt: skip
    assert expand_per_mode("frequency_hz=±10%", model) == [
        "frequency_hz[2]=±10%", "frequency_hz[3]=±10%"
    ]  # fmt: skip
    assert expand_per_mode("damping_ratio=0.001:0.01", model) == [
        "damping_ratio[2]=0.001:0.01", "damping_ratio[3]=0.001:0.01"
    ]  # fmt: skip
    assert len(expand_per_mode("residue_scale=±10%", model)) == 3  # its residues do act
    with pytest.raises(ValueError, match="one interval for every mode"):
        expand_per_mode("frequency_hz=1:20", model)  # two elastic modes, one range


def test_given_frf_with_too_few_points_is_refused_without_naming_segment_s(tmp_path, run_cli):
    """4 points passed the per-mode count for 1 mode but not the fit's 4N + 2, whose message
    advised --segment-s, an option frf refuses for a UFF file."""
    import pyuff

    from waveabsorb.experiment.frf_given import fit_given_frf

    f = np.linspace(2.0, 4.0, 4)
    h = 1 / ((2 * np.pi * 3.0) ** 2 - (2 * np.pi * f) ** 2 + 0.1j * f)
    with pytest.raises(ValueError, match=r"too few for 1 modes \(at least 6"):
        fit_given_frf(f, h, modes=1)
    path = tmp_path / "four.uff"
    pyuff.UFF(str(path)).write_sets(pyuff.prepare_58(
        binary=0, func_type=4, rsp_node=4, rsp_dir=3, ref_node=2, ref_dir=3, data=h, x=f,
        id1="FRF", rsp_ent_name="g", ref_ent_name="p", abscissa_spacing=0,
        abscissa_spec_data_type=18, ordinate_spec_data_type=12, orddenom_spec_data_type=13,
        ord_data_type=6,
    ), "add")  # fmt: skip
    status, out, err = run_cli("frf", str(path), "--modes", "1")
    assert status == 2 and out == "" and err.count("\n") == 1, err
    assert "at least 6" in err and "--segment-s" not in err


def test_modal_controller_file_edited_is_refused_with_or_without_the_config(tmp_path, run_cli):
    """A modal design's file: its plant is described as the modal model it is (not a beam
    on a hub); an embedded model that no longer reads (bad TOML, a bad value) is refused
    given the config as without it (it was taken for "another model" and warned about),
    and a loop.modes beyond the model's names plant.loop.modes, not a --modes not typed."""
    import hashlib

    config = tmp_path / "two.toml"
    config.write_text(modal_toml(TWO_PAIRS))
    out = tmp_path / "design"
    quick = ["--maxiter", "2", "--popsize", "4", "--refine-runs", "0", "--check-points", "2"]
    status, _, err = run_cli("design", str(config), "--objective", "max-damping", "--vary",
                             "frequency_hz[1]=±10%", *quick, "--out", str(out))  # fmt: skip
    assert status == 0, err
    document = json.loads((out / "controller.json").read_text())
    assert document["plant"]["mount"] == "modal"
    assert "modal model" in document["plant"]["description"]
    assert "hub" not in document["plant"]["description"]
    text = document["plant"]["config_toml"]
    edits = (
        ("toml", {"config_toml": text + "\n[[["}, "plant.config_toml: "),
        ("damping", {"config_toml": text.replace("damping_ratio = 0.003",
                                                 "damping_ratio = 1.5", 1)},
         "plant.config_toml: modal.modes[0].damping_ratio = 1.5"),
        ("modes", {"loop": document["plant"]["loop"] | {"modes": 9}},
         "plant.loop.modes = 9, but plant.config_toml's modal model has 3 modes"),
    )  # fmt: skip
    for name, change, message in edits:
        edited = json.loads(json.dumps(document))
        edited["plant"] |= change
        edited["plant"]["sha256"] = hashlib.sha256(
            edited["plant"]["config_toml"].encode("utf-8")
        ).hexdigest()
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(edited))
        for args in ([], [str(config)]):
            status, out_text, err = run_cli("loop", *args, "--controller", str(path))
            assert status == 2 and out_text == "" and err.count("\n") == 1, (name, args, err)
            assert message in err and "--modes" not in err, (name, args, err)
