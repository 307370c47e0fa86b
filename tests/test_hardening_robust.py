"""The bad-input campaign against ``waveabsorb robust`` (issue 24): every finding as a test
that failed before the fix. As in :mod:`tests.test_hardening`, each command runs as a real
process within 1 GiB of address space and a budget of processor seconds (never a
wall-clock limit); a full disk is a real one (a 64 KiB tmpfs, where this machine lets the
test mount one) or a file-size limit (``RLIMIT_FSIZE``: a write past it fails with EFBIG;
Python ignores the SIGXFSZ that comes with it)."""

from __future__ import annotations

import hashlib
import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.test_hardening import (
    CPU_LIMIT_S,
    HANG_GUARD_S,
    MEMORY_LIMIT,
    REFUSAL_CPU_S,
    assert_refused,
    run,
)

SERIAL = ("--scheduler", "serial")
ARENAS = {"MALLOC_ARENA_MAX": "2"}
"""glibc reserves 64 MB of address space for each thread's malloc arena; pyarrow's and the
BLAS's thread pools reserve more than the 1 GiB limit that way, without using a page of it
(a 400-design study peaks at ~320 MB resident). Two arenas keep the limit a bound on
memory, not on reservations (the code before this campaign needed the same)."""
NUMPY_REPRS = ("np.float", "np.int", "array(", "dtype=")


def robust(*args: str, cpu_s: int = CPU_LIMIT_S, fsize: int | None = None):
    """``waveabsorb robust ARGS`` as a process: (status, stdout, stderr); ``fsize`` limits
    the size of every file it writes (bytes)."""

    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_s, cpu_s))
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    result = subprocess.run(
        [sys.executable, "-m", "waveabsorb", "robust", *args], capture_output=True, text=True,
        timeout=HANG_GUARD_S, check=False, preexec_fn=apply, env=os.environ | ARENAS,
    )  # fmt: skip
    for stream in (result.stdout, result.stderr):
        assert not any(r in stream for r in NUMPY_REPRS), stream  # plain numbers only
        assert "Traceback" not in stream and "invalid literal" not in stream, stream
    return result.returncode, result.stdout, result.stderr


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file below ``folder`` (relative name → bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# Answers to a different question ------------------------------------------------------------


@pytest.mark.parametrize(
    "args",
    [
        ("--vary", "gain=0.5:1", "--vary", "gain=1:2"),
        ("--vary", "gain=1:2", "--vary", "youngs_modulus_pa=±5%", "--vary", "gain=±5%"),
        ("--grid", "gain=0.5:1:2", "--grid", "gain=1:2:2"),
    ],
    ids=["vary", "vary-among-others", "grid"],
)
def test_a_parameter_given_twice_is_refused(tmp_path, args):
    # Before: the later spec silently replaced the earlier (one axis, one range, dropped).
    status, out, err = robust(*args, *SERIAL, "--out", str(tmp_path / "o"), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "gain is given twice", args[0])
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (("--vary", "gain=1:2"), "--vary"),
        (("--samples", "5"), "--samples"),
        (("--sampling", "sobol"), "--sampling"),
        (("--seed", "3"), "--seed"),
        (("--vary", "youngs_modulus_pa=±5%", "--samples", "7"), "--vary, --samples"),
    ],
)
def test_a_design_map_refuses_the_sampling_options(tmp_path, extra, named):
    # Before: --grid silently ignored --vary and --samples (a map of other parameters).
    status, out, err = robust(
        "--grid", "gain=1:12:3", *extra, *SERIAL, "--out", str(tmp_path / "o"),
        cpu_s=REFUSAL_CPU_S,
    )  # fmt: skip
    assert_refused(status, out, err, "--grid", named)
    assert not (tmp_path / "o").exists()


# Resume: only this study's own parts ---------------------------------------------------------

STUDY = ("--vary", "gain=1:12", "--samples", "400", "--chunk", "10", *SERIAL, "--json")
"""A study whose 40 parts (10 rows, ~16 KB each) are far smaller than its samples.parquet
(400 rows, ~150 KB): under a 64 KiB file-size limit every part is written, and the study
stops where the results are consolidated, unfinished — as a kill would leave it."""
PART_SIZE_LIMIT = 64 * 1024


@pytest.fixture(scope="module")
def unfinished(tmp_path_factory):
    folder = tmp_path_factory.mktemp("unfinished") / "study"
    status, out, err = robust(*STUDY, "--out", str(folder), fsize=PART_SIZE_LIMIT)
    assert status == 2 and out == "" and err.count("\n") == 1, err
    assert str(folder / "parts" / "samples.parquet") in err and "File too large" in err
    assert "40 finished chunks are kept" in err
    assert not (folder / "study.json").exists() and not (folder / "samples.parquet").exists()
    return folder


@pytest.fixture(scope="module")
def fresh_result(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fresh") / "study"
    status, out, err = robust(*STUDY, "--out", str(folder))
    assert status == 0, err
    return json.loads(out), (folder / "samples.parquet").read_bytes()


def copy_of(unfinished: Path, tmp_path: Path) -> Path:
    target = tmp_path / "study"
    shutil.copytree(unfinished, target)
    return target


def test_the_study_record_holds_the_version_and_every_parts_checksum(unfinished):
    record = json.loads((unfinished / "parts" / "study.json").read_text())
    assert record["version"] and record["fingerprint"]
    assert record["description"]["seed"] == 0 and record["description"]["chunk"] == 10
    assert record["description"]["uncertain"] == [
        {"name": "gain", "kind": "uniform", "first": 1.0, "second": 12.0}
    ]
    journal = [json.loads(line) for line in (unfinished / "parts" / "journal.jsonl").open()]
    assert sorted(e["part"] for e in journal) == list(range(40))
    for entry in journal:
        path = unfinished / "parts" / f"part-{entry['part']:06d}.parquet"
        assert entry["rows"] == 10 and entry["sha256"] == sha256(path)


def test_an_untouched_unfinished_study_resumes_to_the_fresh_result(unfinished, tmp_path,
                                                                   fresh_result):  # fmt: skip
    folder = copy_of(unfinished, tmp_path)
    status, out, err = robust(*STUDY, "--out", str(folder), "--resume")
    assert status == 0, err
    document, samples = fresh_result
    assert (folder / "samples.parquet").read_bytes() == samples
    assert json.loads(out)["probability_unstable"] == document["probability_unstable"]
    record = json.loads((folder / "study.json").read_text())
    assert record["samples"] == {"rows": 400, "sha256": sha256(folder / "samples.parquet")}
    assert len(record["parts"]) == 40 and not (folder / "parts").exists()


def test_a_kill_while_a_part_is_recorded_loses_nothing(unfinished, tmp_path, fresh_result):
    # Killed while appending the last part's journal line: the line is cut short and the
    # part is still under its temporary name. The resume drops both and computes it again.
    folder = copy_of(unfinished, tmp_path)
    parts = folder / "parts"
    lines = (parts / "journal.jsonl").read_text().splitlines(keepends=True)
    name = f"part-{json.loads(lines[-1])['part']:06d}.parquet"
    os.replace(parts / name, parts / f".{name}.tmp")
    (parts / "journal.jsonl").write_text("".join(lines[:-1]) + lines[-1][:20])
    status, _, err = robust(*STUDY, "--out", str(folder), "--resume")
    assert status == 0, err
    assert (folder / "samples.parquet").read_bytes() == fresh_result[1]


def _swap(parts: Path) -> str:
    # A part of the same study, with the right columns, in another's place: before, the
    # resume used it as it was (a tampered part gave P(unstable) = 1 and exit 0).
    shutil.copy(parts / "part-000000.parquet", parts / "part-000007.parquet")
    return "part-000007.parquet"


def _garbage(parts: Path) -> str:
    (parts / "part-000003.parquet").write_bytes(b"not parquet at all")
    return "part-000003.parquet"


def _truncated(parts: Path) -> str:
    data = (parts / "part-000005.parquet").read_bytes()
    (parts / "part-000005.parquet").write_bytes(data[: len(data) // 2])
    return "part-000005.parquet"


def _unrecorded_name(parts: Path) -> str:
    shutil.copy(parts / "part-000001.parquet", parts / "part-abc.parquet")  # int('abc')
    return "part-abc.parquet"


def _beyond_the_study(parts: Path) -> str:
    shutil.copy(parts / "part-000001.parquet", parts / "part-000999.parquet")
    return "part-000999.parquet"


def _journal_line(parts: Path) -> str:
    lines = (parts / "journal.jsonl").read_text().splitlines(keepends=True)
    lines[4] = '{"part": 4, "rows": 10, "sha256": "0"}\n'
    (parts / "journal.jsonl").write_text("".join(lines))
    return "journal.jsonl"


@pytest.mark.parametrize(
    "damage",
    [_swap, _garbage, _truncated, _unrecorded_name, _beyond_the_study, _journal_line],
)
def test_resume_refuses_a_part_it_did_not_write_before_any_work(unfinished, tmp_path, damage):
    folder = copy_of(unfinished, tmp_path)
    named = damage(folder / "parts")
    before = snapshot(folder)
    # An unreachable scheduler: the parts are checked before the work is even sent anywhere.
    # (--scheduler once: a second one is refused as given twice.)
    unreachable = tuple("tcp://127.0.0.1:9" if a == "serial" else a for a in STUDY)
    status, out, err = robust(*unreachable, "--out", str(folder), "--resume",
                              cpu_s=REFUSAL_CPU_S)  # fmt: skip
    assert_refused(status, out, err, "--resume", str(folder / "parts" / named))
    assert "pyarrow" not in err.lower() and "arrow" not in err.lower()
    assert snapshot(folder) == before  # nothing changed, nothing removed


def test_resume_refuses_a_study_of_another_version(unfinished, tmp_path):
    folder = copy_of(unfinished, tmp_path)
    record = json.loads((folder / "parts" / "study.json").read_text())
    record["version"] = "0.0.1"
    record["fingerprint"] = "0" * 64
    (folder / "parts" / "study.json").write_text(json.dumps(record))
    status, out, err = robust(*STUDY, "--out", str(folder), "--resume", cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, "different study", "0.0.1")


# Results lost ---------------------------------------------------------------------------------

SMALL = ("--vary", "gain=1:12", "--samples", "20", "--chunk", "10", *SERIAL)


@pytest.fixture(scope="module")
def complete(tmp_path_factory):
    folder = tmp_path_factory.mktemp("complete") / "study"
    status, _, err = robust(*SMALL, "--out", str(folder))
    assert status == 0, err
    return folder


@pytest.mark.parametrize("scheduler", ["tcp://127.0.0.1:9", "proccesses"])
def test_force_with_a_bad_scheduler_keeps_the_previous_study(complete, tmp_path, scheduler):
    # Before: --force deleted samples.parquet, then the scheduler could not be reached.
    folder = tmp_path / "study"
    shutil.copytree(complete, folder)
    before = snapshot(folder)
    status, out, err = robust("--vary", "gain=2:3", "--samples", "30", "--scheduler", scheduler,
                              "--out", str(folder), "--force", cpu_s=REFUSAL_CPU_S)  # fmt: skip
    assert_refused(status, out, err, "--scheduler")
    assert snapshot(folder) == before


@pytest.mark.parametrize("scheduler", ["tcp://127.0.0.1:9", "proccesses"])
def test_a_failed_start_leaves_nothing(tmp_path, scheduler):
    # Before: study.json and parts/ were left behind.
    status, out, err = robust("--vary", "gain=1:2", "--samples", "4", "--scheduler", scheduler,
                              "--out", str(tmp_path / "new"), cpu_s=REFUSAL_CPU_S)  # fmt: skip
    assert_refused(status, out, err, "--scheduler")
    assert not (tmp_path / "new").exists()
    (tmp_path / "empty").mkdir()
    status, out, err = robust("--vary", "gain=1:2", "--samples", "4", "--scheduler", scheduler,
                              "--out", str(tmp_path / "empty"), cpu_s=REFUSAL_CPU_S)  # fmt: skip
    assert_refused(status, out, err, "--scheduler")
    assert list((tmp_path / "empty").iterdir()) == []


def test_resume_on_a_new_folder_is_refused_and_leaves_nothing(tmp_path):
    # Before: an empty folder was left.
    status, out, err = robust(*SMALL, "--out", str(tmp_path / "new"), "--resume",
                              cpu_s=REFUSAL_CPU_S)  # fmt: skip
    assert_refused(status, out, err, "--resume", "no campaign to resume")
    assert not (tmp_path / "new").exists()


def test_a_full_disk_names_the_file_and_keeps_the_previous_study(complete, tmp_path):
    # Before: the old samples.parquet was gone and a result-less study.json was left.
    folder = tmp_path / "study"
    shutil.copytree(complete, folder)
    before = snapshot(folder)
    status, out, err = robust(*STUDY, "--out", str(folder), "--force", fsize=PART_SIZE_LIMIT)
    assert_refused(status, out, err, str(folder / "parts" / "samples.parquet"), "File too large")
    after = snapshot(folder)
    assert {k: v for k, v in after.items() if not k.startswith("parts")} == before
    assert all(after.values())  # no empty file anywhere


def test_a_full_disk_at_the_first_part_leaves_nothing(tmp_path):
    status, out, err = robust(*SMALL, "--out", str(tmp_path / "new"), fsize=4096)
    assert_refused(status, out, err, str(tmp_path / "new"), "File too large")
    assert not (tmp_path / "new").exists()


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KiB tmpfs (a disk that really fills up), where this process may mount one."""
    mount = tmp_path / "disk"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                          capture_output=True, check=False)  # fmt: skip
    if made.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root); the RLIMIT_FSIZE tests stand in")
    yield mount
    subprocess.run(["umount", str(mount)], check=False)


def test_a_disk_that_fills_up_names_the_file_and_the_study_resumes(small_disk):
    folder = small_disk / "study"
    status, out, err = robust(*STUDY, "--out", str(folder))
    assert_refused(status, out, err, str(folder / "parts"), "No space left on device", "--resume")
    assert not (folder / "study.json").exists()
    assert all(p.stat().st_size > 0 for p in folder.rglob("*") if p.is_file())
    subprocess.run(["mount", "-o", "remount,size=8m", str(small_disk)], check=True)
    status, out, err = robust(*STUDY, "--out", str(folder), "--resume")
    assert status == 0, err
    assert json.loads(out)["samples"] == 400


# Hangs ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (("--samples", "2", "--vary", "delay_s=50:100"), ("--vary delay_s", "100 sampling")),
        (("--samples", "2", "--vary", "delay_s=5:6"), ("--vary delay_s", "600 sampling")),
        (("--vary", "ts_s=0.001:0.01", "--vary", "delay_s=0:0.5"), ("delay_s", "500 sampling")),
        (("--grid", "delay_s=0:50:2"), ("--grid delay_s", "100 sampling")),
        (("--vary", "ts_s=1:1e300"), ("--vary ts_s", "3.14159e+06")),
        (("--vary", "gain=1:1e300"), ("--vary gain", "1e+09")),
        (("--vary", "cutoff_rad_s=1:1e300"), ("--vary cutoff_rad_s", "1e+09")),
        (("--vary", "gain=1:2", "--samples", "1000000", "--chunk", "1"), ("--chunk", "20000")),
        (("--vary", "gain=1:2", "--samples", "100000000"), ("--samples", "1000000")),
    ],
)
def test_unbounded_work_is_refused_quickly(tmp_path, args, fragments):
    # Before: two designs with a 5 s delay (500 samples at 100 Hz) took 45 s; 50 s, minutes.
    status, out, err = robust(*args, *SERIAL, "--out", str(tmp_path / "o"), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, *fragments)
    assert not (tmp_path / "o").exists()


def test_a_delay_within_the_bound_is_evaluated(tmp_path):
    status, out, err = robust("--vary", "delay_s=0:0.5", "--samples", "4", *SERIAL, "--json",
                              "--out", str(tmp_path / "o"))  # fmt: skip
    assert status == 0, err
    assert json.loads(out)["valid"] == 4


# Reported but unsafe --------------------------------------------------------------------------


def test_a_study_whose_designs_all_fail_is_an_error(tmp_path):
    # Before: exit 0 with "0 of 4 designs evaluated; P(unstable) = nan".
    status, out, err = robust("--vary", "youngs_modulus_pa=1e-300:1e300", "--samples", "4",
                              *SERIAL, "--out", str(tmp_path / "o"))  # fmt: skip
    assert_refused(status, out, err, "--vary", "none of the 4 designs", "EI")
    assert not (tmp_path / "o").exists()


def test_the_summary_says_how_many_designs_could_not_be_built(tmp_path):
    args = ("--vary", "ts_s=0.005:0.2", "--samples", "20", *SERIAL)
    status, out, err = robust(*args, "--out", str(tmp_path / "text"))
    assert status == 0, err
    first, second = out.splitlines()[:2]
    valid = int(first.split(" of ")[0])
    assert 0 < valid < 20
    assert second.startswith(f"{20 - valid} designs could not be built"), second
    assert "Nyquist" in second
    status, out, err = robust(*args, "--json", "--out", str(tmp_path / "json"))
    document = json.loads(out)
    assert sum(document["invalid_reasons"].values()) <= 20 - document["valid"]
    assert document["invalid_reasons"]


# Messages --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment", "absent"),
    [
        (("--grid", "gain=0:1"), "--grid gain", "--vary"),
        (("--grid", "gain=1:2:1"), "--grid gain: COUNT", "--vary"),
        (("--grid", "bogus=1:2:3"), "--grid: unknown parameter 'bogus'", "--vary"),
        (("--vary", "cutoff_rad_s=0:1"), "--vary cutoff_rad_s=0:1", "--cutoff"),
        (("--grid", "cutoff_rad_s=0:1:3"), "--grid cutoff_rad_s=0:1", "--cutoff"),
        (("--vary", "gain=1:2", "--chunk", "1", "--samples", "30000"), "--chunk 1", "chunk_size"),
    ],
)
def test_messages_name_the_option_and_the_parameter_as_typed(tmp_path, args, fragment, absent):
    status, out, err = robust(*args, *SERIAL, "--out", str(tmp_path / "o"), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, fragment)
    assert absent not in err, err


def test_numbers_are_plain_in_what_robust_prints(tmp_path):
    # The worst design and the counts, as text: no np.float64(...) (robust() checks).
    status, out, err = robust("--vary", "gain=0.5:12", "--vary", "youngs_modulus_pa=±5%",
                              "--samples", "12", *SERIAL, "--out", str(tmp_path))  # fmt: skip
    assert status == 0, err
    assert "worst design: gain = " in out


def test_numpy_reprs_become_plain_numbers():
    from waveabsorb.robust.uncertainty import plain_numbers

    assert plain_numbers("gain must be ... (got np.float64(0.99))") == "gain must be ... (got 0.99)"
    assert plain_numbers("poles must be finite (got array([inf]))") == (
        "poles must be finite (got [inf])"
    )
    assert plain_numbers("x (got array([1., 2.], dtype=float32))") == "x (got [1., 2.])"


def test_a_refused_design_says_which_field_and_why():
    # Before: pydantic's first line, "1 validation error for Beam", for every refused beam.
    import numpy as np

    from waveabsorb.config import default_beam
    from waveabsorb.loop.setup import LoopSettings
    from waveabsorb.robust.evaluate import Campaign, evaluate_chunk

    campaign = Campaign(default_beam().model_dump(), LoopSettings(), ("youngs_modulus_pa",), 4)
    reasons = evaluate_chunk(campaign, 0, np.array([[-1.0], [1e300]]))["reason"]
    assert reasons[0].startswith("youngs_modulus_pa: ") and "EI" in reasons[1], reasons


def test_help_says_a_design_map_is_not_sampled():
    status, out, _ = run("robust", "--help", cpu_s=REFUSAL_CPU_S)
    assert status == 0 and "--grid" in out and "not with --vary" in " ".join(out.split())


# The held-back campaign (issue 24): each failed before its fix -------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--vary", "gain=±-5%"), "half-width"),  # sampled as ±5 %
        (("--law", "sqrt", "--vary", "cutoff_rad_s=±5%"), "no filter"),  # a study of nothing
        (("--law", "derivative", "--grid", "cutoff_rad_s=20:30:2"), "no filter"),
        (("--vary", "gain=1:2", "--samples", "3", "--samples", "4"), "--samples is given twice"),
        (("--vary", "gain=1:2", "--scheduler", "tcp://127.0.0.1:99999"), "Port out of range"),
    ],
)
def test_a_question_the_study_would_not_answer_is_refused(tmp_path, args, fragment):
    extra = () if "--scheduler" in args else SERIAL
    status, out, err = robust(*args, *extra, "--out", str(tmp_path / "o"), cpu_s=REFUSAL_CPU_S)
    assert_refused(status, out, err, fragment)
    assert not (tmp_path / "o").exists()
