"""``waveabsorb card``: the robustness card on the command line (issue 27, part 5)."""

from __future__ import annotations

import json

SHIPPED = "docs/controllers/fss_order10_max_damping.json"
AXES = ("--axis", "sample_period_factor", "--axis", "loop_gain_db")


def test_card_of_the_shipped_design_beside_sqrt_filter(run_cli, tmp_path):
    status, out, err = run_cli("card", "--controller", SHIPPED, *AXES, "--out", str(tmp_path),
                               "--json")  # fmt: skip
    assert status == 0, err
    document = json.loads(out)
    labels = [d["label"] for d in document["designs"]]
    assert labels[0] == SHIPPED and labels[1].startswith("sqrt-filter (gain 5.43")
    shipped = {a["name"]: a for a in document["designs"][0]["limits"]}
    assert 0.985 < shipped["sample_period_factor"]["low"] < 0.987
    assert shipped["loop_gain_db"]["high"] < 1.4 and shipped["loop_gain_db"]["bounded_high"]
    assert len(document["set"]["loops"]) == 5  # the nominal and the 4 corners
    saved = json.loads((tmp_path / "card.json").read_text())
    assert saved["designs"] == document["designs"]
    assert (tmp_path / "card.svg").read_text().startswith("<?xml")


def test_card_refuses_bad_input_in_one_line(run_cli, tmp_path):
    for args, fragment in (
        (("--axis", "temperature"), "--axis"),
        (("--check-points", "1"), "--check-points"),
        (("--vary", "gain=0.5:2"), "--vary"),
        (("--controller", str(tmp_path / "missing.json")), "missing.json"),
    ):
        status, out, err = run_cli("card", *args)
        assert status == 2 and out == "" and err.count("\n") == 1 and fragment in err, (args, err)
    (tmp_path / "card.json").write_text("mine")
    status, _, err = run_cli("card", *AXES, "--out", str(tmp_path))
    assert status == 2 and "--force" in err and (tmp_path / "card.json").read_text() == "mine"
