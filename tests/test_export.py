"""The exported controller, checked where it will run: compiled by the system C compiler
with every warning an error (and once under AddressSanitizer and UBSan), driven by 10⁵
recorded sensor samples (random, steps, a saturating sinusoid), against the per-sample
Python reference and against SciPy's ``sosfilt``; and what each precision does to the loop."""

from __future__ import annotations

import importlib.util
import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tests.chip import DRIVER
from waveabsorb.config import default_beam
from waveabsorb.export.c_code import c_sources
from waveabsorb.export.compiled import WARNINGS
from waveabsorb.export.quantize import node_bounds
from waveabsorb.export.targets import ReferenceController, export_controller
from waveabsorb.loop.setup import LoopSettings

CC = shutil.which("cc")
SAMPLES = 100_000
LIMIT_V = 0.02  # the FSS controller's output for ±2 V input is ~0.02 V: this one saturates


def sensor_record(seed: int = 1) -> np.ndarray:
    """10⁵ sensor volts: random, steps, and a sinusoid large enough to saturate."""
    rng = np.random.default_rng(seed)
    third = SAMPLES // 3
    k = np.arange(SAMPLES - 2 * third)
    return np.concatenate(
        [
            rng.standard_normal(third) * 2.0,
            np.repeat(rng.uniform(-5, 5, third // 500 + 1), 500)[:third],
            8.0 * np.sin(2 * np.pi * 1.0 * k * 0.01),
        ]
    )


def compiled_outputs(tmp_path, exported, inputs, flags=()) -> np.ndarray:
    """Build the exported C with a driver and run the record through it."""
    sources = c_sources(exported.stored, "ctrl", list(exported.test_vector))
    for name, text in sources.files.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "driver.c").write_text(DRIVER.format(name="ctrl"))
    program = tmp_path / "driver"
    command = [CC, *WARNINGS, "-O2", *flags, "ctrl.c", "driver.c", "-o", str(program)]
    subprocess.run(command, cwd=tmp_path, check=True, capture_output=True, text=True)
    result = subprocess.run(
        [str(program)], input=np.asarray(inputs, float).tobytes(), capture_output=True, check=True
    )
    return np.frombuffer(result.stdout, dtype=float)


@pytest.fixture(scope="module")
def record():
    return sensor_record()


def export(precision, saturation=LIMIT_V, **kwargs):
    return export_controller(
        default_beam(), LoopSettings(), target="c", precision=precision,
        saturation=saturation, transducers=True, **kwargs,
    )  # fmt: skip


needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")  # cc is on every CI machine


@needs_cc
@pytest.mark.parametrize("precision", ["float64", "float32", "q31"])
def test_compiled_c_equals_the_reference_bit_for_bit(tmp_path, record, precision):
    exported = export(precision)
    theirs = compiled_outputs(tmp_path, exported, record)
    ours = ReferenceController(exported.stored).run(record)
    assert theirs.size == SAMPLES
    np.testing.assert_array_equal(theirs, ours)
    saturated = np.mean(np.abs(ours) >= LIMIT_V * (1 - 1e-6))
    assert 0.01 < saturated < 0.9  # the record does drive the output into its limit


@needs_cc
def test_compiled_c_is_clean_under_address_and_undefined_behaviour_sanitizers(tmp_path, record):
    exported = export("q31")
    flags = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g")
    theirs = compiled_outputs(tmp_path, exported, record[:20_000], flags)
    np.testing.assert_array_equal(theirs, ReferenceController(exported.stored).run(record[:20_000]))


def test_float64_sections_equal_scipy_sosfilt(record):
    from scipy.signal import sosfilt

    exported = export("float64", saturation=None)
    ours = ReferenceController(exported.stored).run(record)
    theirs = sosfilt(exported.stored.effective_sos, record)
    # SciPy sums b1·x − a1·y first, the export (as CMSIS-DSP) b1·x + s1 first: rounding apart.
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12 * np.abs(theirs).max())


def _error_gains(sos: np.ndarray) -> list[float]:
    """Per section, the L1 gain from an error injected into its output or states to the
    cascade's output: through the section's own recursion 1/A_k(z), then the sections after
    it (a state error enters like the section's input, delayed)."""
    from scipy.signal import sosfilt

    gains = []
    for k in range(sos.shape[0]):
        chain = np.vstack([[1.0, 0.0, 0.0, 1.0, *sos[k, 4:]], sos[k + 1 :]])
        radius = max(np.max(np.abs(np.roots([1.0, *row[4:]]))) for row in chain)
        impulse = np.zeros(int(min(1 << 20, max(4096, 60 / -np.log(radius)))))
        impulse[0] = 1.0
        gains.append(float(np.sum(np.abs(sosfilt(chain, impulse)))))
    return gains


def _arithmetic_bound(sos: np.ndarray, inputs: np.ndarray, unit_roundoff: float) -> float:
    """A bound on the output error of rounding every operation in floating point: per
    sample each section rounds its three results, each by at most u·|result|, |result| ≤
    (1 + Σ|coef|)·M with M the section's largest signal; that error reaches the output with
    the L1 gain of :func:`_error_gains` (the input's own rounding is in the first term)."""
    from scipy.signal import sosfilt

    total, x = 0.0, inputs
    for k, gain in enumerate(_error_gains(sos)):
        y = sosfilt(sos[k : k + 1], x)
        largest = max(np.abs(x).max(), np.abs(y).max())
        coefficients = float(np.sum(np.abs(sos[k, [0, 1, 2, 4, 5]])))
        total += 3 * 2 * unit_roundoff * (1 + coefficients) * largest * gain
        x = y
    return total


def test_float32_stays_within_the_bound_its_rounding_allows(record):
    exported = export("float32", saturation=None)
    stored_sos = exported.stored.effective_sos  # float32-rounded coefficients, as float64
    exact = ReferenceController(export("float64", saturation=None).stored)
    with_coefficients = ReferenceController(exported.stored.__class__(
        "float64", exported.stored.sections, stored_sos
    ))  # fmt: skip
    single = ReferenceController(exported.stored).run(record)
    rounded_coefficients = with_coefficients.run(record)
    bound = _arithmetic_bound(stored_sos, record, 2.0**-24)
    error = np.max(np.abs(single - rounded_coefficients))
    assert error <= bound, (error, bound)
    # The worst-case bound is loose (it is ~500× the error seen); measured, the arithmetic
    # costs less than 1e-3 of the output's range.
    assert error < 1e-3 * np.abs(rounded_coefficients).max()
    # And the coefficient rounding itself changes the output by a fraction of a percent.
    design = exact.run(record)
    assert np.max(np.abs(rounded_coefficients - design)) < 5e-3 * np.abs(design).max()


def test_q31_stays_within_a_few_output_lsb_of_its_own_coefficients(record):
    exported = export("q31", saturation=None)
    fixed = exported.stored.fixed_point
    real = ReferenceController(exported.stored.__class__(
        "float64", exported.stored.sections, exported.stored.effective_sos
    )).run(record)  # fmt: skip
    q31 = ReferenceController(exported.stored).run(record)
    lsb = fixed.output_scale / 2.0**31
    # Each section rounds its three results to half an LSB of its own scale per sample; the
    # error reaches the output through 1/A_k and the sections after (_error_gains), in
    # units of the output's LSB (scale ratio). The input's rounding to Q31 passes the whole
    # cascade (its L1 gain).
    sos = exported.stored.effective_sos
    bound_lsb = (
        sum(
            3 * 0.5 * (scale / fixed.output_scale) * gain
            for scale, gain in zip(fixed.scales, _error_gains(sos), strict=True)
        )
        + 0.5 * (fixed.input_scale / fixed.output_scale) * node_bounds(sos)[-1]
    )
    error_lsb = np.max(np.abs(q31 - real)) / lsb
    assert error_lsb <= bound_lsb, (error_lsb, bound_lsb)
    assert error_lsb < 2e4  # measured ~6,000 of the output's 2^31 codes: 3e-6 of full scale


def test_the_default_design_survives_float32_and_q31():
    for precision in ("float32", "q31"):
        report = export(precision).report
        assert report.controller_stable and report.loop_stable and not report.verdict_changed
        assert report.mode1_damping == pytest.approx(report.mode1_damping_design, rel=1e-3)


def test_the_thesis_approximation_does_not_survive_float32(run_cli, tmp_path):
    # Eq. 2.67's pole at 1e-3 rad/s maps to z = 0.99999: float32 stores it as exactly 1.
    settings = LoopSettings(approximation="thesis")
    report = export_controller(default_beam(), settings, precision="float32").report
    assert not report.controller_stable and report.verdict_changed
    assert report.max_pole_radius >= 1.0
    status, out, err = run_cli(
        "export",
        "--approximation",
        "thesis",
        "--precision",
        "float32",
        "--out",
        str(tmp_path / "x"),
    )
    assert status == 2 and out == "" and "unstable" in err and "--force" in err
    assert not (tmp_path / "x").exists()
    assert run_cli("export", "--approximation", "thesis", "--precision", "float32",
                   "--out", str(tmp_path / "x"), "--force")[0] == 0  # fmt: skip
    # q31's finer coefficients keep it stable.
    q31 = export_controller(default_beam(), settings, precision="q31").report
    assert q31.controller_stable and q31.loop_stable


def test_python_target_is_a_dependency_free_module_with_the_same_step(tmp_path, record):
    for precision in ("float64", "float32", "q31"):
        exported = export_controller(
            default_beam(), LoopSettings(), target="python", precision=precision,
            saturation=LIMIT_V, transducers=True,
        )  # fmt: skip
        (path,) = [tmp_path / name for name in exported.files]
        path.write_text(exported.files[path.name])
        code = (
            f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import fss; print(fss.self_test())"
        )
        result = subprocess.run([sys.executable, "-I", "-c", code], capture_output=True, text=True)
        assert result.stdout.strip() == "True", result.stderr
        spec = importlib.util.spec_from_file_location(f"fss_{precision}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        controller = module.Controller()
        ours = np.array([controller.step(float(x)) for x in record[:20_000]])
        reference = ReferenceController(exported.stored).run(record[:20_000])
        np.testing.assert_array_equal(ours, reference)


def test_json_target(tmp_path):
    exported = export_controller(default_beam(), LoopSettings(), target="json", precision="q31")
    document = json.loads(exported.files["fss.json"])
    assert document["precision"] == "q31" and len(document["sections_sos"]) == 4
    assert document["fixed_point"]["fractional_bits"] == list(exported.stored.fixed_point.fracs)
    controller = ReferenceController(exported.stored)
    for row in document["test_vector"]:
        assert controller.step(row["input"]) == row["output"]


@needs_cc
def test_the_check_program_of_the_c_target(run_cli, tmp_path):
    status, _, err = run_cli("export", "--out", str(tmp_path), "--transducers", "--json")
    assert status == 0, err
    build = subprocess.run(
        [CC, *WARNINGS, "fss.c", "fss_test.c", "-o", "check"], cwd=tmp_path, capture_output=True,
        text=True,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr
    result = subprocess.run(["./check"], cwd=tmp_path, capture_output=True, text=True)
    assert result.returncode == 0 and "equal the reference" in result.stdout
    header = (tmp_path / "fss.h").read_text()
    assert "law sqrt-filter, gain 1" in header and "T = 0.01 s" in header
    assert "cmsis" in header and "-a1" in header


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--target", "rust"), "--target"),
        (("--precision", "q15"), "--precision"),
        (("--saturation-v", "0"), "--saturation-v"),
        (("--saturation-v", "-1"), "--saturation-v"),
        (("--precision", "q31", "--input-range", "0"), "--input-range"),
        (("--continuous",), "sampled"),
    ],
)
def test_bad_export_options(run_cli, tmp_path, args, fragment):
    status, out, err = run_cli("export", "--out", str(tmp_path / "out"), *args)
    assert status == 2 and out == "" and err.count("\n") == 1 and fragment in err, err
    assert not (tmp_path / "out").exists()


def test_export_refuses_to_replace_foreign_files(run_cli, tmp_path):
    (tmp_path / "fss.c").write_text("/* mine */")
    status, _, err = run_cli("export", "--out", str(tmp_path))
    assert status == 2 and "--force" in err
    assert (tmp_path / "fss.c").read_text() == "/* mine */"


def test_q31_scaling_keeps_every_node_inside_its_full_scale(record):
    exported = export("q31", saturation=None)
    fixed = exported.stored.fixed_point
    sos = exported.stored.sections.sos
    bounds = node_bounds(sos) * fixed.input_scale
    assert all(b <= s for b, s in zip(bounds, fixed.scales, strict=True))
    assert all(s <= 2.02 * b or math.isclose(s, 2 * b) for b, s in zip(bounds, fixed.scales,
               strict=True))  # fmt: skip


@needs_cc
def test_the_compiled_controller_in_the_loop_gives_the_python_records():
    from waveabsorb.experiment.runs import run_experiment

    python = run_experiment(default_beam(), seed=3)
    compiled = run_experiment(default_beam(), seed=3, compiled_controller=True)
    for run in ("initial_condition", "forced", "forced_1hz"):
        ours, theirs = getattr(python, run).records, getattr(compiled, run).records
        assert sorted(ours) == sorted(theirs)
        for law in ours:
            for field in ("sensor_v", "actuator_v", "moment_nm", "outputs"):
                a, b = getattr(ours[law], field), getattr(theirs[law], field)
                scale = np.max(np.abs(a))
                assert np.max(np.abs(a - b)) <= 1e-12 * scale, (run, law, field)
            assert ours[law].saturation_events == theirs[law].saturation_events


def test_no_compiler_is_one_line(run_cli, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    status, out, err = run_cli("experiment", "--controller-c", "--json")
    assert status == 2 and out == "" and err.count("\n") == 1 and "no C compiler" in err
