"""Calibration: synthetic recovery, identifiability, the thesis' Table 3, bad input.

The synthetic references are the exact model's own frequencies at known perturbed
parameters, with Gaussian relative noise of a stated size; the fit must find the
perturbed values within the standard errors it reports (and within 1 % at 0.1 % noise)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import waveabsorb as wa
from waveabsorb.calibrate.fit import calibrate, model_frequencies_hz
from waveabsorb.calibrate.measured import MeasuredMode, load_measured, parse_measured
from waveabsorb.calibrate.parameters import beam_data, with_values
from waveabsorb.experiment.published import PUBLISHED

NAMES = ["youngs_modulus_pa", "lumped_masses[0].mass_kg", "lumped_masses[0].rotary_inertia_kg_m2"]
FACTORS = np.array([0.97, 1.05, 0.93])


def _measurements(beam, names, values, noise, seed, modes=4):
    truth = with_values(beam_data(beam), dict(zip(names, values, strict=True)))
    rng = np.random.default_rng(seed)
    f = model_frequencies_hz(truth, modes)
    return [
        MeasuredMode(i + 1, float(fi * (1 + noise * rng.standard_normal())), None, 1.0)
        for i, fi in enumerate(f)
    ]


@pytest.mark.parametrize("seed", [0, 1])
def test_recovers_perturbed_parameters(seed):
    beam = wa.fss()
    start = np.array([71e9, 0.4672, 2.0436e-4])
    true = start * FACTORS
    measured = _measurements(beam, NAMES, true, 1e-3, seed)
    result = calibrate(beam, measured, NAMES, noise_percent=0.1)
    assert result.identifiable and result.success
    values = np.array([p.value for p in result.parameters])
    errors = np.array([p.standard_error for p in result.parameters])
    np.testing.assert_allclose(values, true, rtol=0.01)
    assert np.all(np.abs(values - true) <= 3.0 * errors)
    assert np.all(errors > 0.0) and np.all(errors < 0.01 * true)


def test_standard_errors_cover_the_truth_two_times_in_three():
    # Over 12 noise draws (36 parameter estimates) about 68 % fall within one reported
    # standard error if the errors are right; binomial ±3σ: 0.43 … 0.93.
    beam = wa.fss()
    names = NAMES[:2]
    true = np.array([71e9, 0.4672]) * FACTORS[:2]
    z = []
    for seed in range(12):
        result = calibrate(beam, _measurements(beam, names, true, 2e-3, 100 + seed, 3), names,
                           noise_percent=0.2)  # fmt: skip
        z += [
            (p.value - t) / p.standard_error for p, t in zip(result.parameters, true, strict=True)
        ]
    inside = np.mean(np.abs(z) <= 1.0)
    assert 0.43 <= inside <= 0.93, inside


def test_inseparable_parameters_are_named_not_reported():
    beam = wa.fss()
    measured = _measurements(beam, ["youngs_modulus_pa"], [71e9 * 0.95], 0.0, 0)
    result = calibrate(beam, measured, ["youngs_modulus_pa", "second_moment_m4"])
    assert not result.identifiable
    assert result.unseparated == (("youngs_modulus_pa", "second_moment_m4"),)
    assert "youngs_modulus_pa and second_moment_m4" in result.reason
    assert not any(p.determined for p in result.parameters)
    assert abs(result.correlation[0, 1]) > 0.999
    # Their product, EI, is what the data fix.
    ei = result.parameters[0].value * result.parameters[1].value
    assert ei == pytest.approx(0.95 * beam.flexural_rigidity_n_m2, rel=1e-6)


def test_thesis_table3_fit_within_half_a_percent():
    beam = wa.fss()
    measured = load_measured("preset:fss-table3")
    assert [(m.frequency_hz, m.damping_ratio) for m in measured] == [
        (r.frequency_hz, r.damping_ratio) for r in PUBLISHED.free_decay
    ]
    # Stiffness alone cannot: it scales both modes alike, and the ratios differ.
    alone = calibrate(beam, measured, ["second_moment_m4"])
    assert max(abs(r.residual) for r in alone.modes) > 0.01
    result = calibrate(beam, measured, ["second_moment_m4", "lumped_masses[0].mass_kg",
                                        "damping_ratio"], noise_percent=0.5)  # fmt: skip
    assert result.identifiable
    assert max(abs(r.residual) for r in result.modes) < 0.005
    assert [d.model for d in result.damping] == [3.7e-3, 3.9e-3]
    assert all(spec.count("lognormal(") == 1 for spec in result.vary_specs())


def test_a_parameter_stopped_by_its_bound_is_said():
    result = calibrate(
        wa.fss(), load_measured("preset:fss-table3"), ["second_moment_m4"],
        bounds={"second_moment_m4": (8e-12, 9e-12)},
    )  # fmt: skip
    assert result.at_bounds == ("second_moment_m4",)
    assert "stopped at a bound" in result.reason
    assert result.parameters[0].value == pytest.approx(8e-12)


def test_compliant_root_fit_of_table3():
    result = calibrate(
        wa.fss(), load_measured("preset:fss-table3"),
        ["youngs_modulus_pa", "root_rotational_stiffness_nm_per_rad"], noise_percent=0.5,
    )  # fmt: skip
    assert result.identifiable
    assert max(abs(r.residual) for r in result.modes) < 0.005
    k = result.parameters[1]
    assert 5.0 < k.value < 500.0 and k.standard_error < k.value


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


GOOD = "mode,frequency_hz\n1,0.95\n2,17.0\n"


@pytest.mark.parametrize(
    ("text", "args", "message"),
    [
        ("mode,frequency_hz,colour\n1,0.95,red\n", ["--fit", "second_moment_m4"],
         "unknown column 'colour' (columns: mode, frequency_hz,"),  # a column, not an option
        ("mode,frequency_hz\n1,-0.95\n", ["--fit", "second_moment_m4"],
         "a natural frequency must be positive"),
        ("mode,frequency_hz\n1,0.95\n", ["--fit", "second_moment_m4", "--fit",
         "lumped_masses[0].mass_kg"], "1 frequencies for 2 fitted parameters"),
        (GOOD, ["--fit", "stiffness"], "unknown parameter 'stiffness' (valid: youngs_modulus_pa"),
        (GOOD, ["--fit", "second_moment_m4", "--bounds", "second_moment_m4=1e-11:2e-11"],
         "exclude the start"),
        ("mode,frequency_hz\n1,0.95\n1,0.96\n", ["--fit", "second_moment_m4"], "listed twice"),
    ],
)  # fmt: skip
def test_bad_input_one_line_exit_2(run_cli, tmp_path, text, args, message):
    measured = _write(tmp_path, "measured.csv", text)
    out = tmp_path / "updated.toml"
    status, _, stderr = run_cli(
        "calibrate", "preset:fss", "--measured", measured, *args, "--updated-config", str(out)
    )
    assert status == 2
    assert message in stderr and stderr.count("\n") == 1
    assert not out.exists()


def test_cli_writes_once_and_the_result_runs(run_cli, run_json, tmp_path):
    measured = _write(tmp_path, "m.toml", "[[modes]]\nmode = 1\nfrequency_hz = 0.95\n"
                      "[[modes]]\nmode = 2\nfrequency_hz = 17.0\nweight = 4.0\n")  # fmt: skip
    out = tmp_path / "updated.toml"
    args = ["calibrate", "preset:fss", "--measured", measured, "--fit", "second_moment_m4",
            "--fit", "lumped_masses[0].mass_kg", "--updated-config", str(out)]  # fmt: skip
    doc = run_json(*args, "--noise-percent", "0.5")
    assert set(doc) >= {"parameters", "correlation", "identifiable", "modes", "updated_config"}
    assert set(doc["parameters"]["second_moment_m4"]) >= {"value", "standard_error"}
    assert set(doc["modes"][0]) >= {"mode", "measured_hz", "model_hz", "residual"}
    assert doc["updated_config"] == str(out) and doc["identifiable"] is True
    before = out.read_bytes()
    status, _, stderr = run_cli(*args)
    assert status == 2 and "--force" in stderr and out.read_bytes() == before
    # The calibrated file is a config like any other: its exact frequencies are the fit's.
    beam = wa.load_beam(str(out))
    np.testing.assert_allclose(
        [r["model_hz"] for r in doc["modes"]], model_frequencies_hz(beam, 2), rtol=1e-12
    )
    modes = run_json("modes", str(out), "--count", "2")
    np.testing.assert_allclose(modes["frequencies_hz"], [0.95, 17.0], rtol=5e-3)


def test_inseparable_cli_refuses_to_write(run_cli, tmp_path):
    measured = _write(tmp_path, "m.csv", GOOD)
    out = tmp_path / "u.toml"
    status, stdout, stderr = run_cli(
        "calibrate", "preset:fss", "--measured", measured, "--fit", "youngs_modulus_pa",
        "--fit", "second_moment_m4", "--updated-config", str(out), "--json",
    )  # fmt: skip
    assert status == 2 and "not identifiable" in stderr and not out.exists()
    status, stdout, _ = run_cli(
        "calibrate", "preset:fss", "--measured", measured, "--fit", "youngs_modulus_pa",
        "--fit", "second_moment_m4", "--json",
    )  # fmt: skip
    doc = json.loads(stdout)
    assert doc["identifiable"] is False and doc["parameters"]["youngs_modulus_pa"]["value"] is None


def test_measured_toml_unknown_key():
    with pytest.raises(ValueError, match="unknown column 'freq'"):
        parse_measured("[[modes]]\nmode = 1\nfreq = 1.0\n", "m.toml")


def test_on_hub_calibration_feeds_the_experiment_rig(run_json, tmp_path):
    out = tmp_path / "clamp.toml"
    doc = run_json(
        "calibrate", "preset:fss", "--measured", "preset:fss-table3", "--noise-percent", "0.5",
        "--fit", "youngs_modulus_pa", "--fit", "root_rotational_stiffness_nm_per_rad",
        "--on-hub", "--updated-config", str(out),
    )  # fmt: skip
    assert doc["model"] == "fe" and doc["identifiable"] is True
    assert all(abs(r["residual"]) < 1e-6 for r in doc["modes"])
    from waveabsorb.config import load_study
    from waveabsorb.experiment.rig import build_rig

    study = load_study(str(out))
    assert study.beam.root == "clamped" and study.beam.root_rotational_stiffness_nm_per_rad
    rig = build_rig(study.beam, study.experiment)
    np.testing.assert_allclose(rig.elastic_frequencies_hz[:2], [0.95, 17.0], rtol=1e-6)
    loop = run_json("loop", str(out))
    assert loop
    # The fit's standard errors seed a robustness campaign: robust reads its vary specs.
    from waveabsorb.robust.uncertainty import parse_uncertain

    settings = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": 0.01, "delay_s": 0.0}
    specs = [parse_uncertain(text, study.beam, settings) for text in doc["vary"]]
    assert [u.name for u in specs] == ["youngs_modulus_pa", "root_rotational_stiffness_nm_per_rad"]
    stiffness = doc["parameters"]["root_rotational_stiffness_nm_per_rad"]
    assert specs[1].first == pytest.approx(stiffness["value"], rel=1e-5)
    assert specs[1].second == pytest.approx(
        stiffness["standard_error"] / stiffness["value"], rel=1e-3
    )


def test_mac_pairing_finds_a_mode_the_test_missed():
    # "Measured": modes 1, 3 and 4 of a perturbed FSS beam, labelled 1, 2, 3 (mode 2 was
    # missed), with their shapes at five DOFs, scaled by −2 (scale and sign are arbitrary).
    from waveabsorb.calibrate.shapes import model_modes

    beam = wa.fss()
    names = ["youngs_modulus_pa", "lumped_masses[0].mass_kg"]
    true = [71e9 * 0.9, 0.4672 * 1.1]
    truth = with_values(beam_data(beam), dict(zip(names, true, strict=True)))
    dofs = ["w:2", "w:4", "w:6", "tip", "theta:8"]
    hz, shapes = model_modes(truth, 4, "exact", dofs)
    rows = "".join(
        f"[[modes]]\nmode = {label}\nfrequency_hz = {float(hz[k])!r}\n"
        f"shape = {[float(v) for v in -2.0 * shapes[:, k]]}\n"
        for label, k in ((1, 0), (2, 2), (3, 3))
    )
    measured = parse_measured(f"shape_dofs = {json.dumps(dofs)}\n" + rows, "m.toml")
    result = calibrate(beam, measured, names)
    assert [r.model_mode for r in result.modes] == [1, 3, 4]
    assert all(r.mac > 0.999 for r in result.modes)
    np.testing.assert_allclose([p.value for p in result.parameters], true, rtol=1e-6)
    # Paired by label instead, the same frequencies cannot be fitted.
    by_number = calibrate(beam, [MeasuredMode(m.mode, m.frequency_hz, None, 1.0)
                                 for m in measured], names)  # fmt: skip
    assert max(abs(r.residual) for r in by_number.modes) > 0.05
    # The FE model's shapes at the same DOFs are the exact ones (MAC 1).
    _, fe_shapes = model_modes(truth, 4, "fe", dofs)
    cos = np.abs(np.sum(shapes * fe_shapes, 0)) / np.linalg.norm(shapes, axis=0)
    np.testing.assert_allclose(cos / np.linalg.norm(fe_shapes, axis=0), 1.0, atol=1e-6)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('shape_dofs = ["w:2"]\n[[modes]]\nmode = 1\nfrequency_hz = 1.0\n', "needs a shape"),
        ("[[modes]]\nmode = 1\nfrequency_hz = 1.0\nshape = [1.0]\n", "needs shape_dofs"),
        ('shape_dofs = ["w:2", "tip"]\n[[modes]]\nmode = 1\nfrequency_hz = 1.0\nshape = [1.0]\n',
         "must list 2 numbers"),
        ('shape_dofs = ["w:2"]\n[[modes]]\nmode = 1\nfrequency_hz = 1.0\nshape = [0.0]\n',
         "not all zero"),
    ],
)  # fmt: skip
def test_bad_shapes(text, message):
    with pytest.raises(ValueError, match=message):
        parse_measured(text, "m.toml")


def test_unknown_shape_dof_is_refused():
    measured = parse_measured(
        'shape_dofs = ["v:2"]\n[[modes]]\nmode = 1\nfrequency_hz = 1.0\nshape = [1.0]\n', "m"
    )
    with pytest.raises(ValueError, match="'v:2' is not w:N, theta:N or tip"):
        calibrate(wa.fss(), measured, ["youngs_modulus_pa"])
