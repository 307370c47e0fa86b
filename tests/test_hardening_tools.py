"""Issue 24's campaign against the tool commands — ``export``, ``calibrate``, ``identify``,
``frf`` — and controller files, in the style of :mod:`tests.test_hardening`: every command
runs as a real process within 1 GiB and a budget of its own processor seconds, and each
bad input must give one line on stderr and exit status 2 (nothing written), or a correct
result where the input is legitimate."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from tests.test_hardening import REFUSAL_CPU_S, assert_refused, run

NUMPY_REPR = re.compile(r"np\.\w+\(|array\(")
"""A NumPy repr in a message (``np.float64(0.99)``, ``array([inf])``): never shown."""


def write(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def assert_plain(err: str) -> None:
    assert not NUMPY_REPR.search(err), err


# Measured files: the config's number rules ------------------------------------------------


def calibrate(measured: str):
    return run(
        "calibrate", "preset:fss", "--measured", measured, "--fit", "youngs_modulus_pa",
        cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip


TOML_MODE_2 = "[[modes]]\nmode = 2\nfrequency_hz = 17.0\n"


@pytest.mark.parametrize(
    ("row", "fragment"),
    [
        ("mode = 1\nfrequency_hz = true", "modes.0.frequency_hz"),  # read as 1 Hz
        ("mode = true\nfrequency_hz = 0.95", "modes.0.mode"),  # read as mode 1
        ('mode = 1\nfrequency_hz = "0.95"', "modes.0.frequency_hz"),
        ("mode = 1.0\nfrequency_hz = 0.95", "modes.0.mode"),  # an integer is meant
        ("mode = 1\nfrequency_hz = 0.95\nweight = true", "modes.0.weight"),  # read as 1
        ("mode = 1\nfrequency_hz = 0.95\ndamping_ratio = false", "modes.0.damping_ratio"),
        ("mode = 1\nfrequency_hz = nan", "modes.0.frequency_hz"),
        ("mode = 1\nfrequency_hz = inf", "modes.0.frequency_hz"),
    ],
)
def test_a_measured_toml_takes_numbers_only(tmp_path, row, fragment):
    path = write(tmp_path, "m.toml", f"[[modes]]\n{row}\n" + TOML_MODE_2)
    assert_refused(*calibrate(path), "m.toml", fragment)


@pytest.mark.parametrize(
    ("row", "fragment"),
    [
        ("1.0,0.95", "mode"),  # an integer is meant
        ("1,true", "frequency_hz"),
        ("1,nan", "frequency_hz"),
        ("1,0.95,inf", "damping_ratio"),
    ],
)
def test_a_measured_csv_takes_numbers_only(tmp_path, row, fragment):
    header = "mode,frequency_hz" + (",damping_ratio" if row.count(",") == 2 else "")
    tail = ",3.9e-3" if row.count(",") == 2 else ""
    path = write(tmp_path, "m.csv", f"{header}\n{row}\n2,17.0{tail}\n")
    status, out, err = calibrate(path)
    assert_refused(status, out, err, "m.csv", "line 2", fragment)


def test_calibrate_bounds_the_stated_noise():
    # 1e308 % overflowed the variance: "internal error (OverflowError)".
    status, out, err = run(
        "calibrate", "preset:fss", "--measured", "preset:fss-table3", "--fit",
        "youngs_modulus_pa", "--noise-percent", "1e308", cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip
    assert_refused(status, out, err, "--noise-percent", "100 %")


def test_a_measured_csv_still_reads_what_it_read(tmp_path):
    path = write(tmp_path, "m.csv", "# Table 3\nmode,frequency_hz,weight\n1,.95,1\n\n2,17.0e0,2\n")
    status, out, err = run(
        "calibrate", "preset:fss", "--measured", path, "--fit", "youngs_modulus_pa", "--json"
    )
    assert status == 0, err
    assert [m["measured_hz"] for m in json.loads(out)["modes"]] == [0.95, 17.0]


# export: ignored and unbounded options, file names ---------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--input-range", "1e308"), "--input-range"),  # every precision clips at it
        (("--precision", "float32", "--input-range", "-5"), "--input-range"),
        (("--precision", "q31", "--saturation-v", "1e308"), "--saturation-v"),  # OverflowError
        (("--saturation-v", "1e308"), "--saturation-v"),
        (("--precision", "q31", "--saturation-v", "1e-300"), "--saturation-v"),  # rounds to 0
        (("--saturation-v", "inf"), "--saturation-v"),
        (("--precision", "q31", "--input-range", "1e308"), "--input-range"),
        (("--precision", "q31", "--input-range", "1e-300"), "--input-range"),
        (("--precision", "q31", "--input-range", "nan"), "--input-range"),
    ],
)
def test_export_refuses_ignored_and_unbounded_options(tmp_path, args, fragment):
    out = tmp_path / "out"
    status, stdout, err = run("export", *args, "--out", str(out), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, stdout, err, fragment)
    assert "internal error" not in err
    assert_plain(err)
    assert not out.exists()


@pytest.mark.parametrize(
    "args",
    [
        # A zero controller's magnitude error is infinite: the JSON target wrote no file
        # ("Out of range float values are not JSON compliant").
        ("--target", "json", "--precision", "q31", "--gain", "0"),
        # A pole far left maps to z = 0: the q31 scaling took log(0) ("math domain error").
        ("--law", "rational", "--zeros=-1", "--poles=-1e10", "--precision", "q31"),
    ],
)
def test_export_of_a_degenerate_controller_is_written(tmp_path, args):
    out = tmp_path / "out"
    status, _, err = run("export", *args, "--out", str(out), "--json")
    assert status == 0, err
    if "json" in args:
        document = json.loads((out / "fss.json").read_text())
        assert document["quantization"]["max_magnitude_error_db"] is None


@pytest.mark.parametrize(
    "name",
    ["os", "OS", "sys", "json", "class", "import", "my-controller", "2nd", "", "a b", "é"],
)
def test_export_refuses_a_name_that_is_no_module_of_its_own(tmp_path, name):
    out = tmp_path / "out"
    status, stdout, err = run(
        "export", "--target", "python", "--name", name, "--out", str(out), cpu_s=REFUSAL_CPU_S
    )
    assert_refused(status, stdout, err, "--name")
    assert not out.exists()


def test_export_takes_a_plain_name(tmp_path):
    out = tmp_path / "out"
    status, _, err = run("export", "--target", "python", "--name", "ctl", "--out", str(out))
    assert status == 0, err
    assert (out / "ctl.py").is_file()


# Messages name the option or key as typed ----------------------------------------------


def decay_record(tmp_path: Path, name: str = "decay.csv") -> str:
    t = np.arange(0.0, 30.0, 0.01)
    x = np.exp(-0.004 * 2 * np.pi * t) * np.cos(2 * np.pi * t)
    return write(tmp_path, name, "\n".join(f"{a:.6f},{b:.9e}" for a, b in zip(t, x, strict=True)))


@pytest.mark.parametrize(
    ("args", "fragment", "not_said"),
    [
        (("--mode-hz", "nan"), "--mode-hz", "near_hz"),
        (("--mode-hz", "1e300"), "--mode-hz", "near_hz"),
        (("--highpass-hz", "0"), "--highpass-hz", "cutoff"),
        (("--highpass-hz", "nan"), "--highpass-hz", "cutoff"),
        (("--mode-hz", "0.001"), "--mode-hz", "argmax"),  # no spectral line near it
    ],
)
def test_identify_names_its_options(tmp_path, args, fragment, not_said):
    status, out, err = run("identify", decay_record(tmp_path), *args, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, fragment)
    assert not_said not in err


def controller_file(tmp_path: Path, gain: str, zeros="[]", poles="[[-100, 0], [-200, 0]]"):
    text = (
        '{"format": "waveabsorb-controller", "version": 1, "controller": '
        f'{{"gain": {gain}, "zeros_rad_s": {zeros}, "poles_rad_s": {poles}}}}}'
    )
    return write(tmp_path, "c.json", text)


@pytest.mark.parametrize(
    ("gain", "zeros"),
    [("1e308", "[]"), ("1e308", "[[-1000, 0]]"), ("-1e200", "[]"), ("1e20", "[[1e5, 0]]")],
)
def test_a_controller_file_names_its_key(tmp_path, gain, zeros):
    path = controller_file(tmp_path, gain, zeros)
    status, out, err = run("loop", "--controller", path, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "c.json", "controller.")
    assert "--gain" not in err and "nan" not in err
    assert_plain(err)


def test_a_controller_file_with_a_far_right_half_plane_zero_is_refused(tmp_path):
    # e^{rT} of a zero at +1e5 rad/s overflows at T = 0.01 s: no sampled counterpart.
    path = controller_file(tmp_path, "1", "[[1e5, 0]]")
    status, out, err = run("loop", "--controller", path, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "c.json", "controller.zeros_rad_s")
    assert_plain(err)


def frf_record(tmp_path: Path, name: str = "record.csv", scale: float = 1.0, n: int = 10_000):
    """Two resonances (5 Hz, ζ 2 %; 12 Hz, ζ 1 %) driven by white noise at 100 Hz."""
    from scipy.signal import bilinear, lfilter

    rate = 100.0
    u = np.random.default_rng(0).standard_normal(n)
    y = np.zeros(n)
    for f, zeta, phi in ((5.0, 0.02, 1.0), (12.0, 0.01, -0.7)):
        w = 2 * np.pi * f
        b, a = bilinear([phi * phi], [1.0, 2 * zeta * w, w * w], rate)
        y += lfilter(b, a, u)
    t = np.arange(n) / rate
    rows = "\n".join(
        f"{a:.6f},{scale * b:.9e},{scale * c:.9e}" for a, b, c in zip(t, u, y, strict=True)
    )
    return write(tmp_path, name, "time_s,force,tip\n" + rows + "\n")


@pytest.mark.parametrize(
    ("segment", "fragments"),
    [("1e-9", ("too short", "0.16 s")), ("1e9", ("too long", "40 s"))],
)
def test_frf_says_which_way_the_segment_is_wrong(tmp_path, segment, fragments):
    path = frf_record(tmp_path)
    status, out, err = run(
        "frf", path, "--input", "force", "--output", "tip", "--segment-s", segment,
        cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip
    assert_refused(status, out, err, "--segment-s", *fragments)
    assert "shorten it" not in err


# NumPy reprs never reach a message ----------------------------------------------------------


def test_messages_show_plain_numbers(tmp_path):
    t = np.arange(0.0, 30.0, 0.01)
    t[100] = t[99]  # not increasing at row 100
    x = np.exp(-0.03 * t) * np.cos(2 * np.pi * t)
    lines = [f"{float(a)!r},{float(b)!r}" for a, b in zip(t, x, strict=True)]
    decay = write(tmp_path, "bad.csv", "\n".join(lines))
    status, out, err = run("identify", decay, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "0.99")
    assert_plain(err)
    both = write(tmp_path, "bad2.csv", "time_s,force,tip\n" + "\n".join(f"{v},0" for v in lines))
    status, out, err = run("frf", both, "--input", "force", "--output", "tip")
    assert_refused(status, out, err, "0.99")
    assert_plain(err)


# Solver chatter ------------------------------------------------------------------------------


@pytest.mark.parametrize("scale", [1e300, 1e-300])
def test_frf_is_scale_free_and_says_nothing_but_its_answer(tmp_path, scale):
    args = ("--input", "force", "--output", "tip", "--band-hz", "2:20", "--segment-s", "20")
    status, out, err = run("frf", frf_record(tmp_path), *args, "--json")
    assert status == 0, err
    reference = json.loads(out)
    scaled = frf_record(tmp_path, "scaled.csv", scale)
    status, out, err = run("frf", scaled, *args, "--json")
    assert status == 0 and err == "", err
    document = json.loads(out)  # exactly one JSON document on stdout
    for ours, theirs in zip(document["modes"], reference["modes"], strict=True):
        assert ours["frequency_hz"] == pytest.approx(theirs["frequency_hz"], rel=1e-6)
        assert ours["damping_ratio"] == pytest.approx(theirs["damping_ratio"], rel=1e-4)
    status, out, err = run("frf", scaled, *args)  # the table, and no LAPACK chatter
    assert status == 0 and err == "", err
    assert "DLASCL" not in out and "On entry" not in out


def test_frf_refuses_a_response_that_overflows(tmp_path):
    # Output 1e300, input 1e-300: H1 = 1e600 is no double, whatever the fit does.
    t = np.arange(10_000) / 100.0
    u = np.random.default_rng(1).standard_normal(t.size)
    rows = "\n".join(f"{a:.6f},{1e-300 * b:.9e},{1e300 * b:.9e}" for a, b in zip(t, u, strict=True))
    path = write(tmp_path, "wide.csv", "time_s,force,tip\n" + rows + "\n")
    status, out, err = run("frf", path, "--input", "force", "--output", "tip", "--json")
    assert_refused(status, out, err, "tip", "force")
    assert "DLASCL" not in err


# The held-back campaign (issue 24): each failed before its fix -------------------------------


@pytest.mark.parametrize(
    "args",
    [
        ("loop", "--gain", "1", "--gain", "2"),  # analysed gain 2
        ("loop", "--gain=1", "--gain=3"),
        ("simulate", "--disturbance-hz", "1", "--disturbance-hz", "2"),
        ("design", "--points", "21", "--points", "30"),
        ("modes", "--count", "3", "--count", "4"),
    ],
)
def test_a_single_valued_option_given_twice_is_refused(args):
    status, out, err = run(*args, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "is given twice", args[1].split("=")[0])


def test_options_that_collect_values_and_repeated_flags_still_work():
    status, out, err = run("loop", "--json", "--json", "--gain", "2")
    assert status == 0, err
    assert json.loads(out)["gain"] == 2.0


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("design", "--weight", "reflected=1", "--weight", "reflected=2"), "--weight reflected"),
        (("design", "--seed", "3"), "--seed"),  # no search reads it
        (("design", "--damping-target", "0.1"), "--damping-target"),
        (("design", "--objective", "absorbed-power", "--popsize", "4"), "--popsize"),
        (("loop", "--continuous", "--plant-discretization", "tustin"), "--plant-discretization"),
        (("loop", "--law", "derivative-filter", "--approximation", "thesis"), "--approximation"),
    ],
)
def test_options_that_would_be_ignored_or_replaced_are_refused(args, fragment):
    assert_refused(*run(*args, cpu_s=REFUSAL_CPU_S), fragment)


def test_calibrate_bounds_given_twice_are_refused():
    status, out, err = run(
        "calibrate", "preset:fss", "--measured", "preset:fss-table3", "--fit",
        "youngs_modulus_pa", "--bounds", "youngs_modulus_pa=1e9:1e12", "--bounds",
        "youngs_modulus_pa=5e10:8e10", cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip
    assert_refused(status, out, err, "--bounds", "given twice")


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--disturbance-hz", "1e-320"), "--disturbance-hz"),  # "internal error (OverflowError)"
        (("--amplitude-nm", "1e308"), "--amplitude-nm"),  # peaks overflowed to null, exit 0
    ],
)
def test_simulate_refuses_what_overflows(tmp_path, args, fragment):
    csv = tmp_path / "t.csv"
    status, out, err = run("simulate", *args, "--csv", str(csv), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, fragment)
    assert "internal error" not in err
    assert not csv.exists()


@pytest.mark.parametrize(
    ("row", "fragment"),
    [
        ("1,1e308", "frequency_hz"),  # fitted as a residual of -100 %, exit 0
        ("1,٠.95", "frequency_hz"),  # an Arabic-Indic digit, read as 0.95
        ("１,0.95", "mode"),  # a full-width digit, read as mode 1
    ],
)
def test_a_measured_csv_takes_ascii_decimals_within_bounds(tmp_path, row, fragment):
    path = write(tmp_path, "m.csv", f"mode,frequency_hz\n{row}\n2,17.0\n")
    assert_refused(*calibrate(path), "m.csv", fragment)


def test_frf_refuses_a_column_against_itself(tmp_path):
    status, out, err = run(
        "frf", frf_record(tmp_path), "--input", "tip", "--output", "tip", cpu_s=REFUSAL_CPU_S
    )
    assert_refused(status, out, err, "--input", "--output", "'tip'")


def test_identify_refuses_a_high_pass_above_the_mode_it_finds(tmp_path):
    # The 1-Hz decay high-passed at 49.99 Hz: what is left is the mode's leakage, and its
    # damping had been reported as if the filter had kept it.
    status, out, err = run("identify", decay_record(tmp_path), "--highpass-hz", "49.99")
    assert_refused(status, out, err, "--highpass-hz", "below the cutoff")


def test_a_controller_file_with_a_key_given_twice_is_refused(tmp_path):
    text = (
        '{"format": "waveabsorb-controller", "version": 1, "controller": {"gain": 5, '
        '"zeros_rad_s": [], "poles_rad_s": [[-100, 0], [-200, 0]], "gain": 1}}'
    )
    path = write(tmp_path, "c.json", text)
    status, out, err = run("loop", "--controller", path, cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "c.json", "'gain' is given twice")


def test_the_explorer_refuses_a_parameter_given_twice():
    import warnings

    import waveabsorb as wa
    from waveabsorb.explore.app import create_app

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from starlette.testclient import TestClient

    client = TestClient(create_app(wa.fss(), 8765), base_url="http://127.0.0.1:8765")
    for path in ("/api/update?gain=1&gain=2", "/api/export?gain=1&gain=2"):
        response = client.get(path)  # the last had won in silence
        assert response.status_code == 400, response.text
        assert "gain is given twice" in response.json()["error"]


def test_run_names_the_sampling_period_that_puts_nyquist_below_its_disturbance(tmp_path):
    # It named the internal `frequency_hz` of the forced response, which run has no option for.
    out = tmp_path / "out"
    status, stdout, err = run("run", "--ts", "3", "--cutoff", "0.5", "--out", str(out),
                              cpu_s=REFUSAL_CPU_S)  # fmt: skip
    assert_refused(status, stdout, err, "--ts", "1-Hz disturbance", "below 0.5 s")
    assert "frequency_hz" not in err and not out.exists()
