"""Robustness campaigns: correct probabilities, faster quasi-random convergence, the same
numbers on every scheduler (serial, a local Dask cluster, a distributed LocalCluster by its
address), and a resume after a real kill that loses and repeats nothing."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

from waveabsorb.config import default_beam
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.loop.sweep import gain_sweep
from waveabsorb.robust.campaign import run_campaign
from waveabsorb.robust.uncertainty import parse_uncertain

LOOP = {"gain": 1.0, "cutoff_rad_s": 30.0, "ts_s": 0.01, "delay_s": 0.0}


def spec(text):
    return parse_uncertain(text, default_beam(), LOOP)


def test_probability_of_instability_matches_the_exact_fraction(tmp_path):
    # Gain uniform on an interval straddling the largest stable gain (found by bisection,
    # independently of the campaign): P(unstable) = (HI − limit)/(HI − LO) exactly.
    setup = build_loop(default_beam(), LoopSettings())
    limit = gain_sweep(setup.plant, setup.unit_controller, np.linspace(0, 20, 41)).max_stable_gain
    low, high = 6.0, 14.0
    exact = (high - limit) / (high - low)
    summary = run_campaign(
        default_beam(), LoopSettings(), (spec(f"gain={low}:{high}"),), samples=300,
        scheduler="serial", folder=tmp_path, refine=False,
    )  # fmt: skip
    ci_low, ci_high = summary.probability_unstable_ci
    assert ci_low <= exact <= ci_high, (exact, summary.probability_unstable_ci)
    assert summary.valid == 300


def test_quasi_random_points_converge_faster_than_monte_carlo():
    # A smooth quantity: the mean of a parameter's own samples (its exact mean is known);
    # Sobol and LHS reach it with a much smaller error than plain Monte Carlo.
    from waveabsorb.robust.sampling import chunks

    uncertain = (spec("youngs_modulus_pa=±5%"), spec("damping_ratio=0.003:0.005"))
    errors = {}
    for method in ("mc", "lhs", "sobol"):
        runs = []
        for seed in range(8):
            points = np.vstack([c.values for c in chunks(uncertain, 256, method, seed, 64)])
            runs.append(abs(points[:, 1].mean() - 0.004) / 0.001)
        errors[method] = float(np.mean(runs))
    assert errors["sobol"] < 0.2 * errors["mc"], errors
    assert errors["lhs"] < 0.2 * errors["mc"], errors


def test_vertices_are_every_corner_then_sobol_points_inside():
    from waveabsorb.robust.sampling import chunks

    uncertain = (spec("youngs_modulus_pa=60e9:80e9"), spec("damping_ratio=0.003:0.005"),
                 spec("gain=1:3"))  # fmt: skip
    points = np.vstack([c.values for c in chunks(uncertain, 16, "vertices", 3, 7)])
    low = np.array([60e9, 0.003, 1.0])
    high = np.array([80e9, 0.005, 3.0])
    corners = {tuple(np.isclose(row, high)) for row in points[:8]}
    assert len(corners) == 8  # all 2^3 distinct corners, each a corner
    assert np.all(np.isclose(points[:8], low) | np.isclose(points[:8], high))
    inside = points[8:]
    assert inside.shape == (8, 3) and np.all((inside > low) & (inside < high))


def test_the_vertex_check_finds_the_unstable_gain_corners(tmp_path):
    # The gain's corners straddle the largest stable gain (bisection, independent of the
    # campaign): both high-gain corners unstable, both low-gain corners stable.
    setup = build_loop(default_beam(), LoopSettings())
    limit = gain_sweep(setup.plant, setup.unit_controller, np.linspace(0, 20, 41)).max_stable_gain
    run_campaign(
        default_beam(), LoopSettings(),
        (spec("youngs_modulus_pa=±1%"), spec(f"gain={0.5 * limit}:{1.5 * limit}")),
        samples=4, method="vertices", scheduler="serial", folder=tmp_path, refine=False,
    )  # fmt: skip
    table = pq.read_table(tmp_path / "samples.parquet").to_pydict()
    for gain, stable in zip(table["gain"], table["stable"], strict=True):
        assert stable == (gain < limit), (gain, limit)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--vary", "gain=1:2", "--vary", "youngs_modulus_pa=±5%", "--samples", "3"),
         "fewer than the 4 vertices"),
        (("--vary", "gain=1:2", "--vary", "youngs_modulus_pa=normal(71e9,1e9)"),
         "not uniform"),
    ],
)  # fmt: skip
def test_bad_vertex_studies_are_one_line(run_cli, tmp_path, args, fragment):
    status, out, err = run_cli("robust", *args, "--sampling", "vertices", "--out",
                               str(tmp_path / "out"))  # fmt: skip
    assert status == 2 and out == "" and err.count("\n") == 1 and fragment in err, err
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory):
    folder = tmp_path_factory.mktemp("serial")
    run_campaign(
        default_beam(), LoopSettings(), (spec("youngs_modulus_pa=±5%"), spec("gain=0.5:12")),
        samples=60, scheduler="serial", folder=folder, chunk_size=10, refine=False,
    )  # fmt: skip
    return pq.read_table(folder / "samples.parquet")


def test_local_cluster_gives_the_serial_numbers(tmp_path, serial_table):
    run_campaign(
        default_beam(), LoopSettings(), (spec("youngs_modulus_pa=±5%"), spec("gain=0.5:12")),
        samples=60, scheduler="processes", folder=tmp_path, chunk_size=10, refine=False,
    )  # fmt: skip
    assert pq.read_table(tmp_path / "samples.parquet").equals(serial_table)


def test_a_distributed_scheduler_by_address_gives_the_serial_numbers(tmp_path, serial_table):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        run_campaign(
            default_beam(), LoopSettings(),
            (spec("youngs_modulus_pa=±5%"), spec("gain=0.5:12")), samples=60,
            scheduler=cluster.scheduler_address, folder=tmp_path, chunk_size=10, refine=False,
        )  # fmt: skip
    assert pq.read_table(tmp_path / "samples.parquet").equals(serial_table)


ARGS = ["robust", "--vary", "youngs_modulus_pa=±5%", "--vary", "gain=0.5:12", "--samples",
        "400", "--chunk", "10", "--scheduler", "serial", "--json"]  # fmt: skip


HANG_GUARD_S = 900
"""Not a limit on the work: a guard that turns a stuck process into a failed test."""


def test_resume_after_a_kill_loses_and_repeats_nothing(tmp_path):
    killed = tmp_path / "killed"
    process = subprocess.Popen(
        [sys.executable, "-m", "waveabsorb", *ARGS, "--out", str(killed)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    # Until five chunks are on disk, however long a busy machine takes to get there (the
    # deadline only turns a hang into a failure).
    deadline = time.monotonic() + HANG_GUARD_S
    while (
        process.poll() is None
        and time.monotonic() < deadline
        and len(list((killed / "parts").glob("*.parquet"))) < 5
    ):
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)  # no chance to clean up: only whole chunks remain
    process.wait()
    finished = len(list((killed / "parts").glob("*.parquet")))
    assert 5 <= finished < 40 and not (killed / "samples.parquet").exists()
    resumed = subprocess.run(
        [sys.executable, "-m", "waveabsorb", *ARGS, "--out", str(killed), "--resume"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    whole = tmp_path / "whole"
    fresh = subprocess.run(
        [sys.executable, "-m", "waveabsorb", *ARGS, "--out", str(whole)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert fresh.returncode == 0, fresh.stderr
    a = pq.read_table(killed / "samples.parquet")
    b = pq.read_table(whole / "samples.parquet")
    assert a.num_rows == 400 and sorted(a.column("sample").to_pylist()) == list(range(400))
    assert a.equals(b)
    assert (
        json.loads(resumed.stdout)["probability_unstable"]
        == json.loads(fresh.stdout)["probability_unstable"]
    )


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--vary", "youngs_modulus=±5%"), "valid:"),
        (("--vary", "youngs_modulus_pa=normal(71e9,20e9)"), "must be > 0"),
        (("--vary", "damping_ratio=0.5:1.2"), "must be < 1"),
        (("--vary", "gain=±5", "--samples", "10"), "cannot read"),
        (("--vary", "gain=1:2", "--samples", "0"), "--samples"),
        (("--vary", "gain=1:2", "--scheduler", "tcp://127.0.0.1:9"), "cannot be reached"),
        ((), "--vary"),
    ],
)
def test_bad_campaigns_are_one_line(run_cli, tmp_path, args, fragment):
    status, out, err = run_cli("robust", *args, "--out", str(tmp_path / "out"))
    assert status == 2 and out == "" and err.count("\n") == 1 and fragment in err, err


def test_resume_refuses_another_study(run_cli, tmp_path):
    def campaign(samples: str, *extra: str):
        return run_cli("robust", "--vary", "gain=1:2", "--samples", samples, "--scheduler",
                       "serial", "--out", str(tmp_path), *extra)  # fmt: skip

    assert campaign("20")[0] == 0
    before = (tmp_path / "samples.parquet").read_bytes()
    status, _, err = campaign("30", "--resume")
    assert status == 2 and "different study" in err
    assert (tmp_path / "samples.parquet").read_bytes() == before  # nothing lost


def test_design_map_of_gain_and_cutoff(run_json, tmp_path):
    document = run_json(
        "robust", "--grid", "gain=1:15:5", "--grid", "cutoff_rad_s=20:40:3", "--scheduler",
        "serial", "--out", str(tmp_path),
    )  # fmt: skip
    assert document["samples"] == 15
    assert any(path.endswith("design_map.png") for path in document["figures"])
    assert 0 < document["probability_unstable"] < 1  # the map crosses the stability edge


@pytest.mark.parametrize(
    "settings",
    [LoopSettings(), LoopSettings(gain=9.0, dt=0.005), LoopSettings(law="derivative-filter"),
     LoopSettings(dt=None)],
    ids=["nominal", "near-limit-200Hz", "derivative", "continuous"],
)  # fmt: skip
def test_the_campaigns_compiled_loop_gain_is_the_librarys(settings):
    # The campaign's margins read a compiled L(e^{jωT}); the reference is the library's
    # NumPy loop gain (complex division, a different order of operations), and the
    # margins found from each must agree: same crossings, values to rounding.
    from waveabsorb.loop.frequency import loop_gain, margins, margins_of, search_grid
    from waveabsorb.robust.kernels import loop_gain_function

    setup = build_loop(default_beam(), settings)
    grid = search_grid(setup.plant)
    compiled = loop_gain_function(setup.plant, setup.controller)
    reference = loop_gain(setup.plant, setup.controller, grid)
    assert np.max(np.abs(compiled(grid) - reference) / np.abs(reference)) < 1e-12
    ours, theirs = margins_of(compiled, grid), margins(setup.plant, setup.controller)
    assert ours.gain_margin_db == pytest.approx(theirs.gain_margin_db, abs=1e-9)
    assert ours.phase_margin_deg == pytest.approx(theirs.phase_margin_deg, abs=1e-9)
    assert ours.phase_crossover_rad_s == pytest.approx(theirs.phase_crossover_rad_s, rel=1e-9)
