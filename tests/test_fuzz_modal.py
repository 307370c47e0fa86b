"""Property-based fuzzing (Hypothesis, fixed seed, bounded examples) of the modal model's
inputs, as :mod:`tests.test_fuzz_tools` does for the tools' files: a ``[modal]`` table with
any values in any key, and a modes CSV of any cells. The property: the input is either read
into a model whose every number is finite and in range, or refused with a one-line
``ValueError`` naming the key path (or the file and row) — never another exception."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.test_fuzz import assert_one_line_naming
from waveabsorb.io.modal_files import read_modal_csv
from waveabsorb.modal.description import MAX_GAIN, ModalDescription
from waveabsorb.modal.parse import parse_modal

FAST = settings(
    max_examples=200,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
numbers = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1.0, 0.999999, 1e-300, 1e300, 3.016]),
)
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=6), st.sampled_from(["N", "m/s"]))
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=3), st.dictionaries(st.text(max_size=5), children, max_size=2)
    ),
    max_leaves=6,
)
MODE = {"frequency_hz": 3.0, "damping_ratio": 0.002, "input_gains": [0.03],
        "output_gains": [0.03]}  # fmt: skip
TOP = {"name": "b", "inputs": ["p"], "outputs": ["g"], "modes": [MODE]}
TOP_KEYS = [*TOP, "input_unit", "output_unit", "wave_medium", "source", "extra"]
MODE_KEYS = [*MODE, "residue"]


def _valid(model: ModalDescription) -> None:
    f = model.frequencies_hz
    assert np.all(np.isfinite(f)) and np.all(f >= 0) and np.all(np.diff(f) >= 0)
    z = model.damping_ratios
    assert np.all((z >= 0) & (z < 1))
    for gains in (model.input_gains, model.output_gains):
        assert np.all(np.isfinite(gains)) and np.all(np.abs(gains) <= MAX_GAIN)
    assert model.input_gains.shape == (model.n_modes, len(model.inputs))
    assert model.output_gains.shape == (len(model.outputs), model.n_modes)


@FAST
@given(
    top=st.dictionaries(st.sampled_from(TOP_KEYS), values, max_size=3),
    mode=st.dictionaries(st.sampled_from(MODE_KEYS), values, max_size=3),
)
def test_modal_table_as_data(top, mode):
    table = {**TOP, **top}
    if "modes" not in top:
        table["modes"] = [{**MODE, **mode}]
    try:
        model = parse_modal(table)
    except ValueError as exc:
        assert_one_line_naming(str(exc), "modal")
        return
    _valid(model)


cells = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-5, max_value=10**6).map(str),
    st.text(alphabet='0123456789.-e,;"x ', max_size=6),
)


@FAST
@given(rows=st.lists(st.lists(cells, min_size=0, max_size=4), max_size=4))
def test_modes_csv_as_data(tmp_path_factory, rows):
    path = tmp_path_factory.mktemp("csv") / "modes.csv"
    lines = ["frequency_hz,damping_ratio,residue", *(",".join(r) for r in rows)]
    path.write_text("\n".join(lines) + "\n")
    try:
        model = read_modal_csv(path)
    except ValueError as exc:
        assert_one_line_naming(str(exc), str(path))
        return
    _valid(model)
    residues = model.output_gains[0] * model.input_gains[:, 0]
    assert all(math.isfinite(r) for r in residues)
