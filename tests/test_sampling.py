"""Plant discretization against SciPy's general (matrix-exponential / bilinear) routines."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete

from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam
from waveabsorb.plant.modal import modal_plant
from waveabsorb.plant.sampled import discretize_plant


@pytest.fixture(scope="module")
def plant():
    return modal_plant(modal_analysis(assemble(default_beam())), 16, outputs=("sensor", "tip"))


@pytest.mark.parametrize("dt", [0.01, 0.0025, 1e-5])
def test_zoh_equals_matrix_exponential(plant, dt):
    ours = discretize_plant(plant, dt, "zoh").state_space()
    theirs = cont2discrete(plant.state_space(), dt, method="zoh")[:4]
    for mine, ref in zip(ours, theirs, strict=True):
        np.testing.assert_allclose(mine, ref, rtol=1e-9, atol=1e-13 * np.abs(ref).max())


def test_tustin_equals_bilinear(plant):
    dt = 0.01
    ours = discretize_plant(plant, dt, "tustin")
    theirs = cont2discrete(plant.state_space(), dt, method="bilinear")[:4]
    for mine, ref in zip(ours.state_space(), theirs, strict=True):
        np.testing.assert_allclose(mine, ref, rtol=1e-10, atol=1e-14)


def test_prewarped_tustin_matches_at_the_warp_frequency(plant):
    # Prewarping makes the discrete response equal the continuous one exactly at ω₀, and
    # only there (away from it the usual Tustin warping remains).
    dt, w0 = 0.01, 50.0
    ours = discretize_plant(plant, dt, "tustin", prewarp_rad_s=w0)
    np.testing.assert_allclose(
        ours.frequency_response([w0]), plant.frequency_response([w0]), rtol=1e-10
    )
    plain = discretize_plant(plant, dt, "tustin")
    assert not np.allclose(plain.frequency_response([w0]), plant.frequency_response([w0]))


def test_discrete_evaluation_matches_state_space(plant):
    discrete = discretize_plant(plant, 0.005, "tustin")
    a, b, c, d = discrete.state_space()
    z = np.exp(1j * np.array([0.3, 2.0, 50.0]) * 0.005) * 1.01
    eye = np.eye(a.shape[0])
    direct = np.array([c @ np.linalg.solve(zi * eye - a, b) + d for zi in z])
    np.testing.assert_allclose(discrete.evaluate(z), direct, rtol=1e-10)


def test_bad_sampling(plant):
    for dt in (0.0, -0.01, float("nan")):
        with pytest.raises(ValueError, match="dt"):
            discretize_plant(plant, dt)
    with pytest.raises(ValueError, match="zoh"):
        discretize_plant(plant, 0.01, "euler")


@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_siso_evaluation_matches_state_space(method):
    siso = modal_plant(modal_analysis(assemble(default_beam())), 16)
    discrete = discretize_plant(siso, 0.01, method)
    a, b, c, d = discrete.state_space()
    z = np.exp(1j * np.array([0.5, 6.0, 111.0, 300.0]) * 0.01)
    eye = np.eye(a.shape[0])
    direct = np.array([c @ np.linalg.solve(zi * eye - a, b) + d for zi in z])
    np.testing.assert_allclose(discrete.evaluate(z), direct, rtol=1e-10)
