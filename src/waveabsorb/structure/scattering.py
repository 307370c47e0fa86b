"""A joint's scattering matrix, and the equilibrium solve that gives it (planar and 3-D).

The modules :mod:`waveabsorb.structure.waves` (planar) and
:mod:`waveabsorb.structure.space_waves` (3-D) describe the members' waves and the joint's
rotations; :func:`scatter` solves Σ_m Rₘᵀ fₘ + Z q = 0 with dₘ = Rₘ q for b = S a.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointScattering:
    """Scattering at one joint, ``matrix`` ``(nfreq, wN, wN)`` in member order (``members``),
    w waves each (planar: w = 3, :data:`waveabsorb.structure.waves.WAVES`; 3-D: w = 6,
    :data:`waveabsorb.structure.space_waves.WAVES`); ``propagating`` indexes the
    power-carrying waves."""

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
    """Which of [U, V, Θ] (3-D: [U, Θ], six) the joint's support leaves free."""
    member_propagating: tuple[int, ...] = (0, 1)
    """Which of a member's waves carry power (planar: axial and bending)."""

    @property
    def waves_per_member(self) -> int:
        return self.matrix.shape[-1] // len(self.members)

    @property
    def propagating(self) -> np.ndarray:
        n, w = len(self.members), self.waves_per_member
        return np.array([w * m + k for m in range(n) for k in self.member_propagating])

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


def scatter(
    node_id: str,
    members: tuple[str, ...],
    omega: np.ndarray,
    z_joint: np.ndarray,
    parts,
    free: tuple[int, ...],
    member_propagating=(0, 1),
) -> JointScattering:
    """Solve a joint's equilibrium for its scattering (planar and 3-D alike).

    Parameters
    ----------
    z_joint
        The joint's own impedance on its free DOFs, ``(nfreq, n_free, n_free)``.
    parts
        Per member: the rotation ``(w, n_free)`` from the joint's free DOFs to the member
        end's local DOFs (local x away from the joint), and the member's outgoing and
        incoming waves ``(Φ, Ψ)``, each ``(nfreq, w, w)`` (end displacements, applied forces).
    """
    nf = omega.size
    n = len(parts)
    w = parts[0][0].shape[0]
    total = z_joint
    rhs = np.zeros((nf, len(free), w * n), dtype=complex)
    kept = []
    for m, (rotation, (phi_out, psi_out), (phi_in, psi_in)) in enumerate(parts):
        phi_out_inv = np.linalg.inv(phi_out)
        z_member = psi_out @ phi_out_inv  # end force of outgoing waves per end displacement
        total = total + rotation.T @ z_member @ rotation
        rhs[:, :, w * m : w * (m + 1)] = -rotation.T @ (psi_in - z_member @ phi_in)
        kept.append((rotation, phi_out_inv, phi_in))
    compliance = np.linalg.inv(total) if free else np.zeros((nf, 0, 0), dtype=complex)
    q = compliance @ rhs  # (nf, n_free, wN): joint displacement per unit incoming wave
    matrix = np.zeros((nf, w * n, w * n), dtype=complex)
    load = np.zeros((nf, w * n, len(free)), dtype=complex)
    for m, (rotation, phi_out_inv, phi_in) in enumerate(kept):
        block = rotation @ q  # member end displacement per incoming wave
        block[:, :, w * m : w * (m + 1)] -= phi_in
        matrix[:, w * m : w * (m + 1)] = phi_out_inv @ block
        load[:, w * m : w * (m + 1)] = phi_out_inv @ (rotation @ compliance)
    return JointScattering(node_id, members, omega, matrix, load, q, compliance, free,
                           tuple(member_propagating))  # fmt: skip
