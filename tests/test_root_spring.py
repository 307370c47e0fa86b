"""A compliant root: springs k_w, k_θ at x = 0 in the FE model, the exact model and the wave
junction. References: the rigid end conditions themselves (the limits k → ∞ and k → 0), and
for the junction the identity "spring in parallel with the actuator = controller C + k_θ"
(which holds only with the spring's physical sign)."""

import numpy as np
import pytest

import waveabsorb as wa
from waveabsorb.beam.description import Beam
from waveabsorb.beam.exact import exact_beam, natural_frequencies
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.waves.basis import WaveMedium
from waveabsorb.waves.junction import (
    four_block,
    passive_end,
    root_junction,
    thesis_junction,
    with_springs,
)
from waveabsorb.waves.power import absorbed_fraction, half_differentiator


def _beam(**changes) -> Beam:
    return Beam.model_validate(wa.fss().model_dump(exclude_none=True) | changes)


def _fe_hz(beam: Beam, count: int = 4) -> np.ndarray:
    return modal_analysis(assemble(beam), count=count).natural_frequencies_rad_s / (2 * np.pi)


def _exact_hz(beam: Beam, count: int = 4) -> np.ndarray:
    return natural_frequencies(exact_beam(beam, damping="none"), count) / (2 * np.pi)


@pytest.mark.parametrize("model", [_fe_hz, _exact_hz])
def test_stiff_springs_are_the_clamp(model):
    clamped = model(_beam())
    stiff = model(
        _beam(root_rotational_stiffness_nm_per_rad=1e13, root_translational_stiffness_n_per_m=1e15)
    )
    np.testing.assert_allclose(stiff, clamped, rtol=1e-6)


@pytest.mark.parametrize("model", [_fe_hz, _exact_hz])
def test_soft_rotational_spring_is_the_pin(model):
    # Tip pinned too, so that the pinned root leaves no rigid-body mode to compare.
    pinned = model(_beam(root="pinned", tip="pinned"))
    soft = model(_beam(tip="pinned", root_rotational_stiffness_nm_per_rad=1e-9))
    np.testing.assert_allclose(soft, pinned, rtol=1e-6)


def test_fe_and_exact_agree_on_a_compliant_root():
    beam = _beam(
        root_rotational_stiffness_nm_per_rad=30.0, root_translational_stiffness_n_per_m=1e5
    )
    fine = Beam.uniform(
        64, length_m=0.5, youngs_modulus_pa=71e9, second_moment_m4=8.46825e-12,
        mass_per_length_kg_m=0.112014, root_rotational_stiffness_nm_per_rad=30.0,
        root_translational_stiffness_n_per_m=1e5,
    )  # fmt: skip
    np.testing.assert_allclose(_fe_hz(fine, 3), _exact_hz(fine, 3), rtol=1e-6)
    # The spring lowers every frequency of the FSS beam, mode 1 most in relative terms.
    drop = _exact_hz(beam) / _exact_hz(_beam()) - 1.0
    assert np.all(drop < 0.0)
    assert drop[0] < drop[1]


def test_springs_refused_where_they_replace_nothing():
    with pytest.raises(ValueError, match="root_rotational_stiffness_nm_per_rad replaces"):
        _beam(root="pinned", root_rotational_stiffness_nm_per_rad=10.0)
    with pytest.raises(ValueError, match="root_translational_stiffness_n_per_m replaces"):
        _beam(root="guided", root_translational_stiffness_n_per_m=10.0)
    with pytest.raises(ValueError, match="root_rotational_stiffness_nm_per_rad"):
        _beam(root_rotational_stiffness_nm_per_rad=-1.0)


MEDIUM = WaveMedium.from_beam(wa.fss())
S = 1j * 2 * np.pi * np.geomspace(0.1, 1000.0, 9)


def test_junction_limits():
    clamped = four_block(passive_end("clamped"), S, MEDIUM).S
    pinned = four_block(passive_end("pinned"), S, MEDIUM).S
    stiff = four_block(with_springs(passive_end("pinned"), 0.0, 1e15), S, MEDIUM).S
    soft = four_block(with_springs(passive_end("pinned"), 0.0, 1e-12), S, MEDIUM).S
    np.testing.assert_allclose(stiff, clamped, atol=1e-6)
    np.testing.assert_allclose(soft, pinned, atol=1e-6)
    both = four_block(with_springs(passive_end("free"), 1e18, 1e15), S, MEDIUM).S
    np.testing.assert_allclose(both, clamped, atol=1e-6)


def test_spring_is_a_controller_in_parallel_and_absorbs_nothing():
    omega = S.imag
    kappa = wa.kappa_hinf(wa.fss())
    k_theta = 0.5
    compliant = root_junction("clamped", (0.0, k_theta))
    with_spring = absorbed_fraction(compliant, MEDIUM, omega, half_differentiator(kappa))
    parallel = absorbed_fraction(
        thesis_junction(), MEDIUM, omega, lambda s: kappa * np.sqrt(s) + k_theta
    )
    np.testing.assert_allclose(with_spring, parallel, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(absorbed_fraction(compliant, MEDIUM, omega), 0.0, atol=1e-12)
    rigid = absorbed_fraction(thesis_junction(), MEDIUM, omega, half_differentiator(kappa))
    # The spring costs absorption, most at low frequency where k_θ outweighs κ√ω.
    loss = rigid - with_spring
    assert np.all(loss > 0.0) and loss[0] > loss[-1]
    # A stiff clamp leaves the actuator nothing to absorb with.
    stiff = root_junction("clamped", (0.0, 1e15))
    np.testing.assert_allclose(
        absorbed_fraction(stiff, MEDIUM, omega, half_differentiator(kappa)), 0.0, atol=1e-6
    )


def test_design_on_a_compliant_root_keeps_kappa_and_loses_power():
    rigid = wa.design(wa.fss())
    compliant = wa.design(_beam(root_rotational_stiffness_nm_per_rad=0.05))
    assert compliant.kappa_hinf == rigid.kappa_hinf
    assert compliant.absorbed_fraction_hinf < rigid.absorbed_fraction_hinf
    assert compliant.absorbed_fraction_power <= rigid.absorbed_fraction_power + 1e-12


HUB = {"root": "hub", "hub_inertia_kg_m2": 10.0, "hub_radius_m": 0.3}


def test_compliant_clamp_to_a_hub():
    rigid = _fe_hz(_beam(**HUB), 5)
    stiff = _fe_hz(_beam(**HUB, root_rotational_stiffness_nm_per_rad=1e12,
                         root_translational_stiffness_n_per_m=1e14), 5)  # fmt: skip
    np.testing.assert_allclose(stiff, rigid, rtol=1e-6, atol=1e-9)
    # A hub too heavy to move is the ground: the same springs on a fixed root.
    springs = {"root_rotational_stiffness_nm_per_rad": 36.0,
               "root_translational_stiffness_n_per_m": 1e5}  # fmt: skip
    heavy = _fe_hz(_beam(**HUB | {"hub_inertia_kg_m2": 1e9}, **springs), 5)
    ground = _fe_hz(_beam(**springs), 4)
    assert heavy[0] == 0.0  # the rigid rotation survives: the springs ride on the hub
    np.testing.assert_allclose(heavy[1:], ground, rtol=1e-6)
    # The hub's inputs and outputs stay on ψ, not on the beam's freed root rotation.
    from waveabsorb.plant.modal import input_vector, output_vector

    fe = assemble(_beam(**HUB, root_rotational_stiffness_nm_per_rad=36.0))
    torque = input_vector(fe, "hub_torque")
    angle, _ = output_vector(fe, "hub")
    assert torque[0] == 1.0 and np.count_nonzero(torque) == 1
    np.testing.assert_array_equal(angle, torque)
    assert fe.dof(0, "theta") == 1  # θ₀ is its own DOF now


def test_frequencies_near_a_guess_equal_the_full_search():
    from waveabsorb.beam.exact_modes import natural_frequencies_near

    nominal = _exact_hz(_beam()) * 2 * np.pi
    changed = exact_beam(
        _beam(youngs_modulus_pa=71e9 * 1.03, root_rotational_stiffness_nm_per_rad=50.0),
        damping="none",
    )
    np.testing.assert_allclose(
        natural_frequencies_near(changed, nominal), natural_frequencies(changed, 4), rtol=1e-13
    )
    # Guesses that do not isolate the modes (here: mode 2 guessed at mode 1) are refused.
    assert natural_frequencies_near(changed, nominal[[0, 0]] * [1.0, 1.5]) is None
