"""Behaviour is unchanged: every command prints the numbers recorded on main before the
package was reshaped (``tests/references/cli_golden.json``, made by
``tests/references/record_cli_golden.py`` at commit 63c3485)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.references.record_cli_golden import COMMANDS, run_command

GOLDEN = json.loads((Path(__file__).parent / "references" / "cli_golden.json").read_text())
RELATIVE = 1e-9
#: Keys whose values are paths into a temporary folder: compared by file name only.
PATH_KEYS = {"figures", "file", "csv"}
#: Keys added since the recording (by document path), with why.
ADDED = {
    # The design now says whether the closed form (eq. 2.66) or the optimizer produced it.
    "design": {"method"},
    "run.design": {"method"},
    # run says whether its largest stable gain is only the top of its grid (a lower bound).
    "run.sqrt-filter": {"all_sweep_gains_stable"},
    "run.derivative-filter": {"all_sweep_gains_stable"},
    # run writes the HTML report too (issue 13): its two files.
    "run": {"report"},
    # The loop's computation delay (issue 27), 0 s in every recorded command.
    **{name: {"delay_s"} for name in (
        "loop", "loop_sweep", "loop_sqrt_refined", "loop_tustin", "loop_integral",
        "loop_rational", "loop_thesis", "loop_thesis_derivative", "loop_continuous",
        "simulate", "simulate_derivative")},
    # The rig's computation delay (issue 27), 0 s as the thesis' rig.
    "preset.experiment.hardware": {"computation_delay_s"},
}  # fmt: skip
#: Files renamed since the recording (by document path): recorded name → name now, with why.
RENAMED = {
    # run writes its figures as the report's SVG, rendered once for both (issue 25).
    "run.figures": {f"{n}.png": f"{n}.svg" for n in
                    ("bode", "forced_response", "gain_sweep", "approximation")},
}  # fmt: skip
#: Keys whose recorded values came from the numerical H∞ optimizer and are now the closed
#: form evaluated on the grid. The optimizer was accurate to ~1e-8 in κ (its own tests
#: ask for that); the difference is the optimizer's error, not a change of result. Both
#: paths are checked here: the default against the recording at the optimizer's accuracy,
#: and ``--method numerical`` against the same recording at 1e-9 (design_numerical).
OPTIMIZER_KEYS = {
    "kappa_hinf", "controller_exponent", "x_opt", "sigma_min", "absorbed_fraction_hinf",
    "kappa_power", "absorbed_fraction_power", "kappa_power_over_kappa_hinf",
    "kh_relative_difference",
}  # fmt: skip
OPTIMIZER_RELATIVE = 1e-6
#: New invocations compared with an old recording: name → (argv, recorded name).
SAME_AS = {
    "design_numerical": (("design", "--method", "numerical", "--json"), "design"),
}


def _names(paths) -> list[str]:
    return [Path(p).name for p in (paths if isinstance(paths, list) else [paths])]


def assert_same(new, old, where: str, relative: float = RELATIVE, exact_design=False) -> None:
    if isinstance(old, dict):
        assert isinstance(new, dict), where
        added = ADDED.get(where, set())
        assert sorted(set(new) - added) == sorted(old), f"{where}: keys {sorted(new)}"
        for key in old:
            tolerance = relative
            if exact_design and where.endswith("design") and key in OPTIMIZER_KEYS:
                tolerance = OPTIMIZER_RELATIVE
            if key in PATH_KEYS:
                renamed = RENAMED.get(f"{where}.{key}", {})
                names = [
                    renamed.get(Path(p).name, Path(p).name)
                    for p in (old[key] if isinstance(old[key], list) else [old[key]])
                ]
                got = [
                    Path(p).name for p in (new[key] if isinstance(new[key], list) else [new[key]])
                ]
                assert got == names, f"{where}.{key}"
                continue
            assert_same(new[key], old[key], f"{where}.{key}", tolerance, exact_design)
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), f"{where}: length"
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            assert_same(a, b, f"{where}[{i}]", relative, exact_design)
    elif isinstance(old, bool) or old is None or isinstance(old, str):
        assert new == old, f"{where}: {new!r} != {old!r}"
    else:
        assert isinstance(new, int | float) and not isinstance(new, bool), where
        assert math.isclose(new, old, rel_tol=relative, abs_tol=1e-300), (
            f"{where}: {new!r} != {old!r}"
        )


@pytest.mark.parametrize(("name", "argv"), COMMANDS, ids=[c[0] for c in COMMANDS])
def test_command_prints_the_recorded_numbers(name, argv, tmp_path):
    assert GOLDEN[name]["argv"] == list(argv)
    assert_same(run_command(argv, tmp_path), GOLDEN[name]["output"], name, exact_design=True)


@pytest.mark.parametrize("name", sorted(SAME_AS))
def test_new_invocation_prints_the_recorded_numbers(name, tmp_path):
    argv, recorded = SAME_AS[name]
    assert_same(run_command(argv, tmp_path), GOLDEN[recorded]["output"], recorded)
