"""The bad-input campaign of issue 24 for structures, ``placement`` and output paths: each
example with what it must give now — one line on stderr and exit status 2 naming the culprit
(or a correct result where the input is legitimate), nothing written. Every command runs as
a real process within 1 GiB and a processor-time budget (``tests.test_hardening.run``); no
test bounds wall-clock time. Each of these failed on the code before the campaign (the
comment says how)."""

from __future__ import annotations

import json
import math
import os
import pty
import select
import subprocess
import sys
from pathlib import Path

import pytest

from tests.test_hardening import (
    CPU_LIMIT_S,
    HANG_GUARD_S,
    REFUSAL_CPU_S,
    assert_refused,
    config,
    limits,
    run,
)

SECTION = """youngs_modulus_pa = 71e9
second_moment_m4 = 6.6e-11
area_m2 = 8.1e-5
density_kg_m3 = 2700.0
"""
LFRAME = f"""[structure]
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
elements = 16
{SECTION}
[[structure.members]]
start = "B"
end = "C"
elements = 16
{SECTION}
[[structure.actuators]]
node = "B"
member = "B-C"
kind = "moment"
"""


def lframe(tmp_path: Path, *edits: tuple[str, str], extra: str = "") -> str:
    """The L-frame config with some text replaced (each edit must apply) and text added."""
    text = LFRAME
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return config(tmp_path, text + extra, "structure.toml")


def chain(tmp_path: Path, members: int) -> str:
    """A 1-m cantilever cut into ``members`` one-element members, N0 (clamped) … N{members},
    a moment actuator at the tip."""
    lines = ["[structure]", 'name = "chain"']
    for k in range(members + 1):
        support = '\nsupport = "clamped"' if k == 0 else ""
        lines.append(f'[[structure.nodes]]\nid = "N{k}"\nx_m = {k / members!r}\ny_m = 0.0{support}')
    for k in range(members):
        lines.append(f'[[structure.members]]\nstart = "N{k}"\nend = "N{k + 1}"\nelements = 1')
        lines.append(SECTION)
    tip = f"N{members}"
    lines.append(f'[[structure.actuators]]\nnode = "{tip}"\nmember = "N{members - 1}-{tip}"')
    return config(tmp_path, "\n".join(lines) + "\n", "chain.toml")


def complete_graph(tmp_path: Path, nodes: int, members: int | None = None) -> str:
    """``nodes`` on a circle of 10 m radius, every pair joined (the first ``members`` pairs):
    the most densely joined structure a config of this many members can be. Inline tables,
    so that 10,000 members fit the 1-MiB config limit."""
    points = []
    for k in range(nodes):
        angle = 2 * math.pi * k / nodes
        support = ',support="clamped"' if k == 0 else ""
        points.append(
            f'{{id="n{k}",x_m={10 * math.cos(angle):.6f},y_m={10 * math.sin(angle):.6f}{support}}}'
        )
    pairs = [(i, j) for i in range(nodes) for j in range(i + 1, nodes)][:members]
    links = [
        f'{{start="n{i}",end="n{j}",youngs_modulus_pa=1,second_moment_m4=1,area_m2=1,'
        f"density_kg_m3=1}}"
        for i, j in pairs
    ]
    text = f'[structure]\nname = "complete"\nnodes = [{",".join(points)}]\n'
    text += f"members = [{','.join(links)}]\n"
    return config(tmp_path, text, "complete.toml")


# placement ----------------------------------------------------------------------------------

TRUSS_JOINTS = ",".join([f"T{k}" for k in range(1, 11)] + [f"B{k}" for k in range(1, 11)])


def test_placement_beyond_the_bound_is_refused_before_any_work():
    # Was: 1,140 placements accepted and run (~8 processor minutes) with no word of it.
    status, out, err = run(
        "placement", "preset:truss10", "--candidates", TRUSS_JOINTS, "--actuators", "3",
        cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip
    assert_refused(status, out, err, "--candidates", "--actuators", "1,140", "at most 1,000")


def test_a_combinatorial_placement_count_is_computed_not_listed(tmp_path):
    # Was: every one of C(59, 29) ≈ 6e16 sets listed before the count was checked (out of
    # memory); the count is now computed (math.comb) and refused at once.
    path = chain(tmp_path, 59)
    joints = ",".join(f"N{k}" for k in range(1, 60))
    status, out, err = run(
        "placement", path, "--candidates", joints, "--actuators", "29", cpu_s=REFUSAL_CPU_S
    )
    assert_refused(status, out, err, "--actuators = 29", "C(59, 29) = 59,132,290,782,430,712")


@pytest.mark.parametrize(
    ("candidates", "actuators", "fragments"),
    [
        ("1,1,2", "2", ("--candidates", "'1' is not a node of 'truss10'", "B0, T0")),
        ("T1,T1,T2", "2", ("--candidates", "'T1' twice")),  # was: silently deduplicated
        ("999", "1", ("--candidates", "'999'")),
        (",", "1", ("--candidates", "at least one joint")),  # was: "actuators … 1..0"
        ("T1,T2", "0", ("--actuators", "1..2")),
        ("T1,T2", "3", ("--actuators", "1..2")),
        ("B0,T1", "1", ("--candidates", "'B0'", "clamped")),  # was: found mid-study
    ],
)
def test_bad_candidate_lists_name_the_option(candidates, actuators, fragments):
    status, out, err = run(
        "placement", "preset:truss10", "--candidates", candidates, "--actuators", actuators,
        cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip
    assert_refused(status, out, err, *fragments)


def test_a_pinned_candidate_joint_is_refused_before_any_work(tmp_path):
    # Was: "node 'B': joint scattering is built for rigid joints", from inside the study.
    # (A triangle, so that the hinge at B is no mechanism.)
    hinge = ('id = "B"\nx_m = 0.0\ny_m = 1.0', 'id = "B"\nx_m = 0.0\ny_m = 1.0\njoint = "pinned"')
    brace = f'[[structure.members]]\nstart = "A"\nend = "C"\n{SECTION}'
    path = lframe(tmp_path, hinge, extra=brace)
    status, out, err = run("placement", path, "--candidates", "C,B", "--actuators", "1",
                           cpu_s=REFUSAL_CPU_S)  # fmt: skip
    assert_refused(status, out, err, "--candidates", "'B' is a pinned joint")


# The ranking of this study as the code before the campaign printed it (placement
# preset:truss10 --candidates T2,T4,T6,T8,T10 --actuators 2 --json, commit b342afd).
RANKING_BEFORE = [
    ["T6", "T10"], ["T2", "T8"], ["T4", "T8"], ["T6", "T8"], ["T4", "T10"],
    ["T2", "T6"], ["T2", "T10"], ["T4", "T6"], ["T2", "T4"], ["T8", "T10"],
]  # fmt: skip
MIN_DAMPING_BEFORE = [
    0.0004949360523968189, 0.00026469566780133464, 0.00022870986902016934,
    0.00019881713635963772, 0.00017143430117999445, 6.167799190230847e-05,
    5.2799877878303784e-05, 4.685133636385998e-05, 4.0913911760361634e-05,
    3.681625425893446e-05,
]  # fmt: skip


def test_placement_within_the_bound_ranks_as_before_and_says_how_long():
    # Was: no estimate. Now one line on stderr once the first placement is timed; stdout
    # is still exactly one JSON document, and off a terminal there is no progress bar.
    status, out, err = run(
        "placement", "preset:truss10", "--candidates", "T2,T4,T6,T8,T10", "--actuators", "2",
        "--json",
    )  # fmt: skip
    assert status == 0, err
    document = json.loads(out)
    assert [p["nodes"] for p in document["placements"]] == RANKING_BEFORE
    scores = [p["min_damping"] for p in document["placements"]]
    assert scores == pytest.approx(MIN_DAMPING_BEFORE, rel=1e-9)
    assert err.count("\n") == 1 and "\x1b" not in err and "\r" not in err, err
    assert err.startswith("waveabsorb: placement: 10 placements; the first took ")
    assert err.rstrip().endswith(" in all"), err


def _on_a_terminal(*args: str) -> tuple[int, str, bytes]:
    """Run the command with stderr on a pseudo-terminal: (status, stdout, what the
    terminal received)."""
    leader, follower = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "waveabsorb", *args],
        stdout=subprocess.PIPE,
        stderr=follower,
        preexec_fn=limits(),
    )
    os.close(follower)
    received = []
    while True:
        ready, _, _ = select.select([leader], [], [], 1.0)
        if ready:
            try:
                chunk = os.read(leader, 65536)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            received.append(chunk)
        elif process.poll() is not None:
            break
    out = process.stdout.read().decode()
    process.wait(timeout=HANG_GUARD_S)
    os.close(leader)
    return process.returncode, out, b"".join(received)


def test_placement_shows_progress_on_a_terminal_and_never_with_json():
    # Was: nothing on the terminal while the study ran.
    args = ("placement", "preset:truss10", "--candidates", "T2,T6,T10", "--actuators", "1",
            "--count", "3")  # fmt: skip
    status, out, terminal = _on_a_terminal(*args)
    assert status == 0, terminal
    assert b"3 placements; the first took" in terminal
    assert b"/3" in terminal and b"\x1b[" in terminal  # rich's bar: m/3 done, redrawn
    assert "placements, best first" in out and "\x1b" not in out
    status, out, terminal = _on_a_terminal(*args, "--json")
    assert status == 0, terminal
    assert len(json.loads(out)["placements"]) == 3
    assert terminal.count(b"\n") == 1 and b"\x1b" not in terminal  # the estimate only


# Output paths -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args",
    [
        ("simulate", "--csv", "{file}/x.csv", "--force"),
        ("calibrate", "preset:fss", "--measured", "preset:fss-table3", "--fit",
         "youngs_modulus_pa", "--updated-config", "{file}/x.toml", "--force"),
        ("loop", "preset:lframe", "--out", "{file}/figures", "--force"),
        ("run", "preset:lframe", "--out", "{file}/a/b", "--force"),
        ("design", "--out", "{file}/d", "--force"),
        ("robust", "--vary", "youngs_modulus_pa=±5%", "--samples", "4", "--scheduler",
         "serial", "--out", "{file}/campaign", "--force"),
    ],
)  # fmt: skip
def test_a_file_where_a_folder_is_needed_is_named(tmp_path, args):
    # Was: "x.csv exists; pass --force to overwrite it" (with --force given), or
    # "…: Not a directory" once the work was done.
    blocker = tmp_path / "notes"
    blocker.write_text("mine")
    argv = [a.format(file=blocker) for a in args]
    status, out, err = run(*argv, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, f"{blocker} is a file, not a folder")
    assert "pass --force" not in err
    assert blocker.read_text() == "mine"


def test_the_old_calibrate_out_spelling_gets_the_same_answer(tmp_path):
    blocker = tmp_path / "notes"
    blocker.write_text("mine")
    status, out, err = run(
        "calibrate", "preset:fss", "--measured", "preset:fss-table3", "--fit",
        "youngs_modulus_pa", "--out", str(blocker / "x.toml"), "--force", cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip
    warning, error = err.splitlines()
    assert status == 2 and out == "" and "--out is deprecated" in warning
    expected = f"cannot write {blocker}/x.toml: {blocker} is a file, not a folder"
    assert error == f"waveabsorb: error: {expected}"


def test_an_unwritable_output_folder_is_refused_before_the_work(tmp_path, monkeypatch):
    # Was: found only when the files were written, after the whole computation. The
    # superuser may write anywhere, so the permission is simulated (os.access says no).
    from waveabsorb.report import files

    folder = tmp_path / "read-only"
    folder.mkdir()
    real = os.access
    monkeypatch.setattr(
        files.os, "access", lambda path, mode: False if Path(path) == folder else real(path, mode)
    )
    with pytest.raises(ValueError, match="read-only: the folder is not writable"):
        files.check_outputs(folder, ["a.png"], force=True)
    with pytest.raises(ValueError, match=f"{folder} is not writable"):
        files.check_outputs(folder / "new" / "deeper", ["a.png"], force=True)
    with pytest.raises(ValueError, match=f"the folder {folder} is not writable"):
        files.check_file(folder / "x.csv", force=True)


@pytest.mark.skipif(os.geteuid() == 0, reason="the superuser writes into a read-only folder")
def test_a_read_only_out_folder_is_refused_as_a_process(tmp_path):
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    status, out, err = run("loop", "preset:lframe", "--out", str(folder), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "not writable")


# Structures -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("edits", "extra", "fragments"),
    [
        # Was: "not supported: it has a mode below 1.7e+141 rad/s" (a clamped frame).
        ((("youngs_modulus_pa = 71e9", "youngs_modulus_pa = 1e300"),), "",
         ("structure.members.0", "EI = youngs_modulus_pa × second_moment_m4")),
        # Was: "q must be finite".
        ((("x_m = 0.8", "x_m = 1e300"),), "", ("structure.nodes.2", "x_m")),
        # Was: an internal error (OverflowError) for an integer beyond double range.
        ((("x_m = 0.8", "x_m = " + "9" * 400),), "", ("structure.nodes.2", "400 digits")),
        # Was: "omega_rad_s must be positive and finite (got array([inf]))".
        ((("y_m = 1.0", "y_m = 1e-300"),), "", ("member 'A-B' is 1e-300 m long",)),
        # Was: "not supported: it has a mode below 0.000723 rad/s".
        ((), '[[structure.lumped_masses]]\nnode = "C"\nmass_kg = 1e300\n',
         ("structure.lumped_masses.0", "mass_kg")),
        # Was: accepted, the escape sequence kept in the node's id.
        ((('id = "A"', 'id = "A\\u001b[2J"'), ('start = "A"', 'start = "A\\u001b[2J"')), "",
         ("structure.nodes.0", "printable")),
    ],
)  # fmt: skip
def test_hostile_structure_values_are_refused_naming_the_key(tmp_path, edits, extra, fragments):
    path = lframe(tmp_path, *edits, extra=extra)
    assert_refused(*run("modes", path, cpu_s=REFUSAL_CPU_S), *fragments)


@pytest.mark.parametrize(
    ("edits", "extra", "fragments"),
    [
        # Was: "omega_rad_s must be positive and finite (got array([inf]))".
        ((('kind = "moment"', 'kind = "moment"\nsensor_offset_m = 1e-300'),), "",
         ("sensor_offset_m 1e-300 m splits member 'B-C'",)),
        # Was: "not supported: it has a mode below 4.63e+16 rad/s".
        ((('kind = "moment"', 'kind = "moment"\nsensor_offset_m = 0.7999999999'),), "",
         ("sensor_offset_m", "splits member 'B-C'")),
        # Was: accepted, and the joint given twice the gain.
        ((), '[[structure.actuators]]\nnode = "B"\nmember = "B-C"\n', ("given twice",)),
        # Was: "closed-loop poles could not be followed beyond gain fraction 0".
        ((('kind = "moment"', 'kind = "moment"\ngain = 1e300'),), "",
         ("gain fraction 0", "1e+300 at B", "lower [[structure.actuators]] gain")),
    ],
)  # fmt: skip
def test_hostile_actuators_are_refused_naming_the_key(tmp_path, edits, extra, fragments):
    path = lframe(tmp_path, *edits, extra=extra)
    assert_refused(*run("loop", path, cpu_s=REFUSAL_CPU_S), *fragments)


def test_a_cantilever_of_200_members_is_not_called_a_mechanism(tmp_path):
    # Was: "not supported: it has a mode below 18.5 rad/s (a rigid-body motion or a
    # mechanism)": the search started at 1e-4 of the stiffest member's scale, and a 5-mm
    # member's is 200² times the whole cantilever's.
    status, out, err = run("modes", chain(tmp_path, 200), "--count", "3", "--json")
    assert status == 0, err
    first = json.loads(out)["modes"][0]["frequency_hz"]
    # Cantilever: ω₁ = 1.8751² √(EI/ρA) / L², L = 1 m.
    expected = 1.875104068711961**2 * math.sqrt(71e9 * 6.6e-11 / (2700.0 * 8.1e-5)) / (2 * math.pi)
    assert first == pytest.approx(expected, rel=1e-6)


def test_a_frame_with_a_soft_arm_is_not_called_a_mechanism(tmp_path):
    # Was: "not supported: its stiffness has a zero eigenvalue": the FE loop keeps every mode
    # and compared mode 1 with the highest (1e-12 of it), not with the model's scale.
    arm = '[[structure.nodes]]\nid = "D"\nx_m = 2.0\ny_m = 2.0\n'
    arm += f'[[structure.members]]\nstart = "C"\nend = "D"\n{SECTION}'
    status, out, err = run("loop", lframe(tmp_path, extra=arm), "--json")
    assert status == 0, err
    document = json.loads(out)
    assert document["fe_stable"] and document["exact_stable"]


def test_a_truss_of_eight_elements_a_member_closes_its_loop(tmp_path):
    # Was: "count must be below 899 for a model this large" (loop has no --count): the FE
    # loop keeps every mode and ARPACK cannot give them all; LAPACK does, to 1,500 DOFs.
    from waveabsorb.structure.presets import truss10

    truss = truss10(elements=8)
    lines = ["[structure]", 'name = "truss10-fine"']
    for n in truss.nodes:
        lines.append(
            f'[[structure.nodes]]\nid = "{n.id}"\nx_m = {n.x_m}\ny_m = {n.y_m}\n'
            f'support = "{n.support}"'
        )
    for m in truss.members:
        lines.append(f'[[structure.members]]\nstart = "{m.start}"\nend = "{m.end}"\nelements = 8')
        lines.append(
            f"youngs_modulus_pa = {m.youngs_modulus_pa}\nsecond_moment_m4 = "
            f"{m.second_moment_m4}\narea_m2 = {m.area_m2}\ndensity_kg_m3 = {m.density_kg_m3}"
        )
    for mass in truss.lumped_masses:
        lines.append(f'[[structure.lumped_masses]]\nnode = "{mass.node}"\nmass_kg = {mass.mass_kg}')
    for a in truss.actuators:
        lines.append(f'[[structure.actuators]]\nnode = "{a.node}"\nmember = "{a.member}"')
    path = config(tmp_path, "\n".join(lines) + "\n", "truss.toml")
    status, out, err = run("loop", path, "--json")
    assert status == 0, err
    document = json.loads(out)
    assert document["fe_stable"]
    rows = document["closed_loop"]
    assert all(r["damping_fe"] == pytest.approx(r["damping_exact"], rel=0.02) for r in rows[:3])


def test_a_fe_model_too_large_to_keep_every_mode_keeps_its_lowest(tmp_path):
    # Was: the exact loop computed, then "count must be below 6047 for a model this large";
    # then refused before the work. Now the FE loop keeps the lowest 200 modes, and says so.
    path = lframe(tmp_path, ("elements = 16", "elements = 2000"))
    status, out, err = run("loop", path, "--json")
    assert status == 0, err
    document = json.loads(out)
    assert document["fe_modes"] == 200 and document["fe_stable"]
    rows = document["closed_loop"]
    # 2,000 elements of 0.5 mm: K's condition (~1e13) leaves the FE's low modes ~1e-3 off
    # and their damping a few percent (measured −0.5 … −2.7 % on the same frame with every
    # member so cut, 20 or 200 modes kept; 200 elements a member: 1e-5).
    assert all(r["damping_fe"] == pytest.approx(r["damping_exact"], rel=3e-2) for r in rows[:3])


def test_a_structure_too_large_for_the_exact_loop_is_refused_before_the_work(tmp_path):
    # Was: accepted up to 1,500 joint DOFs, minutes of work each (78 s at 450); now the
    # band's work n·(b + 1)² is bounded. 200 nodes, three of them joined to every other:
    # 597 joint DOFs of half-bandwidth ~300, 5e7 > 2e7.
    path = Path(complete_graph(tmp_path, 200, members=600))
    path.write_text(path.read_text() + 'actuators = [{node="n1",member="n0-n1"}]\n')
    assert_refused(*run("loop", path, cpu_s=REFUSAL_CPU_S), "597 joint DOFs", "n·(b + 1)²")
    status, out, err = run(
        "placement", path, "--candidates", "n1,n2", "--actuators", "1", cpu_s=REFUSAL_CPU_S
    )
    assert_refused(status, out, err, "597 joint DOFs")


def test_a_dollar_sign_in_a_name_draws_as_a_dollar_sign(tmp_path):
    # Was: the figure failed on mathtext ("\frac{a … ParseSyntaxException") after the work.
    path = lframe(
        tmp_path, ('name = "lframe"', 'name = "$\\\\frac{a$ frame"'), ('id = "B"', 'id = "$B"'),
        ('end = "B"', 'end = "$B"'), ('start = "B"', 'start = "$B"'),
        ('node = "B"\nmember = "B-C"', 'node = "$B"\nmember = "$B-C"'),
    )  # fmt: skip
    out_dir = tmp_path / "out"
    status, _, err = run("run", path, "--out", str(out_dir), "--json")
    assert status == 0, err
    assert sorted(p.name for p in out_dir.glob("*.png")) == [
        "structure_damping.png",
        "structure_modes.png",
    ]


def test_ten_thousand_members_are_refused_naming_the_table(tmp_path):
    # Was: "structure has 10000 members (at most 5000)", after validating all 10,000.
    path = complete_graph(tmp_path, 142, members=10_000)
    status, out, err = run("modes", path, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "structure.members: 10,000 entries (at most 5,000)")


def test_a_densely_joined_structure_of_4950_members_fits_in_memory(tmp_path):
    # Was: out of memory within 1 GiB (906 MB resident without the limit, 137 processor
    # s): SuperLU's partial pivoting filled the FE factor thirty-fold. The CPU budget is a
    # work bound: single-threaded this takes ~22 s, a threaded BLAS on a busy machine more.
    path = complete_graph(tmp_path, 100)
    status, out, err = run("modes", path, "--json", cpu_s=4 * CPU_LIMIT_S)
    assert status == 0, err
    document = json.loads(out)
    assert document["structure"]["members"] == 4950 and len(document["modes"]) == 10
    assert all(abs(m["relative_error"]) < 1e-3 for m in document["modes"])


# The held-back campaign (issue 24): each failed before its fix -------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--candidates", "T1,,T2"), "empty item"),  # the empty id was dropped in silence
        (("--candidates", "T1,T2", "--scheduler", "tcp://"), "--scheduler"),  # never checked
        (("--candidates", "T1,T2", "--actuators", "1", "--actuators", "2"), "given twice"),
    ],
)
def test_placement_refuses_what_it_would_drop_or_ignore(args, fragment):
    status, out, err = run("placement", "preset:truss10", *args, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, fragment)


@pytest.mark.parametrize("command", ["modes", "exact"])
def test_a_structure_config_from_standard_input(command):
    # Before: "a [structure] config works with modes, ...; this command needs a [beam] table".
    status, out, err = run(command, "-", "--json", stdin=LFRAME)
    assert status == 0, err
    assert json.loads(out)["structure"]["name"] == "lframe"
    status, out, err = run(command, "-", "--json", stdin=LFRAME.replace("0.8", "0.9"))
    assert status == 0, err
