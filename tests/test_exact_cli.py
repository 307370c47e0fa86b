"""``waveabsorb exact`` on the command line."""

from __future__ import annotations

import numpy as np
import pytest


def test_exact_json_keys_and_values(run_json):
    out = run_json("exact", "--count", "6")
    assert set(out) >= {"frequencies_hz", "fe_frequencies_hz", "relative_error"}
    exact, fe = np.array(out["frequencies_hz"]), np.array(out["fe_frequencies_hz"])
    assert exact.shape == fe.shape == (6,)
    # FE mode 1 is Appendix B's 1.01324976094 Hz; the exact one lies just below it.
    assert abs(fe[0] - 1.01324976094) < 1e-9
    assert 0 < 1.01324976094 - exact[0] < 1e-6
    np.testing.assert_allclose(out["relative_error"], fe / exact - 1, rtol=0, atol=1e-14)


def test_exact_table_output(run_cli):
    status, out, _ = run_cli("exact", "--count", "3")
    assert status == 0 and "relative_error" in out


def test_exact_bad_count_is_one_line_exit_2(run_cli):
    status, out, err = run_cli("exact", "--count", "0")
    assert status == 2 and out == "" and err.count("\n") == 1 and "count" in err


def test_exact_gain_adds_closed_loop_rows(run_json):
    out = run_json("exact", "--count", "3", "--gain", "1", "--law", "sqrt")
    rows = out["closed_loop"]
    assert [r["mode"] for r in rows] == [1, 2, 3]
    for r in rows:
        assert set(r) >= {"frequency_hz", "damping_exact", "damping_rational", "damping_truncated"}
        # Closed loop adds damping to each mode (open loop: Rayleigh ζ ≤ 0.0036 here).
        assert r["damping_exact"] > r["open_loop_damping"] > 0
    # Mode 1 moves only a little (< 1 %) in frequency.
    assert abs(rows[0]["frequency_hz"] / out["frequencies_hz"][0] - 1) < 1e-2
    assert out["law"] == "sqrt" and out["cutoff_rad_s"] is None


def test_exact_sqrt_filter_law_and_higher_gain(run_json):
    low = run_json("exact", "--count", "2", "--gain", "1", "--law", "sqrt-filter")
    high = run_json("exact", "--count", "2", "--gain", "5", "--law", "sqrt-filter")
    assert low["cutoff_rad_s"] == 30.0
    assert high["closed_loop"][0]["damping_exact"] > low["closed_loop"][0]["damping_exact"]


def test_exact_out_writes_the_bode_figure_and_refuses_to_overwrite(run_cli, tmp_path):
    status, _, err = run_cli("exact", "--count", "3", "--gain", "1", "--out", str(tmp_path))
    assert status == 0, err
    png = tmp_path / "exact_bode.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    png.write_bytes(b"changed since")  # no longer what waveabsorb wrote
    status, _, err = run_cli("exact", "--count", "3", "--out", str(tmp_path))
    assert status == 2 and err.count("\n") == 1 and "--force" in err
    status, _, err = run_cli("exact", "--count", "3", "--out", str(tmp_path), "--force")
    assert status == 0, err


@pytest.mark.parametrize(
    "args, word",
    [
        (("--gain", "-1"), "gain"),
        (("--gain", "nan"), "gain"),
        (("--gain", "1", "--law", "sqrt-filter", "--cutoff", "0"), "cutoff"),
        (("--gain", "1", "--order", "0"), "order"),
        (("--gain", "1", "--band", "10:1"), "band"),
    ],
)
def test_exact_bad_closed_loop_options_are_one_line_exit_2(run_cli, args, word):
    status, out, err = run_cli("exact", "--count", "2", *args)
    assert status == 2 and out == "" and err.count("\n") == 1 and word in err
