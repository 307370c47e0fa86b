"""The real-time controller object against SciPy's polynomial filter (independent)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter, zpk2tf

from waveabsorb.controllers.realtime import DiscreteController
from waveabsorb.controllers.zpk import Zpk


def test_step_matches_lfilter_of_the_same_zeros_and_poles():
    zeros = [0.9, 0.3 + 0.4j, 0.3 - 0.4j]
    poles = [0.95, 0.5 + 0.2j, 0.5 - 0.2j]
    tf = Zpk(zeros, poles, 1.7, dt=0.01)
    b, a = zpk2tf(zeros, poles, 1.7)
    e = np.random.default_rng(3).standard_normal(300)
    ctrl = DiscreteController.from_zpk(tf)
    np.testing.assert_allclose(ctrl.run(e), lfilter(b.real, a.real, e), rtol=1e-11, atol=1e-12)
    assert ctrl.order == 3 and ctrl.dt == 0.01


def test_state_reset_and_validation():
    ctrl = DiscreteController.from_zpk(Zpk([0.5], [0.2], 2.0, dt=0.1))
    first = ctrl.step(1.0)
    assert np.any(ctrl.state != 0)
    ctrl.reset()
    assert ctrl.step(1.0) == first
    with pytest.raises(ValueError, match="state"):
        ctrl.state = np.zeros(5)
    with pytest.raises(ValueError, match="discrete"):
        DiscreteController.from_zpk(Zpk([], [-1.0], 1.0))
    with pytest.raises(ValueError, match="dt"):
        DiscreteController(np.zeros((1, 1)), [1.0], [1.0], [0.0], 0.0)
