"""Property-based fuzzing (Hypothesis, fixed seed, bounded examples) of the tool commands'
input files, as :mod:`tests.test_fuzz` does for configs and records: the measured modes that
``calibrate`` reads (TOML and CSV) and the controller files of ``--controller``
(:func:`waveabsorb.controllers.designed.load_controller`). The property: a file is either
read into a valid result, or refused with a one-line ``ValueError`` that names the file and
the key (or, for a file that is not one at all, what it is not) — never another exception."""

from __future__ import annotations

import json
import math
import re

import pytest
import tomli_w
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tests.test_fuzz import assert_one_line_naming
from waveabsorb.calibrate.measured import COLUMNS, MAX_MODE, parse_measured
from waveabsorb.controllers.designed import (
    MAX_CONTROLLER_GAIN,
    MAX_ROOT_RAD_S,
    controller_from_document,
    load_controller,
)

FAST = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,  # a fixed sequence of examples: the same in CI as here
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

numbers = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30),
    st.integers(min_value=-3, max_value=60),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 0.95, 17.0, 1e-300, 1e300, 0.999999, 1.0]),
)
scalars = st.one_of(
    numbers,
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from(["0.95", "1", "nan", "true", "\x1b[31m", ""]),
)
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=4), st.dictionaries(st.text(max_size=6), children, max_size=3)
    ),
    max_leaves=8,
)

# Measured modes ------------------------------------------------------------------------------

MEASURED_WORDS = [*COLUMNS, "shape", "modes", "column", "TOML", "empty", "header", "line"]
"""What a refusal of a measured file names: the key, or what the file is not."""


def mostly(usual, other, odds: int = 4):
    """``usual`` ``odds`` times in ``odds + 1``, else ``other`` (Hypothesis' ``one_of``
    weighs its branches evenly and merges repeated ones)."""
    return st.integers(0, odds).flatmap(lambda k: other if k == 0 else usual)


good = {
    "mode": st.integers(1, 4),
    "frequency_hz": st.floats(1e-3, 1e4),
    "damping_ratio": st.floats(0.0, 0.99),
    "weight": st.floats(1e-3, 1e3),
}
"""Values a row can hold, so that some rows are valid and a refusal is about one key."""
lookalikes = st.one_of(st.booleans(), st.sampled_from(["1", "0.95", 1.0, 2.0]), scalars)
"""What converts to a number but is none (``true`` is 1, ``"0.95"``), or no integer (2.0)."""
rows = st.lists(
    st.fixed_dictionaries(
        {k: mostly(good[k], lookalikes, 6) for k in ("mode", "frequency_hz")},
        optional={
            k: mostly(good[k], st.one_of(lookalikes, values)) for k in ("damping_ratio", "weight")
        },
    ),
    min_size=1,  # an empty file is tried by the CSV property
    max_size=3,
)


def assert_valid_modes(modes) -> None:
    assert len({m.mode for m in modes}) == len(modes) >= 1
    for m in modes:
        assert type(m.mode) is int and 1 <= m.mode <= MAX_MODE
        assert math.isfinite(m.frequency_hz) and m.frequency_hz > 0
        assert m.damping_ratio is None or 0 <= m.damping_ratio < 1
        assert math.isfinite(m.weight) and m.weight > 0
        if m.shape is not None:
            assert len(m.shape) == len(m.shape_dofs) and any(m.shape)
            assert all(math.isfinite(v) for v in m.shape)


def check_measured(text: str, source: str) -> bool:
    """The property; ``True`` if the file was read."""
    try:
        modes = parse_measured(text, source)
    except ValueError as exc:
        message = str(exc)
        assert_one_line_naming(message, source)
        assert any(word in message for word in MEASURED_WORDS), message
        return False
    assert_valid_modes(modes)
    return True


def is_number(value) -> bool:
    """The config's rule (a boolean is no number); NaN and infinity are refused too."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


@FAST
@given(
    table=rows,
    dofs=mostly(
        st.none(),
        st.one_of(
            st.lists(st.sampled_from(["w:7", "tip"]), min_size=1, max_size=2, unique=True),
            st.lists(st.sampled_from(["w:7", "tip", 3])),
        ),
        2,
    ),
    shapes=st.lists(st.one_of(st.lists(st.floats(-1.0, 1.0), max_size=2), values), max_size=4),
    extra=mostly(st.none(), st.tuples(st.sampled_from(["bogus", "modes"]), values)),
    inline=st.booleans(),
)
@example([{"mode": True, "frequency_hz": 0.95}], None, [], None, False)  # read as mode 1
@example([{"mode": 1, "frequency_hz": True}], None, [], None, False)  # read as 1 Hz
@example([{"mode": 1, "frequency_hz": 0.95, "weight": "2"}], None, [], None, False)
def test_measured_toml(table, dofs, shapes, extra, inline):
    document = {"modes": table} if dofs is None else {"modes": table, "shape_dofs": dofs}
    if dofs is not None:  # a shape for each row that the list reaches
        table[: len(shapes)] = [{**row, "shape": v} for row, v in zip(table, shapes, strict=False)]
    if extra is not None and table:
        table[0] = {**table[0], extra[0]: extra[1]}
    try:
        if inline:  # modes = [{mode = 1, …}, …]
            text = tomli_w.dumps(document)
        else:  # [[modes]] tables, as the docs write them
            text = tomli_w.dumps({} if dofs is None else {"shape_dofs": dofs})
            text += "".join("[[modes]]\n" + tomli_w.dumps(row) for row in table)
    except (TypeError, ValueError):  # a value TOML cannot write (an empty key, …)
        return
    if check_measured(text, "fuzz.toml"):  # read: then every value was a number
        for row in table:
            assert type(row["mode"]) is int and is_number(row["frequency_hz"]), row
            assert all(is_number(row[k]) for k in ("damping_ratio", "weight") if k in row), row


cells = st.one_of(
    st.integers(1, 4).map(str),
    st.floats(1e-3, 1e4).map(repr),
    numbers.map(repr),
    st.sampled_from(["", "1", "2", "0.95", ".5", "1e-3", "nan", "inf", "-inf", "true", "1.0",
                     "1_0", "0x10", "9" * 30, "17.0e0", " 3 "]),
    st.text(alphabet="0123456789.eE+-x ", max_size=6),
)  # fmt: skip


good_cells = st.fixed_dictionaries(
    {k: good[k].map(repr if k != "mode" else str) for k in COLUMNS}
)  # one row's cells by column, as a tool would write them


@FAST
@given(
    header=mostly(
        st.one_of(st.just(["mode", "frequency_hz"]), st.permutations([*COLUMNS])),
        st.lists(st.sampled_from([*COLUMNS, "colour"]), min_size=1, max_size=5),
    ),
    body=st.lists(
        st.tuples(good_cells, mostly(st.just({}), st.dictionaries(st.integers(0, 4), cells))),
        max_size=5,
    ),
    ragged=mostly(st.just(False), st.just(True)),
    comment=st.booleans(),
)
@example(["mode", "frequency_hz"], [({"mode": "1.0", "frequency_hz": "0.95"}, {})], False, False)
def test_measured_csv(header, body, ragged, comment):
    lines = ["# measured by hand"] if comment else []
    lines.append(",".join(header))
    for usual, noise in body:  # a tool's row, with a few cells replaced by anything
        row = [noise.get(k, usual.get(key, "1")) for k, key in enumerate(header)]
        lines.append(",".join(row[:-1] if ragged else row))
    if check_measured("\n".join(lines) + "\n", "fuzz.csv"):  # read: then numbers, mode integers
        for line in lines[1 + comment :]:
            cells = dict(zip(header, (c.strip() for c in line.split(",")), strict=True))
            assert re.fullmatch(r"[+-]?\d+", cells["mode"]), line
            assert all(is_number(float(v)) for v in cells.values() if v), line


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[[modes]]\nmode = 1\nfrequency_hz = true\n", "modes.0.frequency_hz"),
        ("mode,frequency_hz\n1,true\n", "frequency_hz"),
        ("mode,frequency_hz,weight\n1,0.95,0\n", "weight"),
    ],
)
def test_the_measured_property_sees_failures(text, key):
    with pytest.raises(ValueError, match=key):
        parse_measured(text, "fuzz")


# Controller files -----------------------------------------------------------------------------

VALID_CONTROLLER = {
    "format": "waveabsorb-controller",
    "version": 1,
    "controller": {
        "gain": 1.04e7,
        "zeros_rad_s": [[-3.0, 0.0], [-30.0, 5.0], [-30.0, -5.0]],
        "poles_rad_s": [[-300.0, 0.0], [-55.0, 40.0], [-55.0, -40.0], [-30.0, 0.0]],
    },
}
CONTROLLER_KEYS = ["gain", "zeros_rad_s", "poles_rad_s", "bogus"]
CONTROLLER_WORDS = ["controller", "format", "version", "JSON", "nested"]

roots = st.one_of(
    st.lists(st.floats(-1e4, -1e-3).map(lambda r: [r, 0.0]), max_size=4),
    st.lists(
        st.one_of(st.tuples(numbers, numbers).map(list), st.lists(scalars, max_size=3), scalars),
        max_size=5,
    ),
)


def assert_valid_controller(designed) -> None:
    zpk = designed.zpk
    assert math.isfinite(zpk.gain) and abs(zpk.gain) <= MAX_CONTROLLER_GAIN
    assert zpk.poles.size >= max(1, zpk.zeros.size)
    assert all(p.real < 0 for p in zpk.poles)
    for r in (*zpk.zeros, *zpk.poles):
        assert abs(r.real) <= MAX_ROOT_RAD_S and abs(r.imag) <= MAX_ROOT_RAD_S


@FAST
@given(
    changes=st.dictionaries(
        st.sampled_from(CONTROLLER_KEYS), st.one_of(roots, numbers, values), max_size=3
    ),
    top=st.one_of(
        st.just({}),
        st.just({}),
        st.dictionaries(st.sampled_from(["format", "version", "controller"]), values, max_size=1),
    ),
)
def test_controller_document(changes, top):
    document = {**VALID_CONTROLLER, "controller": {**VALID_CONTROLLER["controller"], **changes}}
    document.update(top)
    try:
        designed = controller_from_document(document, "fuzz.json")
    except ValueError as exc:
        message = str(exc)
        assert_one_line_naming(message, "fuzz.json")
        assert any(word in message for word in CONTROLLER_WORDS), message
        return
    assert_valid_controller(designed)


json_fragments = st.lists(
    st.sampled_from(
        [json.dumps(VALID_CONTROLLER), "{", "}", "[", "]", ",", '"gain": ', "NaN", "Infinity",
         "1e999", "-1e308", "true", '"controller"', "[" * 5000 + "]" * 5000, "\x00", "1" * 5000]
    ),
    max_size=6,
).map("".join)  # fmt: skip


@FAST
@given(text=st.one_of(json_fragments, st.text(max_size=120)))
def test_controller_file_as_raw_text(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("controller") / "c.json"
    path.write_text(text, encoding="utf-8")
    try:
        designed = load_controller(path)
    except ValueError as exc:
        assert_one_line_naming(str(exc), str(path))
        return
    assert_valid_controller(designed)


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"gain": 1e308}, "controller.gain"),
        ({"gain": True}, "controller.gain"),
        ({"poles_rad_s": [[1.0, 0.0]]}, "controller.poles_rad_s.0"),
        ({"zeros_rad_s": [[1e11, 0.0]]}, "controller.zeros_rad_s.0"),
    ],
)
def test_the_controller_property_sees_failures(change, key):
    document = {**VALID_CONTROLLER, "controller": {**VALID_CONTROLLER["controller"], **change}}
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        controller_from_document(document, "fuzz.json")
