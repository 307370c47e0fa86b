"""``waveabsorb exact`` on the command line."""

from __future__ import annotations

import numpy as np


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
