"""Start-up budget: light commands load no heavy library (Numba, matplotlib, SciPy's
optimizers, python-control), and ``import waveabsorb`` loads no NumPy at all. Times are
measured by ``benchmarks/bench_startup.py``, not here."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("numba", "matplotlib", "scipy.optimize", "control")
PROBE = """
import json, sys
from waveabsorb.cli import main
status = main(sys.argv[1:])
heavy = [m for m in {heavy!r} if m in sys.modules]
sys.stderr.write("HEAVY=" + json.dumps([status, heavy]) + "\\n")
"""


def loaded(*argv: str) -> tuple[int, list[str]]:
    result = subprocess.run(
        [sys.executable, "-c", PROBE.format(heavy=HEAVY), *argv],
        capture_output=True,
        text=True,
        check=False,
    )
    line = next(x for x in result.stderr.splitlines() if x.startswith("HEAVY="))
    status, heavy = json.loads(line.removeprefix("HEAVY="))
    return status, heavy


@pytest.mark.parametrize(
    "argv",
    [
        ("--help",),
        ("preset", "fss"),
        ("modes", "--json"),
        ("loop", "--json"),
        ("loop", "--gain-sweep", "0:2:3", "--json"),
        ("design", "--json"),
        ("simulate", "--json"),
        ("approximation", "--json"),
    ],
    ids=lambda argv: " ".join(argv),
)
def test_light_commands_load_no_heavy_library(argv):
    status, heavy = loaded(*argv)
    assert status == 0
    assert heavy == [], f"waveabsorb {' '.join(argv)} loaded {heavy}"


def test_the_probe_can_fail():
    # The numerical design needs SciPy's optimizers: the probe must see them.
    status, heavy = loaded("design", "--method", "numerical", "--points", "2", "--json")
    assert status == 0 and "scipy.optimize" in heavy


def test_import_waveabsorb_is_lazy():
    code = (
        "import sys, waveabsorb; before = 'numpy' in sys.modules;"
        "waveabsorb.kappa_hinf; print(before, 'waveabsorb.waves.gain' in sys.modules,"
        " 'pydantic' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True", "False"]


def test_dir_shows_the_vocabulary_and_loads_nothing():
    code = (
        "import sys, json, waveabsorb; names = dir(waveabsorb); numpy = 'numpy' in sys.modules;"
        "waveabsorb.kappa_hinf; loaded = 'waves' in vars(waveabsorb);"
        "print(json.dumps([names, dir(waveabsorb), waveabsorb.__all__, numpy, loaded]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after, public, numpy, loaded = json.loads(out.stdout)
    # Not TYPE_CHECKING, annotations or importlib; nor the subpackage a name has loaded.
    assert loaded, "kappa_hinf should have made waveabsorb.waves an attribute"
    assert before == after == public
    assert "export_controller" in public and "TYPE_CHECKING" not in before
    assert not numpy


def test_facade_names_resolve_and_are_documented():
    import inspect

    import waveabsorb as wa

    assert wa.__all__ == sorted(wa._HOME)
    for name in wa.__all__:
        doc = inspect.getdoc(getattr(wa, name)) or ""
        assert "Examples" in doc, f"wa.{name} has no example"
        if (
            inspect.isfunction(getattr(wa, name))
            and inspect.signature(getattr(wa, name)).parameters
        ):
            assert "Parameters" in doc and "Returns" in doc, f"wa.{name}: numpydoc sections"
    with pytest.raises(AttributeError, match="no attribute"):
        wa.no_such_name  # noqa: B018
