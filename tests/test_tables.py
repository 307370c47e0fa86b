"""No table cuts a number: every command's tables, rendered at 80 columns, show every number
whole (rich's ``…`` never appears), within the width; ``run``'s summary fits as it is."""

from __future__ import annotations

import re

import pytest

from waveabsorb.cli.common import print_table

WIDTH = 80
BOX = "┏┃┡│└┗┣╇┩┳┻━"


@pytest.fixture
def columns80(monkeypatch):
    monkeypatch.setenv("COLUMNS", str(WIDTH))


def _table_lines(out: str) -> list[str]:
    return [line for line in out.splitlines() if line[:1] in BOX]


def _check(out: str) -> None:
    assert "…" not in out, out
    lines = _table_lines(out)
    assert lines, out
    too_wide = [line for line in lines if len(line) > WIDTH]
    assert too_wide == [], "\n".join(too_wide)


def test_a_wide_table_is_split_and_no_number_is_cut(columns80, capsys):
    numbers = [-0.000541332 * (k + 1) ** 3 for k in range(14)]
    print_table("wide", ["row", *(f"column {k}" for k in range(14))], [("first", *numbers)])
    out = capsys.readouterr().out
    _check(out)
    assert out.count("(continued)") >= 1
    for value in numbers:
        assert f"{value:.6g}" in out
    for part in out.split("(continued)"):
        assert "first" in part  # the first column repeats in every part


def test_text_wraps_before_a_number_narrows(columns80, capsys):
    words = "a long explanation of the quantity that wraps over several lines of the table"
    print_table("t", ["quantity", "value"], [(words, 0.00710349123), ("≥ bound", "≥ 10.8559")])
    out = capsys.readouterr().out
    _check(out)
    assert "0.00710349" in out and "≥ 10.8559" in out


def test_markup_and_control_characters_are_shown_literally(columns80, capsys):
    print_table("[red]title", ["[b]name"], [("[red]x\x1b[2J",)])
    out = capsys.readouterr().out
    assert "[red]title" in out and "[b]name" in out and "[red]x\\x1b[2J" in out
    assert "\x1b" not in out


def test_labels_align_left(columns80, capsys):
    print_table("t", ["", "a"], [("stable", "yes"), ("ζ1", 0.5)], labels=True)
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("│")]
    assert rows[0].startswith("│ stable ") and rows[1].startswith("│ ζ1     ")


@pytest.mark.parametrize(
    "args",
    [
        ("modes", "--shapes"),
        ("loop",),
        ("exact",),
        ("approximation",),
        ("simulate",),
        ("design",),
    ],
)
def test_every_table_fits_80_columns_whole(columns80, run_cli, args):
    status, out, err = run_cli(*args)
    assert status == 0, err
    _check(out)


def test_run_summary_fits_80_columns_with_every_number(columns80, run_cli, tmp_path):
    status, out, err = run_cli("run", "--out", str(tmp_path))
    assert status == 0, err
    _check(out)
    assert "(continued)" not in out  # one table: a law per column, a quantity per row
    text = out.split("figures:")[0]
    assert all(len(line) <= WIDTH for line in text.splitlines()), text
    rows = {line.split("│")[1].strip(): line for line in _table_lines(out) if "│" in line}
    # Both laws' numbers at 4 significant digits, the negative damping in full view.
    assert re.search(r"ζ2 closed loop +│ +0\.003352 │ +-0\.0005413 │", rows["ζ2 closed loop"])
    assert "0.007103" in rows["ζ1 closed loop"] and "10.86" in rows["max stable gain"]
    assert "κ is 1.79 % above BEAM.M's kh = 0.182926" in out
