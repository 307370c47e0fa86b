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

from dataclasses import dataclass

import numpy as np

from waveabsorb.structure.description import Structure

WAVES = ("axial", "bending", "evanescent")
"""Wave order per member in S (rows: outgoing, columns: incoming)."""


@dataclass(frozen=True)
class JointScattering:
    """Scattering at one joint, ``matrix`` ``(nfreq, 3N, 3N)`` in member order (``members``),
    three waves each (:data:`WAVES`); ``propagating`` indexes the power-carrying waves."""

    node: str
    members: tuple[str, ...]
    omega_rad_s: np.ndarray
    matrix: np.ndarray
    load_matrix: np.ndarray | None = None
    """Outgoing waves per unit load on the joint's free DOFs, ``(nfreq, 3N, n_free)``."""
    displacement_waves: np.ndarray | None = None
    """Joint displacement per unit incoming wave, ``(nfreq, n_free, 3N)``."""
    displacement_load: np.ndarray | None = None
    """Joint displacement per unit load, ``(nfreq, n_free, n_free)``."""
    free: tuple[int, ...] = ()
    """Which of [U, V, Θ] the joint's support leaves free."""

    @property
    def propagating(self) -> np.ndarray:
        n = len(self.members)
        return np.array([3 * m + w for m in range(n) for w in (0, 1)])

    @property
    def power_matrix(self) -> np.ndarray:
        """S restricted to propagating waves, ``(nfreq, 2N, 2N)``."""
        p = self.propagating
        return self.matrix[:, p[:, None], p[None, :]]

    def absorbed_fraction(self) -> np.ndarray:
        """Fraction of incident power absorbed for equal power in every propagating incident
        wave, ``(nfreq,)``: 1 − ‖S_pp‖²_F / 2N."""
        s = self.power_matrix
        return 1.0 - (np.abs(s) ** 2).sum(axis=(1, 2)) / s.shape[-1]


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
        (controllers), or ``None`` for a passive joint.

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
    n = len(ends)
    total = z_joint[:, free][:, :, free]
    rhs = np.zeros((nf, len(free), 3 * n), dtype=complex)
    parts = []
    for m, member in enumerate(ends):
        c, sn = structure.direction(member)
        if member.end == node_id:
            c, sn = -c, -sn
        rotation = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])[:, free]
        phi_out, psi_out = _member_waves(member, omega, -1.0)
        phi_in, psi_in = _member_waves(member, omega, +1.0)
        phi_out_inv = np.linalg.inv(phi_out)
        z_member = psi_out @ phi_out_inv  # end force of outgoing waves per end displacement
        total = total + rotation.T @ z_member @ rotation
        rhs[:, :, 3 * m : 3 * m + 3] = -rotation.T @ (psi_in - z_member @ phi_in)
        parts.append((rotation, phi_out_inv, phi_in))
    compliance = np.linalg.inv(total) if free else np.zeros((nf, 0, 0), dtype=complex)
    q = compliance @ rhs  # (nf, n_free, 3N): joint displacement per unit incoming wave
    matrix = np.zeros((nf, 3 * n, 3 * n), dtype=complex)
    load = np.zeros((nf, 3 * n, len(free)), dtype=complex)
    for m, (rotation, phi_out_inv, phi_in) in enumerate(parts):
        block = rotation @ q  # member end displacement per incoming wave
        block[:, :, 3 * m : 3 * m + 3] -= phi_in
        matrix[:, 3 * m : 3 * m + 3] = phi_out_inv @ block
        load[:, 3 * m : 3 * m + 3] = phi_out_inv @ (rotation @ compliance)
    return JointScattering(
        node_id, tuple(m.id for m in ends), omega, matrix, load, q, compliance, tuple(free)
    )


def moment_impedance(law) -> object:
    """Joint impedance of a moment actuator M = −C(s)Θ, for :func:`joint_scattering`."""

    def impedance(omega: np.ndarray) -> np.ndarray:
        out = np.zeros((omega.size, 3, 3), dtype=complex)
        out[:, 2, 2] = law(1j * omega)
        return out

    return impedance


def force_impedance(law, axis: tuple[float, float]) -> object:
    """Joint impedance of a force actuator F = −C(s)(e·q)e along a member axis e."""
    e = np.array([axis[0], axis[1], 0.0])

    def impedance(omega: np.ndarray) -> np.ndarray:
        return law(1j * omega)[:, None, None] * np.outer(e, e)[None]

    return impedance
