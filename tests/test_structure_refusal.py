"""Issue 21, part 3: no false refusal. A structure is "not supported" when it has a
zero-frequency mode — a rigid-body motion its supports leave free, or a mechanism — and that
is decided from its topology and supports (``Structure.zero_frequency_modes``), never from a
frequency threshold; the exact search finds its lower end by halving until the
Wittrick–Williams count is 0. Each elastic example here was refused before (the comment says
how); each mechanism is still refused, in one line. No test bounds wall-clock time."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.test_hardening import assert_refused
from waveabsorb.beam.exact_segment import clamped_count
from waveabsorb.structure.description import Actuator, Member, Node, NodeMass, Structure
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import _LOW_FACTOR, merged_runs, natural_frequencies
from waveabsorb.structure.fe import assemble_frame, frame_modes
from waveabsorb.structure.presets import lframe
from waveabsorb.structure.study import structure_loop

SECTION = dict(youngs_modulus_pa=71e9, second_moment_m4=6.6e-11, area_m2=8.1e-5)
SECTION["density_kg_m3"] = 2700.0
EI = 71e9 * 6.6e-11  # N·m²
RHO_A = 2700.0 * 8.1e-5  # kg/m
STUB_M = 0.005
"""The stub's length (m). One element of 5 mm beside the preset's 62.5-mm and 50-mm elements
is a ratio of 12.5, well inside MAX_ELEMENT_RATIO (1000)."""
CANTILEVER_BETA_L = (1.8751040687119611, 4.6940911329741745, 7.854757438237613)
"""Roots of cos βL cosh βL = −1 (clamped–free Euler–Bernoulli beam)."""


def toml(structure: Structure) -> str:
    """A ``[structure]`` table for the command line, field by field from the description."""
    lines = ["[structure]", f'name = "{structure.name}"']
    for n in structure.nodes:
        lines += ["[[structure.nodes]]", f'id = "{n.id}"', f"x_m = {n.x_m!r}", f"y_m = {n.y_m!r}",
                  f'support = "{n.support}"', f'joint = "{n.joint}"']  # fmt: skip
    for m in structure.members:
        lines += ["[[structure.members]]", f'id = "{m.id}"', f'start = "{m.start}"',
                  f'end = "{m.end}"', f"elements = {m.elements}"]  # fmt: skip
        lines += [f"{key} = {getattr(m, key)!r}" for key in SECTION]
    for mass in structure.lumped_masses:
        lines += ["[[structure.lumped_masses]]", f'node = "{mass.node}"',
                  f"mass_kg = {mass.mass_kg!r}",
                  f"rotary_inertia_kg_m2 = {mass.rotary_inertia_kg_m2!r}"]  # fmt: skip
    for a in structure.actuators:
        lines += ["[[structure.actuators]]", f'node = "{a.node}"', f'member = "{a.member}"',
                  f'kind = "{a.kind}"']  # fmt: skip
    return "\n".join(lines) + "\n"


def write(tmp_path, structure: Structure) -> str:
    path = tmp_path / f"{structure.name}.toml"
    path.write_text(toml(structure), encoding="utf-8")
    return str(path)


def stub_lframe(elements: int = 16, stub_m: float = STUB_M) -> Structure:
    """The ``lframe`` preset (its actuator at B) with a short member standing on its free
    end C: C (0.8, 1) to D (0.8, 1 + stub_m), one element, the same section."""
    base = lframe(elements)
    return replace(
        base,
        name="lframe-stub",
        nodes=(*base.nodes, Node("D", 0.8, 1.0 + stub_m)),
        members=(*base.members, Member("C", "D", elements=1, **SECTION)),
    )


def chain(members: int) -> Structure:
    """A 1-m cantilever cut into ``members`` collinear one-element members, clamped at N0,
    a moment actuator at the tip."""
    nodes = tuple(
        Node(f"N{k}", k / members, 0.0, "clamped" if k == 0 else "free") for k in range(members + 1)
    )
    links = tuple(Member(f"N{k}", f"N{k + 1}", elements=1, **SECTION) for k in range(members))
    tip = Actuator(f"N{members}", f"N{members - 1}-N{members}")
    return Structure(f"chain{members}", nodes, links, actuators=(tip,))


def cantilever_rad_s(length_m: float = 1.0) -> np.ndarray:
    """ω = (βL)² √(EI/ρA) / L² of the first three clamped–free modes (rad/s)."""
    return np.array(CANTILEVER_BETA_L) ** 2 * math.sqrt(EI / RHO_A) / length_m**2


# The members' own count -----------------------------------------------------------------


def test_a_member_has_no_clamped_clamped_frequency_below_pi():
    # Was: −1 below βL ≈ 2e-4: the sign of 1 − cos z cosh z = z⁴/6 + … was rounding there,
    # so the structure's count at the old search start went negative ("a mode below
    # 0.000142 rad/s (a rigid-body motion or a mechanism)" for the L-frame with a stub).
    assert np.all(clamped_count(np.geomspace(1e-12, 3.14, 500)) == 0)
    assert np.all(clamped_count(np.array([4.7300 - 1e-4, 4.7301])) == (0, 1))


# An L-frame with a 5-mm stub ----------------------------------------------------------------


def test_an_lframe_with_a_5mm_stub_runs_modes_exact_and_loop(tmp_path, run_json):
    # Was: "not supported: it has a mode below 0.000142 rad/s (a rigid-body motion or a
    # mechanism)"; the search started at 1e-4 of the stub's √(EI/ρAL⁴), 18.5 rad/s, above
    # the frame's first mode (6.56 rad/s).
    structure = stub_lframe()
    path = write(tmp_path, structure)
    modes = run_json("modes", path, "--count", "3")["modes"]
    assert run_json("exact", path, "--count", "3")["modes"] == modes
    exact = np.array([m["frequency_hz"] for m in modes]) * 2 * np.pi
    fe = np.array([m["fe_frequency_hz"] for m in modes]) * 2 * np.pi
    np.testing.assert_allclose(fe, exact, rtol=1e-3)  # 16 elements a member: 3e-6 apart
    # The case the search had refused: its start lies above the first mode (two halvings).
    p = exact_frame(structure)._properties
    start = _LOW_FACTOR * np.max(np.sqrt(p["ei"] / (p["rho_a"] * p["length"] ** 4)))
    assert start > 2.0 * exact[0]
    loop = run_json("loop", path)
    assert loop["fe_stable"] and loop["exact_stable"]
    assert all(row["damping_exact"] > 0.0 for row in loop["closed_loop"])


def test_the_stubs_first_modes_equal_two_independent_references():
    exact = natural_frequencies(exact_frame(stub_lframe()), 3)
    # A finer FE model: 50 elements a member (20 and 16 mm; the stub's 5-mm element stays).
    # Measured 1.5e-8 apart on mode 1 (100 elements: 4e-8, 200: 1.5e-6 — the FE stiffness
    # loses digits as its elements shrink), so 1e-6.
    fine = frame_modes(assemble_frame(stub_lframe(elements=50)), 3).natural_frequencies_rad_s
    np.testing.assert_allclose(exact, fine, rtol=1e-6)
    # The stub as the rigid body it nearly is: its mass ρA·s and its rotary inertia about C,
    # ρA·s³/3, lumped at C (its own modes are above 1e5 rad/s). Left out: its centre of mass
    # sits s/2 off C (a coupling of order (s/L)·(its mass share), 2.5e-5); measured 1.5e-5.
    mass = RHO_A * STUB_M
    lumped = replace(lframe(), lumped_masses=(NodeMass("C", mass, mass * STUB_M**2 / 3.0),))
    np.testing.assert_allclose(exact, natural_frequencies(exact_frame(lumped), 3), rtol=1e-4)
    # Neither is the bare frame: the stub's 1.1 g lowers mode 1 by 0.5 %.
    assert exact[0] < 0.996 * natural_frequencies(exact_frame(lframe()), 1)[0]


def test_a_stub_too_short_to_resolve_is_refused_for_precision_not_as_a_mechanism(run_cli):
    # A 0.1-mm stub: the static joint stiffness spans 1.5e14 (smallest/largest eigenvalue
    # 6.6e-15), beyond what the count resolves; the message says so, not "mechanism".
    structure = stub_lframe(stub_m=1e-4)
    assert structure.zero_frequency_modes == 0
    with pytest.raises(ValueError, match="singular to rounding") as refusal:
        natural_frequencies(exact_frame(structure), 1)
    assert "mechanism" not in str(refusal.value)
    # The FE model computes it (was: "its stiffness has a zero eigenvalue (a rigid-body
    # motion or a mechanism)", ω₁² being below 1e-14 of its stiffest element's scale), to
    # 2e-4 of the stub as a lumped mass: its stiffness is as ill-conditioned.
    fe = frame_modes(assemble_frame(structure), 1).natural_frequencies_rad_s[0]
    mass = RHO_A * 1e-4
    lumped = replace(lframe(), lumped_masses=(NodeMass("C", mass, mass * 1e-8 / 3.0),))
    assert fe == pytest.approx(natural_frequencies(exact_frame(lumped), 1)[0], rel=1e-3)


# A cantilever of 300 members ---------------------------------------------------------------


def test_a_cantilever_of_300_members_gives_the_closed_form(tmp_path, run_json, run_cli):
    path = write(tmp_path, chain(300))
    modes = run_json("modes", path, "--count", "3")["modes"]
    again = run_json("exact", path, "--count", "3")["modes"]  # the same table
    assert [m["frequency_hz"] for m in again] == [m["frequency_hz"] for m in modes]
    exact = np.array([m["frequency_hz"] for m in modes]) * 2 * np.pi
    np.testing.assert_allclose(exact, cantilever_rad_s(), rtol=1e-8)  # measured 2e-14
    # The FE model (300 cubic elements): measured 3.6e-7 off on mode 1, its rounding.
    fe = np.array([m["fe_frequency_hz"] for m in modes]) * 2 * np.pi
    np.testing.assert_allclose(fe, cantilever_rad_s(), rtol=1e-6)
    # The exact closed loop of 900 joint DOFs: its straight run merged (one member, exact),
    # it is the loop of the same cantilever cut into 10 members (30 DOFs, as they are).
    loop = run_json("loop", path)
    one = structure_loop(chain(10), len(loop["closed_loop"]), fe=False).loop
    exact = np.array([row["damping_exact"] for row in loop["closed_loop"]])
    np.testing.assert_allclose(exact, one.exact_damping, rtol=1e-7)
    frequency = np.array([row["frequency_hz"] for row in loop["closed_loop"]]) * 2 * np.pi
    np.testing.assert_allclose(frequency, np.abs(one.exact_poles), rtol=1e-9)
    assert loop["exact_stable"] and loop["fe_stable"] and loop["fe_modes"] == 900
    fe = np.array([row["damping_fe"] for row in loop["closed_loop"]])
    np.testing.assert_allclose(fe, exact, rtol=1e-3)  # the FE loop of 300 elements


def test_a_long_members_loop_is_not_misled_by_its_clamped_clamped_poles():
    """A cantilever as one member: from mode 5 on (βL ≥ 14) its member's clamped–clamped
    pole lies within e^(−βL) ≈ 1e-6 of each mode, inside a 1e-6 central difference; those
    modes were left undamped (ζ ~ 1e-32). The same cantilever as two members (poles 4×
    higher) is the reference."""
    one = structure_loop(chain(1), 10, fe=False).loop
    two = structure_loop(chain(2), 10, fe=False).loop
    np.testing.assert_allclose(one.exact_damping, two.exact_damping, rtol=1e-7)
    assert one.exact_damping[4:].min() > 0.01


def test_a_straight_run_of_like_members_is_counted_as_one_member():
    merged = merged_runs(chain(300))
    assert [(m.start, m.end) for m in merged.members] == [("N0", "N300")]
    assert merged.members[0].elements == 300 and not merged.actuators
    # Counted member by member the result is the same, to the count's rounding on 180 DOFs.
    frame = exact_frame(chain(60))
    one_by_one = natural_frequencies(frame, 3, merge=False)
    np.testing.assert_allclose(one_by_one, cantilever_rad_s(), rtol=1e-8)
    np.testing.assert_allclose(natural_frequencies(frame, 3), cantilever_rad_s(), rtol=1e-12)


@pytest.mark.parametrize(
    "change", ["lumped mass", "other section", "pinned joint", "support", "kink"]
)
def test_a_run_is_not_merged_through_what_changes_it(change):
    # N0 (clamped) … N4, members of 0.25 m: N1 and N3 pass; N2 carries the change.
    base = chain(4)
    nodes, members, masses = list(base.nodes), list(base.members), ()
    if change == "lumped mass":
        masses = (NodeMass("N2", 0.01),)
    elif change == "other section":
        members[2:] = [replace(m, second_moment_m4=1e-10) for m in members[2:]]
    elif change == "pinned joint":
        nodes[2] = replace(nodes[2], joint="pinned")
    elif change == "support":
        nodes[2] = replace(nodes[2], support="pinned")
    else:  # N2 1 µm off the line: a kink of 4e-6 rad at N1, N2 and N3
        nodes[2] = replace(nodes[2], y_m=1e-6)
    structure = Structure("run", tuple(nodes), tuple(members), masses)
    kept = {n.id for n in merged_runs(structure).nodes}
    assert kept == ({"N0", "N1", "N2", "N3", "N4"} if change == "kink" else {"N0", "N2", "N4"})


# Mechanisms and unsupported structures are still refused ----------------------------------


def _members(*pairs: tuple[str, str]) -> tuple[Member, ...]:
    return tuple(Member(a, b, elements=8, **SECTION) for a, b in pairs)


MECHANISMS = {
    # A cantilever with a hinge at mid-length: the outer half swings freely.
    "hinged-cantilever": Structure(
        "hinged-cantilever",
        (Node("A", 0.0, 0.0, "clamped"), Node("H", 0.5, 0.0, joint="pinned"), Node("B", 1.0, 0.0)),
        _members(("A", "H"), ("H", "B")),
    ),
    # Crank, coupler, rocker on two ground pivots: one degree of freedom.
    "four-bar": Structure(
        "four-bar",
        (
            Node("A", 0.0, 0.0, "pinned"),
            Node("B", 0.0, 1.0, joint="pinned"),
            Node("C", 1.0, 1.2, joint="pinned"),
            Node("D", 1.0, 0.0, "pinned"),
        ),
        _members(("A", "B"), ("B", "C"), ("C", "D")),
    ),
    # Three hinges in line: a mechanism to first order (the middle one moves sideways).
    "hinges-in-line": Structure(
        "hinges-in-line",
        (
            Node("A", 0.0, 0.0, "pinned"),
            Node("H", 1.0, 0.0, joint="pinned"),
            Node("B", 2.0, 0.0, "pinned"),
        ),
        _members(("A", "H"), ("H", "B")),
    ),
}


@pytest.mark.parametrize("name", sorted(MECHANISMS))
def test_a_mechanism_is_refused_in_one_line(tmp_path, run_cli, name):
    structure = MECHANISMS[name]
    assert structure.rigid_body_modes == 0 and structure.zero_frequency_modes == 1
    path = write(tmp_path, structure)
    for command in ("modes", "exact"):
        assert_refused(*run_cli(command, path), f"structure {name!r} is not supported",
                       "is a mechanism (1 motion(s) in which no member deforms")  # fmt: skip
    with pytest.raises(ValueError, match="is a mechanism"):
        natural_frequencies(exact_frame(structure), 3)
    with pytest.raises(ValueError, match="is a mechanism"):
        frame_modes(assemble_frame(structure), 3)


def test_an_unsupported_structure_is_refused_in_one_line(tmp_path, run_cli):
    free = replace(lframe(), name="floating",
                   nodes=tuple(replace(n, support="free") for n in lframe().nodes))  # fmt: skip
    assert free.rigid_body_modes == 3 and free.zero_frequency_modes == 3
    path = write(tmp_path, free)
    for command in ("modes", "exact", "loop"):
        assert_refused(*run_cli(command, path), "not supported", "3 rigid-body motion(s) free")
    with pytest.raises(ValueError, match="rigid-body motion"):
        natural_frequencies(exact_frame(free), 3)


def test_the_same_hinges_out_of_line_are_an_elastic_arch():
    arch = Structure(
        "arch",
        (Node("A", 0.0, 0.0, "pinned"), Node("H", 1.0, 0.2, joint="pinned"),
         Node("B", 2.0, 0.0, "pinned")),
        _members(("A", "H"), ("H", "B")),
    )  # fmt: skip
    assert arch.zero_frequency_modes == 0
    exact = natural_frequencies(exact_frame(arch), 3)
    fe = frame_modes(assemble_frame(arch), 3).natural_frequencies_rad_s
    np.testing.assert_allclose(fe, exact, rtol=1e-3)


# The supports' own check -----------------------------------------------------------------


def test_a_clamp_at_a_pinned_joint_holds_the_frame():
    # Was: "its supports leave 1 rigid-body motion(s) free": the rank of the supports did
    # not count a clamp's rotation at a pinned joint, which the DOFs do fix (every member end
    # there is clamped). With one member at A the frame is the preset.
    base = lframe()
    clamped = replace(base, nodes=(replace(base.nodes[0], joint="pinned"), *base.nodes[1:]))
    assert clamped.rigid_body_modes == 0 and clamped.zero_frequency_modes == 0
    np.testing.assert_allclose(
        natural_frequencies(exact_frame(clamped), 4),
        natural_frequencies(exact_frame(base), 4),
        rtol=1e-12,
    )


def test_supports_far_from_the_origin_hold_as_they_do_near_it():
    # Was: "its supports leave 1 rigid-body motion(s) free" at x = 999 km: two pinned
    # supports 1 mm apart, ranked on raw coordinates (rows [1, 0, −y], [0, 1, x] with
    # x ≈ 1e6), lost the rotation in rounding. The rank is now taken on coordinates from
    # the structure's centre over its radius.
    def frame(x0: float) -> Structure:
        nodes = (Node("A", x0, 0.0, "pinned"), Node("B", x0 + 1e-3, 0.0, "pinned"),
                 Node("C", x0 + 1e-3, 1.0))  # fmt: skip
        members = (
            Member("A", "B", elements=1, **SECTION),
            Member("B", "C", elements=16, **SECTION),
        )
        return Structure("far", nodes, members)

    far, near = frame(999_000.0), frame(0.0)
    assert far.rigid_body_modes == 0 and far.zero_frequency_modes == 0
    # The lengths from coordinates of 1e6 m carry 1e-10 m of rounding: 1e-7 of the 1-mm member.
    np.testing.assert_allclose(
        natural_frequencies(exact_frame(far), 3), natural_frequencies(exact_frame(near), 3),
        rtol=1e-5,
    )  # fmt: skip


def test_the_topology_count_is_the_nullity_of_the_static_stiffness():
    # 200 random small frames (unit sections, nodes on a 4 × 4 grid of 1-m spacing, random
    # supports and joints): the number of motions that deform no member equals the nullity
    # of the exact model's joint stiffness at ω = 0. Its zero singular values are ≤ 1.5e-16
    # of the largest, the others ≥ 4e-5 (measured over 1,852 such frames): 1e-9 separates.
    rng = np.random.default_rng(21)
    unit = dict(youngs_modulus_pa=1.0, second_moment_m4=1.0, area_m2=1.0, density_kg_m3=1.0)
    checked, seen = 0, set()
    while checked < 200:
        n = int(rng.integers(2, 7))
        points = rng.choice(16, size=n, replace=False)
        nodes = tuple(
            Node(f"n{k}", float(p % 4), float(p // 4),
                 support=str(rng.choice(["free", "free", "free", "pinned", "clamped"])),
                 joint=str(rng.choice(["rigid", "pinned"])))
            for k, p in enumerate(points)
        )  # fmt: skip
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        rng.shuffle(pairs)
        count = int(rng.integers(n - 1, min(len(pairs), n + 3) + 1))
        links = tuple(Member(f"n{i}", f"n{j}", elements=1, **unit) for i, j in pairs[:count])
        try:
            structure = Structure("random", nodes, links)
            frame = exact_frame(structure)
        except ValueError:  # in pieces, or every joint fixed
            continue
        static = frame.dynamic_stiffness(np.zeros(1, dtype=complex)).real[0]
        singular = np.linalg.svd(static, compute_uv=False)
        nullity = int(np.sum(singular < 1e-9 * singular.max()))
        assert structure.zero_frequency_modes == nullity, (nodes, links)
        checked += 1
        seen.add(nullity)
    assert {0, 1, 2, 3} <= seen  # elastic frames, mechanisms and free-floating ones alike
