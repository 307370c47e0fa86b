"""3-D joints and controllers: the wave view at a 3-D joint, joint controllers about any
axis, and the closed loop of a space frame, exact against FE.

Independent references: at a joint between two collinear identical members with nothing
else there, a wave passes with no reflection (continuity of the medium: S is the exchange
of the two members' waves); a lossless joint's propagating block is unitary (power
conservation, not built into the solve, which never enforces it).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from tests.test_structure3d import BOX, RHO, TUBE, E, _tripod
from waveabsorb.structure.closed_loop import closed_loop
from waveabsorb.structure.control import design_controllers
from waveabsorb.structure.description import Actuator, Member, Node, Structure
from waveabsorb.structure.space_waves import PROPAGATING
from waveabsorb.structure.study import design_band
from waveabsorb.structure.waves import joint_scattering, moment_impedance


def _chain() -> Structure:
    """A-J-B along a skewed line, J free: one member continued by an identical one."""
    d = np.array([0.4, -0.3, 0.866])
    d /= np.linalg.norm(d)
    a, j, b = np.zeros(3), 1.1 * d, 2.3 * d
    nodes = (Node("A", *a[:2], "clamped", z_m=a[2]), Node("J", *j[:2], z_m=j[2]),
             Node("B", *b[:2], "clamped", z_m=b[2]))  # fmt: skip
    v = (1.0, 0.0, 0.0)
    return Structure("chain", nodes, (Member("A", "J", orientation=v, **TUBE),
                                      Member("J", "B", orientation=v, **TUBE)))  # fmt: skip


def test_a_wave_crosses_a_joint_in_an_unbroken_member_unreflected():
    omega = np.geomspace(10.0, 3e4, 7)
    scattering = joint_scattering(_chain(), "J", omega)
    s = scattering.matrix
    # members listed A-J then J-B; waves of each in space_waves.WAVES order
    reflection = np.abs(s[:, :6, :6]).max(), np.abs(s[:, 6:, 6:]).max()
    assert max(reflection) < 1e-12
    transmitted = np.abs(s[:, 6:, :6])
    np.testing.assert_allclose(transmitted[:, PROPAGATING][:, :, PROPAGATING],
                               np.broadcast_to(np.eye(4), (7, 4, 4)), atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("node", ["J", "T"])
def test_a_passive_3d_joint_conserves_power(node):
    structure = _tripod(section=BOX)
    omega = np.geomspace(5.0, 5e4, 9)
    p = joint_scattering(structure, node, omega).power_matrix
    identity = np.eye(p.shape[-1])
    assert np.abs(p @ np.conj(np.swapaxes(p, 1, 2)) - identity).max() < 1e-12


def test_a_moment_controller_absorbs_and_only_about_its_axis():
    """A dashpot-like √s law about an axis absorbs power; about the member's own axis at a
    joint of one member it meets only the torsional wave, so the bending waves reflect
    whole."""
    structure = _chain()
    omega = np.geomspace(10.0, 1e4, 5)
    law = lambda s: 50.0 * np.sqrt(s)  # noqa: E731
    passive = joint_scattering(structure, "J", omega).absorbed_fraction()
    active = joint_scattering(structure, "J", omega, moment_impedance(law, (0.0, 1.0, 0.0)))
    assert np.all(passive < 1e-12) and np.all(active.absorbed_fraction() > 1e-3)
    axis = structure.local_axes(structure.members[0])[0]
    twist = joint_scattering(structure, "J", omega, moment_impedance(law, tuple(axis)))
    power = np.abs(twist.power_matrix) ** 2  # (nfreq, 8, 8): waves 0..3 of A-J, 4..7 of J-B
    bending = [2, 3, 6, 7]  # both members' propagating bending waves (of PROPAGATING)
    np.testing.assert_allclose(power[:, bending][:, :, bending].sum(axis=1), 1.0, atol=1e-12)


def _controlled(offset: float = 0.0) -> Structure:
    base = _tripod(elements=8, section=BOX)
    actuators = (
        Actuator("J", "J-T", axis=(0.0, 1.0, 0.0)),
        Actuator("J", "A-J", kind="force"),
        Actuator("J", "J-T", axis=(1.0, 0.0, 0.3), sensor_offset_m=offset),
    )
    return Structure(base.name, base.nodes, base.members, base.lumped_masses, actuators)


def test_collocated_controllers_damp_every_mode_exact_equals_fe():
    structure = _controlled()
    controllers = design_controllers(structure, design_band(structure), rational=True)
    assert [c.kind for c in controllers] == ["moment", "force", "moment"]
    assert all(0.0 < c.absorbed_fraction < 1.0 for c in controllers)
    loop = closed_loop(structure, controllers, 10)
    assert loop.fe_stable
    damping = -loop.exact_poles.real / np.abs(loop.exact_poles)
    assert np.all(damping > 1e-4)
    np.testing.assert_allclose(loop.fe_poles, loop.exact_poles, rtol=2e-4)


def test_a_truncated_fe_loop_keeps_the_modes_left_out_as_their_static_residual():
    """The residual R = cᵀ(K⁻¹ − Φ_kept Ω⁻² Φ_keptᵀ)b equals the left-out modes' own sum
    Σ_rest cᵀφ φᵀb / ω² (every mode, dense: another way); with it, 40 of the tripod's 180
    FE modes give the exact loop's damping to 2 % (without it: 41 %)."""
    from waveabsorb.structure.closed_loop import _static_residual, fe_closed_loop, matched_poles
    from waveabsorb.structure.exact_loop import signal_vectors
    from waveabsorb.structure.fe import all_modes, assemble_frame, frame_modes
    from waveabsorb.structure.sensors import with_sensor_nodes

    structure = _controlled()
    fe = assemble_frame(with_sensor_nodes(structure)[0])
    b, c = (fe.joint_vector(v) for v in signal_vectors(structure, fe.joints))
    kept, every = frame_modes(fe, 40), all_modes(fe)
    bq, cq = kept.shapes.T @ b, c.T @ kept.shapes
    residual = _static_residual(fe, b, c, bq, cq, kept.natural_frequencies_rad_s**2)
    rest = every.shapes[:, 40:]
    expected = (c.T @ rest) / every.natural_frequencies_rad_s[40:] ** 2 @ (rest.T @ b)
    np.testing.assert_allclose(residual, expected, rtol=1e-6, atol=1e-9 * np.abs(expected).max())
    controllers = design_controllers(structure, design_band(structure), rational=True)
    exact = closed_loop(structure, controllers, 8, fe=False).exact_poles
    eig, _ = fe_closed_loop(structure, controllers, 40)
    fe_poles = matched_poles(eig[eig.imag > 0], exact)
    damping = -fe_poles.real / np.abs(fe_poles)
    np.testing.assert_allclose(damping, -exact.real / np.abs(exact), rtol=0.02)


@pytest.mark.parametrize("offset", [0.0, 0.05])
def test_the_band_loop_is_the_dense_loop(monkeypatch, offset):
    """The loop beyond 300 DOFs (band LU and its derivative, sparse inverse iteration for
    the shapes) against the dense one (``solve`` of A⁻¹A′, the SVD) on the same 3-D
    structure, an offset sensor's node included."""
    import waveabsorb.structure.exact_loop as cl

    structure = _controlled(offset)
    controllers = design_controllers(structure, design_band(structure), rational=True)
    dense = closed_loop(structure, controllers, 8, fe=False)
    monkeypatch.setattr(cl, "MAX_LOOP_DOFS", 0)
    assert cl.loop_layout(structure)[3] is not None  # the band route, this time
    band = closed_loop(structure, controllers, 8, fe=False)
    np.testing.assert_allclose(band.exact_poles, dense.exact_poles, rtol=1e-10)
    np.testing.assert_allclose(band.power_share, dense.power_share, atol=1e-7)


def test_two_moment_actuators_about_one_axis_are_one_dof():
    base = _tripod()
    twice = (Actuator("J", "J-T", axis=(0.0, 2.0, 0.0)), Actuator("J", "J-T", axis=(0, -1, 0)))
    with pytest.raises(ValueError, match="given twice"):
        Structure("t", base.nodes, base.members, actuators=twice)


def _write(path, structure: Structure) -> None:
    lines = [f'[structure]\nname = "{structure.name}"']
    for n in structure.nodes:
        lines.append(f'[[structure.nodes]]\nid = "{n.id}"\nx_m = {n.x_m!r}\ny_m = {n.y_m!r}\n'
                     f'z_m = {n.z_m!r}\nsupport = "{n.support}"')  # fmt: skip
    for m in structure.members:
        extra = "" if m.orientation is None else f"orientation = {list(m.orientation)}\n"
        lines.append(
            f'[[structure.members]]\nstart = "{m.start}"\nend = "{m.end}"\n'
            f"youngs_modulus_pa = {E!r}\narea_m2 = {m.area_m2!r}\ndensity_kg_m3 = {RHO!r}\n"
            f"shear_modulus_pa = {m.shear_modulus_pa!r}\nsecond_moment_y_m4 = "
            f"{m.second_moment_y_m4!r}\nsecond_moment_z_m4 = {m.second_moment_z_m4!r}\n"
            f"torsion_constant_m4 = {m.torsion_constant_m4!r}\nelements = {m.elements}\n{extra}"
        )
    for a in structure.actuators:
        axis = "" if a.axis is None else f"axis = {list(a.axis)}\n"
        lines.append(f'[[structure.actuators]]\nnode = "{a.node}"\nmember = "{a.member}"\n'
                     f'kind = "{a.kind}"\n{axis}')  # fmt: skip
    path.write_text("\n".join(lines) + "\n")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "waveabsorb", *args], capture_output=True,
                          text=True, timeout=600)  # fmt: skip


def test_loop_and_placement_commands_on_a_3d_structure(tmp_path):
    import json

    structure = _controlled()
    path = tmp_path / "tripod.toml"
    _write(path, Structure(structure.name, structure.nodes, structure.members, (),
                           structure.actuators[:2]))  # fmt: skip
    done = _cli("loop", str(path), "--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["structure"]["name"] == "tripod"
    done = _cli("placement", str(path), "--candidates", "J,T", "--actuators", "1", "--moment-axis",
                "0,1,0", "--count", "3", "--json")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert len(json.loads(done.stdout)["placements"]) == 2
    done = _cli("placement", str(path), "--candidates", "J,T", "--actuators", "1")
    assert done.returncode == 2 and "--moment-axis AX,AY,AZ" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_3d_mode_shape_figure_turns_interior_nodes_to_global_axes(tmp_path):
    """The figure's translations of a skewed cantilever's first (bending) mode are
    perpendicular to the member and grow towards the tip; a wrong turn of the interior
    nodes' local DOFs would break both. And ``run`` draws it."""
    from tests.test_structure3d import _cantilever
    from waveabsorb.report.structure_figures import _space_translations
    from waveabsorb.structure.fe import assemble_frame, frame_modes

    structure = _cantilever((0.3, -0.5, 0.8), (1.0, 0.2, 0.1), elements=8)
    fe = assemble_frame(structure)
    shape = frame_modes(fe, 1).shapes[:, 0]
    (moved,) = _space_translations(structure, fe, shape)
    axis = structure.local_axes(structure.members[0])[0]
    size = np.linalg.norm(moved, axis=1)
    assert np.abs(moved @ axis).max() < 1e-9 * size.max()
    assert np.all(np.diff(size) > 0)
    path = tmp_path / "tripod.toml"
    _write(path, _controlled())
    done = _cli("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "structure_modes.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "old, new, fragment",
    [
        ("orientation = [1.0, 0.0, 0.0]", "orientation = [0.4, 0.3, 0.7]", "parallel to its"),
        ("torsion_constant_m4 = 9e-08\nelements = 8\norientation", "elements = 8\norientation",
         "missing: torsion_constant_m4"),
        ("orientation = [1.0, 0.0, 0.0]", 'orientation = "x"', "orientation must be 3 numbers"),
        ('axis = [0.0, 1.0, 0.0]', "", "needs its axis"),
    ],
)  # fmt: skip
def test_bad_3d_configs_are_one_line_and_exit_2(tmp_path, old, new, fragment):
    path = tmp_path / "tripod.toml"
    base = _controlled()
    _write(path, Structure(base.name, base.nodes, base.members, (), base.actuators[:1]))
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    done = _cli("modes", str(path))
    assert done.returncode == 2 and fragment in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr
