"""The z-section parametrization and the epigraph refinement of the max-damping design."""

from __future__ import annotations

import math

import numpy as np
import pytest

from waveabsorb.config import default_beam
from waveabsorb.controllers.discrete_sections import (
    continuous_image,
    discrete_sections,
    parameter_count,
    section_margins,
    sections_discrete,
    sections_realization,
)
from waveabsorb.controllers.discretize import matched
from waveabsorb.controllers.laws import low_pass
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.epigraph import STABILITY_MARGIN, _Problem, epigraph_search
from waveabsorb.robust.models import discrete_controller, evaluate_on_set, model_set

DT = 0.01
TARGETS = (0.037, 0.01, 0.01)
PROBES = np.geomspace(1.0, 2.0, 15)[1:]


@pytest.fixture(scope="module")
def models():
    return model_set(default_beam(), None, DT)


@pytest.fixture(scope="module")
def start():
    """A feasible start: a lead–lag D(z) with the sensor filter (stable on the whole set)."""
    designed = Zpk([-2.0, -60.0], [-20.0, -250.0], 0.08)
    d = discrete_controller(designed, DT)
    x, sign = discrete_sections(d, 4)
    return designed, x, sign


def _random_sections(rng, order):
    x = np.concatenate([[rng.uniform(-1, 1)], rng.uniform(-0.8, 0.8, 2 * order)])
    return x


def test_the_realization_is_the_transfer_function_of_the_roots():
    rng = np.random.default_rng(3)
    z = np.exp(1j * np.array([0.05, 0.7, 2.0, 3.1]))
    for order in (2, 4, 8):
        x = _random_sections(rng, order)
        d = sections_discrete(x, order, -1.0, DT)
        a, b, c, dd = sections_realization(x, order, -1.0, DT)
        h = np.array([c @ np.linalg.solve(p * np.eye(a.shape[0]) - a, b) + dd for p in z])
        np.testing.assert_allclose(h, d.evaluate(z), rtol=1e-11)
        # the gain normalization: unit-modulus sections at 5 Hz, so |D| there is 10^x0
        z5 = np.exp(2j * math.pi * 5.0 * DT)
        assert abs(d.evaluate(z5)) == pytest.approx(10 ** x[0], rel=1e-12)


def test_a_discrete_controller_in_sections_and_back_is_the_same():
    designed = Zpk([-3.0, -40 + 90j, -40 - 90j], [-15.0, -120 + 150j, -120 - 150j], -2.5)
    d = matched(designed, DT)  # odd order: padded by a cancelling real pair
    x, sign = discrete_sections(d, 6)
    again = sections_discrete(x, 6, sign, DT)
    z = np.exp(1j * np.linspace(0.01, 3.1, 25))
    np.testing.assert_allclose(again.evaluate(z), d.evaluate(z), rtol=1e-11)
    image = continuous_image(d)  # the continuous C_d whose matched image is d
    np.testing.assert_allclose(matched(image, DT).evaluate(z), d.evaluate(z), rtol=1e-10)
    np.testing.assert_allclose(np.sort_complex(image.poles), np.sort_complex(designed.poles),
                               rtol=1e-10)  # fmt: skip


def test_section_margins_flag_outside_poles_and_negative_real_roots():
    x = np.array([0.0, 0.5, -0.3, 0.2, 0.1, 0.6, -0.2, 0.4, 0.2])  # order 4, admissible
    assert np.all(section_margins(x, 4) >= 0)
    outside = x.copy()
    outside[1:3] = [0.9, -0.3]  # |0.9 ± 0.3j| = 0.95 ≤ 0.995 still
    assert np.all(section_margins(outside, 4) >= 0)
    outside[1:3] = [0.95, -0.3]  # 0.996: outside the pole radius
    assert section_margins(outside, 4)[0] < 0
    negative = x.copy()
    negative[7:9] = [0.1, 0.2]  # zeros 0.3 and −0.1: a negative real root
    assert section_margins(negative, 4).min() < 0
    with pytest.raises(ValueError, match="order"):
        parameter_count(3)
    with pytest.raises(ValueError, match="not positive"):
        continuous_image(Zpk([0.5], [-0.4], 1.0, DT))


def test_ratios_and_moduli_are_the_librarys_and_their_derivatives_are_exact(models, start):
    designed, x, sign = start
    fixed = discrete_controller(low_pass(30.0), DT)
    problem = _Problem(models, TARGETS, 4, sign, fixed, PROBES)
    ratio, slack, d_ratio, d_slack = problem.evaluate(x)
    # the same loops as the library's analysis of the continuous controller
    e = evaluate_on_set(models, designed * low_pass(30.0), 3, margins=False)
    np.testing.assert_allclose(ratio, (e.damping_ratios / np.array(TARGETS)).ravel(), rtol=1e-9)
    # the largest modulus of each loop's poles other than the targeted modes' (and their
    # conjugates), from the library's batched analysis (not the search's own eigenvalues)
    from waveabsorb.robust.refine import other_radius

    largest = 1.0 - slack.reshape(-1, 6)[: models.n_models, 0] - STABILITY_MARGIN
    total = discrete_controller(designed * low_pass(30.0), DT)
    for k, plant in enumerate(models.plants):
        assert largest[k] == pytest.approx(other_radius(plant, total, 3), rel=1e-12)
    # derivatives from eigenvectors against central differences of the values (h = 1e-4:
    # truncation ~h² ≈ 1e-8, where a smaller h is swamped by the eigenvalues' rounding)
    h = 1e-4
    for p in range(x.size):
        step = np.zeros(x.size)
        step[p] = h
        r_plus, s_plus, *_ = problem.evaluate(x + step)
        r_minus, s_minus, *_ = problem.evaluate(x - step)
        np.testing.assert_allclose(d_ratio[:, p], (r_plus - r_minus) / (2 * h),
                                   rtol=1e-5, atol=1e-7)  # fmt: skip
        np.testing.assert_allclose(d_slack[:, p], (s_plus - s_minus) / (2 * h),
                                   rtol=1e-5, atol=1e-8)  # fmt: skip


def test_the_search_is_never_worse_than_its_start_and_its_result_is_feasible(models, start):
    _, x, sign = start
    fixed = discrete_controller(low_pass(30.0), DT)
    result = epigraph_search(models, TARGETS, x, sign, 4, fixed=fixed, probes=PROBES,
                             maxiter=25, restarts=2)  # fmt: skip
    assert math.isfinite(result.start_value)
    assert result.value > result.start_value  # the lead–lag is far from any optimum
    controller = continuous_image(sections_discrete(result.parameters, 4, sign, DT))
    controller = controller * low_pass(30.0)
    e = evaluate_on_set(models, controller, 3)
    assert e.all_stable
    assert np.min(e.damping_ratios / np.array(TARGETS)) == pytest.approx(result.value, rel=1e-9)
    probed = evaluate_on_set(models, controller, 3, gains=np.geomspace(1.0, 2.0, 60))
    assert all(bool(p.stable[0]) for p in probed)  # also between the probed factors
    assert e.gain_margin_db >= 20 * math.log10(2.0) - 1e-9


def test_the_check_grid_spans_the_box_and_holds_its_corners(models):
    from waveabsorb.robust.models import extended, grid_set

    grid = grid_set(default_beam(), None, DT, 4)
    assert grid.n_models == 16 and grid.names == models.names
    lows, highs = grid.values.min(axis=0), grid.values.max(axis=0)
    corners = models.values[1:]  # the design set's corners are the grid's corners
    assert np.all(np.isclose(corners, lows) | np.isclose(corners, highs))
    assert {tuple(np.round(c / highs, 12)) for c in corners} <= {
        tuple(np.round(v / highs, 12)) for v in grid.values
    }
    more = extended(models, grid, [5, 7])
    assert more.n_models == models.n_models + 2
    np.testing.assert_array_equal(more.values[-2:], grid.values[[5, 7]])
    assert more.plants[-1] is grid.plants[7]
    with pytest.raises(ValueError, match="points"):
        grid_set(default_beam(), None, DT, 100)  # 10 000 loops


def test_the_cutting_plane_adds_the_boxs_worst_loop_until_the_check_agrees(models, start):
    """Designed on the nominal loop alone, checked over the box (its corners as the grid, then
    local searches): the refinement must add loops its first result fails, and end with a
    controller the check agrees with."""
    from waveabsorb.robust.models import BoxCheck, ModelSet
    from waveabsorb.robust.refine import refine_designed_part

    designed, _, _ = start
    nominal = ModelSet(models.names, models.values[:1], models.plants[:1], DT,
                       models.elastic_frequencies_hz)  # fmt: skip
    lower, upper = models.values[1:].min(axis=0), models.values[1:].max(axis=0)
    box = BoxCheck(models, lower, upper, default_beam())
    refined, refinement = refine_designed_part(
        nominal, designed, TARGETS, filter_cutoff_rad_s=30.0, probes=PROBES, runs=2, box=box,
    )  # fmt: skip
    assert 1 <= refinement.rounds < 8
    assert refinement.models.n_models == 1 + len(refinement.added) == 1 + refinement.rounds
    assert np.all((refinement.added >= lower - 1e-9) & (refinement.added <= upper + 1e-9))
    controller = refined * low_pass(30.0)
    on_set = evaluate_on_set(refinement.models, controller, 3, margins=False)
    ratio = np.min(on_set.damping_ratios / np.array(TARGETS))
    assert ratio == pytest.approx(refinement.search.value, rel=1e-9)
    worst = refinement.worst  # the check of the returned design
    assert worst.ratio >= ratio - 1e-3 and worst.other_radius <= 1.0 - STABILITY_MARGIN
    on_corners = evaluate_on_set(models, controller, 3, margins=False)
    assert on_corners.all_stable
    assert np.min(on_corners.damping_ratios / np.array(TARGETS)) >= worst.ratio - 1e-12


def test_the_box_check_finds_an_aliased_band_the_grid_steps_over():
    """A design refined against a 21-point grid alone: stable on every loop of the grid, but
    elastic mode 6 (231 Hz), aliased onto 31.5 Hz, is unstable for E between two grid points."""
    from pathlib import Path

    from waveabsorb.controllers.designed import load_controller
    from waveabsorb.robust.models import box_check, set_of
    from waveabsorb.robust.refine import other_radius, worst_in_box

    path = Path(__file__).parent / "references" / "fss_order8_aliased_band.json"
    controller = load_controller(path).zpk
    box = box_check(default_beam(), None, DT, 21)
    zd = discrete_controller(controller, DT)
    on_grid = evaluate_on_set(box.grid, controller, 3, margins=False)
    assert on_grid.all_stable
    assert max(other_radius(p, zd, 3) for p in box.grid.plants) < 1.0
    worst = worst_in_box(box, controller, TARGETS)
    assert worst.ratio == -math.inf and worst.other_radius > 1.0
    e_step = (box.upper[0] - box.lower[0]) / 20
    nominal_e = default_beam().youngs_modulus_pa
    assert 1.01 * nominal_e < worst.row[0] < 1.04 * nominal_e
    # independently: a fine line of E through the found band, at its tip mass, by the library's
    # batched analysis — unstable inside, stable at the grid's E on either side of it
    k = np.floor((worst.row[0] - box.lower[0]) / e_step)
    e_values = box.lower[0] + e_step * np.array([k, *np.linspace(k + 0.05, k + 0.95, 19), k + 1])
    rows = np.column_stack([e_values, np.full(e_values.size, worst.row[1])])
    line = evaluate_on_set(set_of(default_beam(), box.grid.names, rows, DT), controller, 3,
                           margins=False)  # fmt: skip
    assert line.stable[0] and line.stable[-1] and not line.stable[1:-1].all()


def test_the_decay_floor_is_the_mode1_targets_unless_stated():
    from waveabsorb.robust.epigraph import decay_margin
    from waveabsorb.robust.synthesis import DesignSpec

    # a pole of modulus 1 − δ decays at σ: |z| = e^{−σT}
    assert 1.0 - decay_margin(0.25, DT) == pytest.approx(math.exp(-0.25 * DT), rel=1e-15)
    assert DesignSpec().decay_per_s(1.0273) == pytest.approx(0.037 * 2 * math.pi * 1.0273)
    assert DesignSpec(min_decay_per_s=0.5).decay_per_s(1.0273) == 0.5
    with pytest.raises(ValueError, match="min_decay_per_s"):
        DesignSpec(min_decay_per_s=0.0)
