"""The bad-input campaign, as a table: every class of failure found by trying the program as
a hostile user would, each example with what it must give now — one line on stderr, exit
status 2 (or a correct result where the input is legitimate), nothing written. Each command
runs as a real process (the console's streams, signals and exit codes are part of what is
tested), with its address space limited to 1 GiB and its processor time to a budget: a
command that needed more memory or did more work would fail its test.

No test here bounds wall-clock time, which depends on what else the machine runs (a busy
2-core laptop failed a 10-s limit that the same work met alone). Work is bounded by the
process's own CPU seconds (``RLIMIT_CPU``), which other processes do not inflate."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

FSS = """[beam]
name = "fss"
youngs_modulus_pa = 71e9
second_moment_m4 = 8.46825e-12
mass_per_length_kg_m = 0.112014
element_lengths_m = [0.0635, 0.0635, 0.0635, 0.0635, 0.0635, 0.0635, 0.0635, 0.14478]
damping_ratio = 0.0036
{extra}
[[beam.lumped_masses]]
node = 7
mass_kg = 0.4672
rotary_inertia_kg_m2 = 2.0436e-4

[beam.patch]
start_node = 0
end_node = 1
"""


def config(tmp_path: Path, text: str, name: str = "beam.toml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def fss_with(tmp_path: Path, **replace: str) -> str:
    """The FSS beam with some lines replaced (key → its new TOML line) or added."""
    text = FSS.format(extra="")
    for key, line in replace.items():
        lines = text.splitlines()
        hits = [i for i, x in enumerate(lines) if x.startswith(f"{key} =")]
        if hits:
            lines[hits[0]] = line
        else:
            lines.insert(2, line)
        text = "\n".join(lines) + "\n"
    return config(tmp_path, text)


MEMORY_LIMIT = 1 << 30  # bytes of address space (stricter than resident memory)
CPU_LIMIT_S = 60
"""Processor seconds a command may use: a work bound, about 20× what the heaviest command
here needs (the 2-million-row identify, ~3 s); a command past it is killed by SIGXCPU."""
REFUSAL_CPU_S = 10
"""Processor seconds for a refusal: start-up and validation take under 1 s, so a command
that began the oversized work before refusing it would be killed instead."""
HANG_GUARD_S = 900
"""Not a time limit on the work (that is the CPU budget): a guard that turns a process
stuck waiting on something into a failed test instead of a stuck suite."""


def limits(cpu_s: int = CPU_LIMIT_S):
    """A ``preexec_fn`` limiting the child's address space and processor time."""

    def apply() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_s, cpu_s))

    return apply


def run(*args: str, cwd: Path | None = None, cpu_s: int = CPU_LIMIT_S, stdin: str | None = None):
    """The console script as a process within 1 GiB and ``cpu_s`` processor seconds:
    (status, stdout, stderr)."""
    result = subprocess.run(
        [sys.executable, "-m", "waveabsorb", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=HANG_GUARD_S,
        input=stdin,
        check=False,
        preexec_fn=limits(cpu_s),
    )
    return result.returncode, result.stdout, result.stderr


INSIDE_THE_RUNS_CPU_S = 1.5
"""Processor seconds after which ``experiment`` is inside its runs."""


def cpu_seconds(pid: int) -> float:
    """Processor time (user + system, s) a running process has used so far (Linux)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def assert_refused(status: int, out: str, err: str, *fragments: str) -> None:
    assert status == 2, (status, err)
    assert out == "", out
    assert err.startswith("waveabsorb: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and "\x1b" not in err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


# Crashes ------------------------------------------------------------------------------------


def test_deeply_nested_toml_is_refused(tmp_path):
    path = config(tmp_path, "a = " + "[" * 3000 + "]" * 3000 + "\n")
    assert_refused(*run("modes", path), "nested too deeply")


@pytest.mark.parametrize("rate", ["1e9", "100000"])
def test_experiment_sample_rate_out_of_range_is_refused(tmp_path, rate):
    path = config(
        tmp_path, FSS.format(extra="") + f"[experiment.hardware]\nsample_rate_hz = {rate}\n"
    )
    status, out, err = run("experiment", path, "--json", cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "sample_rate_hz")


def test_identify_two_million_rows_with_a_high_pass_is_bounded(tmp_path):
    import numpy as np

    t = np.arange(2_000_000) / 1000.0
    x = np.exp(-0.0002 * t) * np.cos(2 * np.pi * t) + 0.3 * np.cos(2 * np.pi * 17 * t) * np.exp(
        -0.005 * t
    )
    path = tmp_path / "big.csv"
    np.savetxt(path, np.column_stack([t, x]), delimiter=",", fmt="%.6f")
    status, out, err = run("identify", str(path), "--highpass-hz", "3", "--json")
    assert status == 0, err  # within 1 GiB and CPU_LIMIT_S: the filter is not quadratic
    assert json.loads(out)["samples"] > 1_990_000


# Bugs -----------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["modes", "loop", "design", "exact", "simulate"])
def test_one_element_beam(tmp_path, command):
    path = fss_with(tmp_path, element_lengths_m="element_lengths_m = [0.5]")
    path = config(
        tmp_path, Path(path).read_text().split("[[beam.lumped_masses]]")[0] + "[beam.patch]\n"
    )
    status, out, err = run(command, path, "--json")
    assert status == 0, err
    json.loads(out)


# Silent wrong answers ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("line", "fragment"),
    [
        ("youngs_modulus_pa = true", "beam.youngs_modulus_pa"),
        ('youngs_modulus_pa = "71e9"', "beam.youngs_modulus_pa"),
        ("youngs_modulus_pa = 1e300", "EI"),
        ("mass_per_length_kg_m = 1e-300", "ρA"),
        ("element_lengths_m = [1e-4, 1.0]", "longest element"),
        ("damping_ratio = true", "beam.damping_ratio"),
        ('name = "\\u001b[31mred"', "control characters"),
        ("elements_per = 3", "beam.elements_per"),
    ],
)
def test_values_that_would_be_silently_wrong_are_refused(tmp_path, line, fragment):
    key = line.split(" =")[0]
    assert_refused(*run("loop", fss_with(tmp_path, **{key: line}), "--json"), fragment)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("loop", "--law", "sqrt", "--zeros", "-1"), "--zeros"),
        (("loop", "--law", "rational"), "--poles"),
        (("loop", "--gain", "nan"), "--gain"),
        (("loop", "--ts", "1"), "--ts"),
        (("loop", "--ts", "1e-12"), "--ts"),
    ],
)
def test_options_that_would_be_ignored_or_wrong_are_refused(args, fragment):
    assert_refused(*run(*args, "--json"), fragment)


def test_a_soft_clamped_beam_has_no_rigid_mode(tmp_path):
    # Elements from 1 mm to 1 m (the largest ratio accepted): mode 1 is 1e-9 of the top mode,
    # far below any fraction-of-the-highest threshold, yet elastic.
    lengths = ", ".join(["0.001"] * 4 + ["1.0"] * 4)
    path = fss_with(tmp_path, element_lengths_m=f"element_lengths_m = [{lengths}]")
    status, out, err = run("loop", path, "--continuous", "--json")
    assert status == 0, err
    document = json.loads(out)
    assert document["rigid_modes"] == []
    assert all(m["frequency_hz"] is not None and m["frequency_hz"] > 0 for m in document["modes"])


# Output hygiene -----------------------------------------------------------------------------


def test_empty_output_folder_is_refused(tmp_path):
    status, out, err = run("run", "--out", "", "--json", cwd=tmp_path)
    assert_refused(status, out, err, "empty")
    assert list(tmp_path.iterdir()) == []


def test_native_chatter_on_stdout_goes_to_stderr_under_json():
    code = (
        "import os\n"
        "from waveabsorb.cli.common import json_stdout, print_json\n"
        "with json_stdout(True):\n"
        "    os.write(1, b' ** On entry to DLASCL parameter number  4 had an illegal value\\n')\n"
        "    print('a stray print')\n"
        "    print_json({'ok': 1})\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert json.loads(result.stdout) == {"ok": 1}
    assert "DLASCL" in result.stderr and "a stray print" in result.stderr


def test_quick_start_runs_twice(tmp_path):
    first = run("run", cwd=tmp_path)
    second = run("run", cwd=tmp_path)
    assert first[0] == 0 and second[0] == 0, second[2]
    names = sorted(p.name for p in (tmp_path / "waveabsorb-out").iterdir())
    assert names == [
        ".waveabsorb-manifest.json", "approximation.svg", "bode.svg", "forced_response.svg",
        "gain_sweep.svg", "report.html", "report.json",
    ]  # fmt: skip


def test_a_folder_in_the_way_is_never_replaced(tmp_path):
    (tmp_path / "out" / "bode.svg").mkdir(parents=True)
    (tmp_path / "out" / "bode.svg" / "keep.txt").write_text("mine")
    assert_refused(*run("run", "--out", str(tmp_path / "out"), "--force"), "bode.svg")
    assert (tmp_path / "out" / "bode.svg" / "keep.txt").read_text() == "mine"


def test_a_failure_while_staging_leaves_nothing(tmp_path):
    from waveabsorb.report.files import write_outputs

    class Broken:
        """Content that cannot be written (like a disk that fills up)."""

    folder = tmp_path / "new"
    with pytest.raises(TypeError):
        write_outputs(folder, {"a.png": b"1", "b.png": Broken()}, force=False)
    assert not folder.exists()
    existing = tmp_path / "old"
    write_outputs(existing, {"a.png": b"first"}, force=False)
    with pytest.raises(TypeError):
        write_outputs(existing, {"a.png": b"second", "b.png": Broken()}, force=False)
    assert sorted(p.name for p in existing.iterdir()) == [".waveabsorb-manifest.json", "a.png"]
    assert (existing / "a.png").read_bytes() == b"first"


def test_a_failure_while_moving_into_place_restores_the_old_files(tmp_path, monkeypatch):
    from waveabsorb.report import files

    folder = tmp_path / "out"
    files.write_outputs(folder, {"a.png": b"old a", "b.png": b"old b"}, force=False)
    real = os.replace
    calls = []

    def failing(src, dst):
        calls.append(dst)
        if len(calls) == 4:  # a moved to backup, new a in place, b to backup, then fail
            raise OSError(28, "No space left on device", str(dst))
        return real(src, dst)

    monkeypatch.setattr(files.os, "replace", failing)
    with pytest.raises(OSError):
        files.write_outputs(folder, {"a.png": b"new a", "b.png": b"new b"}, force=False)
    monkeypatch.setattr(files.os, "replace", real)
    assert (folder / "a.png").read_bytes() == b"old a"
    assert (folder / "b.png").read_bytes() == b"old b"
    assert not any(p.name.startswith(".waveabsorb-staging") for p in folder.iterdir())


def test_an_unwritable_output_names_the_target(tmp_path):
    (tmp_path / "file").write_text("x")
    target = tmp_path / "file" / "out.csv"  # a path below a file
    status, out, err = run("simulate", "--csv", str(target))
    assert_refused(status, out, err, str(target))
    assert ".tmp" not in err


# Resources ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("exact", "--count", "500"), "--count"),
        (("approximation", "--order", "10000000"), "--order"),
        (("simulate", "--disturbance-hz", "1e-6"), "samples"),
        (("modes", "--count", "100000"), "--count"),
    ],
)
def test_oversized_requests_are_refused_quickly(args, fragment):
    assert_refused(*run(*args, "--json", cpu_s=REFUSAL_CPU_S), fragment)


def test_a_million_element_beam_is_refused_quickly(tmp_path):
    path = fss_with(tmp_path, element_lengths_m="length_m = 1.0\nelements = 1000000")
    path = config(
        tmp_path, Path(path).read_text().split("[[beam.lumped_masses]]")[0] + "[beam.patch]\n"
    )
    assert_refused(*run("modes", path, "--json", cpu_s=REFUSAL_CPU_S), "beam.elements")


# Messages ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("loop", "--band", "1e-300:1e300"), "--band"),
        (("design", "--fmin-hz", "1e-300"), "--fmin-hz"),
        (("loop", "--cutoff", "1e-300"), "--cutoff"),
    ],
)
def test_messages_name_the_culprit_as_typed(args, fragment):
    assert_refused(*run(*args, "--json"), fragment)


def test_config_from_standard_input():
    preset = run("preset", "fss")[1]
    for path in ("-", "/dev/stdin"):
        status, out, err = run("modes", path, "--json", stdin=preset)
        assert status == 0, err
        assert len(json.loads(out)["frequencies_hz"]) == 16


def test_control_characters_in_a_file_name_are_escaped(tmp_path):
    status, out, err = run("modes", str(tmp_path / "x\x1b[2Jy.toml"))
    assert_refused(status, out, err, "\\x1b")


def test_a_newline_in_a_value_does_not_split_the_message(tmp_path):
    path = fss_with(tmp_path, name='name = "two\\nlines"')
    assert_refused(*run("modes", path), "beam.name", "\\n")


# Interrupts --------------------------------------------------------------------------------


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupt_leaves_no_output(tmp_path, signum, status):
    out = tmp_path / "figures"
    process = subprocess.Popen(
        [sys.executable, "-m", "waveabsorb", "experiment", "--out", str(out), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=limits(),
    )
    # Inside the runs: past start-up (~0.7 processor seconds) and before the end (~3 s),
    # measured in the child's own processor time, which a busy machine does not stretch.
    while process.poll() is None and cpu_seconds(process.pid) < INSIDE_THE_RUNS_CPU_S:
        time.sleep(0.02)
    assert process.poll() is None, "the command ended before the signal"
    process.send_signal(signum)
    stdout, stderr = process.communicate(timeout=HANG_GUARD_S)
    assert process.returncode == status, stderr
    assert stdout == ""
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert not out.exists()


# Second campaign (an independent hostile run against the reshaped program) --------------


def test_a_device_or_a_link_is_never_replaced(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    link = tmp_path / "link.csv"
    link.symlink_to(tmp_path / "missing" / "x.csv")
    for target in (fifo, link, Path("/dev/null")):
        status, out, err = run("simulate", "--csv", str(target), "--force")
        assert_refused(status, out, err, "not replaced")
    assert fifo.is_fifo() and link.is_symlink()


def test_an_output_folder_with_a_foreign_manifest_is_refused(tmp_path):
    (tmp_path / "a" / ".waveabsorb-manifest.json").mkdir(parents=True)
    assert_refused(*run("run", "--out", str(tmp_path / "a")), "not replaced")
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == [".waveabsorb-manifest.json"]
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / ".waveabsorb-manifest.json").write_text('{"mine": true}')
    assert_refused(*run("run", "--out", str(tmp_path / "b"), "--force"), "manifest")
    assert (tmp_path / "b" / ".waveabsorb-manifest.json").read_text() == '{"mine": true}'


def test_a_one_bit_adc_and_a_broken_pipe(tmp_path):
    path = config(tmp_path, FSS.format(extra="") + "[experiment.hardware]\nadc_bits = 1\n")
    status, out, err = run("experiment", path, "--json")
    assert status == 0 and "internal error" not in err, err
    json.loads(out)  # a one-bit A/D is a poor sensor, not a crash
    pipe = subprocess.run(
        f"{sys.executable} -m waveabsorb run --out {tmp_path / 'o'} | head -c 10",
        shell=True, capture_output=True, text=True,
    )  # fmt: skip
    assert pipe.stderr == "", pipe.stderr


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("loop", "--law", "rational", "--zeros=-1e300", "--poles=-1"), "--zeros"),
        (("loop", "--gain-sweep", "0:20:10000", "--order", "64"), "--gain-sweep"),
        (("exact", "--count", "100", "--gain", "1"), "--count"),
    ],
)
def test_absurd_roots_and_unbounded_work_are_refused(args, fragment):
    assert_refused(*run(*args, "--json", cpu_s=REFUSAL_CPU_S), fragment)


def test_an_unresolvable_sampled_pole_is_not_called_undamped():
    # At T = 3 s the top modes decay by hundreds of orders within one sample: their z ≈ 0
    # has no angle to read. They are reported as not computable, never as ζ = 0.
    status, out, err = run("loop", "--ts", "3", "--cutoff", "0.5", "--json")
    assert status == 0, err
    top = json.loads(out)["modes"][-1]
    assert top["damping_ratio"] is None and top["frequency_hz"] is None


@pytest.mark.parametrize(
    "line",
    [
        "noise_bandwidth_hz = 0.0001",
        "adc_range_v = 1e-300",
        "amplifier_gain = 1e300",
        "sensor_gain_rad_per_v = 1e300",
        "sample_rate_hz = 10000",
    ],
)
def test_hardware_out_of_range_is_refused(tmp_path, line):
    path = config(tmp_path, FSS.format(extra="") + f"[experiment.hardware]\n{line}\n")
    status, out, err = run("experiment", path, "--json", cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, line.split(" =")[0])


def test_identify_is_scale_free_and_refuses_absurd_lines(tmp_path):
    import numpy as np

    t = np.arange(0.0, 30.0, 0.01)
    x = np.exp(-0.004 * 2 * np.pi * t) * np.cos(2 * np.pi * t)
    results = []
    for scale in (1e-200, 1.0, 1e200):
        path = tmp_path / f"d{scale:g}.csv"
        path.write_text("\n".join(f"{a:.6f},{scale * b:.9e}" for a, b in zip(t, x, strict=True)))
        status, out, err = run("identify", str(path), "--json")
        assert status == 0 and err == "", err
        results.append(json.loads(out)["damping_ratio_envelope"])
    assert max(results) - min(results) < 1e-9
    wide = tmp_path / "wide.csv"
    wide.write_text("0,1," + ",".join(["1"] * 5000) + "\n")
    assert_refused(*run("identify", str(wide)), "characters")
