"""3-D frames: the exact and FE models against closed forms and each other, repeated
frequencies, the planar structure embedded in 3-D, and the 3-D description's refusals.

The closed forms are derived here, not taken from the code under test: a cantilever's
bending frequencies are (βₙL)²·√(EI/ρA)/L² with βₙL the roots of 1 + cos βL cosh βL = 0
(Blevins, *Formulas for Natural Frequency and Mode Shape*, table 8-1: 1.87510407,
4.69409113, 7.85475744, 10.99554073), its axial and torsional ones (2n − 1)π/(2L)·c with
c = √(E/ρ) and √(GJ/(ρI_p)).
"""

from __future__ import annotations

import numpy as np
import pytest

from waveabsorb.structure.description import Actuator, Member, Node, NodeMass, Structure
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import mode_count, natural_frequencies
from waveabsorb.structure.fe import assemble_frame, frame_modes
from waveabsorb.structure.parse import parse_structure

E, G, RHO = 70e9, 26e9, 2700.0
TUBE = dict(youngs_modulus_pa=E, second_moment_m4=None, area_m2=1e-4, density_kg_m3=RHO,
            shear_modulus_pa=G, second_moment_y_m4=2e-8, second_moment_z_m4=5e-8,
            torsion_constant_m4=3e-8)  # fmt: skip
BETA_L = np.array([1.8751040687119611, 4.6940911329741745, 7.854757438237613, 10.995540734875467])


def _cantilever(direction, orientation, elements: int = 16, **section) -> Structure:
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    length = 1.3
    start = np.array([0.1, 0.2, -0.3])
    end = start + length * d
    nodes = (Node("A", *start[:2], "clamped", z_m=start[2]), Node("B", *end[:2], z_m=end[2]))
    member = Member("A", "B", elements=elements, orientation=orientation, **{**TUBE, **section})
    return Structure("cantilever", nodes, (member,))


def _closed_form(section=TUBE, length: float = 1.3) -> np.ndarray:
    rho_a = section["density_kg_m3"] * section["area_m2"]
    polar = section["density_kg_m3"] * (
        section["second_moment_y_m4"] + section["second_moment_z_m4"]
    )
    odd = (2 * np.arange(1, 4) - 1) * np.pi / (2 * length)
    values = [
        *((BETA_L / length) ** 2 * np.sqrt(E * section["second_moment_y_m4"] / rho_a)),
        *((BETA_L / length) ** 2 * np.sqrt(E * section["second_moment_z_m4"] / rho_a)),
        *(odd * np.sqrt(G * section["torsion_constant_m4"] / polar)),
        *(odd * np.sqrt(E / RHO)),
    ]
    return np.sort(values)


@pytest.mark.parametrize(
    "direction, orientation",
    [((0.3, -0.5, 0.8), (1.0, 0.2, 0.1)), ((1.0, 0.0, 0.0), None), ((0.0, 0.0, 1.0), None),
     ((-0.2, 0.9, -0.4), (0.0, 0.0, 1.0))],
)  # fmt: skip
def test_skewed_cantilever_exact_matches_the_closed_forms(direction, orientation):
    structure = _cantilever(direction, orientation)
    reference = _closed_form()[:9]
    exact = natural_frequencies(exact_frame(structure), 9)
    np.testing.assert_allclose(exact, reference, rtol=1e-10)
    fe = frame_modes(assemble_frame(structure), 9).natural_frequencies_rad_s
    np.testing.assert_allclose(fe, reference, rtol=1e-3)
    assert np.all(fe >= reference * (1 - 1e-12))  # consistent mass: an upper bound


def test_each_bending_plane_uses_its_own_second_moment():
    """Along global x with v = global z, v lies in the local x–y plane, so local y is
    global z and local z = x × v is −global y (CBAR). A tip load along global z bends the
    local x–y plane (FL³/(3EI_z)), one along global y the x–z plane (FL³/(3EI_y))."""
    structure = _cantilever((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), elements=4)
    fe = assemble_frame(structure)
    tip = fe.joints.node_dofs[1]
    for axis, second in ((2, TUBE["second_moment_z_m4"]), (1, TUBE["second_moment_y_m4"])):
        load = np.zeros(fe.n_dof)
        load[tip[axis]] = 1.0
        from scipy.sparse.linalg import spsolve

        deflection = spsolve(fe.stiffness.tocsc(), load)[tip[axis]]
        assert deflection == pytest.approx(1.3**3 / (3 * E * second), rel=1e-10)


BOX = {**TUBE, "second_moment_y_m4": 4e-8, "second_moment_z_m4": 5e-8, "torsion_constant_m4": 9e-8}
"""A closed thin-walled section: J ≈ I_y + I_z."""


def _tripod(joint: str = "rigid", elements: int = 16, section=TUBE) -> Structure:
    """Three non-coplanar members from a clamped base to a common node, one more member on
    to a tip with a mass (and, when the joint is a ball joint, a brace from the tip back to
    a base, without which the tip member would swing about it): no symmetry."""
    nodes = (
        Node("A", 0.0, 0.0, "clamped"),
        Node("B", 1.2, 0.1, "clamped", z_m=0.2),
        Node("C", 0.3, 1.1, "clamped", z_m=-0.1),
        Node("J", 0.5, 0.4, joint=joint, z_m=0.9),
        Node("T", 0.9, 0.7, z_m=1.6),
    )
    members = tuple(Member(a, "J", elements=elements, **section) for a in "ABC")
    members += (Member("J", "T", elements=elements, orientation=(1.0, 0.0, 0.0), **section),)
    if joint == "pinned":
        members += (Member("B", "T", elements=elements, **section),)
    return Structure("tripod", nodes, members, (NodeMass("T", 0.3, 1e-4),))


@pytest.mark.parametrize("joint", ["rigid", "pinned"])
def test_fe_converges_to_the_exact_model_of_a_3d_frame(joint):
    structure = _tripod(joint, section=BOX)
    exact = natural_frequencies(exact_frame(structure), 20)
    fe = frame_modes(assemble_frame(structure), 20).natural_frequencies_rad_s
    np.testing.assert_allclose(fe, exact, rtol=1e-3)
    assert np.all(fe >= exact * (1 - 1e-10))


def test_repeated_frequencies_are_counted_with_their_multiplicity():
    """A round tube (I_y = I_z) clamped at one end: every bending frequency is double."""
    section = dict(second_moment_y_m4=4e-8, second_moment_z_m4=4e-8)
    structure = _cantilever((0.3, -0.5, 0.8), (1.0, 0.2, 0.1), **section)
    frame = exact_frame(structure)
    omega = natural_frequencies(frame, 4)
    single = (BETA_L[:2] / 1.3) ** 2 * np.sqrt(E * 4e-8 / (RHO * 1e-4))
    np.testing.assert_allclose(omega, np.repeat(single, 2), rtol=1e-10)
    counts = mode_count(frame, np.concatenate([single * (1 - 1e-6), single * (1 + 1e-6)]))
    np.testing.assert_array_equal(counts, [0, 2, 2, 4])


@pytest.mark.parametrize(("count", "pair"), [(1, 0), (3, 1), (6, 2)])  # mode 5 is no bending mode
def test_a_count_ending_inside_a_repeated_pair_returns_its_first_member(count, pair):
    """Asked for modes up to the first of a pair of the round tube's double bending
    frequencies, the last one is that pair's (closed form) — the count at the search's top
    exceeds ``count`` there (a stale ``count`` made the last mode converge on another sign
    change of det D)."""
    section = dict(second_moment_y_m4=4e-8, second_moment_z_m4=4e-8)
    frame = exact_frame(_cantilever((0.3, -0.5, 0.8), (1.0, 0.2, 0.1), **section))
    bending = (BETA_L[:3] / 1.3) ** 2 * np.sqrt(E * 4e-8 / (RHO * 1e-4))
    omega = natural_frequencies(frame, count)
    assert omega[-1] == pytest.approx(bending[pair], rel=1e-10)
    np.testing.assert_allclose(omega, natural_frequencies(frame, 8)[:count], rtol=1e-10)


def test_a_planar_frame_keeps_its_frequencies_in_3d():
    """The L-frame in the x–y plane, given the 3-D keys: its planar frequencies are among
    the 3-D model's, the rest are out-of-plane. With the default orientation (global z),
    local y is out of the plane, so in-plane bending is about local y: I_y is the planar I."""
    from waveabsorb.structure.presets import lframe

    planar = lframe()
    first = planar.members[0]
    section = dict(youngs_modulus_pa=first.youngs_modulus_pa, area_m2=first.area_m2,
                   density_kg_m3=first.density_kg_m3)  # fmt: skip
    spatial_members = tuple(
        Member(m.start, m.end, second_moment_m4=None, elements=m.elements, shear_modulus_pa=G,
               second_moment_y_m4=m.second_moment_m4, second_moment_z_m4=3 * m.second_moment_m4,
               torsion_constant_m4=m.second_moment_m4, **section)
        for m in planar.members
    )  # fmt: skip
    spatial = Structure("l3d", planar.nodes, spatial_members)
    assert spatial.is_spatial and not planar.is_spatial
    flat = natural_frequencies(exact_frame(planar), 6)
    space = natural_frequencies(exact_frame(spatial), 16)
    for omega in flat:
        assert np.min(np.abs(space - omega) / omega) < 1e-9


def test_rigid_body_motions_in_3d():
    base = _tripod()
    free = Structure(
        "free", [Node(n.id, n.x_m, n.y_m, z_m=n.z_m) for n in base.nodes], base.members
    )
    assert free.rigid_body_modes == 6
    one = Structure("one", [Node(n.id, n.x_m, n.y_m, "pinned" if n.id == "A" else "free",
                                 z_m=n.z_m) for n in base.nodes], base.members)  # fmt: skip
    assert one.rigid_body_modes == 3
    assert base.rigid_body_modes == 0
    with pytest.raises(ValueError, match="rigid-body motion"):
        free.require_supported()


def test_toml_table_of_a_3d_structure():
    table = {
        "name": "boom",
        "nodes": [{"id": "A", "x_m": 0.0, "y_m": 0.0, "z_m": 0.0, "support": "clamped"},
                  {"id": "B", "x_m": 0.0, "y_m": 0.0, "z_m": 1.3}],
        "members": [{"start": "A", "end": "B", "youngs_modulus_pa": E, "area_m2": 1e-4,
                     "density_kg_m3": RHO, "shear_modulus_pa": G, "second_moment_y_m4": 2e-8,
                     "second_moment_z_m4": 5e-8, "torsion_constant_m4": 3e-8,
                     "orientation": [1.0, 0.0, 0.0], "elements": 8}],
        "actuators": [{"node": "A", "member": "A-B", "axis": [1.0, 0.0, 0.0]}],
    }  # fmt: skip
    structure = parse_structure(table)
    assert structure.is_spatial
    assert structure.members[0].orientation == (1.0, 0.0, 0.0)
    np.testing.assert_allclose(
        natural_frequencies(exact_frame(structure), 4), _closed_form()[:4], rtol=1e-10
    )


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(orientation=(0.3, -0.5, 0.8)), "member 'A-B' is parallel to its orientation"),
        (dict(orientation=(0.0, 0.0, 0.0)), "orientation must not be zero"),
        (dict(orientation=(1.0, 2.0)), "orientation must be 3 numbers"),
        (dict(torsion_constant_m4=None), "missing: torsion_constant_m4"),
        (dict(second_moment_m4=1e-8), "not second_moment_m4"),
        (dict(shear_modulus_pa=-1.0), "shear_modulus_pa must be positive"),
    ],
)
def test_bad_3d_members_are_refused_naming_them(change, message):
    with pytest.raises(ValueError, match=message):
        _cantilever((0.3, -0.5, 0.8), change.pop("orientation", None), **change)


def test_a_3d_structure_needs_the_keys_on_every_member():
    base = _tripod()
    planar_member = Member("J", "T", 70e9, 5e-8, 1e-4, RHO, id="J-T")
    with pytest.raises(
        ValueError, match=r"member 'J-T' lacks the 3-D keys .* \(member 'A-J' has them\)"
    ):
        Structure("mixed", base.nodes, (*base.members[:3], planar_member))
    lifted = [Node("A", 0.0, 0.0, "clamped"), Node("B", 1.0, 0.0, z_m=0.5)]
    with pytest.raises(ValueError, match=r"node 'B' has z_m = 0\.5 m"):
        Structure("lifted", lifted, (Member("A", "B", 70e9, 5e-8, 1e-4, RHO),))


def test_actuator_axis_rules():
    base = _tripod()
    with pytest.raises(ValueError, match="needs its axis"):
        Structure("a", base.nodes, base.members, actuators=(Actuator("J", "J-T"),))
    structure = Structure("a", base.nodes, base.members,
                          actuators=(Actuator("J", "J-T", axis=(0.0, 1.0, 0.0)),))  # fmt: skip
    assert structure.actuators[0].axis == (0.0, 1.0, 0.0)
    from waveabsorb.structure.presets import lframe

    planar = lframe()
    with pytest.raises(ValueError, match="axis applies to a 3-D structure"):
        Structure(
            "p", planar.nodes, planar.members, actuators=(Actuator("B", "A-B", axis=(0, 0, 1)),)
        )
    with pytest.raises(ValueError, match="axis applies to a moment actuator"):
        Actuator("B", "A-B", kind="force", axis=(1.0, 0.0, 0.0))


def test_fe_axial_and_torsional_error_falls_as_h_squared():
    """With a torsion constant well below I_p (an open section), torsional modes enter the
    first 20 and the linear rod shape functions' (kh)²/24 error shows: at 16 elements per
    member mode 19 is 1.3e-3 off; halving h cuts every mode's error about four-fold."""
    structure = _tripod()
    exact = natural_frequencies(exact_frame(structure), 20)
    coarse = frame_modes(assemble_frame(structure), 20).natural_frequencies_rad_s
    fine = frame_modes(assemble_frame(_tripod(elements=32)), 20).natural_frequencies_rad_s
    e_coarse, e_fine = (coarse - exact) / exact, (fine - exact) / exact
    assert e_coarse.max() < 2e-3
    assert np.all(e_fine > 0) and np.all(e_coarse / e_fine > 3.5)


def test_the_band_count_equals_the_dense_eigenvalue_count(monkeypatch):
    """Above BANDED_FROM joint DOFs the count comes from LDLᵀ pivots on the band (Sylvester's
    inertia); it must equal the dense eigenvalues' count, and the frequencies the dense
    path's, on a 25-bay space truss (450 DOFs)."""
    import waveabsorb.structure.exact_modes as exact_modes
    from waveabsorb.structure.banded import BANDED_FROM, ldl_pivots
    from waveabsorb.structure.presets import truss3d

    frame = exact_frame(truss3d(25))
    assert frame.n_dof >= BANDED_FROM and frame.band.bandwidth < 40
    omega = np.geomspace(0.5, 800.0, 60)
    dense = (np.linalg.eigvalsh(frame.dynamic_stiffness(1j * omega).real) < 0).sum(axis=1)
    pivots = ldl_pivots(frame.band_stiffness(omega))
    np.testing.assert_array_equal((pivots < 0).sum(axis=1), dense)
    sign, log = np.linalg.slogdet(frame.dynamic_stiffness(1j * omega).real)
    np.testing.assert_array_equal(np.prod(np.sign(pivots), axis=1), sign)
    np.testing.assert_allclose(np.log(np.abs(pivots)).sum(axis=1), log, rtol=1e-10)
    banded = natural_frequencies(frame, 6)
    monkeypatch.setattr(exact_modes, "BANDED_FROM", 10**9)
    np.testing.assert_allclose(banded, natural_frequencies(exact_frame(truss3d(25)), 6), rtol=1e-11)
    assert banded[0] == pytest.approx(banded[1], rel=1e-10)  # the section's symmetry: a pair
