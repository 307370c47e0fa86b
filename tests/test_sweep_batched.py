"""The batched closed-loop core of gain sweeps equals ``analyse`` gain by gain."""

from __future__ import annotations

import numpy as np
import pytest

import waveabsorb
from tests.references.per_gain_sweep import per_gain_sweep
from waveabsorb.loop import sweep
from waveabsorb.loop.assembly import close_loop
from waveabsorb.loop.poles import _keep_modes, _match, analyse
from waveabsorb.loop.setup import LoopSettings, build_loop
from waveabsorb.loop.sweep import BatchedAnalysis, SweepResult, batched_analysis, gain_sweep

RTOL, ATOL = 1e-12, 1e-15


def _hub():
    return waveabsorb.fss().model_copy(
        update={"root": "hub", "hub_inertia_kg_m2": 10.0, "hub_radius_m": 0.3}
    )


#: name → (beam, settings, gain grid spanning stable and unstable gains)
CASES = {
    "fss": (waveabsorb.fss, LoopSettings(), np.linspace(0.0, 40.0, 41)),
    "derivative-filter": (
        waveabsorb.fss,
        LoopSettings(law="derivative-filter"),
        np.linspace(0.0, 10.0, 41),
    ),
    "thesis": (
        waveabsorb.fss,
        LoopSettings(convention="thesis", law="sqrt-filter", modes=8),
        np.linspace(0.0, 400.0, 41),
    ),
    "continuous": (waveabsorb.fss, LoopSettings(dt=None), np.linspace(0.0, 40.0, 41)),
    "hub": (_hub, LoopSettings(), np.linspace(0.0, 40.0, 41)),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    make_beam, settings, gains = CASES[request.param]
    setup = build_loop(make_beam(), settings)
    return request.param, setup, gains


def assert_equals_analyse(batch: BatchedAnalysis, plant, controller, gains) -> None:
    refs = [analyse(plant, controller, g) for g in gains]
    np.testing.assert_array_equal(batch.gains, gains)
    np.testing.assert_array_equal(batch.stable, [r.stable for r in refs])
    damping = [[m.damping_ratio for m in r.modes] for r in refs]
    frequency = [[m.frequency_hz for m in r.modes] for r in refs]
    np.testing.assert_allclose(batch.damping_ratios, damping, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(batch.frequencies_hz, frequency, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(batch.mode_poles, [[m.pole for m in r.modes] for r in refs])
    np.testing.assert_allclose(
        batch.spectral_radius, [r.spectral_radius for r in refs], rtol=RTOL, atol=ATOL
    )
    np.testing.assert_allclose(batch.poles, [r.poles for r in refs], rtol=RTOL, atol=ATOL)
    assert batch.rigid_modes == refs[0].rigid_modes
    assert batch.first_elastic_mode == refs[0].first_elastic_mode
    assert batch.dt == refs[0].dt


def test_batched_analysis_equals_analyse_gain_by_gain(case):
    name, setup, gains = case
    plant, controller = setup.plant, setup.unit_controller
    edge = gain_sweep(plant, controller, gains).max_stable_gain
    gains = np.concatenate([gains, [edge, edge * (1 + 1e-9)]])  # both sides of the limit
    batch = batched_analysis(plant, controller, gains)
    assert batch.stable.any() and not batch.stable.all(), name
    assert_equals_analyse(batch, plant, controller, gains)


def test_the_stacked_matrices_are_close_loops_bit_for_bit(case):
    _, setup, gains = case
    core = sweep._core(setup.plant, setup.unit_controller)
    plant = _keep_modes(setup.plant, ~core.set_aside[0]) if core.set_aside else setup.plant
    stack = sweep._assemble(core, gains)
    for g, a in zip(gains, stack, strict=True):
        reference = close_loop(plant, setup.unit_controller, g).a
        np.testing.assert_array_equal(a.view(np.int64), reference.view(np.int64))


def test_gain_sweep_equals_the_per_gain_route(case):
    name, setup, gains = case
    new = gain_sweep(setup.plant, setup.unit_controller, gains)
    old = per_gain_sweep(setup.plant, setup.unit_controller, gains)
    assert isinstance(new, SweepResult)
    np.testing.assert_array_equal(new.gains, old.gains)
    np.testing.assert_array_equal(new.stable, old.stable)
    np.testing.assert_allclose(new.damping_ratios, old.damping_ratios, rtol=RTOL, atol=ATOL)
    assert new.max_stable_gain == old.max_stable_gain, name
    assert new.max_stable_mode1_damping == pytest.approx(old.max_stable_mode1_damping, rel=RTOL)
    assert (new.all_stable, new.first_elastic_mode) == (old.all_stable, old.first_elastic_mode)


def test_thesis_largest_stable_gain():
    setup = build_loop(
        waveabsorb.fss(), LoopSettings(convention="thesis", law="sqrt-filter", modes=8)
    )
    assert setup.plant.method == "tustin" and setup.plant.feedthrough[0, 0] != 0
    assert setup.unit_controller.state_space()[3][0, 0] != 0  # an algebraic loop
    result = gain_sweep(setup.plant, setup.unit_controller, np.linspace(0, 400, 81))
    assert result.max_stable_gain == pytest.approx(317.658996, rel=1e-6)


def test_hub_rigid_mode_is_set_aside():
    setup = build_loop(_hub(), LoopSettings())
    batch = batched_analysis(setup.plant, setup.unit_controller, [0.0, 2.0, 5.0])
    assert batch.rigid_modes == (1,) and batch.first_elastic_mode == 2
    assert batch.damping_ratios.shape == (3, setup.plant.n_modes)
    assert np.all(batch.damping_ratios[:, 0] == 0) and np.all(batch.frequencies_hz[:, 0] == 0)
    assert np.all(batch.mode_poles[:, 0] == 1.0)
    assert batch.poles.shape[1] == 2 * (setup.plant.n_modes - 1) + setup.unit_controller.order


def test_order_chunks_and_read_only(monkeypatch):
    setup = build_loop(waveabsorb.fss(), LoopSettings())
    gains = np.array([20.0, 0.0, 5.0, 11.0, 1.0, 3.0, 7.5])
    whole = batched_analysis(setup.plant, setup.unit_controller, gains)
    np.testing.assert_array_equal(whole.gains, gains)  # the order given is kept
    monkeypatch.setattr(sweep, "_CHUNK_BYTES", 1)  # one gain per chunk
    chunked = batched_analysis(setup.plant, setup.unit_controller, gains)
    for field in ("poles", "stable", "spectral_radius", "damping_ratios", "frequencies_hz"):
        np.testing.assert_array_equal(getattr(chunked, field), getattr(whole, field))
        assert not getattr(whole, field).flags.writeable
    assert_equals_analyse(whole, setup.plant, setup.unit_controller, gains)
    empty = batched_analysis(setup.plant, setup.unit_controller, [])
    assert empty.poles.shape == (0, whole.poles.shape[1])
    assert empty.damping_ratios.shape == (0, setup.plant.n_modes)


def test_greedy_assignment_equals_match_with_clashes():
    rng = np.random.default_rng(7)
    for trial in range(300):
        n_modes, n_poles = rng.integers(1, 7), rng.integers(7, 14)
        open_poles = rng.normal(size=n_modes) + 1j * rng.normal(size=n_modes)
        spread = 0.05 if trial % 2 else 3.0  # clustered candidates: nearest-pole clashes
        poles = spread * (rng.normal(size=n_poles) + 1j * rng.normal(size=n_poles))
        upper = rng.random(n_poles) < 0.8
        upper[:n_modes] = True
        idx = np.flatnonzero(upper)
        expected = idx[_match(open_poles, poles[idx])]
        candidates = np.where(upper, poles, np.inf)
        scale = np.maximum(np.abs(open_poles), 1e-12)
        cost = np.abs(candidates[None, None, :] - open_poles[None, :, None]) / scale[:, None]
        np.testing.assert_array_equal(sweep._assign(cost)[0], expected)


def test_errors():
    setup = build_loop(waveabsorb.fss(), LoopSettings())
    continuous = build_loop(waveabsorb.fss(), LoopSettings(dt=None))
    with pytest.raises(ValueError, match="both be continuous or both discrete"):
        batched_analysis(setup.plant, continuous.unit_controller, [1.0])
    with pytest.raises(ValueError, match="finite"):
        batched_analysis(setup.plant, setup.unit_controller, [1.0, np.nan])
    with pytest.raises(ValueError, match="1-D"):
        batched_analysis(setup.plant, setup.unit_controller, [[1.0]])
    thesis = build_loop(
        waveabsorb.fss(), LoopSettings(convention="thesis", law="sqrt-filter", modes=8)
    )
    dc = thesis.unit_controller.state_space()[3][0, 0]
    singular = -1.0 / (dc * thesis.plant.feedthrough[0, 0])  # 1 + g·D_c·D_p = 0
    for run in (analyse, lambda p, c, g: batched_analysis(p, c, [1.0, g])):
        with pytest.raises(ValueError, match="ill-posed"):
            run(thesis.plant, thesis.unit_controller, singular)
