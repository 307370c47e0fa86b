"""Property-based fuzzing (Hypothesis, fixed seed, bounded examples) of structure files, the
``[structure]`` table: random structures (nodes on a small grid, so that duplicate nodes,
zero-length and crossing members, disconnected pieces come up) with random hostile values
(NaN, ±inf, booleans, strings, integers beyond double range, huge counts, non-ASCII and
control characters in names). The property: a table is either a valid structure — whose
modes and loop are then computed or refused with a ``ValueError`` — or refused with a
``ValueError`` whose message is one line naming the key path (``structure.members.2...``);
never another exception. Then ``waveabsorb modes FILE`` as a process on generated hostile
files: one line, exit status 2, no traceback."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.test_hardening import REFUSAL_CPU_S, assert_refused, run
from waveabsorb.config import ConfigError, load_structure
from waveabsorb.structure.parse import parse_structure

FAST = settings(
    max_examples=200,
    deadline=None,
    derandomize=True,  # a fixed sequence of examples: the same in CI as here
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

hostile_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 1e300, -1e300, 10**400, -(10**400), 2**63, 1e15, 1e16]),
    st.booleans(),
    st.text(max_size=6),
    st.just("71e9"),
)
hostile_counts = st.one_of(
    st.integers(min_value=-5, max_value=10),
    st.sampled_from([0, 2000, 2001, 10**6, 10**30, 2**63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.just("8"),
)
hostile_names = st.one_of(
    st.text(max_size=8),  # non-ASCII, control characters, empty
    st.sampled_from(["", " ", "A", "\x1b[2J", "Träger", "桁", "$\\frac{a$", "a~s0", "x" * 201]),
    st.integers(),
    st.booleans(),
)
SECTION = {
    "youngs_modulus_pa": 71e9,
    "second_moment_m4": 6.6e-11,
    "area_m2": 8.1e-5,
    "density_kg_m3": 2700.0,
}
NODE_KEYS = ("id", "x_m", "y_m", "support", "joint")
MEMBER_KEYS = ("start", "end", *SECTION, "elements", "id")


@st.composite
def structures(draw, hostile: bool = True) -> dict:
    """A ``[structure]`` table: 2–6 nodes at distinct points of a 4×4 grid of 0.5-m spacing,
    joined by a random tree of members and a few more (a frame with loops), node 0 clamped,
    the others' supports and joints random, maybe a lumped mass and an actuator; with
    ``hostile``, up to three spoils: hostile values, unknown keys, duplicate, isolated or
    coincident nodes, duplicate members."""
    n = draw(st.integers(min_value=2, max_value=6))
    ids = [f"N{k}" for k in range(n)]
    points = draw(
        st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3)), min_size=n, max_size=n,
                 unique=True)
    )  # fmt: skip
    nodes = [
        {
            "id": ids[k],
            "x_m": 0.5 * points[k][0],
            "y_m": 0.5 * points[k][1],
            "support": "clamped" if k == 0 else draw(st.sampled_from(["free", "free", "pinned"])),
            "joint": draw(st.sampled_from(["rigid", "rigid", "rigid", "pinned"])),
        }
        for k in range(n)
    ]
    pairs = [(draw(st.integers(0, k - 1)), k) for k in range(1, n)]
    others = [(i, j) for i in range(n) for j in range(i + 1, n) if (i, j) not in pairs]
    if others:
        pairs += draw(st.lists(st.sampled_from(others), max_size=2, unique=True))
    members = [
        {"start": ids[i], "end": ids[j], **SECTION, "elements": draw(st.integers(1, 4))}
        for i, j in pairs
    ]
    table: dict = {"name": draw(st.sampled_from(["frame", "Träger ünd 桁", "f"])), "nodes": nodes}
    table["members"] = members
    if draw(st.booleans()):
        table["lumped_masses"] = [
            {"node": draw(st.sampled_from(ids)), "mass_kg": draw(st.sampled_from([0.0, 0.5, 2.0]))}
        ]
    if draw(st.booleans()):
        member = draw(st.sampled_from(members))
        table["actuators"] = [
            {
                "node": draw(st.sampled_from([member["start"], member["end"]])),
                "member": f"{member['start']}-{member['end']}",
                "kind": draw(st.sampled_from(["moment", "force"])),
            }
        ]
    if not hostile:
        return table
    for _ in range(draw(st.integers(min_value=0, max_value=3))):
        _spoil(draw, table)
    return table


def _spoil(draw, table: dict) -> None:
    """Replace one value of the table by a hostile one (or add, drop or duplicate an entry)."""
    what = draw(
        st.sampled_from(["node", "member", "mass", "actuator", "top", "copy", "apart", "same"])
    )
    nodes, members = _entries(table, "nodes"), _entries(table, "members")
    if what == "apart" and nodes:  # a node on no member
        table["nodes"].append({"id": "lonely", "x_m": 9.0, "y_m": 9.0})
    elif what == "same" and len(nodes) > 1:
        a, b = draw(st.permutations(nodes))[:2]  # coincident: a zero-length member?
        b["x_m"], b["y_m"] = a.get("x_m"), a.get("y_m")
    elif what == "top":
        key = draw(st.sampled_from(["name", "nodes", "members", "bogus", "actuators"]))
        table[key] = draw(st.one_of(hostile_names, hostile_numbers, st.just([]), st.just({})))
    elif what == "copy":  # a duplicate node or member
        key = draw(st.sampled_from(["nodes", "members"]))
        if _entries(table, key):
            table[key].append(copy.deepcopy(draw(st.sampled_from(_entries(table, key)))))
    elif what == "node" and nodes:
        node = draw(st.sampled_from(nodes))
        key = draw(st.sampled_from([*NODE_KEYS, "bogus"]))
        node[key] = draw(hostile_names if key in ("id", "support", "joint") else hostile_numbers)
    elif what == "member" and members:
        member = draw(st.sampled_from(members))
        key = draw(st.sampled_from([*MEMBER_KEYS, "bogus"]))
        if key == "elements":
            member[key] = draw(hostile_counts)
        elif key in ("start", "end", "id"):
            member[key] = draw(hostile_names)
        else:
            member[key] = draw(hostile_numbers)
    elif what == "mass":
        key = draw(st.sampled_from(["node", "mass_kg", "rotary_inertia_kg_m2"]))
        value = draw(hostile_names if key == "node" else hostile_numbers)
        table["lumped_masses"] = [{"node": "N0", "mass_kg": 1.0} | {key: value}]
    elif what == "actuator":
        key = draw(st.sampled_from(["node", "member", "kind", "sensor_offset_m", "gain"]))
        value = draw(hostile_names if key in ("node", "member", "kind") else hostile_numbers)
        table["actuators"] = [*_entries(table, "actuators"), {"node": "N0", "member": "N0-N1"}]
        table["actuators"][-1][key] = value


def _entries(table: dict, key: str) -> list[dict]:
    """The table's entries under ``key`` that are tables (an earlier spoil may have made the
    array something else)."""
    entries = table.get(key)
    return [e for e in entries if isinstance(e, dict)] if isinstance(entries, list) else []


def assert_one_line_naming_the_key(message: str) -> None:
    assert message and "\n" not in message and "\r" not in message, repr(message)
    assert message.startswith("structure"), message  # structure.members.2…, structure: …


def _valid_or_refused(table):
    try:
        return parse_structure(table)
    except ValueError as exc:
        assert_one_line_naming_the_key(str(exc))
        return None


@FAST
@given(table=structures())
def test_a_structure_table_is_valid_or_refused_naming_its_key(table):
    structure = _valid_or_refused(table)
    if structure is not None:
        assert structure.nodes and structure.members
        assert all(math.isfinite(n.x_m) and math.isfinite(n.y_m) for n in structure.nodes)


@settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(table=structures(hostile=False))
def test_a_valid_structure_has_modes_or_is_refused(table):
    from waveabsorb.structure.study import structure_modes

    structure = _valid_or_refused(table)
    if structure is None:
        return
    try:
        modes = structure_modes(structure, 3)
    except ValueError as exc:
        assert exc.args[0] and "\n" not in str(exc), repr(exc)
        return
    assert np.all(np.isfinite(modes.exact_rad_s)) and np.all(modes.exact_rad_s > 0)
    assert np.all(np.diff(modes.exact_rad_s) >= 0)
    # The FE model is an upper bound of the exact one (consistent mass), mode by mode.
    assert np.all(modes.fe_rad_s >= modes.exact_rad_s * (1 - 1e-6))


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(table=structures(hostile=False))
def test_a_valid_structure_closes_its_loop_or_is_refused(table):
    from waveabsorb.structure.study import structure_loop

    structure = _valid_or_refused(table)
    if structure is None or not structure.actuators:
        return
    try:
        study = structure_loop(structure, 3)
    except ValueError as exc:
        assert exc.args[0] and "\n" not in str(exc), repr(exc)
        return
    damping = study.loop.exact_damping
    assert damping.shape == (3,) and np.all(np.isfinite(damping))


toml_fragments = st.lists(
    st.sampled_from(
        [
            "[structure]\n",
            "[[structure.nodes]]\n",
            "[[structure.members]]\n",
            "[[structure.actuators]]\n",
            "[[structure.lumped_masses]]\n",
            'id = "A"\n',
            'id = "\\u001b[31m"\n',
            "x_m = nan\n",
            "y_m = 1e999\n",
            "x_m = 0.0\ny_m = 0.0\n",
            'start = "A"\nend = "A"\n',
            "elements = 1e3\n",
            "elements = 99999999999999999999\n",
            "youngs_modulus_pa = true\n",
            "mass_kg = -inf\n",
            'support = "clamped"\n',
            "name = '桁'\n",
            "[beam]\n",
            "= = =\n",
            "members = 5\n",
            "nodes = [[[1]]]\n",
        ]
    ),
    max_size=10,
).map("".join)


@FAST
@given(text=toml_fragments)
def test_a_structure_file_is_read_or_refused_in_one_line(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("toml") / "structure.toml"
    path.write_text(text, encoding="utf-8")
    try:
        load_structure(path)
    except ConfigError as exc:
        message = str(exc)
        assert message.startswith(str(path)) and "\n" not in message, message


# The same property as processes: a few generated hostile files --------------------------------

ALWAYS_BAD = {  # key path → values each of which that key refuses
    ("nodes", 1, "x_m"): [math.nan, math.inf, True, "0.5", 1e300, 10**400],
    ("nodes", 0, "id"): ["", "\x1b[2J", "x" * 101],
    ("members", 0, "elements"): [0, -1, 10**6, 1.5, True],
    ("members", 1, "youngs_modulus_pa"): [math.nan, -math.inf, 0, 1e300, False],
    ("actuators", 0, "sensor_offset_m"): [math.nan, -1.0, math.inf],
    ("lumped_masses", 0, "mass_kg"): [math.inf, -1.0, 1e300],
}
LFRAME = {
    "name": "lframe ünd 桁",
    "nodes": [
        {"id": "A", "x_m": 0.0, "y_m": 0.0, "support": "clamped"},
        {"id": "B", "x_m": 0.0, "y_m": 1.0},
        {"id": "C", "x_m": 0.8, "y_m": 1.0},
    ],
    "members": [
        {"start": "A", "end": "B", **SECTION, "elements": 8},
        {"start": "B", "end": "C", **SECTION, "elements": 8},
    ],
    "lumped_masses": [{"node": "C", "mass_kg": 0.1}],
    "actuators": [{"node": "B", "member": "B-C"}],
}


@settings(max_examples=6, deadline=None, derandomize=True, database=None)
@given(
    spoiled=st.sampled_from(sorted(ALWAYS_BAD, key=str)).flatmap(
        lambda path: st.tuples(st.just(path), st.sampled_from(ALWAYS_BAD[path]))
    )
)
def test_modes_on_a_hostile_structure_file_is_one_line_and_exit_2(tmp_path_factory, spoiled):
    (table, index, key), value = spoiled
    document = copy.deepcopy(LFRAME)
    document[table][index][key] = value
    path = tmp_path_factory.mktemp("hostile") / "structure.toml"
    path.write_text(tomli_w.dumps({"structure": document}), encoding="utf-8")
    status, out, err = run("modes", str(path), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, f"structure.{table}.{index}")


@pytest.mark.parametrize("table", [{}, {"nodes": []}, {"nodes": [{}], "members": [{}]}])
def test_the_property_sees_failures(table):
    # The checks above can fail: these tables are refused, with a one-line key path.
    with pytest.raises(ValueError) as info:
        parse_structure(table)
    assert_one_line_naming_the_key(str(info.value))
