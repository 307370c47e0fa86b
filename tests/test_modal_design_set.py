"""The design set of a many-parameter box (issue 22: "a box of 6–12 dimensions"): up to 7
parameters every corner, beyond the two extreme corners and each with one parameter
flipped, and the check grid the box's vertices — independently enumerated here."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import waveabsorb as wa
from waveabsorb.plant.described import beam_description
from waveabsorb.robust.models import ALL_CORNERS, MAX_SET_PARAMETERS, box_check, model_set


def _vary(modes: int) -> tuple[str, ...]:
    return tuple(f"frequency_hz[{k}]=±10%" for k in range(1, modes + 1)) + tuple(
        f"damping_ratio[{k}]=0.001:0.01" for k in range(1, modes + 1)
    )


@pytest.mark.parametrize("modes", [3, 4, 6], ids=["6 parameters", "8", "12"])
def test_set_corners_and_check_vertices(modes):
    model = beam_description(wa.fss(), None, 6)
    vary = _vary(modes)
    d = len(vary)
    assert d <= MAX_SET_PARAMETERS
    models = model_set(model, vary, 0.01)
    low = np.array([model.modes[k].frequency_hz * 0.9 for k in range(modes)] + [0.001] * modes)
    high = np.array([model.modes[k].frequency_hz * 1.1 for k in range(modes)] + [0.01] * modes)
    corners = models.values[1:]
    if d <= ALL_CORNERS:
        expected = np.array(list(itertools.product(*zip(low, high, strict=True))))
    else:
        flips = [np.where(np.arange(d) == k, high, low) for k in range(d)]
        flips += [np.where(np.arange(d) == k, low, high) for k in range(d)]
        expected = np.vstack([low, high, *flips])
    assert corners.shape == expected.shape
    np.testing.assert_allclose(np.sort(corners, axis=0), np.sort(expected, axis=0), rtol=1e-12)
    for row in expected:  # every expected corner is in the set
        assert np.min(np.max(np.abs(corners - row) / np.abs(row), axis=1)) < 1e-12
    grid = box_check(model, vary, 0.01, 2).grid
    assert grid.n_models == 2**d  # with two points a parameter, the vertices: each end
    at_end = np.isclose(grid.values, low, rtol=1e-12) | np.isclose(grid.values, high, rtol=1e-12)
    assert at_end.all() and len({tuple(r) for r in grid.values}) == 2**d


def test_more_than_twelve_parameters_are_refused():
    model = beam_description(wa.fss(), None, 7)
    with pytest.raises(ValueError, match="at most 12 parameters"):
        model_set(model, _vary(7), 0.01)
