"""The structure commands: the issue's [structure] schema, bad input (one line, exit 2),
figures written all-or-nothing, the placement study."""

from __future__ import annotations

import json

import numpy as np
import pytest

from waveabsorb.structure.description import Actuator, Member, Node, Structure

LFRAME = """
[structure]
name = "lframe"
[[structure.nodes]]
id = "A"
x_m = 0.0
y_m = 0.0
support = "clamped"
[[structure.nodes]]
id = "B"
x_m = 0.0
y_m = 1.0
[[structure.nodes]]
id = "C"
x_m = 0.8
y_m = 1.0
[[structure.members]]
start = "A"
end = "B"
youngs_modulus_pa = 71e9
second_moment_m4 = 6.6e-11
area_m2 = 8.1e-5
density_kg_m3 = 2700
elements = 16
[[structure.members]]
start = "B"
end = "C"
youngs_modulus_pa = 71e9
second_moment_m4 = 6.6e-11
area_m2 = 8.1e-5
density_kg_m3 = 2700
elements = 16
[[structure.lumped_masses]]
node = "C"
mass_kg = 0.0
[[structure.actuators]]
node = "B"
member = "B-C"
kind = "moment"
sensor_offset_m = 0.0
"""


def _write(tmp_path, text: str, name: str = "frame.toml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_the_issue_schema_gives_the_preset_lframe(tmp_path, run_json):
    from_file = run_json("modes", _write(tmp_path, LFRAME), "--count", "6")
    preset = run_json("modes", "preset:lframe", "--count", "6")
    assert from_file["modes"] == preset["modes"]
    assert from_file["structure"]["actuators"][0]["node"] == "B"
    assert all(row["relative_error"] < 1e-3 for row in from_file["modes"])


@pytest.mark.parametrize(
    ("edit", "named"),
    [
        (('x_m = 0.8\ny_m = 1.0', 'x_m = 0.0\ny_m = 1.0'), "member 'B-C' has zero length"),
        (('[[structure.members]]\nstart = "B"', '[[structure.nodes]]\nid = "D"\nx_m = 5.0\n'
          'y_m = 5.0\n[[structure.members]]\nstart = "B"'), "node 'D' is not connected"),
        (('member = "B-C"', 'member = "A-B"\nnode_typo = 1'), "unknown key 'node_typo'"),
        (('node = "B"\nmember = "B-C"', 'node = "C"\nmember = "A-B"'),
         "member 'A-B' does not end there"),
        (('support = "clamped"', 'support = "free"'), "not supported"),
        (('end = "C"', 'end = "Z"'), "unknown node 'Z'"),
    ],
)  # fmt: skip
def test_bad_structures_are_one_line_naming_the_member_or_node(tmp_path, run_cli, edit, named):
    text = LFRAME.replace(*edit, 1)
    assert text != LFRAME
    status, out, err = run_cli("modes", _write(tmp_path, text))
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and named in err, err


def test_a_disconnected_pair_of_members_is_refused():
    section = dict(youngs_modulus_pa=1.0, second_moment_m4=1.0, area_m2=1.0, density_kg_m3=1.0)
    nodes = (Node("A", 0, 0, "clamped"), Node("B", 1, 0), Node("C", 5, 0), Node("D", 6, 0))
    with pytest.raises(ValueError, match="node 'C' is not connected to node 'A'"):
        Structure("two", nodes, (Member("A", "B", **section), Member("C", "D", **section)))
    with pytest.raises(ValueError, match="actuator at unknown node 'Q'"):
        Structure(
            "one", nodes[:2], (Member("A", "B", **section),), actuators=(Actuator("Q", "A-B"),)
        )


def test_beam_options_are_refused_for_a_structure(run_cli):
    status, _, err = run_cli("modes", "preset:lframe", "--shapes")
    assert status == 2 and "--shapes applies to a beam config" in err
    status, _, err = run_cli("loop", "preset:lframe", "--gain", "2")
    assert status == 2 and "--gain" in err


def test_loop_and_run_write_their_figures_and_keep_a_users_file(tmp_path, run_cli):
    out = tmp_path / "out"
    status, stdout, err = run_cli("run", "preset:lframe", "--out", str(out), "--json")
    assert status == 0, err
    document = json.loads(stdout)
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "report.html",
        "structure_damping.png",
        "structure_modes.png",
    ]
    assert (out / "structure_modes.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert document["report"] == [str(out / "report.html")]
    assert (out / "report.html").read_text(encoding="utf-8").count("<svg") == 2
    loop = document["loop"]
    assert loop["fe_stable"] and loop["exact_stable"]
    exact = np.array([r["damping_exact"] for r in loop["closed_loop"]])
    fe = np.array([r["damping_fe"] for r in loop["closed_loop"]])
    np.testing.assert_allclose(fe[:6], exact[:6], rtol=0.01)
    (out / "structure_damping.png").write_bytes(b"the user's own edit")
    status, _, err = run_cli("loop", "preset:lframe", "--out", str(out))
    assert status == 2 and "--force" in err
    assert (out / "structure_damping.png").read_bytes() == b"the user's own edit"


def test_placement_ranks_every_pair_by_the_least_damped_mode(tmp_path, run_json):
    document = run_json(
        "placement", "preset:lframe", "--candidates", "B,C", "--actuators", "1", "--count", "3"
    )
    rows = document["placements"]
    assert sorted(tuple(r["nodes"]) for r in rows) == [("B",), ("C",)]
    scores = [r["min_damping"] for r in rows]
    assert scores == sorted(scores, reverse=True)
    assert all(min(r["damping"]) == r["min_damping"] > 0.0 for r in rows)


def test_a_beam_config_keeps_its_own_commands(run_json):
    document = run_json("modes", "preset:fss", "--count", "3")
    assert "beam" in document and "structure" not in document


def test_beam_only_commands_say_which_commands_take_a_structure(tmp_path, run_cli):
    status, out, err = run_cli("simulate", _write(tmp_path, LFRAME))
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "works with modes, exact, design, loop, run and placement" in err
    status, out, err = run_cli("experiment", "preset:truss10")  # a structure preset
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "'truss10' is a structure: modes, exact, design, loop, run and placement" in err


def test_placement_on_a_local_dask_cluster_equals_the_serial_run(tmp_path, run_json):
    args = ("placement", "preset:truss10", "--candidates", "T10,T5,B10", "--count", "3")
    serial = run_json(*args)
    dask = run_json(*args, "--scheduler", "processes")
    assert serial == dask
    scores = [r["min_damping"] for r in serial["placements"]]
    assert len(scores) == 3 and scores == sorted(scores, reverse=True) and scores[-1] > 0.0


def test_loop_with_a_sampling_period_adds_the_sampled_loop(run_json):
    document = run_json("loop", "preset:lframe", "--ts", "0.0005")
    assert document["ts_s"] == 0.0005 and document["sampled_stable"] is False
    first = document["closed_loop"][0]
    assert 0.95 * first["damping_exact"] < first["damping_sampled"] < first["damping_exact"]
    continuous = run_json("loop", "preset:lframe")
    assert continuous["ts_s"] is None and "damping_sampled" not in continuous["closed_loop"][0]


def test_design_gives_each_controlled_joint_its_local_optimum(run_json):
    document = run_json("design", "preset:lframe", "--fmin-hz", "1", "--fmax-hz", "100")
    (controller,) = document["controllers"]
    assert document["band_hz"] == [1.0, 100.0] and controller["node"] == "B"
    # The same κ the loop designs over the same band (rad/s), and a real absorption.
    from waveabsorb.structure.control import design_controllers
    from waveabsorb.structure.presets import lframe

    again = design_controllers(lframe(), (2 * np.pi, 200 * np.pi))[0]
    assert controller["gain"] == pytest.approx(again.gain, rel=1e-12)
    assert 0.05 < controller["absorbed_fraction"] < 1.0


def test_the_fss_beam_as_members_gives_the_beam_commands_frequencies(run_json):
    beam = run_json("modes", "preset:fss", "--count", "8")["frequencies_hz"]
    members = run_json("modes", "preset:fss-members", "--count", "8")["modes"]
    np.testing.assert_allclose([m["fe_frequency_hz"] for m in members], beam, rtol=1e-9)
    exact = run_json("exact", "preset:fss", "--count", "8")["frequencies_hz"]
    np.testing.assert_allclose([m["frequency_hz"] for m in members], exact, rtol=1e-9)
