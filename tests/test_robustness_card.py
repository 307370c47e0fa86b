"""The robustness card (issue 27): the stability limits of a design along each axis a rig
gets wrong, over the design set, reproducing the review's stress test of the shipped
order-10 design and of √s + filter at its 6-dB gain (5.43)."""

from __future__ import annotations

import numpy as np
import pytest

import waveabsorb as wa
from waveabsorb.controllers.designed import load_controller
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.experiment.hardware import ExperimentSettings
from waveabsorb.experiment.rig import _controller_zpk, build_rig
from waveabsorb.loop.sweep import batched_analysis
from waveabsorb.robust.card import robustness_card
from waveabsorb.robust.models import discrete_controller, set_of

AXES = ("youngs_modulus_factor", "tip_mass_factor", "sample_period_factor", "loop_gain_db",
        "delay_periods")  # fmt: skip
SHIPPED = "docs/controllers/fss_order10_max_damping.json"


@pytest.fixture(scope="module")
def cards():
    beam = wa.fss()
    shipped = discrete_controller(load_controller(SHIPPED).zpk, 0.01)
    rig = build_rig(beam, ExperimentSettings())
    sqrt = _controller_zpk(rig, "sqrt-filter") * rig.gains["sqrt-filter"]
    return {
        "shipped": robustness_card(beam, shipped, axes=AXES, vary=None),
        "sqrt": robustness_card(beam, sqrt, axes=AXES, vary=None),
        "controllers": (shipped, sqrt),
    }


def test_the_shipped_designs_limits_are_the_reviews_table(cards):
    card = cards["shipped"]
    e = card.limit("youngs_modulus_factor")
    assert e.low == pytest.approx(0.84, abs=0.01) and e.high == pytest.approx(1.116, abs=0.005)
    clock = card.limit("sample_period_factor")
    assert 0.01 * clock.low == pytest.approx(0.00986, abs=2e-5)
    assert 0.01 * clock.high == pytest.approx(0.01030, abs=2e-5)
    assert card.limit("loop_gain_db").high == pytest.approx(1.38, abs=0.01)  # not 6 dB
    # The review: 0.5 ms of computation delay stable over the box, 1 ms not; one whole
    # sample (output at the next tick) far beyond.
    delay = card.limit("delay_periods")
    assert 0.05 < delay.high < 0.1 and delay.bounded_high


def test_sqrt_filter_is_wider_on_every_axis(cards):
    shipped, sqrt = cards["shipped"], cards["sqrt"]
    assert sqrt.limit("youngs_modulus_factor").low == pytest.approx(0.786, abs=0.005)
    assert not sqrt.limit("youngs_modulus_factor").bounded_high  # beyond 1.5
    assert 0.01 * sqrt.limit("sample_period_factor").low == pytest.approx(0.00945, abs=3e-5)
    assert sqrt.limit("loop_gain_db").high == pytest.approx(2.29, abs=0.01)
    assert not sqrt.limit("delay_periods").bounded_high  # stable to 3 periods
    for axis in ("youngs_modulus_factor", "sample_period_factor", "loop_gain_db",
                 "delay_periods"):  # fmt: skip
        a, b = shipped.limit(axis), sqrt.limit(axis)
        assert b.low <= a.low and b.high >= a.high


def test_each_limit_is_a_boundary_checked_independently(cards):
    # Just inside the clock limit every loop of the set is stable, just outside one is not:
    # closed here loop by loop, without the card's search.
    beam = wa.fss()
    shipped = cards["controllers"][0]
    clock = cards["shipped"].limit("sample_period_factor")
    e, m = beam.youngs_modulus_pa, beam.lumped_masses[0].mass_kg
    rows = [[e, m]] + [[e * a, m * b] for a in (0.85, 1.05) for b in (0.9, 1.1)]
    names = ("youngs_modulus_pa", "lumped_masses[0].mass_kg")

    def every(period):
        plants = set_of(beam, names, rows, period).plants
        z = Zpk(shipped.zeros, shipped.poles, shipped.gain, period)
        return all(batched_analysis(p, z, np.array([1.0])).stable[0] for p in plants)

    assert every(0.01 * (clock.high - 1e-4)) and not every(0.01 * (clock.high + 1e-3))
    assert every(0.01 * (clock.low + 1e-4)) and not every(0.01 * (clock.low - 1e-3))


def test_bad_arguments():
    beam = wa.fss()
    controller = cards_controller()
    with pytest.raises(ValueError, match="axes"):
        robustness_card(beam, controller, axes=("temperature",))
    with pytest.raises(ValueError, match="discrete"):
        robustness_card(beam, load_controller(SHIPPED).zpk)
    with pytest.raises(ValueError, match="unstable at nominal"):
        robustness_card(beam, controller * 100.0, axes=("loop_gain_db",))


def cards_controller():
    return discrete_controller(load_controller(SHIPPED).zpk, 0.01)
