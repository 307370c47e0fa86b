"""The modal plant: realization, frequency response and python-control interoperability."""

from __future__ import annotations

import control
import numpy as np
import pytest

from waveabsorb.beam.description import Beam, Patch
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam
from waveabsorb.plant.modal import modal_plant


@pytest.fixture(scope="module")
def fss_modal():
    return modal_analysis(assemble(default_beam()))


def test_state_space_matches_modal_sum(fss_modal):
    plant = modal_plant(fss_modal, 6, outputs=("sensor", "tip", "theta_rate:4"))
    a, b, c, d = plant.state_space()
    omega = np.logspace(-1, 4, 37)
    direct = np.array([c @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b) + d for w in omega])
    np.testing.assert_allclose(plant.frequency_response(omega), direct, rtol=1e-9, atol=1e-18)
    assert plant.frequency_response(omega).shape == (37, 3, 1)


def test_plant_poles_are_the_damped_modes(fss_modal):
    plant = modal_plant(fss_modal, 16)
    poles = np.linalg.eigvals(plant.state_space()[0])
    omega = fss_modal.natural_frequencies_rad_s
    zeta = default_beam().damping_ratios(16)
    expected = -zeta * omega + 1j * omega * np.sqrt(1 - zeta**2)
    upper = np.sort_complex(poles[poles.imag > 0])
    np.testing.assert_allclose(upper, np.sort_complex(expected), rtol=1e-12)


def test_collocated_sensor_gives_a_positive_real_rate_response(fss_modal):
    # θ̇/M of a collocated moment pair is passive: Re ≥ 0 at every frequency.
    plant = modal_plant(fss_modal, 16, outputs=("sensor_rate",))
    response = plant.frequency_response(np.logspace(-1, 5, 500))[:, 0, 0]
    assert np.all(response.real >= -1e-15)


def test_fss_patch_is_beam_m_theta_1(fss_modal):
    plant = modal_plant(fss_modal, 16)
    phi = fss_modal.mode_shapes
    # BEAM.M: f(2) = 1 and the sensor reads q(2) = θ₁.
    np.testing.assert_allclose(plant.modal_input[:, 0], phi[1], rtol=1e-14)
    np.testing.assert_allclose(plant.modal_output[0], phi[1], rtol=1e-14)


def test_patch_away_from_root_is_a_moment_pair():
    beam = Beam(
        youngs_modulus_pa=1.0, second_moment_m4=1.0, mass_per_length_kg_m=1.0, length_m=1.0,
        elements=6, patch=Patch(start_node=2, end_node=4),
    )  # fmt: skip
    fe = assemble(beam)
    modal = modal_analysis(fe)
    plant = modal_plant(modal, inputs=("actuator", "moment:4", "moment:2"))
    np.testing.assert_allclose(
        plant.modal_input[:, 0], plant.modal_input[:, 1] - plant.modal_input[:, 2], atol=1e-13
    )


def test_to_control_matches(fss_modal):
    plant = modal_plant(fss_modal, 5)
    omega = np.logspace(0, 3, 50)
    sys = plant.to_control()
    assert isinstance(sys, control.StateSpace)
    ours = plant.frequency_response(omega)[:, 0, 0]
    theirs = sys(1j * omega)
    np.testing.assert_allclose(ours, np.ravel(theirs), rtol=1e-10)
    tf = plant.to_control("tf")
    np.testing.assert_allclose(np.ravel(tf(1j * omega)), ours, rtol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"modes": 0}, "modes"),
        ({"modes": 17}, "modes"),
        ({"outputs": ("speed",)}, "kind"),
        ({"outputs": ("w",)}, "node"),
        ({"inputs": ("force:99",)}, "node"),
        ({"inputs": ()}, "inputs"),
        ({"damping_ratios": [0.1, 0.2]}, "damping"),
    ],
)
def test_bad_plant_requests(fss_modal, kwargs, match):
    with pytest.raises(ValueError, match=match):
        modal_plant(fss_modal, **kwargs)


def test_frequency_response_rejects_empty_and_non_finite(fss_modal):
    plant = modal_plant(fss_modal, 3)
    with pytest.raises(ValueError, match="omega"):
        plant.frequency_response([])
    with pytest.raises(ValueError, match="finite"):
        plant.evaluate([np.inf])


def test_short_damping_list_is_an_error():
    beam = default_beam().model_copy(update={"damping_ratio": (0.01, 0.02)})
    modal = modal_analysis(assemble(beam))
    with pytest.raises(ValueError, match="damping_ratio lists 2 modes but 3"):
        modal_plant(modal, 3)
    assert modal_plant(modal, 2).damping_ratios.tolist() == [0.01, 0.02]
