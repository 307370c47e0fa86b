"""Implementation uncertainty in the design set (issue 27, part 2): computation delay, clock
and loop gain as dimensions of ``design --vary``, the gain margin over every loop of the set,
and the modes the loops keep."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from waveabsorb.config import default_beam
from waveabsorb.controllers.designed import load_controller
from waveabsorb.robust.models import _uncertain, discrete_controller, evaluate_on_set, model_set

DT = 0.01
SHIPPED = Path(__file__).parents[1] / "docs" / "controllers" / "fss_order10_max_damping.json"


def test_the_set_accepts_delay_clock_and_loop_gain_beside_the_beam():
    specs = ("youngs_modulus_pa=±5%", "delay_s=0:0.005", "ts_s=±2%", "loop_gain_db=-2:2")
    uncertain = _uncertain(default_beam(), specs, DT, implementation=True)
    supports = {u.name: u.support() for u in uncertain}
    assert supports["delay_s"] == (0.0, 0.005)
    assert supports["ts_s"] == pytest.approx((0.0098, 0.0102), rel=1e-12)
    assert supports["loop_gain_db"] == (-2.0, 2.0)
    symmetric = _uncertain(default_beam(), ("loop_gain_db=±1.5",), DT, implementation=True)
    assert symmetric[0].support() == (-1.5, 1.5)
    # each member: the plant at its T′ with its delay, its gain factor; one modal analysis
    models = model_set(default_beam(), ("delay_s=0:0.002", "ts_s=±1%", "loop_gain_db=-1:1"), DT)
    assert models.n_models == 9 and models.dt == DT
    # corners in itertools.product order: delay slowest, then the clock, then the gain
    np.testing.assert_allclose(models.periods, [DT, *[0.0099, 0.0099, 0.0101, 0.0101] * 2])
    np.testing.assert_allclose(models.delays, [0, 0, 0, 0, 0, *[0.002] * 4])
    np.testing.assert_allclose(20 * np.log10(models.loop_gains), [0, *[-1, 1] * 4], atol=1e-12)
    # the card (robust/card.py) keeps reading beam parameters only
    with pytest.raises(ValueError, match="varies the beam"):
        _uncertain(default_beam(), ("delay_s=0:0.002",), DT)


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        ("delay_s=0.002:0.001", "low < high"),
        ("delay_s=-0.001:0.001", "delay_s must be >= 0"),
        ("delay_s=0:2", "at most 100 sampling periods"),
        ("delay_s=±10%", "is no range"),
        ("ts_s=0:0.02", "ts_s must be > "),
        ("loop_gain_db=2:-2", "low < high"),
        ("loop_gain_db=-50:2", "within ±40 dB"),
        ("loop_gain_db=2dB", "cannot read"),
        ("gain=1:2", "a gain error is loop_gain_db"),
        ("cutoff_rad_s=20:40", "what is designed"),
    ],
)
def test_bad_implementation_ranges_are_one_line_naming_vary(run_cli, spec, needle):
    status, out, err = run_cli("design", "--objective", "max-damping", "--maxiter", "1",
                               "--popsize", "2", "--points", "24", "--vary", spec)  # fmt: skip
    assert status == 2, err
    assert err.count("\n") == 1 and "--vary" in err and needle in err and out == ""


def test_the_gain_margin_is_every_members_and_the_least_is_reported():
    """The shipped order-10 design: 6.08 dB on the nominal loop, 1.38 dB at a corner of its own
    set (the review's number); a loop-gain member's margin is the nominal's less its gain."""
    controller = load_controller(SHIPPED).zpk
    on_set = evaluate_on_set(model_set(default_beam(), None, DT), controller, 3)
    assert on_set.gain_margin_db == pytest.approx(6.0836, abs=1e-4)
    assert on_set.min_gain_margin_db == pytest.approx(1.3785, abs=1e-3)
    gains = evaluate_on_set(model_set(default_beam(), ("loop_gain_db=-1:1",), DT), controller, 3)
    np.testing.assert_allclose(gains.gain_margins_db, on_set.gain_margin_db + np.array([0, 1, -1]),
                               atol=1e-6)  # fmt: skip
    coarse = evaluate_on_set(model_set(default_beam(), None, DT), controller, 3, margins="coarse")
    np.testing.assert_allclose(coarse.gain_margins_db, on_set.gain_margins_db, atol=1e-3)


def _independent_zetas(plant, total_z, gain: float, modes: int) -> np.ndarray:
    """ζ of elastic modes 1..k of u = −g·K(z)·y on the plant's own realization, K's
    z-domain coefficients as given: eigenvalues by numpy, the modes matched to closed-loop
    poles nearest first (relative to the open-loop pole e^{s T′}), ζ of s = ln λ / T′."""
    a, b, c, d = plant.state_space()
    ac, bc, cc, dc = total_z.state_space()
    assert abs(d[0, 0]) == 0.0
    a = np.asarray(a)
    b, c = np.asarray(b)[:, :1], np.asarray(c)[:1]
    ac, bc, cc, dc = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (ac, bc, cc, dc))
    top = np.hstack([a - gain * dc[0, 0] * b @ c, -gain * b @ cc])
    closed = np.vstack([top, np.hstack([bc @ c, ac])])
    lam = np.linalg.eigvals(closed)
    cont = plant.continuous
    w, z = cont.natural_frequencies_rad_s, cont.damping_ratios
    s_open = -z * w + 1j * w * np.sqrt(1 - z**2)
    p_open = np.exp(s_open * plant.dt)  # every mode, the rigid rotation (z = 1) too
    upper = lam[lam.imag >= -1e-12 * np.maximum(1.0, np.abs(lam))]
    # nearest first over all modes at once (the matching convention of every analysis)
    cost = np.abs(upper[None, :] - p_open[:, None]) / np.maximum(np.abs(p_open), 1e-12)[:, None]
    picked = {}
    for _ in range(p_open.size):
        i, j = np.unravel_index(np.argmin(cost), cost.shape)
        picked[int(i)] = upper[j]
        cost[i, :], cost[:, j] = np.inf, np.inf
    elastic = np.flatnonzero(w > 1e-6)[:modes]
    s = np.log(np.array([picked[int(k)] for k in elastic])) / plant.dt
    return -s.real / np.abs(s)


def test_the_epigraph_takes_each_members_clock_and_gain():
    """ζ of the epigraph's constraints on a set with a clock and a gain dimension equal an
    independent eigenvalue computation on the plant sampled at the member's T′ (the
    controller's coefficients those designed for T), closed at the member's gain."""
    from waveabsorb.controllers.discrete_sections import sections_discrete
    from waveabsorb.controllers.laws import low_pass
    from waveabsorb.controllers.zpk import Zpk
    from waveabsorb.plant.sampled import discretize_plant
    from waveabsorb.robust.epigraph import _Problem

    record = json.loads(SHIPPED.read_text())["design"]["search"]["refinement"]
    x, order, sign = np.array(record["z_sections"]), record["order"], record["sign"]
    targets = np.array([0.037, 0.01, 0.01])
    models = model_set(default_beam(), ("ts_s=±2%", "loop_gain_db=-1:1"), DT)
    fixed = discrete_controller(low_pass(30.0), DT)
    problem = _Problem(models, targets, order, sign, fixed, probes=[])
    ratio, *_ = problem.evaluate(x)
    zetas = ratio.reshape(models.n_models, 3) * targets
    total = sections_discrete(x, order, sign, DT) * fixed
    for k, plant in enumerate(models.plants):
        assert plant.dt == pytest.approx(models.periods[k])
        rebuilt = discretize_plant(plant.continuous, models.periods[k])  # independent sampling
        run = Zpk(total.zeros, total.poles, total.gain, plant.dt)
        expected = _independent_zetas(rebuilt, run, models.loop_gains[k], 3)
        np.testing.assert_allclose(zetas[k], expected, rtol=1e-9)
    # the clock matters: the member at T′ = 1.02 T is not the nominal loop
    fast = next(k for k in range(models.n_models) if models.periods[k] > DT)
    assert abs(zetas[fast, 2] - zetas[0, 2]) > 1e-4


def test_a_small_design_over_delay_and_gain_is_stable_on_its_set_and_its_card(run_json, tmp_path):
    """A cheap design (fit order 4, one generation, no refinement) over delay_s × loop_gain_db:
    the set has those dimensions, every member is stable with the gain margin it was asked
    for, and the robustness card finds the set inside the stable intervals."""
    from waveabsorb.robust.card import robustness_card

    payload = run_json(
        "design", "--objective", "max-damping", "--fit-order", "4", "--points", "24",
        "--maxiter", "1", "--popsize", "2", "--refine-runs", "0", "--check-points", "3",
        "--vary", "delay_s=0:0.002", "--vary", "loop_gain_db=-1:1", "--out", str(tmp_path),
    )  # fmt: skip
    dims = {d["name"]: d for d in payload["set"]["dimensions"]}
    assert set(dims) == {"delay_s", "loop_gain_db"}
    assert (dims["delay_s"]["low"], dims["delay_s"]["high"]) == (0.0, 0.002)
    assert (dims["loop_gain_db"]["low"], dims["loop_gain_db"]["high"]) == pytest.approx((-1, 1))
    members = payload["set"]["models"]
    assert len(members) == 5 and all(m["stable"] for m in members)
    assert {m["delay_s"] for m in members} == {0.0, 0.002}
    assert payload["set"]["min_gain_margin_db"] >= 6.0
    assert payload["grid"]["loops"] == 9 and payload["grid"]["all_stable"]
    assert payload["grid"]["min_gain_margin_db"] >= 6.0 - 0.01
    modes = payload["set"]["modes"]
    assert modes["retained"] == modes["fe_degrees_of_freedom"] == 17
    assert "no mode is truncated" in modes["note"]
    # the file records the same set; its controller's card over the set's axes
    document = json.loads((tmp_path / "controller.json").read_text())
    assert document["set"]["dimensions"] == payload["set"]["dimensions"]
    controller = discrete_controller(load_controller(tmp_path / "controller.json").zpk, DT)
    card = robustness_card(default_beam(), controller, axes=("delay_periods", "loop_gain_db"))
    delay, gain = card.limit("delay_periods"), card.limit("loop_gain_db")
    assert delay.high >= 0.002 / DT
    assert gain.low <= -1.0 and gain.high >= 1.0 + 6.0 - 0.01
    # design --json and controller.json carry the card (set: the nominal beam here, as the
    # design set varies only delay and gain), the same as a card of the file's controller
    assert payload["card"] == document["card"]
    limits = {a["name"]: a for a in payload["card"]["limits"]}
    assert set(limits) == {"youngs_modulus_factor", "tip_mass_factor", "sample_period_factor",
                           "loop_gain_db", "delay_periods"}  # fmt: skip
    assert limits["delay_periods"]["high"] == pytest.approx(delay.high, rel=1e-12)
    assert limits["loop_gain_db"]["high"] == pytest.approx(gain.high, rel=1e-12)
