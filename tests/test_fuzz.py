"""Property-based fuzzing (Hypothesis, fixed seed, bounded examples) of everything that reads
a user's input: the config loader (as data and as raw text), the record reader, and the
command line's option parsing. The property: an input is either accepted, or refused with
a ``ValueError`` whose message is one line naming the culprit — never another exception."""

from __future__ import annotations

import math
import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from waveabsorb.config import ConfigError, Study, parse_study
from waveabsorb.experiment.records import read_record

FAST = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,  # a fixed sequence of examples: the same in CI as here
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

VALID_BEAM = {
    "name": "fss",
    "youngs_modulus_pa": 71e9,
    "second_moment_m4": 8.46825e-12,
    "mass_per_length_kg_m": 0.112014,
    "element_lengths_m": [0.0635] * 7 + [0.14478],
    "damping_ratio": 0.0036,
    "lumped_masses": [{"node": 7, "mass_kg": 0.4672, "rotary_inertia_kg_m2": 2.0436e-4}],
    "patch": {"start_node": 0, "end_node": 1},
}
KEYS = [*VALID_BEAM, "density_kg_m3", "area_m2", "length_m", "elements", "root", "tip",
        "hub_inertia_kg_m2", "hub_radius_m", "bogus"]  # fmt: skip

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["clamped", "free", "hub", "pinned", "guided", "71e9", "\x1b[31m"]),
)
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=5), st.dictionaries(st.text(max_size=8), children, max_size=4)
    ),
    max_leaves=12,
)


def assert_one_line_naming(message: str, *candidates: str) -> None:
    assert message and "\n" not in message and "\r" not in message, repr(message)
    if candidates:
        assert any(c in message for c in candidates), message


def beam_keys_named(message: str) -> list[str]:
    return [k for k in KEYS if k in message]


@FAST
@given(changes=st.dictionaries(st.sampled_from(KEYS), values, max_size=4))
def test_config_as_data(changes):
    beam = {**VALID_BEAM, **changes}
    try:
        study = Study.model_validate({"beam": beam})
    except ValueError as exc:  # pydantic's ValidationError is a ValueError
        from waveabsorb.config import describe_validation_error

        message = describe_validation_error(exc)
        assert_one_line_naming(message)
        assert message.startswith("beam") or beam_keys_named(message), message
        return
    assert study.beam.n_elements >= 1
    assert math.isfinite(study.beam.flexural_rigidity_n_m2)


toml_fragments = st.lists(
    st.sampled_from(
        [
            "[beam]\n",
            "[beam.patch]\n",
            "[[beam.lumped_masses]]\n",
            "[experiment.hardware]\n",
            "youngs_modulus_pa = 71e9\n",
            "second_moment_m4 = 8.4e-12\n",
            "mass_per_length_kg_m = 0.11\n",
            "length_m = 1.0\n",
            "elements = 8\n",
            "node = 3\n",
            "mass_kg = -1\n",
            "sample_rate_hz = 1e9\n",
            "x = [[[[1]]]]\n",
            "root = 'hub'\n",
            "elements = 1e3\n",
            "name = 'a\\u0007b'\n",
            "= = =\n",
            "\x00",
            'damping_ratio = [0.1, "a"]\n',
            "tip = true\n",
            "a = " + "[" * 200 + "]" * 200 + "\n",
        ]
    ),
    max_size=10,
).map("".join)


@FAST
@given(text=st.one_of(toml_fragments, st.text(max_size=200)))
def test_config_as_raw_text(text):
    try:
        study = parse_study(text, "fuzz.toml")
    except ConfigError as exc:
        assert_one_line_naming(str(exc), "fuzz.toml")
        return
    assert study.beam is not None


rows = st.lists(
    st.tuples(
        st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5)),
        st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5)),
    ),
    max_size=60,
)


@FAST
@given(
    header=st.booleans(),
    body=st.one_of(
        rows.map(lambda r: "\n".join(f"{a},{b}" for a, b in r)),
        st.text(alphabet=string.printable, max_size=300),
    ),
)
def test_record_reader(tmp_path_factory, header, body):
    path = tmp_path_factory.mktemp("csv") / "record.csv"
    path.write_text(("time,signal\n" if header else "") + body, encoding="utf-8")
    try:
        t, x = read_record(path)
    except ValueError as exc:
        assert_one_line_naming(str(exc), str(path), "record")
        return
    assert t.size == x.size >= 32


option_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**12), max_value=10**12).map(str),
    st.sampled_from(["", "-", "0", "1e-300", "1e300", "abc", "1:2", "3:2:1", "0:1:1e9", "nan"]),
)
LOOP_OPTIONS = ["--gain", "--cutoff", "--modes", "--ts", "--order", "--band", "--zeros",
                "--poles", "--gain-sweep"]  # fmt: skip


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    options=st.lists(st.tuples(st.sampled_from(LOOP_OPTIONS), option_values), max_size=3),
    law=st.sampled_from(["sqrt", "sqrt-filter", "derivative-filter", "integral", "rational"]),
)
def test_command_line_options(capsys, options, law):
    from waveabsorb.cli import main

    argv = ["loop", "--law", law, "--json", "--modes", "4"]
    for option, value in options:
        argv += [option, value]
    status = main(argv)
    out, err = capsys.readouterr()
    assert status in (0, 2), (argv, err)
    if status == 2:
        assert out == ""
        assert err.startswith("waveabsorb: error: ") and err.count("\n") == 1, err
        assert "Traceback" not in err
    else:
        assert err == ""
        assert out.count("\n{") == 0 and out.startswith("{")


@pytest.mark.parametrize("text", ["", "\n\n", "[beam]\n", "a = 1\n"])
def test_the_property_sees_failures(text):
    # The checks above can fail: these inputs are refused, and with a one-line message.
    with pytest.raises(ConfigError) as info:
        parse_study(text, "fuzz.toml")
    assert_one_line_naming(str(info.value), "fuzz.toml")
