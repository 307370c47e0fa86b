"""A computation delay on the emulated rig (issue 27): ``[experiment.hardware]
computation_delay_s`` reaches the emulator and the rig's loop analysis alike, exactly (the
delayed ZOH of :mod:`waveabsorb.plant.delay`), and is checked like every hardware key."""

from __future__ import annotations

import json
import math

import pytest

import waveabsorb as wa
from waveabsorb.config import preset_text
from waveabsorb.experiment.hardware import ExperimentSettings, Hardware
from waveabsorb.experiment.rig import build_rig, loop_analysis
from waveabsorb.experiment.runs import run_experiment

SHIPPED = "docs/controllers/fss_order10_max_damping.json"


def test_the_emulated_decay_identifies_the_delayed_loops_damping():
    settings = ExperimentSettings(hardware=Hardware(computation_delay_s=0.005))
    result = run_experiment(wa.fss(), settings, seed=1)
    rig = result.rig
    assert rig.analysis_plant().delay_s == 0.005 and rig.discrete(100.0).delay_s == 0.005
    analysis = loop_analysis(rig, "sqrt-filter", rig.gains["sqrt-filter"])
    predicted = analysis.modes[analysis.first_elastic_mode - 1].damping_ratio
    row = next(r for r in result.initial_condition.rows if r.law == "sqrt-filter")
    assert row.damping_ratio == pytest.approx(predicted, rel=0.02)
    # And the delay changed the loop: without it the same gain damps mode 1 otherwise.
    plain = build_rig(wa.fss(), ExperimentSettings())
    undelayed = loop_analysis(plain, "sqrt-filter", rig.gains["sqrt-filter"])
    other = undelayed.modes[undelayed.first_elastic_mode - 1].damping_ratio
    assert not math.isclose(other, predicted, rel_tol=0.02)


def test_the_shipped_design_is_unstable_with_half_a_period_of_delay(run_cli, tmp_path):
    # Its card: stable to 0.057 T over the set; on the rig at 0.5 T mode 2 grows.
    config = tmp_path / "delayed.toml"
    config.write_text(preset_text("fss") + "\n[experiment.hardware]\ncomputation_delay_s = 0.005\n")
    status, out, err = run_cli("experiment", str(config), "--controller", SHIPPED, "--json")
    assert status == 0, err
    rows = {r["law"]: r for r in json.loads(out)["initial_condition"]}
    assert rows["designed"]["mode2_growing"] and not rows["sqrt-filter"]["mode2_growing"]


@pytest.mark.parametrize("value", ["-0.001", "nan", "inf", "1.5", "true", '"0.005"'])
def test_a_bad_computation_delay_is_refused_naming_the_key(run_cli, tmp_path, value):
    config = tmp_path / "bad.toml"
    config.write_text(
        preset_text("fss") + f"\n[experiment.hardware]\ncomputation_delay_s = {value}\n"
    )
    status, out, err = run_cli("experiment", str(config), "--json")
    assert status == 2 and out == "" and err.count("\n") == 1 and "computation_delay_s" in err, err


def test_the_design_set_and_the_card_take_the_rigs_own_delay():
    from waveabsorb.controllers.designed import load_controller
    from waveabsorb.robust.card import robustness_card
    from waveabsorb.robust.models import discrete_controller, set_of

    settings = ExperimentSettings(hardware=Hardware(computation_delay_s=0.002))
    beam = wa.fss()
    names, rows = ("youngs_modulus_pa",), [[beam.youngs_modulus_pa]]
    assert set_of(beam, names, rows, 0.01, settings).plants[0].delay_s == 0.002
    assert set_of(beam, names, rows, 0.01).plants[0].delay_s == 0.0
    shipped = discrete_controller(load_controller(SHIPPED).zpk, 0.01)
    # Its delay limit is 0.057 T: at 0.2 T on the rig the card has no stable nominal.
    with pytest.raises(ValueError, match="unstable at nominal"):
        robustness_card(beam, shipped, settings, axes=("loop_gain_db",), vary=None)
