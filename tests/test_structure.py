"""Frames and trusses: one member = the beam, FE → exact, Wittrick–Williams, an L-frame
frequency equation derived here, joint wave scattering, passivity, the truss closed loop."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq

from waveabsorb.beam.description import Beam
from waveabsorb.beam.exact import exact_beam
from waveabsorb.beam.exact_modes import natural_frequencies as beam_frequencies
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import modal_analysis
from waveabsorb.config import default_beam
from waveabsorb.structure.closed_loop import absorbed_power_w, closed_loop
from waveabsorb.structure.control import design_controllers
from waveabsorb.structure.description import Member, Node, Structure
from waveabsorb.structure.exact import axial_entries, exact_frame
from waveabsorb.structure.exact_modes import mode_count, natural_frequencies
from waveabsorb.structure.fe import assemble_frame, frame_modes
from waveabsorb.structure.presets import lframe, structure_from_beam, truss10
from waveabsorb.structure.waves import joint_scattering, moment_impedance

SECTION = dict(youngs_modulus_pa=71e9, second_moment_m4=6.6e-11, area_m2=8.1e-5)
SECTION["density_kg_m3"] = 2700.0


# One member = the beam -----------------------------------------------------------------
def test_fss_as_members_reproduces_the_beam_fe_and_exact_frequencies():
    beam = default_beam()
    structure = structure_from_beam(beam)
    fe = modal_analysis(assemble(beam), 8).natural_frequencies_rad_s
    frame = frame_modes(assemble_frame(structure), 8).natural_frequencies_rad_s
    # The first axial mode (≈ 13,700 rad/s) lies above the eighth bending mode.
    np.testing.assert_allclose(frame, fe, rtol=1e-9)
    exact = beam_frequencies(exact_beam(beam, damping="none"), 8)
    np.testing.assert_allclose(natural_frequencies(exact_frame(structure), 8), exact, rtol=1e-9)


@pytest.mark.parametrize("angle_deg", [0.0, 37.0, 90.0])
def test_a_one_member_cantilever_at_any_angle_is_the_uniform_beam(angle_deg):
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    structure = Structure(
        "one", (Node("A", 0.0, 0.0, "clamped"), Node("B", 1.2 * c, 1.2 * s)),
        (Member("A", "B", elements=12, **SECTION),),
    )  # fmt: skip
    beam = Beam.uniform(
        12, length_m=1.2, youngs_modulus_pa=71e9, second_moment_m4=6.6e-11,
        mass_per_length_kg_m=2700.0 * 8.1e-5,
    )  # fmt: skip
    bending = modal_analysis(assemble(beam), 5).natural_frequencies_rad_s
    frame = frame_modes(assemble_frame(structure), 5).natural_frequencies_rad_s
    np.testing.assert_allclose(frame, bending, rtol=1e-9)
    exact = beam_frequencies(exact_beam(beam, damping="none"), 5)
    np.testing.assert_allclose(natural_frequencies(exact_frame(structure), 5), exact, rtol=1e-9)


# The L-frame ----------------------------------------------------------------------------
def test_lframe_fe_converges_to_the_exact_frequencies():
    exact = natural_frequencies(exact_frame(lframe()), 10)
    coarse = frame_modes(assemble_frame(lframe(4)), 10).natural_frequencies_rad_s
    fine = frame_modes(assemble_frame(lframe(16)), 10).natural_frequencies_rad_s
    assert np.all(np.abs(fine / exact - 1.0) < 1e-3)
    assert np.all(fine >= exact * (1 - 1e-12))  # consistent-mass FE bounds from above
    assert np.abs(coarse / exact - 1.0).max() > 10 * np.abs(fine / exact - 1.0).max()


def _lframe_frequency_equation():
    """det of the 12 boundary and joint conditions of the clamped–free L-frame (column A→B
    along +y, 1 m; arm B→C along +x, 0.8 m), with axial rigidity, derived from the general
    solutions of EI w'''' = ρAω² w and EA u'' = −ρAω² u in each member (sympy)."""
    x, omega = sp.symbols("x omega", positive=True)
    ei = SECTION["youngs_modulus_pa"] * SECTION["second_moment_m4"]
    ea = SECTION["youngs_modulus_pa"] * SECTION["area_m2"]
    rho_a = SECTION["density_kg_m3"] * SECTION["area_m2"]
    beta = (omega**2 * rho_a / ei) ** sp.Rational(1, 4)
    gamma = omega * sp.sqrt(rho_a / ea)
    coeffs = sp.symbols("a0:12")
    basis_w = [sp.cos(beta * x), sp.sin(beta * x), sp.cosh(beta * x), sp.sinh(beta * x)]
    basis_u = [sp.cos(gamma * x), sp.sin(gamma * x)]
    w1 = sum(c * f for c, f in zip(coeffs[0:4], basis_w, strict=True))
    u1 = sum(c * f for c, f in zip(coeffs[4:6], basis_u, strict=True))
    w2 = sum(c * f for c, f in zip(coeffs[6:10], basis_w, strict=True))
    u2 = sum(c * f for c, f in zip(coeffs[10:12], basis_u, strict=True))
    d = sp.diff
    l1, l2 = 1.0, 0.8
    at = lambda expr, value: expr.subs(x, value)  # noqa: E731
    # Column: local x along +y, w1 along −x (global U = −w1, V = u1); arm: U = u2, V = w2.
    equations = [
        at(u1, 0), at(w1, 0), at(d(w1, x), 0),  # clamped at A
        at(-w1, l1) - at(u2, 0), at(u1, l1) - at(w2, 0), at(d(w1, x), l1) - at(d(w2, x), 0),
        # joint B: forces the joint applies to the column's far end (N = EAu', V = −EIw''',
        # M = EIw'') and to the arm's near end (N = −EAu', V = EIw''', M = −EIw'') sum to 0
        -(-ei * at(d(w1, x, 3), l1)) + (-ea * at(d(u2, x), 0)),  # global x
        ea * at(d(u1, x), l1) + ei * at(d(w2, x, 3), 0),  # global y
        ei * at(d(w1, x, 2), l1) - ei * at(d(w2, x, 2), 0),  # moment
        at(d(u2, x), l2), at(d(w2, x, 3), l2), at(d(w2, x, 2), l2),  # free at C
    ]  # fmt: skip
    matrix = sp.Matrix([[sp.diff(e, c) for c in coeffs] for e in equations])
    numeric = sp.lambdify(omega, matrix, "numpy")
    return lambda w: np.linalg.det(np.asarray(numeric(w), dtype=float))


def test_lframe_exact_frequencies_solve_the_frequency_equation_derived_here():
    exact = natural_frequencies(exact_frame(lframe()), 10)
    det = _lframe_frequency_equation()
    grid = np.linspace(1.0, 1.05 * exact[-1], 6000)
    values = np.array([det(w) for w in grid])
    crossings = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
    roots = np.array([brentq(det, grid[k], grid[k + 1], xtol=1e-13) for k in crossings])
    np.testing.assert_allclose(exact, roots[:10], rtol=1e-9)


# Wittrick–Williams ----------------------------------------------------------------------
def test_the_count_steps_by_one_at_each_truss_frequency_and_fe_bounds_every_mode():
    frame = exact_frame(truss10())
    omega = natural_frequencies(frame, 20)
    below = mode_count(frame, omega * (1 - 1e-9))
    above = mode_count(frame, omega * (1 + 1e-9))
    np.testing.assert_array_equal(below, np.arange(20))
    np.testing.assert_array_equal(above, np.arange(1, 21))
    fe = frame_modes(assemble_frame(truss10(elements=4)), 20).natural_frequencies_rad_s
    # A missed exact mode would put some FE frequency below its exact partner.
    assert np.all(fe >= omega * (1 - 1e-12)) and np.all(fe < omega * 1.002)


def test_axial_entries_are_overflow_free_and_match_the_closed_form():
    z = np.array([1e-5, 0.3 + 0.1j, 2.0j, 40.0 + 3.0j, -800.0 + 5.0j])
    coth, csch = axial_entries(z)
    safe = z[:3]
    np.testing.assert_allclose(coth[:3], safe / np.tanh(safe), rtol=1e-12)
    np.testing.assert_allclose(csch[:3], safe / np.sinh(safe), rtol=1e-12)
    assert np.all(np.isfinite(coth)) and np.all(np.isfinite(csch))
    assert abs(csch[-1]) < 1e-300 and abs(coth[-1] - 800.0 + 5.0j) < 1e-9


# Wave scattering at joints --------------------------------------------------------------
def _right_angle():
    nodes = (Node("P", -1.0, 0.0, "clamped"), Node("J", 0.0, 0.0), Node("Q", 0.0, 1.0, "clamped"))
    return Structure("corner", nodes, (Member("P", "J", **SECTION), Member("J", "Q", **SECTION)))


@pytest.mark.parametrize("node", ["J", "B3", "T5", "T10"])
def test_a_passive_joint_conserves_power(node):
    structure = _right_angle() if node == "J" else truss10()
    omega = np.geomspace(1.0, 1e5, 60)
    s = joint_scattering(structure, node, omega).power_matrix
    identity = np.eye(s.shape[1])
    assert np.abs(np.conj(np.swapaxes(s, 1, 2)) @ s - identity).max() < 1e-10


def test_bending_to_axial_conversion_at_a_right_angle_matches_its_closed_form():
    ei = SECTION["youngs_modulus_pa"] * SECTION["second_moment_m4"]
    ea = SECTION["youngs_modulus_pa"] * SECTION["area_m2"]
    rho_a = SECTION["density_kg_m3"] * SECTION["area_m2"]
    omega = 350.0
    k = (omega**2 * rho_a / ei) ** 0.25
    g = omega * np.sqrt(rho_a / ea)
    # Member 1 on x ≤ 0 (U = u₁, V = w₁), member 2 on y ≥ 0 (V = u₂, U = −w₂); a unit
    # bending wave e^(−jkx) arrives along member 1 (e^(jωt)).
    x, y = sp.symbols("x y", real=True)
    r, re_, ra, t, te, ta = sp.symbols("r re ra t te ta")
    j = sp.I
    w1 = sp.exp(-j * k * x) + r * sp.exp(j * k * x) + re_ * sp.exp(k * x)
    u1 = ra * sp.exp(j * g * x)
    w2 = t * sp.exp(-j * k * y) + te * sp.exp(-k * y)
    u2 = ta * sp.exp(-j * g * y)
    at1 = lambda e: e.subs(x, 0)  # noqa: E731
    at2 = lambda e: e.subs(y, 0)  # noqa: E731
    equations = [
        at1(u1) + at2(w2), at1(w1) - at2(u2), at1(sp.diff(w1, x)) - at2(sp.diff(w2, y)),
        ea * at1(sp.diff(u1, x)) - ei * at2(sp.diff(w2, y, 3)),  # Fx: N₁ − V₂
        -ei * at1(sp.diff(w1, x, 3)) - ea * at2(sp.diff(u2, y)),  # Fy: V₁ + N₂
        ei * at1(sp.diff(w1, x, 2)) - ei * at2(sp.diff(w2, y, 2)),  # moments
    ]  # fmt: skip
    solution = sp.solve(equations, [r, re_, ra, t, te, ta], dict=True)[0]
    incident = ei * omega * k**3
    axial_power = lambda a: 0.5 * omega * ea * g * abs(complex(a)) ** 2  # noqa: E731
    bending_power = lambda a: ei * omega * k**3 * abs(complex(a)) ** 2  # noqa: E731
    transmitted = axial_power(solution[ta]) / incident
    reflected = axial_power(solution[ra]) / incident
    s = joint_scattering(_right_angle(), "J", np.array([omega])).matrix[0]
    assert 1e-3 < transmitted < 1.0  # a real conversion, not a trivial zero
    np.testing.assert_allclose(abs(s[3, 1]) ** 2, transmitted, rtol=1e-9)
    np.testing.assert_allclose(abs(s[0, 1]) ** 2, reflected, rtol=1e-9)
    np.testing.assert_allclose(abs(s[1, 1]) ** 2, bending_power(solution[r]) / incident, rtol=1e-9)
    np.testing.assert_allclose(abs(s[4, 1]) ** 2, bending_power(solution[t]) / incident, rtol=1e-9)


def test_a_controlled_joint_absorbs_power_at_every_frequency():
    structure = truss10()
    omega = np.geomspace(1.0, 1e5, 80)
    kappa = design_controllers(structure, (20.0, 2000.0))[0].gain
    s = joint_scattering(structure, "T10", omega, moment_impedance(lambda x: kappa * np.sqrt(x)))
    p = s.power_matrix
    loss = np.linalg.eigvalsh(np.eye(p.shape[1]) - np.conj(np.swapaxes(p, 1, 2)) @ p)
    assert loss.min() > -1e-12 and np.all(loss.max(axis=1) > 1e-3)
    # In the whole truss, driven at a free joint: each controller absorbs P ≥ 0.
    controllers = design_controllers(structure, (20.0, 2000.0), rational=True)
    frame = exact_frame(structure)
    load = np.zeros(frame.n_dof)
    load[frame.joints.node_dofs[structure.node_number("B7"), 1]] = 1.0
    power = absorbed_power_w(structure, controllers, np.geomspace(5.0, 5e3, 400), load)
    assert power.min() >= 0.0 and power.max() > 0.0


def test_the_local_design_beats_a_tenfold_gain_error():
    structure = lframe()
    omega = np.geomspace(10.0, 3000.0, 40)
    best = design_controllers(structure, (10.0, 3000.0))[0]

    def fraction(gain):
        law = moment_impedance(lambda x: gain * np.sqrt(x))
        return joint_scattering(structure, "B", omega, law).absorbed_fraction().mean()

    assert best.absorbed_fraction >= max(fraction(best.gain * 10), fraction(best.gain / 10))


# The truss closed loop ------------------------------------------------------------------
def test_truss_closed_loop_damping_exact_and_fe_agree_within_one_percent():
    structure = truss10()
    omega = natural_frequencies(exact_frame(structure), 10)
    controllers = design_controllers(structure, (omega[0] / 3, 3 * omega[-1]), rational=True)
    loop = closed_loop(structure, controllers, 10)
    assert loop.fe_stable
    assert np.all(loop.exact_damping > 0.0)
    np.testing.assert_allclose(loop.fe_damping, loop.exact_damping, rtol=0.01)
    np.testing.assert_allclose(np.abs(loop.fe_poles), np.abs(loop.exact_poles), rtol=2e-3)


def test_an_offset_sensor_destabilizes_the_mode_both_models_predict():
    # A 5 cm noncollocated sensor adds damping to the low modes but drives mode 9
    # (≈ 914 rad/s, a bending wavelength of a few offsets) unstable: the exact loop and
    # the FE loop both say so, at the same pole.
    from dataclasses import replace

    from waveabsorb.structure.description import Actuator

    actuator = Actuator("B", "B-C", "moment", sensor_offset_m=0.05)
    structure = replace(lframe(8), actuators=(actuator,))
    controllers = design_controllers(structure, (2.0, 4000.0), rational=True)
    loop = closed_loop(structure, controllers, 9)
    assert not loop.fe_stable
    assert np.all(loop.exact_damping[:8] > 0.0) and loop.exact_damping[8] < 0.0
    assert loop.fe_damping[8] < 0.0
    np.testing.assert_allclose(loop.fe_damping[:4], loop.exact_damping[:4], rtol=0.01)
    collocated_actuator = replace(actuator, sensor_offset_m=0.0)
    collocated = closed_loop(
        replace(lframe(8), actuators=(collocated_actuator,)),
        design_controllers(lframe(8), (2.0, 4000.0), rational=True),
        9,
    )
    assert collocated.fe_stable and np.all(collocated.exact_damping > 0.0)


# Pinned joints and force actuators ---------------------------------------------------
def test_a_hinge_between_two_clamped_halves_has_the_cantilever_and_clamped_pinned_spectra():
    # Symmetric modes: the hinge carries no shear, each half is clamped–free (βh = 1.8751,
    # 4.6941, …); antisymmetric: the hinge does not move, each half is clamped–pinned
    # (βh = 3.9266, 7.0686, …). The axial modes (clamped–clamped rod of 2h) lie far above.
    h = 0.5
    nodes = (Node("A", 0.0, 0.0, "clamped"), Node("H", h, 0.0, joint="pinned"),
             Node("B", 2 * h, 0.0, "clamped"))  # fmt: skip
    structure = Structure(
        "hinged",
        nodes,
        (Member("A", "H", elements=24, **SECTION), Member("H", "B", elements=24, **SECTION)),
    )
    ei = SECTION["youngs_modulus_pa"] * SECTION["second_moment_m4"]
    rho_a = SECTION["density_kg_m3"] * SECTION["area_m2"]
    cantilever = [brentq(lambda b: np.cos(b) * np.cosh(b) + 1, a, a + 1) for a in (1.0, 4.0, 7.5)]
    pinned = [brentq(lambda b: np.tan(b) - np.tanh(b), a, a + 1) for a in (3.5, 6.6, 9.8)]
    beta = np.sort(np.concatenate([cantilever, pinned]))
    expected = beta**2 * np.sqrt(ei / (rho_a * h**4))
    exact = natural_frequencies(exact_frame(structure), 6)
    np.testing.assert_allclose(exact, expected, rtol=1e-9)
    fe = frame_modes(assemble_frame(structure), 6).natural_frequencies_rad_s
    np.testing.assert_allclose(fe, expected, rtol=1e-4)


def test_axial_dashpots_at_two_truss_joints_damp_the_truss_and_both_models_agree():
    from dataclasses import replace

    from waveabsorb.structure.description import Actuator

    base = truss10()
    structure = replace(
        base, actuators=(Actuator("B1", "B0-B1", "force"), Actuator("T1", "T0-T1", "force"))
    )
    omega = natural_frequencies(exact_frame(structure), 6)
    controllers = design_controllers(structure, (omega[0] / 3, 3 * omega[-1]))
    loop = closed_loop(structure, controllers, 6)
    assert loop.fe_stable and np.all(loop.exact_damping > 0.0)
    np.testing.assert_allclose(loop.fe_damping, loop.exact_damping, rtol=0.01)
    frame = exact_frame(structure)
    load = np.zeros(frame.n_dof)
    load[frame.joints.node_dofs[structure.node_number("T10"), 1]] = 1.0
    power = absorbed_power_w(structure, controllers, np.geomspace(5.0, 5e3, 300), load)
    assert power.min() >= 0.0


# Sampled-data loops -------------------------------------------------------------------
def test_sampled_loops_converge_to_the_continuous_loop_and_fail_at_nyquist_unfiltered():
    from waveabsorb.structure.sampled import sampled_closed_loop

    structure = lframe(8)
    omega = natural_frequencies(exact_frame(structure), 4)
    controllers = design_controllers(structure, (omega[0] / 3, 3 * omega[-1]), rational=True)
    continuous = closed_loop(structure, controllers, 4)
    errors = []
    for factor in (20, 80, 320):  # sample rate = factor × the 4th mode's frequency
        dt = 2 * np.pi / (factor * omega[-1])
        sampled = sampled_closed_loop(structure, controllers, dt)
        ratio = sampled.damping_near(continuous.fe_poles) / continuous.fe_damping
        errors.append(np.abs(ratio - 1.0).max())
        # The rational √s keeps a large gain far above the band: with every FE mode in the
        # plant, modes between 3× the band and Nyquist go unstable, the followed ones do not.
        assert not sampled.stable
        unstable = sampled.s_poles[np.abs(sampled.z_poles) >= 1.0]
        assert np.abs(unstable).min() > 3.0 * omega[-1]
    assert errors[0] > 2.5 * errors[1] > 6.0 * errors[2]
    assert errors[2] < 0.02


# The wave network -----------------------------------------------------------------------
@pytest.mark.parametrize("name", ["lframe", "truss10"])
def test_the_wave_network_gives_the_dynamic_stiffness_response_and_frequencies(name):
    from waveabsorb.structure.network import network_response, network_singularity

    structure = lframe() if name == "lframe" else truss10()
    frame = exact_frame(structure)
    omega = np.array([3.0, 50.0, 777.0, 3000.0])
    loads = np.zeros((frame.n_dof, 2))
    loads[0, 0] = loads[-1, 1] = 1.0
    direct = frame.solve(1j * omega, loads)
    waves = network_response(structure, omega, loads)
    assert np.abs(waves - direct).max() < 1e-7 * np.abs(direct).max()
    natural = natural_frequencies(frame, 6)
    assert network_singularity(structure, natural).max() < 1e-11
    assert network_singularity(structure, 0.5 * (natural[1:] + natural[:-1])).min() > 1e-3


def test_the_wave_network_with_a_joint_controller_is_the_closed_loop_response():
    from waveabsorb.structure.network import network_response

    structure = lframe()
    frame = exact_frame(structure)
    kappa = 6.0
    law = moment_impedance(lambda s: kappa * np.sqrt(s))
    theta_b = frame.joints.node_dofs[structure.node_number("B"), 2]

    def extra(s):
        out = np.zeros((s.size, frame.n_dof, frame.n_dof), dtype=complex)
        out[:, theta_b, theta_b] = kappa * np.sqrt(s)
        return out

    omega = np.geomspace(2.0, 2000.0, 7)
    loads = np.zeros((frame.n_dof, 1))
    loads[-2, 0] = 1.0  # a transverse force at the free end
    direct = frame.solve(1j * omega, loads, extra)
    waves = network_response(structure, omega, loads, {"B": law})
    assert np.abs(waves - direct).max() < 1e-7 * np.abs(direct).max()


def test_each_joints_power_share_is_what_its_controller_adds_to_the_damping():
    # Lightly damped, well-separated modes (truss modes 1–3): removing one controller
    # leaves the damping the other's share says (first-order perturbation of ζ ∝ ΣP).
    from dataclasses import replace

    structure = truss10()
    controllers = design_controllers(structure, (15.0, 1800.0))
    both = closed_loop(structure, controllers, 3, fe=False)
    assert np.all(both.power_share >= 0.0)
    np.testing.assert_allclose(both.power_share.sum(axis=1), 1.0, rtol=1e-12)
    tip_only = closed_loop(
        replace(structure, actuators=structure.actuators[:1]), controllers[:1], 3, fe=False
    )
    np.testing.assert_allclose(
        tip_only.exact_damping / both.exact_damping, both.power_share[:, 0], rtol=0.02
    )


def test_oversized_models_are_refused_before_any_work():
    from waveabsorb.structure import exact as exact_module
    from waveabsorb.structure import fe as fe_module

    nodes = tuple(Node(f"N{k}", float(k), 0.0, "clamped" if k == 0 else "free") for k in range(602))
    members = tuple(Member(f"N{k}", f"N{k + 1}", elements=400, **SECTION) for k in range(601))
    chain = Structure("long", nodes, members)
    frame = exact_frame(chain)  # 1,803 joint DOFs: its frequencies are counted on the band,
    with pytest.raises(ValueError, match=f"at most {exact_module.MAX_DOFS:,}"):
        frame.dynamic_stiffness(np.array([1j]))  # its dense matrices refused
    with pytest.raises(ValueError, match=f"at most {fe_module.MAX_FE_ELEMENTS}"):
        assemble_frame(chain)
    section = dict(SECTION, second_moment_m4=None, shear_modulus_pa=26e9, second_moment_y_m4=2e-8,
                   second_moment_z_m4=2e-8, torsion_constant_m4=4e-8)  # fmt: skip
    n = exact_module.MAX_BANDED_DOFS // 6 + 1
    nodes = tuple(Node(f"N{k}", 0.0, 0.0, "clamped" if k == 0 else "free", z_m=float(k))
                  for k in range(n + 1))  # fmt: skip
    spatial = Structure("tall", nodes, tuple(Member(f"N{k}", f"N{k + 1}", elements=1, **section)
                                             for k in range(n)))  # fmt: skip
    with pytest.raises(ValueError, match=f"at most {exact_module.MAX_BANDED_DOFS:,}"):
        exact_frame(spatial)


def test_a_symmetric_cross_keeps_its_unreachable_twin_modes_and_damps_the_rest():
    # Four identical arms clamped at their tips, a free centre with a moment actuator: the
    # arms' clamped–clamped modes (the centre at rest) are a triple root of the exact
    # model, sitting on the members' own poles; no controller reaches them. The exact loop
    # must follow them (pole-free determinant, Aberth-separated twins) and leave them
    # undamped, damp the others, and agree with the FE loop.
    nodes = (Node("O", 0.0, 0.0), *(Node(k, x, y, "clamped") for k, x, y in
             (("E", 1, 0), ("N", 0, 1), ("W", -1, 0), ("S", 0, -1))))  # fmt: skip
    members = tuple(Member("O", k, elements=8, **SECTION) for k in "ENWS")
    from waveabsorb.structure.description import Actuator

    structure = Structure("cross", nodes, members, actuators=(Actuator("O", "O-E"),))
    omega = natural_frequencies(exact_frame(structure), 8)
    controllers = design_controllers(structure, (omega[0] / 3, 3 * omega[-1]), rational=True)
    loop = closed_loop(structure, controllers, 8)
    assert loop.fe_stable
    reached = loop.exact_damping > 1e-6
    np.testing.assert_array_equal(reached, [True, False, False, False, True, False, False, False])
    np.testing.assert_allclose(loop.fe_damping[reached], loop.exact_damping[reached], rtol=0.01)
    assert np.all(np.abs(loop.exact_damping[~reached]) < 1e-12)
    np.testing.assert_allclose(loop.power_share[reached], 1.0, rtol=1e-12)  # one controller
