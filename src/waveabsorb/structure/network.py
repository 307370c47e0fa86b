"""The structure as a network of waves: joint scattering plus member propagation.

Each member end carries, in its joint's away-from-joint frame (:mod:`.waves`), three
outgoing and three incoming waves. A wave leaving one end arrives at the other end after
the member's length, as an incoming wave of the other joint's frame:

    a(far end) = −diag(e^(−jγL), e^(−jkL), e^(−kL)) · b(near end),

the minus sign because the far joint's frame is turned by 180° (u and w change sign, θ
does not), and every factor bounded by 1 (nothing overflows at any frequency or length).
With b = S a + G f at every joint (S its scattering matrix, G its response to a load f)
and a = P b along every member, the network is (I − S P) b = G f; the joint displacements
follow from each joint's own relation q = Q_a a + Q_f f. Natural frequencies are where
I − S P is singular.

This is the same physics as the dynamic stiffness, computed another way: the tests check
that both give the same response and the same natural frequencies.
"""

from __future__ import annotations

import numpy as np

from waveabsorb.structure.description import Structure
from waveabsorb.structure.dofs import joint_dofs
from waveabsorb.structure.waves import joint_scattering


def _pieces(structure: Structure, omega: np.ndarray, impedances):
    """Global S, G, P and each joint's slots and displacement maps."""
    n_waves = 6 * len(structure.members)
    nf = omega.size
    dofs = joint_dofs(structure)
    s_global = np.zeros((nf, n_waves, n_waves), dtype=complex)
    g_global = np.zeros((nf, n_waves, dofs.n_dof), dtype=complex)
    joints = []
    for k, node in enumerate(structure.nodes):
        scattering = joint_scattering(structure, node.id, omega, (impedances or {}).get(node.id))
        slots = []
        for member_id in scattering.members:
            m = structure.member_number(member_id)
            end = 0 if structure.members[m].start == node.id else 1
            slots += [6 * m + 3 * end + w for w in range(3)]
        slots = np.array(slots)
        free_dofs = dofs.node_dofs[k, list(scattering.free)]
        s_global[:, slots[:, None], slots[None, :]] = scattering.matrix
        g_global[:, slots[:, None], free_dofs[None, :]] = scattering.load_matrix
        joints.append((slots, free_dofs, scattering))
    p = np.zeros((nf, n_waves, n_waves), dtype=complex)
    for m, member in enumerate(structure.members):
        length = structure.member_length_m(member)
        k = (omega**2 * member.linear_density_kg_m / member.flexural_rigidity_n_m2) ** 0.25
        gamma = omega * np.sqrt(member.linear_density_kg_m / member.axial_rigidity_n)
        factors = -np.exp(-np.stack([1j * gamma, 1j * k, k], axis=1) * length)  # (nf, 3)
        for w in range(3):
            near, far = 6 * m + w, 6 * m + 3 + w
            p[:, far, near] = factors[:, w]
            p[:, near, far] = factors[:, w]
    return s_global, g_global, p, joints, dofs


def network_response(
    structure: Structure, omega_rad_s: np.ndarray, loads: np.ndarray, impedances=None
) -> np.ndarray:
    """Joint displacements under harmonic joint loads, from the wave network.

    Parameters
    ----------
    structure
        Rigid joints only (the scattering of a pinned joint is not built).
    omega_rad_s
        Positive angular frequencies (rad/s), ``(nfreq,)``.
    loads
        Load columns over the joint DOFs of :func:`waveabsorb.structure.dofs.joint_dofs`,
        ``(n_dof, k)``.
    impedances
        Optional ``{node id: callable}`` of joint impedances (controllers), as for
        :func:`waveabsorb.structure.waves.joint_scattering`.

    Returns
    -------
    numpy.ndarray
        ``(nfreq, n_dof, k)``: the same quantity as
        :meth:`waveabsorb.structure.exact.ExactFrame.solve` at s = jω.
    """
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    s_global, g_global, p, joints, dofs = _pieces(structure, omega, impedances)
    loads = np.asarray(loads, dtype=float)
    if loads.ndim != 2 or loads.shape[0] != dofs.n_dof:
        raise ValueError(f"loads must have shape ({dofs.n_dof}, k) (got {loads.shape})")
    eye = np.eye(s_global.shape[1])
    b = np.linalg.solve(eye - s_global @ p, g_global @ loads)
    a = p @ b
    out = np.zeros((omega.size, dofs.n_dof, loads.shape[1]), dtype=complex)
    for slots, free_dofs, scattering in joints:
        if free_dofs.size == 0:
            continue
        q = (
            scattering.displacement_waves @ a[:, slots]
            + scattering.displacement_load @ (loads[free_dofs])
        )
        out[:, free_dofs] = q
    return out


def network_singularity(structure: Structure, omega_rad_s: np.ndarray) -> np.ndarray:
    """Smallest singular value of I − S P at each ω (rad/s): zero at natural frequencies."""
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    s_global, _, p, _, _ = _pieces(structure, omega, None)
    eye = np.eye(s_global.shape[1])
    return np.linalg.svd(eye - s_global @ p, compute_uv=False)[:, -1]
