"""``waveabsorb design`` with its design options, controller files in every loop command, the
law ``designed`` in the experiment, the objectives' searches, and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from waveabsorb.cli import main
from waveabsorb.config import default_beam
from waveabsorb.controllers.designed import load_controller
from waveabsorb.robust.synthesis import DesignSpec, design_controller


@pytest.fixture(scope="module")
def controller_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("design")
    assert main(["design", "--fit-order", "4", "--out", str(folder)]) == 0
    return folder / "controller.json"


def test_design_json_predicts_and_the_file_reads_back(run_json, tmp_path, controller_file):
    payload = run_json("design", "--fit-order", "4", "--out", str(tmp_path))
    assert set(payload["predicted"]) == {"stable", "mode1_damping", "gain_margin_db"}
    assert payload["files"] == [str(tmp_path / "controller.json")]
    assert payload["fit_poles_in_lhp"] and payload["fit_zeros_in_lhp"]
    assert payload["sigma_fit"] >= payload["sigma_bound"] - 1e-12
    assert payload["sigma_bound"] == pytest.approx(1 / math.sqrt(2), abs=1e-9)
    # the prediction is the emulated rig's linear loop, rebuilt from the file by the rig's
    # own law machinery (make_law 'designed' → matched at the hub rate)
    from waveabsorb.experiment.rig import build_rig, loop_analysis

    designed = load_controller(tmp_path / "controller.json")
    rig = build_rig(default_beam(), designed=designed)
    analysis = loop_analysis(rig, "designed", 1.0)
    first = analysis.first_elastic_mode - 1
    predicted = payload["predicted"]
    assert predicted["mode1_damping"] == pytest.approx(analysis.modes[first].damping_ratio,
                                                       rel=1e-9)  # fmt: skip
    assert predicted["stable"] is True and analysis.stable
    assert predicted["gain_margin_db"] > 6.0
    # the check grid over the box (21 × 21 by default): its verdict is the library's
    grid = payload["grid"]
    assert grid["loops"] == 441 and grid["points_per_parameter"] == 21
    from waveabsorb.robust.models import evaluate_on_set, grid_set

    on_grid = evaluate_on_set(grid_set(default_beam(), None, 0.01, 21), designed.zpk, 3,
                              margins=False)  # fmt: skip
    assert grid["all_stable"] is on_grid.all_stable is predicted["stable"]
    assert grid["max_spectral_radius"] == pytest.approx(on_grid.spectral_radius.max(), rel=1e-12)
    # the same design twice: the same file
    assert json.loads((tmp_path / "controller.json").read_text()) == json.loads(
        controller_file.read_text()
    )


def test_every_loop_command_takes_the_controller(run_json, run_cli, tmp_path, controller_file):
    path = str(controller_file)
    loop = run_json("loop", "--controller", path)
    assert loop["law"] == "designed" and loop["stable"] is True
    assert run_json("simulate", "--controller", path)["law"] == "designed"
    exported = run_json("export", "--controller", path, "--target", "json", "--out",
                        str(tmp_path / "export"))  # fmt: skip
    assert exported["quantization"]["loop_stable"] is True
    robust = run_json(
        "robust",
        "--controller",
        path,
        "--vary",
        "youngs_modulus_pa=±5%",
        "--samples",
        "3",
        "--scheduler",
        "serial",
        "--out",
        str(tmp_path / "r"),
    )
    assert robust["valid"] == 3  # fmt: skip
    status, _, err = run_cli("loop", "--controller", path, "--law", "sqrt")
    assert status == 2 and err.count("\n") == 1 and "--controller replaces --law" in err


def test_experiment_runs_the_designed_law(run_json, controller_file):
    payload = run_json("experiment", "--controller", str(controller_file))
    rows = {row["law"]: row for row in payload["initial_condition"]}
    assert set(rows) == {"none", "sqrt-filter", "derivative-filter", "designed"}
    identified = rows["designed"]["damping_ratio"]
    linear = payload["initial_condition_linear"]["designed"]["mode1_damping_ratio"]
    # identified from the emulated decay (noise, quantization on), near the linear loop's
    assert identified == pytest.approx(linear, rel=0.1)
    assert identified > 2 * rows["none"]["damping_ratio"]
    assert "designed" in {row["law"] for row in payload["forced"]}
    assert payload["gains"]["designed"] == 1.0


def test_max_damping_search_is_reproducible_and_never_worse_than_its_start():
    spec = DesignSpec(
        objective="max-damping",
        maxiter=1,
        popsize=2,
        seed=4,
        points=24,
        refine_runs=1,
        check_points=2,  # the corners: the grid rounds run, cheaply
    )
    first = design_controller(default_beam(), spec)
    second = design_controller(default_beam(), spec)
    for name in ("zeros", "poles", "gain"):
        np.testing.assert_array_equal(getattr(first.controller, name),
                                      getattr(second.controller, name))  # fmt: skip
    assert first.search.value >= first.search.start_value
    # the reported value is the score of the returned controller on the set
    ratio = first.evaluation.damping_ratios / np.array(spec.targets)
    expected = np.min(ratio) + 0.1 * np.mean(np.minimum(ratio, 1.0))
    assert first.search.value == pytest.approx(expected, rel=1e-9)


def test_refine_rounds_bound_the_grid_rounds():
    """``refine_rounds = 0``: the grid checks the refined design but adds no loop to the set."""
    spec = DesignSpec(objective="max-damping", maxiter=1, popsize=2, seed=4, points=24,
                      refine_runs=1, refine_rounds=0, check_points=2)  # fmt: skip
    design = design_controller(default_beam(), spec)
    refinement = design.search.refinement
    assert refinement.rounds == 0 and refinement.added.shape[0] == 0
    assert refinement.worst is not None  # the box was still searched


def test_absorbed_power_search_reduces_the_shortfall():
    spec = DesignSpec(objective="absorbed-power", order=2, maxiter=3, points=20)
    design = design_controller(default_beam(), spec)
    assert design.search.value <= design.search.start_value


def test_noncollocated_design_runs(run_json):
    payload = run_json(
        "design", "--fit-order", "3", "--sensor-offset-m", "0.0498", "--points", "20"
    )
    assert payload["sensor_offset_m"] == 0.0498
    assert payload["sigma_bound"] == pytest.approx(1 / math.sqrt(2), abs=1e-9)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--weight", "reflected=0"], "positive"),
        (["--weight", "effort=-1"], "positive"),
        (["--weight", "effort=1:0"], "positive"),
        (["--sensor-offset-m", "0.07"], "longer than the patch element"),
        (["--sensor-offset-m", "-0.01"], "non-negative"),
        (["--fit-order", "0"], "--fit-order"),
        (["--fit-order", "33"], "--fit-order"),
        (["--objective", "max-damping", "--gain-margin-db", "80", "--maxiter", "1",
          "--popsize", "2"], "infeasible"),
        (["--fmax-hz", "60", "--fit-order", "4"], "Nyquist"),
        (["--check-points", "1"], "--check-points"),
        (["--refine-runs", "-1"], "--refine-runs"),
        (["--refine-rounds", "-1"], "--refine-rounds"),
        (["--check-points", "64", "--vary", "youngs_modulus_pa=6e10:7e10", "--vary",
          "mass_per_length_kg_m=0.2:0.3", "--vary", "lumped_masses[0].mass_kg=0.4:0.5"],
         "--check-points = 64 gives 262144 loops"),
        (["--min-decay-per-s", "nan"], "--min-decay-per-s"),
        (["--damping-target", "0.5,x"], "damping-target"),
    ],
)  # fmt: skip
def test_bad_design_input_is_one_line_and_exit_2(run_cli, args, needle):
    status, out, err = run_cli("design", *args)
    assert status == 2, err
    assert err.count("\n") == 1 and needle in err and out == ""


def test_run_shows_the_designed_law_beside_sqrt_and_derivative(run_json, tmp_path,
                                                                controller_file):  # fmt: skip
    payload = run_json("run", "--controller", str(controller_file), "--out", str(tmp_path))
    assert {"sqrt-filter", "derivative-filter", "designed"} <= set(payload)
    assert payload["designed"]["stable"] is True
    # the same loop as 'loop --controller' (both the file's plant, the hub beam, at gain 1;
    # run retains 16 of its 17 modes, as it says); run lists the elastic modes
    loop = run_json("loop", "--controller", str(controller_file), "--modes", "16")
    assert loop["rigid_modes"] == [1]
    assert payload["designed"]["modes"][0]["damping_ratio"] == pytest.approx(
        loop["modes"][1]["damping_ratio"], rel=1e-12
    )


def test_the_shipped_controller_files_predict_what_they_record():
    """docs/controllers/*.json (docs/design.md §6): their recorded predictions are what the
    current code computes from their roots."""
    from pathlib import Path

    from waveabsorb.robust.models import evaluate_on_set, model_set

    models = model_set(default_beam(), None, 0.01)
    for name in ("fss_order6_max_damping.json", "fss_order10_max_damping.json"):
        path = Path(__file__).parents[1] / "docs" / "controllers" / name
        document = json.loads(path.read_text())
        designed = load_controller(path)
        evaluation = evaluate_on_set(models, designed.zpk, 3)
        predicted = document["predicted"]
        assert evaluation.all_stable is predicted["stable"] is True
        assert evaluation.damping_ratios[0, 0] == pytest.approx(predicted["mode1_damping"],
                                                                rel=1e-9)  # fmt: skip
        assert evaluation.gain_margin_db == pytest.approx(predicted["gain_margin_db"], rel=1e-9)
        assert np.all(evaluation.worst[:2] >= [0.037, 0.01])  # modes 1 and 2 on every beam


def test_the_shipped_order10_design_meets_the_band_target_over_the_whole_box():
    """Issue 15's headline on the linear loops: ζ1 ≥ 0.037, ζ2, ζ3 ≥ 0.01 and every loop
    stable, on a 41 × 41 grid of E × [0.85, 1.05] × tip mass × [0.9, 1.1] (finer than the
    21 × 21 grid it was checked on while designed) and on a line of 201 values of E at each
    end of the tip mass, with a nominal gain margin of at least 6 dB, and no other pole
    decaying much slower than the floor it was designed with."""
    import itertools
    from pathlib import Path

    from waveabsorb.robust.models import evaluate_on_set, grid_set, model_set, set_of

    path = Path(__file__).parents[1] / "docs" / "controllers" / "fss_order10_max_damping.json"
    controller = load_controller(path).zpk
    beam = default_beam()
    targets = np.array([0.037, 0.01, 0.01])
    nominal = evaluate_on_set(model_set(beam, None, 0.01), controller, 3)
    assert nominal.gain_margin_db >= 6.0
    grid = evaluate_on_set(grid_set(beam, None, 0.01, 41), controller, 3, margins=False)
    assert grid.all_stable and np.all(grid.damping_ratios >= targets)
    e, m = beam.youngs_modulus_pa, beam.lumped_masses[0].mass_kg
    rows = list(itertools.product(np.linspace(0.85, 1.05, 201) * e, (0.9 * m, 1.1 * m)))
    names = ("youngs_modulus_pa", "lumped_masses[0].mass_kg")
    line_set = set_of(beam, names, rows, 0.01)
    line = evaluate_on_set(line_set, controller, 3, margins=False)
    assert line.all_stable and np.all(line.damping_ratios >= targets)
    # every other pole (aliased modes, the controller's) decays at no less than 95 % of the
    # floor the design held on its own check (recorded in the file), here between them
    from waveabsorb.robust.models import discrete_controller
    from waveabsorb.robust.refine import other_radius

    floor = json.loads(path.read_text())["design"]["search"]["min_decay_per_s"]
    assert floor > 0
    zd = discrete_controller(controller, 0.01)
    for plant in line_set.plants[::8]:
        slowest = -np.log(other_radius(plant, zd, 3)) / 0.01
        assert slowest >= 0.95 * floor


@pytest.mark.parametrize("corner", [(1.0, 1.0), (0.85, 1.1), (1.05, 0.9)])
def test_the_shipped_order10_design_on_the_emulated_experiment(corner):
    """Noise and quantization on, ζ1 identified from the emulated decay as the thesis did:
    at least the lab's 0.037 on the nominal beam and two opposite corners, mode 2 not growing."""
    from pathlib import Path

    import waveabsorb as wa
    from waveabsorb.robust.models import _beam_with

    path = Path(__file__).parents[1] / "docs" / "controllers" / "fss_order10_max_damping.json"
    beam = default_beam()
    names = ("youngs_modulus_pa", "lumped_masses[0].mass_kg")
    row = (corner[0] * beam.youngs_modulus_pa, corner[1] * beam.lumped_masses[0].mass_kg)
    run = wa.run_experiment(_beam_with(beam, names, row), seed=0, designed=load_controller(path))
    rows = {r.law: r for r in run.initial_condition.rows}
    assert rows["designed"].damping_ratio >= 0.037
    assert not rows["designed"].mode2_growing
    assert rows["designed"].damping_ratio > 2 * rows["sqrt-filter"].damping_ratio
