"""The rigid-hub root: beam clamped to the rim of a freely rotating hub.

References are independent of the code under test: a dense free-free assembly typed from
the textbook element matrices with the constraint w₀ = Rψ, θ₀ = ψ applied by hand, the
clamped finite-element model (the J → ∞ limit), the rigid-body inertia about the hub axis
by hand, and the closed form of a massless cantilever with a tip mass on a free hub.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from tests.references.beams import textbook_free_free
from waveabsorb.beam.description import Beam, LumpedMass
from waveabsorb.beam.fe import assemble, full_dof_vectors, stiffness_factor
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam
from waveabsorb.plant.modal import input_vector, modal_plant


def hub_variant(beam: Beam, inertia: float, radius: float) -> Beam:
    data = beam.model_dump(exclude_none=True)
    data.update(root="hub", hub_inertia_kg_m2=inertia, hub_radius_m=radius)
    return Beam.model_validate(data)


def test_hub_assembly_matches_hand_constraint_transformation():
    beam = hub_variant(default_beam(), 3.0, 0.25)
    k_full, m_full = textbook_free_free(
        beam.flexural_rigidity_n_m2, beam.linear_density_kg_m, beam.lengths_m
    )
    for lumped in beam.lumped_masses:
        m_full[2 * lumped.node, 2 * lumped.node] += lumped.mass_kg
        m_full[2 * lumped.node + 1, 2 * lumped.node + 1] += lumped.rotary_inertia_kg_m2
    n_full = k_full.shape[0]
    # q_full = T [ψ, w1, θ1, …]: w0 = Rψ, θ0 = ψ.
    t = np.zeros((n_full, n_full - 1))
    t[0, 0], t[1, 0] = 0.25, 1.0
    t[2:, 1:] = np.eye(n_full - 2)
    k_ref = t.T @ k_full @ t
    m_ref = t.T @ m_full @ t
    m_ref[0, 0] += 3.0
    fe = assemble(beam)
    np.testing.assert_allclose(fe.stiffness_dense(), k_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(fe.mass_dense(), m_ref, rtol=1e-12, atol=1e-15)
    assert fe.dof(0, "theta") == 0 and fe.dof(0, "w") is None


@pytest.mark.parametrize("method", ["dense", "shift-invert"])
def test_large_hub_inertia_tends_to_the_clamped_beam(method):
    clamped = default_beam()
    reference = modal_analysis(assemble(clamped), 6).frequencies_hz
    previous = np.inf
    for inertia in (1.0, 1e2, 1e4, 1e8):
        hub = modal_analysis(assemble(hub_variant(clamped, inertia, 0.3)), 7, method=method)
        assert abs(hub.frequencies_hz[0]) < 1e-6  # the rigid rotation
        error = np.max(np.abs(hub.frequencies_hz[1:] / reference - 1.0))
        assert error < previous
        previous = error
    assert previous < 1e-7
    # A free hub stiffens the root's effective boundary: every elastic mode rises.
    light = modal_analysis(assemble(hub_variant(clamped, 1.0, 0.3)), 7).frequencies_hz
    assert np.all(light[1:] > reference)


@pytest.mark.parametrize("method", ["dense", "shift-invert"])
def test_free_hub_has_exactly_one_rigid_mode_and_the_right_inertia(method):
    beam = hub_variant(default_beam(), 2.0, 0.3)
    modal = modal_analysis(assemble(beam), 5, method=method)
    f = modal.frequencies_hz
    assert abs(f[0]) < 1e-6 and np.all(f[1:] > 0.5)
    # Rigid mode: θ = ψ everywhere, w = (R + x)ψ, with ψ = 1/√I_total (mass-normalized).
    w, theta = modal.node_shapes()
    x = beam.node_positions_m
    psi = theta[0, 0]
    np.testing.assert_allclose(theta[:, 0], psi, rtol=1e-8)
    np.testing.assert_allclose(w[:, 0], (0.3 + x) * psi, rtol=1e-8)
    rho_a = beam.linear_density_kg_m
    total = 2.0 + rho_a * ((0.3 + x[-1]) ** 3 - 0.3**3) / 3.0
    for lumped in beam.lumped_masses:
        total += lumped.mass_kg * (0.3 + x[lumped.node]) ** 2 + lumped.rotary_inertia_kg_m2
    np.testing.assert_allclose(abs(psi), 1.0 / np.sqrt(total), rtol=1e-8)


def test_massless_cantilever_with_tip_mass_on_free_hub_matches_closed_form():
    # Hermite cubics are exact for the static tip-load shape, so with negligible beam mass
    # the FE model is the 2-DOF system ω² = k(1/m + (R + L)²/J), k = 3EI/L³.
    ei, length, tip_mass, inertia, radius = 2.0, 0.8, 0.5, 0.7, 0.2
    beam = Beam(
        youngs_modulus_pa=ei,
        second_moment_m4=1.0,
        mass_per_length_kg_m=1e-12,
        length_m=length,
        elements=4,
        root="hub",
        hub_inertia_kg_m2=inertia,
        hub_radius_m=radius,
        lumped_masses=(LumpedMass(node=4, mass_kg=tip_mass, rotary_inertia_kg_m2=0.0),),
    )
    omega = modal_analysis(assemble(beam), 2).natural_frequencies_rad_s
    stiffness = 3 * ei / length**3
    expected = np.sqrt(stiffness * (1 / tip_mass + (radius + length) ** 2 / inertia))
    assert abs(omega[0]) < 1e-6
    np.testing.assert_allclose(omega[1], expected, rtol=1e-8)


def test_stiffness_factor_keeps_rigid_rotation_exact_on_a_fine_mesh():
    beam = Beam(
        youngs_modulus_pa=71e9, second_moment_m4=8.5e-12, mass_per_length_kg_m=0.11,
        length_m=0.7, elements=5000, root="hub", hub_inertia_kg_m2=4.0, hub_radius_m=0.3,
    )  # fmt: skip
    fe = assemble(beam)
    # The rigid rotation in reduced coordinates, written from the geometry by hand.
    x = beam.node_positions_m
    full = np.column_stack([0.3 + x, np.ones_like(x)]).ravel()
    rigid = full[fe.free_dofs]
    rigid[0] = 1.0  # ψ
    np.testing.assert_allclose(full_dof_vectors(fe, rigid[:, None])[:, 0], full, rtol=1e-15)
    g = stiffness_factor(fe, rigid[:, None])
    # Relative to one element's natural stiffness √(EI/h) per unit rotation.
    scale = np.sqrt(beam.flexural_rigidity_n_m2 / beam.lengths_m[0])
    assert np.max(np.abs(g)) < 1e-9 * scale
    modal = modal_analysis(fe, 3)  # shift-invert (10,001 DOFs)
    assert abs(modal.frequencies_hz[0]) < 1e-5
    coarse_beam = Beam.model_validate({**beam.model_dump(exclude_none=True), "elements": 200})
    coarse = modal_analysis(assemble(coarse_beam), 3)
    np.testing.assert_allclose(modal.frequencies_hz[1:], coarse.frequencies_hz[1:], rtol=1e-6)


def test_hub_torque_input_drives_the_rigid_mode_and_needs_a_hub():
    beam = hub_variant(default_beam(), 2.0, 0.3)
    modal = modal_analysis(assemble(beam), 4)
    plant = modal_plant(modal, 4, inputs=("hub_torque", "actuator"))
    _, theta = modal.node_shapes()
    np.testing.assert_allclose(plant.modal_input[:, 0], theta[0], rtol=1e-12)
    # The patch's moment pair is internal: it cannot spin the whole body.
    assert abs(plant.modal_input[0, 1]) < 1e-12 * np.max(np.abs(plant.modal_input[:, 1]))
    with pytest.raises(ValueError, match="hub_torque"):
        input_vector(assemble(default_beam()), "hub_torque")


def test_hub_fields_are_required_iff_root_is_hub():
    data = default_beam().model_dump(exclude_none=True)
    with pytest.raises(ValidationError, match="hub_inertia_kg_m2"):
        Beam.model_validate({**data, "root": "hub"})
    with pytest.raises(ValidationError, match="apply only"):
        Beam.model_validate({**data, "hub_inertia_kg_m2": 1.0, "hub_radius_m": 0.1})
    with pytest.raises(ValidationError):
        Beam.model_validate({**data, "root": "hub", "hub_inertia_kg_m2": -1.0,
                             "hub_radius_m": 0.1})  # fmt: skip
    with pytest.raises(ValidationError):
        Beam.model_validate({**data, "tip": "hub"})
