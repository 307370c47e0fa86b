"""The exact dynamic stiffness of 3-D members and their Wittrick–Williams counts.

A 3-D member carries four independent waves, each exact with no mesh. Its local 12×12
dynamic stiffness on ``[u, v, w, θx, θy, θz]`` at both ends (forces and moments applied to
the member, local axes) is

* bending in the x–y plane (v, θz = v′): ``(EI_z/L³)·S·D̂(q_z)·S``, q_z = −s²ρAL⁴/EI_z, from
  :func:`waveabsorb.beam.exact_segment.unit_segment_stiffness` (overflow-free);
* bending in the x–z plane (w, θy = −w′): the same with EI_y and the rotations' signs
  flipped;
* axial u: ``(EA/L)·[[z coth z, −z csch z], …]``, z = sL/c, c = √(E/ρ);
* torsion θx: ``(GJ/L)·[[z coth z, −z csch z], …]``, z = sL/c_t, c_t = √(GJ/(ρI_p)),
  I_p = I_y + I_z (the rod's equation with the torsional constants),

the last two by :func:`waveabsorb.structure.exact.axial_entries`. A member's J₀ (its
clamped–clamped frequencies below ω) is the sum of the four waves' counts: each bending
plane's :func:`~waveabsorb.beam.exact_segment.clamped_count`, and ⌈ωL/(πc)⌉ − 1 for the
axial and the torsional rod (fixed–fixed frequencies kπc/L).
"""

from __future__ import annotations

import numpy as np

from waveabsorb.beam.exact_segment import clamped_count, unit_segment_stiffness

KEYS = ("ei_y", "ei_z", "ea", "gj", "rho_a", "rho_ip", "length")
"""The member properties the 3-D exact model reads, in this order."""
_BEND_XY = (1, 5, 7, 11)
_BEND_XZ = (2, 4, 8, 10)
_FLIP = np.array([1.0, -1.0, 1.0, -1.0])


def space_properties(members, lengths_m: np.ndarray) -> dict[str, np.ndarray]:
    """The :data:`KEYS` of 3-D ``members`` (SI), each ``(n_members,)``."""
    return {
        "ei_y": np.array([m.youngs_modulus_pa * m.second_moment_y_m4 for m in members]),
        "ei_z": np.array([m.youngs_modulus_pa * m.second_moment_z_m4 for m in members]),
        "ea": np.array([m.axial_rigidity_n for m in members]),
        "gj": np.array([m.torsional_rigidity_n_m2 for m in members]),
        "rho_a": np.array([m.linear_density_kg_m for m in members]),
        "rho_ip": np.array(
            [m.density_kg_m3 * (m.second_moment_y_m4 + m.second_moment_z_m4) for m in members]
        ),
        "length": np.asarray(lengths_m, dtype=float),
    }


def _bending(ei: np.ndarray, p, s: np.ndarray) -> np.ndarray:
    length = p["length"]
    q = -(s * s) * (p["rho_a"] * length**4 / ei)
    out = unit_segment_stiffness(q)
    scale = np.stack([np.ones_like(length), length, np.ones_like(length), length], axis=-1)
    return out * ((ei / length**3)[:, None, None] * scale[:, :, None] * scale[:, None, :])


def space_member_stiffness(p: dict[str, np.ndarray], s: np.ndarray) -> np.ndarray:
    """Local dynamic stiffness ``(nfreq, n_members, 12, 12)`` at complex s (rad/s)."""
    from waveabsorb.structure.exact import axial_entries

    s = np.asarray(s, dtype=complex)[:, None]
    length = p["length"]
    out = np.zeros((s.shape[0], length.size, 12, 12), dtype=complex)
    flip = _FLIP[:, None] * _FLIP[None, :]
    for dofs, ei, sign in ((_BEND_XY, p["ei_z"], 1.0), (_BEND_XZ, p["ei_y"], flip)):
        out[:, :, np.array(dofs)[:, None], np.array(dofs)[None, :]] = _bending(ei, p, s) * sign
    for (a, b), rigidity, inertia in (((0, 6), p["ea"], p["rho_a"]),
                                       ((3, 9), p["gj"], p["rho_ip"])):  # fmt: skip
        coth, csch = axial_entries(s * length * np.sqrt(inertia / rigidity))
        scale = rigidity / length
        out[:, :, a, a] = out[:, :, b, b] = scale * coth
        out[:, :, a, b] = out[:, :, b, a] = -scale * csch
    return out


def _rod_count(omega: np.ndarray, length, rigidity, inertia) -> np.ndarray:
    x = omega * length * np.sqrt(inertia / rigidity) / np.pi
    return np.maximum(np.ceil(x) - 1.0, 0.0).astype(np.int64)


def space_clamped_count(p: dict[str, np.ndarray], omega: np.ndarray) -> np.ndarray:
    """Σ over members of J₀(ω) of all four waves, ``(nfreq,)`` for ω ``(nfreq,)`` (rad/s)."""
    omega = np.asarray(omega, dtype=float)[:, None]
    length = p["length"]
    total = _rod_count(omega, length, p["ea"], p["rho_a"])
    total = total + _rod_count(omega, length, p["gj"], p["rho_ip"])
    for ei in (p["ei_y"], p["ei_z"]):
        total = total + clamped_count((omega**2 * p["rho_a"] / ei) ** 0.25 * length)
    return total.sum(axis=1)
