"""The wave view of a joint: scattering of bending and axial waves where members meet.

Each member at the joint is taken semi-infinite, with a local axis x ≥ 0 pointing away from
the joint (time dependence e^(jωt)). It carries three waves each way: axial e^(∓jγx),
propagating bending e^(∓jkx) and evanescent bending e^(∓kx) (upper sign: outgoing), with
γ = ω√(ρ/E) and k = (ω²ρA/EI)^¼. The joint (a rigid connection, possibly with a lumped
mass, a support and actuators) is in equilibrium with the members' end forces,

    Σ_m Rₘᵀ fₘ + Z(s) q = 0,     dₘ = Rₘ q,

(fₘ the force the joint applies to member m, q = [U, V, Θ] of the joint, Z = s²·mass plus
the controller impedances: C(s) on Θ for a moment actuator, C(s)·e eᵀ on the translations
for a force actuator along a member axis e). Outgoing amplitudes b follow from incoming a:
b = S a.

**Power normalization**: every propagating wave is scaled to carry 1 W (time-averaged,
½ Re f·conj(jω d)) per unit |amplitude|², outgoing away from the joint and incoming
toward it; evanescent waves carry no power alone and take the scale of the bending wave.
The propagating block of S is then unitary for a lossless joint, and the power a joint
absorbs from incoming propagating waves a is ‖a‖² − ‖S_pp a‖².
"""

from __future__ import annotations

import numpy as np

from waveabsorb.structure.description import Structure
from waveabsorb.structure.scattering import JointScattering, scatter
from waveabsorb.structure.space_waves import space_joint_scattering

WAVES = ("axial", "bending", "evanescent")
"""Wave order per member in S (rows: outgoing, columns: incoming)."""


def _member_waves(member, omega: np.ndarray, sign: float):
    """End displacements Φ and applied forces Ψ ``(nfreq, 3, 3)`` of the three waves
    travelling away (sign = −1: e^(−jkx)) or toward (+1) the joint, power-normalized."""
    ei, ea, rho_a = (
        member.flexural_rigidity_n_m2,
        member.axial_rigidity_n,
        member.linear_density_kg_m,
    )
    k = (omega**2 * rho_a / ei) ** 0.25
    gamma = omega * np.sqrt(rho_a / ea)
    lambdas = (sign * 1j * gamma, sign * 1j * k, sign * k)  # d/dx of each wave at x = 0
    nf = omega.size
    phi = np.zeros((nf, 3, 3), dtype=complex)
    psi = np.zeros((nf, 3, 3), dtype=complex)
    phi[:, 0, 0] = 1.0
    psi[:, 0, 0] = -ea * lambdas[0]  # N applied = −EA u'
    for col in (1, 2):
        lam = lambdas[col]
        phi[:, 1, col] = 1.0
        phi[:, 2, col] = lam
        psi[:, 1, col] = ei * lam**3  # V applied = EI w'''
        psi[:, 2, col] = -ei * lam**2  # M applied = −EI w''
    power = 0.5 * np.real(np.einsum("fic,fic->fc", psi, np.conj(1j * omega[:, None, None] * phi)))
    scale = 1.0 / np.sqrt(np.abs(power[:, :2]))
    scale = np.concatenate([scale, scale[:, 1:2]], axis=1)  # evanescent: the bending scale
    return phi * scale[:, None, :], psi * scale[:, None, :]


def joint_scattering(
    structure: Structure,
    node_id: str,
    omega_rad_s: np.ndarray,
    impedance=None,
) -> JointScattering:
    """Scattering matrix of the waves at joint ``node_id`` (see the module docstring).

    Parameters
    ----------
    structure, node_id
        The joint; every member ending there takes part. Its support and lumped mass count.
    omega_rad_s
        Positive angular frequencies (rad/s), ``(nfreq,)``.
    impedance
        Optional callable ``omega → (nfreq, 3, 3)`` added joint impedance on [U, V, Θ]
        (controllers; 3-D: ``(nfreq, 6, 6)`` on [U, Θ]), or ``None`` for a passive joint.
        A 3-D structure's joint: :func:`~waveabsorb.structure.space_waves.space_joint_scattering`.

    Raises
    ------
    ValueError
        A pinned joint (its member ends are not one rotation), or bad frequencies.
    """
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if omega.ndim != 1 or omega.size == 0 or not np.all(np.isfinite(omega) & (omega > 0)):
        raise ValueError("omega_rad_s must be a non-empty 1-D array of positive frequencies")
    node = structure.node(node_id)
    if node.joint != "rigid":
        raise ValueError(f"node {node_id!r}: joint scattering is built for rigid joints")
    if structure.is_spatial:
        return space_joint_scattering(structure, node, omega, impedance)
    ends = [m for m in structure.members if node_id in (m.start, m.end)]
    nf = omega.size
    s = 1j * omega
    z_joint = np.zeros((nf, 3, 3), dtype=complex)
    for lumped in structure.lumped_masses:
        if lumped.node == node_id:
            z_joint += (s * s)[:, None, None] * np.diag(
                [lumped.mass_kg, lumped.mass_kg, lumped.rotary_inertia_kg_m2]
            )
    if impedance is not None:
        z_joint = z_joint + impedance(omega)
    free = {"clamped": [], "pinned": [2], "free": [0, 1, 2]}[node.support]
    parts = []
    for member in ends:
        c, sn = structure.direction(member)
        if member.end == node_id:
            c, sn = -c, -sn
        rotation = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])[:, free]
        waves = (_member_waves(member, omega, -1.0), _member_waves(member, omega, +1.0))
        parts.append((rotation, *waves))
    return scatter(node_id, tuple(m.id for m in ends), omega, z_joint[:, free][:, :, free],
                   parts, tuple(free))  # fmt: skip


def moment_impedance(law, axis=None) -> object:
    """Joint impedance of a moment actuator M = −C(s)Θ, for :func:`joint_scattering`; in
    3-D (``axis`` a = (ax, ay, az) given), M = −C(s)(a·Θ)a on the joint's [U, Θ]."""
    if axis is not None:
        a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        block = np.zeros((6, 6))
        block[3:, 3:] = np.outer(a, a)
        return lambda omega: law(1j * omega)[:, None, None] * block[None]

    def impedance(omega: np.ndarray) -> np.ndarray:
        out = np.zeros((omega.size, 3, 3), dtype=complex)
        out[:, 2, 2] = law(1j * omega)
        return out

    return impedance


def force_impedance(law, axis) -> object:
    """Joint impedance of a force actuator F = −C(s)(e·q)e along a member axis e
    (``(ex, ey)`` planar on [U, V, Θ]; ``(ex, ey, ez)`` in 3-D on [U, Θ])."""
    if len(axis) == 3:
        e = np.zeros(6)
        e[:3] = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    else:
        e = np.array([axis[0], axis[1], 0.0])

    def impedance(omega: np.ndarray) -> np.ndarray:
        return law(1j * omega)[:, None, None] * np.outer(e, e)[None]

    return impedance
