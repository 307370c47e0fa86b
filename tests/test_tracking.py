"""Poles tracked along a gain sweep (Aberth on the factored characteristic function) are the
eigenvalues of each gain's closed-loop matrix, and the sweep built on them gives the
per-gain route's verdicts."""

from __future__ import annotations

import numpy as np
import pytest

from tests.references.per_gain_sweep import per_gain_sweep
from tests.test_sweep_batched import CASES
from waveabsorb.loop import sweep_core as sweep
from waveabsorb.loop.sweep import gain_sweep
from waveabsorb.loop.sweep_core import TRACK_MIN_GAINS


def _loop(name):
    import waveabsorb.loop.tracking  # noqa: F401  (loaded: sweeps of TRACK_MIN_GAINS track)
    from waveabsorb.loop.setup import build_loop

    beam, settings, grid = CASES[name]
    setup = build_loop(beam(), settings)
    gains = np.linspace(grid[0], grid[-1], TRACK_MIN_GAINS + 50)
    return setup, sweep._core(setup.plant, setup.unit_controller), gains


def _set_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance from a root of either set to the nearest root of the other."""
    d = np.abs(a[:, None] - b[None, :])
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


@pytest.mark.parametrize("name", list(CASES))
def test_tracked_poles_are_the_closed_loop_eigenvalues(name):
    _, core, gains = _loop(name)
    if sweep._modal_sections(core) is None:
        pytest.fail(f"{name}: the plant's realization is not block diagonal")
    tracked = sweep._tracked(core, gains)
    reference = np.linalg.eigvals(sweep._assemble(core, gains))  # LAPACK, gain by gain
    scale = np.abs(reference).max()
    worst = max(_set_distance(t, r) for t, r in zip(tracked, reference, strict=True))
    assert worst <= 1e-12 * scale


@pytest.mark.parametrize("name", ["fss", "thesis", "hub"])
def test_a_tracked_sweep_gives_the_per_gain_verdicts(name):
    setup, _, gains = _loop(name)
    ours = gain_sweep(setup.plant, setup.unit_controller, gains)
    theirs = per_gain_sweep(setup.plant, setup.unit_controller, gains)
    assert np.array_equal(ours.stable, theirs.stable)
    assert ours.max_stable_gain == pytest.approx(theirs.max_stable_gain, rel=1e-12)
    # Damping ratios of light modes amplify rounding in |z| by 1/(ζωT): compare poles'
    # damping to what that conditioning allows, not to the last bit.
    np.testing.assert_allclose(ours.damping_ratios, theirs.damping_ratios, rtol=1e-9, atol=1e-13)


def test_gains_the_acceptance_test_refuses_are_solved_directly():
    # A wrong trace makes every tracked gain fail its power-sum check: each must then come
    # from eigvals, so the result still equals LAPACK's and every gain but the first was
    # solved directly.
    from waveabsorb.loop.tracking import track_poles

    _, core, gains = _loop("fss")
    sections = sweep._modal_sections(core)

    def solve(i):
        return np.linalg.eigvals(sweep._assemble(core, gains[i : i + 1]))[0]

    ctrl = core.controller
    wrong = np.full(gains.size, 1e3)
    poles, direct = track_poles(sections, ctrl.zeros, ctrl.poles, ctrl.gain, core.d_sensor,
                                gains, solve(0), wrong, wrong, solve)  # fmt: skip
    assert direct == gains.size - 1
    reference = np.linalg.eigvals(sweep._assemble(core, gains))
    np.testing.assert_array_equal(poles, reference)
