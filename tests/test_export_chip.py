"""The exported controller on the chip (issue 23): it comes off saturation within the bound
its anti-windup proves, every input bit pattern has a defined result (UBSan clean), it is
bit exact by construction on x86, armhf (Cortex-A7 NEON-VFPv4, GCC's gnu99 mode, which
contracts to fused multiply-add) and Cortex-M4F, C++ links two exports, q31 is integer
only and returns to zero, CMSIS-DSP's own code computes the same cascade, and exports that
would be unsafe are refused."""

from __future__ import annotations

import dataclasses
import functools
import re
import subprocess

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.chip import (
    ARMHF,
    CODES_DRIVER,
    CORTEX_M0,
    CORTEX_M4F,
    build,
    hostile_record,
    run,
    same_bits,
    tool,
    write_sources,
)
from waveabsorb.config import default_beam
from waveabsorb.controllers.designed import load_controller
from waveabsorb.export.compiled import WARNINGS
from waveabsorb.export.targets import ReferenceController, export_controller
from waveabsorb.loop.setup import LoopSettings

PRECISIONS = ("float64", "float32", "q31")
SHIPPED = "docs/controllers/fss_order10_max_damping.json"


def exported(precision="float32", saturation=0.02, settings=None, **kwargs):
    return export_controller(
        default_beam(), settings or LoopSettings(), target="c", precision=precision,
        saturation=saturation, transducers=True, **kwargs,
    )  # fmt: skip


def designed_settings() -> LoopSettings:
    design = load_controller(SHIPPED)
    return LoopSettings(law="designed", zeros_rad_s=design.zeros_rad_s,
                        poles_rad_s=design.poles_rad_s, rational_gain=design.gain)  # fmt: skip


def unsaturated(stored):
    """The same stored controller with no output limit: the reference the output must
    return to."""
    return ReferenceController(
        dataclasses.replace(stored, limit=None, tracking=None, tracking_stored=())
    )


def state_vector(controller: ReferenceController) -> np.ndarray:
    """The states in physical units, in the anti-windup's order ``[s0, s1]`` per section."""
    states = np.array(controller.states, dtype=float)
    fixed = controller.stored.fixed_point
    if fixed is not None:
        states = states / 2.0**31 * np.array(fixed.scales)[:, None]
    return states.ravel()


def recovery_check(stored, episode: np.ndarray, tail: np.ndarray, tolerance: float) -> int:
    """Run ``episode`` then ``tail`` through the saturated and the unsaturated controller;
    from the first sample after which the unsaturated output stays inside the limit, the
    difference must stay under the anti-windup's bound, and the output must leave the limit
    within the bound's sample count. Returns the samples the output took to leave."""
    limit, tracking = stored.limit, stored.tracking
    ours, free = ReferenceController(stored), unsaturated(stored)
    for x in episode:
        ours.step(x)
        free.step(x)
    outputs, frees, deltas = [], [], []
    for x in tail:
        deltas.append(state_vector(ours) - state_vector(free))
        outputs.append(ours.step(x))
        frees.append(free.step(x))
    outputs, frees = np.array(outputs), np.array(frees)
    inside = np.abs(frees) <= 0.5 * limit
    outside = np.flatnonzero(~inside)
    start = int(outside[-1]) + 1 if outside.size else 0
    assert start < tail.size - 1, "the tail never settles inside the limit"
    k = np.arange(tail.size - start)
    bound = tracking.output_error_bound(deltas[start], k)
    error = np.abs(outputs[start:] - frees[start:])
    assert np.all(error <= bound * (1 + 1e-9) + tolerance), np.max(error - bound)
    leave = tracking.samples_to_leave(deltas[start], 0.5 * limit)
    off = np.abs(outputs[start + leave :]) < limit
    assert np.all(off), "the output is still at the limit after the bound's samples"
    return leave


# The latch -------------------------------------------------------------------------------


@pytest.mark.parametrize("precision", PRECISIONS)
def test_one_sample_at_full_scale_no_longer_latches_a_5_mv_limit(tmp_path, precision):
    # The reviewer's case: --saturation-v 0.005, one 10 V sample, then 100,000 zeros.
    stored = exported(precision, saturation=0.005).stored
    assert stored.limit is not None
    record = np.concatenate([[10.0], np.zeros(100_000)])
    controller = ReferenceController(stored)
    reference = controller.run(record)
    compiled, counts = run(build(tmp_path, stored), record)
    assert same_bits(compiled, reference)
    assert counts == " ".join(str(c) for c in controller.faults)
    assert 0 < controller.faults[2] < 100  # it saturates, then comes off
    assert np.max(np.abs(reference[-1000:])) < 1e-6 * stored.limit  # and returns to zero
    leave = recovery_check(stored, [10.0], np.zeros(5000), tolerance=1e-6 * stored.limit)
    assert leave < 5000


@pytest.mark.parametrize("law", ["default", "designed"])
def test_a_10_v_saturating_sine_then_a_1_v_sine_follows_the_unsaturated_controller(law):
    # At the ±10 V A/D range neither controller can reach 10 V (the export says so); with a
    # sensor range that lets them, the limit binds, and then lets go.
    settings = designed_settings() if law == "designed" else LoopSettings()
    at_range = exported("float64", saturation=10.0, settings=settings)
    assert at_range.stored.limit is None and at_range.report.output_bound < 10.0
    assert "never reached, so no saturation code" in at_range.files["fss.h"]
    # A sine at the frequency of the controller's peak gain, with a sensor range that lets it
    # reach twice the limit.
    omega = np.geomspace(0.1, np.pi / 0.01, 4000)
    gain = np.abs(at_range.stored.sections.zpk().frequency_response(omega))
    peak_rad_s, peak = omega[np.argmax(gain)], float(np.max(gain))
    input_range = 20.0 / peak
    stored = exported("float64", saturation=10.0, settings=settings,
                      input_range=input_range).stored  # fmt: skip
    assert stored.limit == 10.0
    k = np.arange(3000)
    saturating = input_range * np.sin(peak_rad_s * k[:500] * 0.01)
    small = 1.0 * np.sin(2 * np.pi * 1.0 * k * 0.01)
    controller = ReferenceController(stored)
    outputs = controller.run(np.concatenate([saturating, small]))
    assert controller.faults[2] > 50  # the sine saturates
    assert np.max(np.abs(outputs[-1000:])) < 0.5 * 10.0  # stuck at ±10 V no longer
    recovery_check(stored, saturating, small, tolerance=1e-9)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    amplitude=st.floats(1.0, 60.0),
    frequency_hz=st.floats(0.1, 20.0),
    length=st.integers(1, 300),
    tail_amplitude=st.floats(0.0, 0.3),
    precision=st.sampled_from(PRECISIONS),
)
def test_after_any_saturating_episode_the_output_returns_within_the_proven_bound(
    amplitude, frequency_hz, length, tail_amplitude, precision
):
    stored = stored_at(precision)
    unit = 1.0 / stored.output_bound * stored.input_range  # input giving ~1 output unit
    k = np.arange(length)
    episode = amplitude * stored.limit * unit * np.sin(2 * np.pi * frequency_hz * k * 0.01)
    tail_k = np.arange(6000)
    tail = tail_amplitude * stored.limit * unit * np.sin(2 * np.pi * 0.7 * tail_k * 0.01)
    # Rounding apart, on both controllers: q31's proven bound; float32's worst-case bound is
    # loose (above the limit itself), so a measured allowance of 1e-4 of the limit.
    tolerance = {"float64": 1e-12, "float32": 1e-4 * stored.limit}.get(
        precision, 2 * export_at(precision).report.arithmetic_error_bound
    )
    recovery_check(stored, episode, tail, tolerance)


@functools.cache
def export_at(precision: str):
    """The FSS export with a 10 mV limit (reachable: the output bound is ~95 mV)."""
    return exported(precision, saturation=0.01)


def stored_at(precision: str):
    return export_at(precision).stored


# Fault policy ----------------------------------------------------------------------------


@pytest.mark.parametrize("precision", PRECISIONS)
def test_non_finite_and_huge_inputs_have_defined_outputs_and_are_counted(precision):
    stored = exported(precision).stored
    controller = ReferenceController(stored)
    controller.run([0.3, -0.2, 0.5])
    before = controller.states
    assert controller.step(float("nan")) == 0.0 and controller.step(float("inf")) == 0.0
    assert controller.step(float("-inf")) == 0.0
    assert controller.states == before  # kept
    assert controller.faults[0] == 3
    huge, at_range = ReferenceController(stored), ReferenceController(stored)
    assert huge.step(1e30) == at_range.step(stored.input_range)  # clipped, not scaled
    assert huge.faults[1] == 1
    # 100 s after a 1e30 input the output is back near zero (was -2e10 V).
    assert abs(huge.run(np.zeros(10_000))[-1]) < 1e-6


@pytest.mark.parametrize("precision", PRECISIONS)
def test_hostile_input_is_bit_exact_and_clean_under_the_undefined_behaviour_sanitizer(
    tmp_path, precision
):
    stored = exported(precision).stored
    record = hostile_record(stored.input_range, samples=40_000)
    flags = ("-fsanitize=undefined,float-cast-overflow", "-fno-sanitize-recover=all", "-g")
    compiled, counts = run(build(tmp_path, stored, flags=flags), record)
    controller = ReferenceController(stored)
    assert same_bits(compiled, controller.run(record))
    assert counts == " ".join(str(c) for c in controller.faults)
    assert controller.faults[0] > 500 and controller.faults[1] > 500  # both policies ran
    assert np.all(np.isfinite(compiled))


def test_q31_integer_step_is_clean_for_every_code(tmp_path):
    stored = exported("q31").stored
    rng = np.random.default_rng(3)
    codes = np.concatenate([
        rng.integers(-(2**31), 2**31, 30_000),
        np.repeat([-(2**31), 2**31 - 1], 2000),
        np.tile([-(2**31), 2**31 - 1], 2000),
    ]).astype(np.int32)  # fmt: skip
    flags = ("-fsanitize=undefined", "-fno-sanitize-recover=all", "-g")
    program = build(tmp_path, stored, flags=flags, driver=CODES_DRIVER)
    compiled, _ = run(program, codes, dtype=np.int32)
    controller = ReferenceController(stored)
    np.testing.assert_array_equal(compiled, [controller.step_q31(int(c)) for c in codes])


# Bit exact on ARM ------------------------------------------------------------------------


@pytest.mark.parametrize("precision", PRECISIONS)
def test_armhf_gnu99_under_qemu_equals_x86_bit_for_bit(tmp_path, precision):
    stored = exported(precision).stored
    record = hostile_record(stored.input_range)
    x86, x86_counts = run(build(tmp_path / "x86", stored), record)
    flags = ("-std=gnu99", *ARMHF, "-static")
    arm = build(tmp_path / "arm", stored, compiler="arm-linux-gnueabihf-gcc", flags=flags)
    armhf, arm_counts = run(arm, record, qemu=True)
    assert same_bits(armhf, x86) and arm_counts == x86_counts
    assert np.sum(np.abs(x86) >= stored.limit * (1 - 1e-6)) > 1000  # it saturated
    if precision == "float32":  # the pragma is what makes it so: without it, FMA
        bare = build(tmp_path / "fma", stored, compiler="arm-linux-gnueabihf-gcc",
                     flags=flags, strip_pragmas=True)  # fmt: skip
        fused, _ = run(bare, record[:20_000], qemu=True)
        assert not same_bits(fused, x86[:20_000])
        assert "vfma" in _disassembly(tmp_path / "fma", "arm-linux-gnueabihf-")
        assert "vfma" not in _disassembly(tmp_path / "arm", "arm-linux-gnueabihf-")


def _disassembly(folder, prefix: str) -> str:
    obj = folder / "ctrl.o"
    command = [tool(f"{prefix}gcc"), "-std=gnu99", "-O2", *ARMHF, "-c", "ctrl.c", "-o", str(obj)]
    subprocess.run(command, cwd=folder, check=True, capture_output=True)
    objdump = [tool(f"{prefix}objdump"), "-d", str(obj)]
    return subprocess.run(objdump, check=True, capture_output=True, text=True).stdout


def _relocations(folder, precision: str, flags, function: str) -> list[str]:
    """Helper functions the ``function`` of a bare-metal build calls (its relocations)."""
    stored = exported(precision).stored
    folder.mkdir(parents=True, exist_ok=True)
    write_sources(folder, stored, "ctrl")
    command = [tool("arm-none-eabi-gcc"), "-std=c99", "-O2", *WARNINGS[1:], *flags,
               "-ffunction-sections", "-c", "ctrl.c", "-o", "ctrl.o"]  # fmt: skip
    subprocess.run(command, cwd=folder, check=True, capture_output=True, text=True)
    objdump = [tool("arm-none-eabi-objdump"), "-r", "-j", f".text.{function}", "ctrl.o"]
    text = subprocess.run(objdump, cwd=folder, check=True, capture_output=True, text=True)
    return re.findall(r"R_ARM_\w+\s+(\S+)", text.stdout)


@pytest.mark.parametrize("precision", ["float32", "q31"])
def test_no_double_precision_helper_in_a_cortex_m4f_step(tmp_path, precision):
    for function in ["ctrl_step", *(["ctrl_step_q31"] if precision == "q31" else [])]:
        calls = _relocations(tmp_path / function, precision, CORTEX_M4F, function)
        assert not [c for c in calls if c.startswith("__aeabi_d")], calls
    # The test can fail: a double-precision step on the M4F does call them.
    calls = _relocations(tmp_path / "f64", "float64", CORTEX_M4F, "ctrl_step")
    assert any(c.startswith("__aeabi_d") for c in calls)


def test_the_q31_step_uses_no_floating_point_on_a_cortex_m0(tmp_path):
    calls = _relocations(tmp_path, "q31", CORTEX_M0, "ctrl_step_q31")
    assert not [c for c in calls if re.match(r"__aeabi_[fd]", c)], calls


def test_cpp_includes_the_header_and_links_two_exports(tmp_path):
    first, second = exported("float32").stored, exported("q31").stored
    write_sources(tmp_path, first, "boom_a")
    write_sources(tmp_path, second, "boom_b")
    (tmp_path / "main.cpp").write_text(
        '#include <cstdio>\n#include "boom_a.h"\n#include "boom_b.h"\n'
        "int main() {\n    boom_a_state a; boom_b_state b;\n"
        "    boom_a_init(&a); boom_b_init(&b);\n"
        "    for (int k = 0; k < 50; ++k) {\n"
        "        float x = 0.01f * static_cast<float>(k % 7);\n"
        '        std::printf("%.9g %.9g\\n", static_cast<double>(boom_a_step(&a, x)),\n'
        "                    static_cast<double>(boom_b_step(&b, x)));\n    }\n    return 0;\n}\n"
    )
    cc, cxx = tool("cc"), tool("c++")
    for name in ("boom_a", "boom_b"):
        subprocess.run([cc, "-std=c99", "-O2", "-c", f"{name}.c"], cwd=tmp_path, check=True)
    subprocess.run([cxx, "-std=c++11", "-Wall", "-Wextra", "-Werror", "main.cpp", "boom_a.o",
                    "boom_b.o", "-o", "both"], cwd=tmp_path, check=True)  # fmt: skip
    lines = subprocess.run(["./both"], cwd=tmp_path, capture_output=True, text=True).stdout
    a, b = ReferenceController(first), ReferenceController(second)
    for k, line in enumerate(lines.splitlines()):
        x = 0.01 * (k % 7)
        x32 = float(np.float32(np.float32(0.01) * np.float32(k % 7)))
        assert [float(v) for v in line.split()] == pytest.approx([a.step(x32), b.step(x32)],
                                                                 rel=1e-8), x  # fmt: skip


# q31 -------------------------------------------------------------------------------------


def _plain_rounding_residue(stored, record) -> int:
    """The earlier q31 arithmetic (round half up, no error feedback), written here again
    independently: where zero input leaves its output."""
    fixed = stored.fixed_point
    states = [[0, 0] for _ in fixed.coefficients]

    def node(value, frac):
        return max(-(2**31), min(2**31 - 1, (value + (1 << (frac - 1))) >> frac))

    y = 0
    for value in record:
        x = max(-(2**31), min(2**31 - 1, round(value / fixed.input_scale * 2.0**31)))
        for (b0, b1, b2, a1, a2), frac, s in zip(fixed.coefficients, fixed.fracs, states,
                                                 strict=True):  # fmt: skip
            y = node(b0 * x + (s[0] << frac), frac)
            s[0], s[1] = node(b1 * x - a1 * y + (s[1] << frac), frac), node(b2 * x - a2 * y, frac)
            x = y
    return abs(y)


def test_q31_zero_input_returns_to_within_the_stated_lsb():
    stored = exported("q31", saturation=None).stored
    residue = export_at("q31").report.zero_input_residue_lsb
    assert 1.0 <= residue < 1000
    rng = np.random.default_rng(5)
    excitation = rng.standard_normal(3000) * stored.input_range / 3
    controller = ReferenceController(stored)
    controller.run(excitation)
    codes = [controller.step_q31(0) for _ in range(20_000)]  # exact response ~e^-60
    assert max(abs(c) for c in codes[-2000:]) <= residue
    # Without error feedback the same excitation leaves the output stuck far above.
    stuck = _plain_rounding_residue(stored, np.concatenate([excitation, np.zeros(20_000)]))
    assert stuck > 5 * residue, (stuck, residue)
    header = exported("q31", saturation=None).files["fss.h"]
    assert f"|output| <= {residue:.0f} LSB" in header


# CMSIS-DSP -------------------------------------------------------------------------------


@pytest.mark.parametrize(("precision", "kind"), [("float32", "f32"), ("float64", "f64")])
def test_cmsis_dsp_computes_the_exported_cascade_bit_for_bit(precision, kind):
    dsp = pytest.importorskip("cmsisdsp")
    exported_ = exported(precision, saturation=None)
    stored = exported_.stored
    dtype = np.float32 if kind == "f32" else np.float64
    text = exported_.files["fss.c"]
    array = re.search(r"fss_cmsis_coefficients\[[^]]*\] = \{([^}]*)\}", text).group(1)
    coefficients = np.array([float(v.rstrip("f")) for v in array.replace("\n", "").split(",")],
                            dtype=dtype)  # fmt: skip
    instance = getattr(dsp, f"arm_biquad_cascade_df2T_instance_{kind}")()
    state = np.zeros(2 * stored.sections.n_sections, dtype=dtype)
    getattr(dsp, f"arm_biquad_cascade_df2T_init_{kind}")(
        instance, stored.sections.n_sections, coefficients, state
    )
    rng = np.random.default_rng(2)
    record = np.clip(rng.standard_normal(20_000) * 2.5, -9.9, 9.9).astype(dtype)
    # Blocks under 16 samples: PyPI's x86 build of cmsisdsp compiles its 16-sample unrolled
    # loop with reassociation (its products are summed across samples, not as CMSIS's C
    # source orders them); the per-sample loop is the source's order, as on a Cortex-M.
    step = getattr(dsp, f"arm_biquad_cascade_df2T_{kind}")
    theirs = np.concatenate([step(instance, record[i : i + 15]) for i in range(0, 20_000, 15)])
    ours = ReferenceController(stored).run(record.astype(float))
    assert same_bits(np.asarray(theirs, dtype=float), ours)


# MISRA C:2012 ----------------------------------------------------------------------------


@pytest.mark.parametrize("precision", PRECISIONS)
def test_every_remaining_misra_finding_is_a_listed_deviation(tmp_path, precision):
    cppcheck = tool("cppcheck")
    files = exported(precision, saturation=0.01, name="ctrl").files
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    result = subprocess.run([cppcheck, "--addon=misra", "-q", "--std=c99", "ctrl.c"],
                            cwd=tmp_path, capture_output=True, text=True)  # fmt: skip
    found = set(re.findall(r"\[misra-c2012-([\d.]+)\]", result.stderr))
    listed = set(re.findall(r"\* Rule (\d+\.\d+),", files["ctrl.h"]))
    assert found <= listed, (found - listed, result.stderr[:2000])
    # The add-on ran: the interface's external linkage is reported (and listed).
    assert "8.7" in found


# What the files say ----------------------------------------------------------------------


def test_the_test_vector_saturates_clips_and_recovers(tmp_path):
    stored = stored_at("float32")
    vector = export_at("float32").test_vector
    outputs = np.array([y for _, y in vector])
    assert np.sum(np.abs(outputs) == stored.limit) >= 3
    assert any(x == 1e30 for x, _ in vector)
    at_limit = np.flatnonzero(np.abs(outputs) == stored.limit)
    assert np.any(np.abs(outputs[at_limit[0] :]) < stored.limit)  # and comes off it
    files = export_at("float32").files
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    cc = tool("cc")
    subprocess.run([cc, "-std=c99", "fss.c", "fss_test.c", "-o", "check"], cwd=tmp_path,
                   check=True)  # fmt: skip
    assert subprocess.run(["./check"], cwd=tmp_path).returncode == 0
    assert "tracking anti-windup" in files["fss.h"] and 'extern "C"' in files["fss.h"]
    assert '#pragma GCC optimize ("fp-contract=off")' in files["fss.c"]


def test_export_of_a_loop_unstable_as_designed_is_refused_unless_forced(run_cli, tmp_path):
    status, out, err = run_cli("export", "--gain", "200", "--out", str(tmp_path / "x"))
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "unstable as designed" in err and "--force" in err
    assert not (tmp_path / "x").exists()
    status, _, err = run_cli("export", "--gain", "200", "--out", str(tmp_path / "x"), "--force")
    assert status == 0, err


def test_a_designed_controllers_export_names_its_design_file_and_hash(run_cli, tmp_path):
    import hashlib

    status, _, err = run_cli("export", "--controller", SHIPPED, "--out", str(tmp_path))
    assert status == 0, err
    digest = hashlib.sha256(open(SHIPPED, "rb").read()).hexdigest()
    header = (tmp_path / "fss.h").read_text()
    assert f"Designed controller file: {SHIPPED} (sha256 {digest})" in header


@pytest.mark.parametrize("precision", PRECISIONS)
def test_the_ctypes_state_is_the_whole_c_struct(precision):
    # The loaded controller's state buffer held only the states: every step wrote the fault
    # counts (and q31's kept bits) past its end, and the heap corruption crashed the
    # garbage collector later in the suite.
    from waveabsorb.export.c_code import c_sources
    from waveabsorb.export.compiled import CompiledController

    stored = exported(precision).stored
    compiled = CompiledController(c_sources(stored, "ctrl", []), precision)
    try:
        record = hostile_record(stored.input_range, samples=4000)
        controller = ReferenceController(stored)
        ours = [compiled.step(float(x)) for x in record]
        assert same_bits(np.array(ours), controller.run(record))
        state = compiled._state
        counts = [state.nonfinite_inputs, state.clipped_inputs, state.saturated_outputs]
        assert counts == controller.faults and min(counts) > 0
    finally:
        compiled.close()


def test_the_header_names_the_delay_the_loop_verdict_assumed(run_cli, tmp_path):
    status, _, err = run_cli("export", "--delay-s", "0.002", "--out", str(tmp_path))
    assert status == 0, err
    assert "computation delay of 0.002 s" in (tmp_path / "fss.h").read_text()
    status, _, err = run_cli("export", "--out", str(tmp_path / "none"))
    assert status == 0 and "computation delay" not in (tmp_path / "none" / "fss.h").read_text()
