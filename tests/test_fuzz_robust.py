"""Property-based fuzzing (Hypothesis, fixed seed, bounded examples) of what ``robust`` reads
from its user: the ``--vary NAME=SPEC`` and ``--grid NAME=LO:HI:COUNT`` texts, in-process,
from random strings and from near-valid specs with random numbers. The property, as in
:mod:`tests.test_fuzz`: a text is a valid spec (finite, inside the parameter's physical
range), or it is refused with a ``ValueError`` whose message is one line beginning with the
option (``vary``/``grid``, which the command line spells ``--vary``/``--grid``), with plain
numbers — never another exception."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from waveabsorb.cli.robust import _as_typed
from waveabsorb.config import default_beam
from waveabsorb.robust.uncertainty import (
    LOOP_PARAMETERS,
    MAX_DELAY_SAMPLES,
    Uncertain,
    check_delay,
    check_unique,
    parameter_names,
    parse_grid,
    parse_uncertain,
)

FAST = settings(
    max_examples=300,
    deadline=None,
    derandomize=True,  # a fixed sequence of examples: the same in CI as here
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
BEAM = default_beam()
LOOP = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": 0.01, "delay_s": 0.0}
NAMES = parameter_names(BEAM)

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-1e3, max_value=1e3).map(lambda x: f"{x:g}"),
    st.integers(min_value=-(10**400), max_value=10**400).map(str),
    st.sampled_from(
        ["0", "-0", "1e-300", "1e300", "1e400", "1e-400", ".5", "5.", "+1", "1e", "e5"]
    ),
)
names = st.one_of(
    st.sampled_from(NAMES),
    st.sampled_from(["", " gain ", "lumped_masses[9].mass_kg", "patch.", "bogus", "gain\n"]),
    st.text(max_size=10),
)
specs = st.one_of(
    st.tuples(numbers, numbers).map(":".join),
    st.tuples(numbers, numbers, numbers).map(":".join),
    numbers.map(lambda x: f"±{x}%"),
    numbers.map(lambda x: f"+-{x}%"),
    st.tuples(st.sampled_from(["normal", "lognormal", "uniform"]), numbers, numbers).map(
        lambda t: f"{t[0]}({t[1]},{t[2]})"
    ),
    st.text(max_size=30),
    st.integers(min_value=0, max_value=500).map(lambda n: "1" * n + ":2"),  # long digit runs
)
texts = st.one_of(
    st.tuples(names, st.sampled_from(["=", "==", "", " = "]), specs).map("".join),
    st.text(max_size=60),
)


def assert_refusal(exc: ValueError, option: str) -> None:
    message = str(exc)
    assert message and "\n" not in message and "\r" not in message, repr(message)
    assert message.startswith(option), message
    assert _as_typed(message).startswith(f"--{option}"), message
    assert "np.float" not in message and "array(" not in message, message


def assert_in_range(name: str, low: float, high: float) -> None:
    from waveabsorb.robust.uncertainty import _range

    assert math.isfinite(low) and math.isfinite(high) and low < high, (name, low, high)
    valid_low, valid_high = _range(name)
    assert valid_low <= low and high <= valid_high, (name, low, high)


@FAST
@given(text=texts)
def test_vary_specs(text):
    try:
        spec = parse_uncertain(text, BEAM, LOOP)
    except ValueError as exc:
        assert_refusal(exc, "vary")
        return
    assert isinstance(spec, Uncertain) and spec.name in NAMES
    assert_in_range(spec.name, *spec.support())
    values = spec.values(np.linspace(0.0, 1.0, 7))
    assert np.all(np.isfinite(values))


@FAST
@given(text=texts)
def test_grid_specs(text):
    try:
        name, values = parse_grid(text, BEAM, LOOP)
    except ValueError as exc:
        assert_refusal(exc, "grid")
        return
    assert name in NAMES and 2 <= values.size <= 200
    assert_in_range(name, float(values[0]), float(values[-1]))


@FAST
@given(
    chosen=st.lists(st.sampled_from([*NAMES[:4], "gain", "ts_s"]), max_size=5),
    option=st.sampled_from(["vary", "grid"]),
)
def test_a_name_given_twice_is_named(chosen, option):
    try:
        check_unique(chosen, option)
    except ValueError as exc:
        assert_refusal(exc, option)
        assert len(set(chosen)) < len(chosen)
        assert any(f"{n} is given twice" in str(exc) for n in chosen)
        return
    assert len(set(chosen)) == len(chosen)


positive = st.floats(min_value=1e-9, max_value=LOOP_PARAMETERS["ts_s"][1])


@FAST
@given(
    delay=st.floats(min_value=0.0, max_value=LOOP_PARAMETERS["delay_s"][1]),
    ts=positive,
    option=st.sampled_from(["vary", "grid"]),
)
def test_a_delay_is_bounded_in_sampling_periods(delay, ts, option):
    try:
        check_delay({"delay_s": (0.0, delay), "ts_s": (ts, 2 * ts)}, LOOP, option)
    except ValueError as exc:
        assert_refusal(exc, option)
        assert delay / ts > MAX_DELAY_SAMPLES  # exact now: no rounding to whole periods
        return
    assert delay / ts <= MAX_DELAY_SAMPLES + 1e-9


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(text=texts, option=st.sampled_from(["--vary", "--grid"]))
def test_the_command_line_refuses_in_one_line(capsys, tmp_path_factory, text, option):
    # Through the command: a bad spec is refused naming its option; a good one reaches the
    # resume check (a folder with no study), so no campaign runs.
    from waveabsorb.cli import main

    folder = tmp_path_factory.mktemp("fuzz") / "none"
    status = main(["robust", option, text, "--scheduler", "serial", "--resume", "--out",
                   str(folder)])  # fmt: skip
    out, err = capsys.readouterr()
    assert status == 2 and out == "", (text, err)
    assert err.startswith("waveabsorb: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and "np.float" not in err
    assert err.startswith(f"waveabsorb: error: {option}") or "--resume" in err, err
    assert not folder.exists()


@pytest.mark.parametrize(
    ("text", "option"),
    [("gain=0:1", "grid"), ("gain=1:2:1", "grid"), ("gain=5:1", "vary"), ("x", "vary"),
     ("damping_ratio=lognormal(0.0036,200)", "vary"), ("delay_s=±5%", "vary"),
     ("gain=" + "1" * 300 + ":2", "vary")],
)  # fmt: skip
def test_the_property_sees_failures(text, option):
    # The checks above can fail: these inputs are refused, each naming its option.
    parse = parse_grid if option == "grid" else parse_uncertain
    with pytest.raises(ValueError) as info:
        parse(text, BEAM, LOOP)
    assert_refusal(info.value, option)
