"""The wave view of a 3-D joint: scattering of axial, torsional and bending waves (two
planes) where members meet.

Each member at the joint is taken semi-infinite along its local x, pointing away from the
joint (a member that ends there is turned end for end: x and y reversed, z kept, so its
bending planes keep their second moments). It carries six waves each way (time dependence
e^(jωt), upper sign outgoing), in this order (:data:`WAVES`):

* axial e^(∓jγx), γ = ω√(ρ/E): u, applied force N = −EA u′;
* torsional e^(∓jτx), τ = ω√(ρI_p/GJ): θx, applied torque T = −GJ θx′;
* bending in the local x–y plane (EI_z), propagating e^(∓jkx) and evanescent e^(∓kx):
  v, θz = v′, applied shear EI v‴ and moment −EI v″;
* bending in the x–z plane (EI_y), likewise: w, θy = −w′, applied shear EI w‴ and moment
  +EI w″ (the conjugate of θy).

The joint's DOFs are [U, Θ] (global), the member end's local ones ``blockdiag(R, R)·q``.
Power normalization as in :mod:`waveabsorb.structure.waves`: each propagating wave carries
1 W per unit |amplitude|²; an evanescent wave takes its plane's bending scale. The
propagating block of S (four waves per member) is unitary at a lossless joint.
"""

from __future__ import annotations

import numpy as np

from waveabsorb.structure.scattering import JointScattering, scatter

WAVES = ("axial", "torsion", "bending_xy", "evanescent_xy", "bending_xz", "evanescent_xz")
"""Wave order per member in S (rows: outgoing, columns: incoming)."""
PROPAGATING = (0, 1, 2, 4)
_FREE = {"clamped": (), "pinned": (3, 4, 5), "free": (0, 1, 2, 3, 4, 5)}


def member_waves(member, omega: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray]:
    """End displacements Φ and applied forces Ψ ``(nfreq, 6, 6)`` on the local DOFs
    ``[u, v, w, θx, θy, θz]`` of the six waves travelling away from (sign = −1) or toward
    (+1) the joint, power-normalized (module docstring)."""
    rho_a = member.linear_density_kg_m
    polar = member.density_kg_m3 * (member.second_moment_y_m4 + member.second_moment_z_m4)
    nf = omega.size
    phi = np.zeros((nf, 6, 6), dtype=complex)
    psi = np.zeros((nf, 6, 6), dtype=complex)
    for col, dof, rigidity, inertia in ((0, 0, member.axial_rigidity_n, rho_a),
                                        (1, 3, member.torsional_rigidity_n_m2, polar)):  # fmt: skip
        lam = sign * 1j * omega * np.sqrt(inertia / rigidity)
        phi[:, dof, col] = 1.0
        psi[:, dof, col] = -rigidity * lam
    planes = ((2, 1, 5, member.second_moment_z_m4, 1.0), (4, 2, 4, member.second_moment_y_m4, -1.0))
    for first, disp, rot, second, turn in planes:
        ei = member.youngs_modulus_pa * second
        k = (omega**2 * rho_a / ei) ** 0.25
        for col, lam in ((first, sign * 1j * k), (first + 1, sign * k)):
            phi[:, disp, col] = 1.0
            phi[:, rot, col] = turn * lam
            psi[:, disp, col] = ei * lam**3
            psi[:, rot, col] = -turn * ei * lam**2
    power = 0.5 * np.real(np.einsum("fic,fic->fc", psi, np.conj(1j * omega[:, None, None] * phi)))
    scale = np.ones((nf, 6))
    scale[:, PROPAGATING] = 1.0 / np.sqrt(np.abs(power[:, PROPAGATING]))
    scale[:, 3], scale[:, 5] = scale[:, 2], scale[:, 4]  # evanescent: their plane's scale
    return phi * scale[:, None, :], psi * scale[:, None, :]


def space_joint_scattering(structure, node, omega: np.ndarray, impedance=None) -> JointScattering:
    """Scattering matrix of the waves at the rigid 3-D joint ``node`` (module docstring),
    ``(nfreq, 6N, 6N)``; ``impedance``: ``omega → (nfreq, 6, 6)`` on [U, Θ] or ``None``."""
    ends = [m for m in structure.members if node.id in (m.start, m.end)]
    s = 1j * omega
    z_joint = np.zeros((omega.size, 6, 6), dtype=complex)
    for lumped in structure.lumped_masses:
        if lumped.node == node.id:
            diagonal = [lumped.mass_kg] * 3 + [lumped.rotary_inertia_kg_m2] * 3
            z_joint += (s * s)[:, None, None] * np.diag(diagonal)
    if impedance is not None:
        z_joint = z_joint + impedance(omega)
    free = _FREE[node.support]
    parts = []
    for member in ends:
        axes = structure.local_axes(member)
        if member.end == node.id:
            axes = axes * np.array([[-1.0], [-1.0], [1.0]])  # turned end for end about z
        rotation = np.zeros((6, 6))
        rotation[:3, :3] = rotation[3:, 3:] = axes
        waves = (member_waves(member, omega, -1.0), member_waves(member, omega, +1.0))
        parts.append((rotation[:, list(free)], *waves))
    z_free = z_joint[:, list(free)][:, :, list(free)]
    return scatter(node.id, tuple(m.id for m in ends), omega, z_free, parts, free, PROPAGATING)
