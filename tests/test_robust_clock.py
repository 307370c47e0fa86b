"""``robust --vary clock_factor=…`` (issue 27): a clock error, the plant sampled at T × f
with the controller's coefficients of T — unlike ``ts_s``, which designs the loop at another
period. Checked against the robustness card, which reaches the same boundary another way
(the rig's loops, bisected), and a hub loop's columns name its elastic modes."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

import waveabsorb as wa
from waveabsorb.controllers.designed import load_controller
from waveabsorb.robust.card import robustness_card
from waveabsorb.robust.models import discrete_controller

SHIPPED = "docs/controllers/fss_order10_max_damping.json"


def test_the_clock_grid_finds_the_cards_boundaries(run_cli, tmp_path):
    out = tmp_path / "clock"
    status, _, err = run_cli("robust", "--controller", SHIPPED, "--grid",
                             "clock_factor=0.88:1.08:21", "--scheduler", "serial",
                             "--out", str(out), "--json")  # fmt: skip
    assert status == 0, err
    table = pq.read_table(out / "samples.parquet").to_pydict()
    stable = {round(c, 3): s for c, s in zip(table["clock_factor"], table["stable"], strict=True)}
    design = load_controller(SHIPPED)
    # The file's plant is the built-in FSS beam (preset fss) on the experiment's hub.
    assert design.plant.source == "preset:fss"
    card = robustness_card(wa.fss(), discrete_controller(design.zpk, 0.01),
                           axes=("sample_period_factor",))  # fmt: skip
    clock = card.limit("sample_period_factor")
    for factor, ok in stable.items():
        if clock.low + 0.005 < factor < clock.high - 0.005:
            assert ok, factor
        elif factor < clock.low - 0.005 or factor > clock.high + 0.005:
            assert not ok, factor
    assert sum(not ok for ok in stable.values()) >= 4  # both ends go unstable
    # A hub loop: mode 1 is the first elastic mode (about 1 Hz), not the rigid rotation.
    assert all(0.9 < f < 1.3 for f in table["frequency_hz_mode_1"])


@pytest.mark.parametrize("spec", ["clock_factor=0.4:1.1", "clock_factor=0.9:2.5"])
def test_a_clock_factor_beyond_a_factor_of_two_is_refused(run_cli, tmp_path, spec):
    status, out, err = run_cli("robust", "--vary", spec, "--samples", "2", "--out",
                               str(tmp_path / "x"))  # fmt: skip
    assert status == 2 and out == "" and err.count("\n") == 1 and "clock_factor" in err, err
    assert not (tmp_path / "x").exists()


def test_the_design_set_refuses_clock_factor_for_ts_s(run_cli):
    status, _, err = run_cli("design", "--objective", "max-damping", "--vary",
                             "clock_factor=0.98:1.02")  # fmt: skip
    assert status == 2 and "ts_s" in err, err
