"""The exact (distributed-parameter) model of a frame: member dynamic stiffness, assembled.

Each member is one uniform beam carrying bending and axial waves, with no mesh. Its local
6×6 dynamic stiffness ``f = D(s) d`` on ``[u, w, θ]`` at both ends (forces applied to the
member) is

* bending: ``(EI/L³)·S·D̂(q)·S`` from :func:`waveabsorb.beam.exact_segment.unit_segment_stiffness`
  with q = −s²ρAL⁴/EI (power series at low |q|, decaying exponentials above: no overflow);
* axial: ``(EA/L)·[[z coth z, −z csch z], [−z csch z, z coth z]]``, z = sL/c, c = √(E/ρ),
  written with e^(−2z) (Re z ≥ 0; both entries are even in z) so nothing overflows, and as
  its series 1 + z²/3, 1 − z²/6 where |z| is tiny.

These are rotated to global axes and summed over the joint DOFs of
:mod:`waveabsorb.structure.dofs` by one sparse assembly operator (a product per batch of
frequencies, no Python loop over members). The matrices equal K + s²M + O(s⁴) of the FE
model, with the same signs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from waveabsorb.beam.exact_segment import unit_segment_stiffness
from waveabsorb.structure.banded import BandLayout, band_layout
from waveabsorb.structure.description import Structure
from waveabsorb.structure.dofs import JointDofs, joint_dofs
from waveabsorb.structure.space import space_lumped
from waveabsorb.structure.space_exact import KEYS as SPACE_KEYS
from waveabsorb.structure.space_exact import space_member_stiffness, space_properties

CHUNK = 128
"""Frequencies per batch of dense global matrices: small enough that a batch stays in cache
(measured on the 10-bay truss: 128 is 1.5× faster than 1024)."""
_AXIAL_SERIES = 1e-3
"""|z| below which the axial entries are their series (error z⁴/45 < 1e-13)."""


def axial_entries(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``z coth z`` and ``z csch z`` for complex z, overflow-free, any shape."""
    z = np.asarray(z, dtype=complex)
    z = np.where(z.real < 0.0, -z, z)  # both even in z: take Re z ≥ 0
    small = np.abs(z) < _AXIAL_SERIES
    safe = np.where(small, 1.0, z)
    e2 = np.exp(-2.0 * safe)
    denominator = -np.expm1(-2.0 * safe)
    coth = safe * (1.0 + e2) / denominator
    csch = safe * 2.0 * np.exp(-safe) / denominator
    z2 = z * z
    return np.where(small, 1.0 + z2 / 3.0, coth), np.where(small, 1.0 - z2 / 6.0, csch)


def _bending_denominator(p, ei: np.ndarray, s: np.ndarray) -> np.ndarray:
    """2e^(−z)(1 − cos z cosh z), z = (−s²ρAL⁴/EI)^¼ (bounded form)."""
    z = np.sqrt(np.sqrt(-(s * s) * (p["rho_a"] * p["length"] ** 4 / ei)))
    return 2.0 * np.exp(-z) - np.cos(z) * (1.0 + np.exp(-2.0 * z))


def _rod_denominator(z: np.ndarray) -> np.ndarray:
    """sinh(z)/z (its series where |z| is tiny)."""
    small = np.abs(z) < _AXIAL_SERIES
    safe = np.where(small, 1.0, z)
    return np.where(small, 1.0 + z * z / 6.0, np.sinh(safe) / safe)


@dataclass(frozen=True)
class ExactFrame:
    """The exact model of a structure (see the module docstring).

    Attributes
    ----------
    structure
        The description.
    joints
        Joint DOF numbering; the global matrix is ``(n_dof, n_dof)`` over free joint DOFs.
    """

    structure: Structure
    joints: JointDofs

    @property
    def spatial(self) -> bool:
        """A 3-D structure (12×12 members, :mod:`waveabsorb.structure.space_exact`)."""
        return self.structure.is_spatial

    @cached_property
    def _properties(self) -> dict[str, np.ndarray]:
        members = self.structure.members
        if self.spatial:
            p = space_properties(members, self.joints.lengths_m)
            return {**p, "ei": np.minimum(p["ei_y"], p["ei_z"])}
        return {
            "ei": np.array([m.flexural_rigidity_n_m2 for m in members]),
            "ea": np.array([m.axial_rigidity_n for m in members]),
            "rho_a": np.array([m.linear_density_kg_m for m in members]),
            "length": self.joints.lengths_m,
        }

    @cached_property
    def _lumped(self) -> np.ndarray:
        """Diagonal lumped mass/inertia over the joint DOFs, ``(n_dof,)``."""
        out = np.zeros(self.joints.n_dof)
        if self.spatial:
            return space_lumped(self.structure, self.joints)
        for lumped in self.structure.lumped_masses:
            dof = self.joints.node_dofs[self.structure.node_number(lumped.node)]
            for d, value in zip(
                dof, (lumped.mass_kg, lumped.mass_kg, lumped.rotary_inertia_kg_m2), strict=True
            ):
                if d >= 0:
                    out[d] += value
        return out

    @cached_property
    def _assembly(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """How the local member matrices sum into the global one, the rotation to global
        axes folded in: entry (I, J) of TᵀDT is Σ_ab T[a, I] D[a, b] T[b, J].

        Returns the flat source entries (member, a, b), their weights, sorted by flat
        target I·n + J, the start of each target's run and the distinct targets (for
        ``np.add.reduceat``, several times faster than a SciPy sparse product here)."""
        n = self.joints.n_dof
        dofs = self.joints.member_dofs
        t = self.joints.transformation()
        size = t.shape[1]  # local DOFs per member: 6 planar, 12 in 3-D
        weight = t[:, :, None, :, None] * t[:, None, :, None, :]  # [m, a, b, i, j]
        m, a, b, i, j = np.nonzero(weight)
        rows, cols = dofs[m, i], dofs[m, j]
        keep = (rows >= 0) & (cols >= 0)
        target = (rows * n + cols)[keep]
        order = np.argsort(target, kind="stable")
        source = ((m * size + a) * size + b)[keep][order]
        values = weight[m, a, b, i, j][keep][order]
        target = target[order]
        starts = np.flatnonzero(np.r_[True, target[1:] != target[:-1]])
        return source, values, starts, target[starts]

    @property
    def n_dof(self) -> int:
        return self.joints.n_dof

    @cached_property
    def _distinct(self) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Properties of the distinct members (a truss repeats a few), and each member's one."""
        p = self._properties
        keys = SPACE_KEYS if self.spatial else ("ei", "ea", "rho_a", "length")
        table = np.column_stack([p[k] for k in keys])
        unique, inverse = np.unique(table, axis=0, return_inverse=True)
        return {k: unique[:, i] for i, k in enumerate(keys)}, inverse.ravel()

    def member_stiffness(self, s: np.ndarray) -> np.ndarray:
        """Local member dynamic stiffness ``(nfreq, n_members, 6, 6)`` (3-D: 12×12) at
        complex s (rad/s)."""
        distinct, inverse = self._distinct
        if self.spatial:
            return space_member_stiffness(distinct, s)[:, inverse]
        return self._stiffness(distinct, s)[:, inverse]

    @staticmethod
    def _stiffness(p: dict[str, np.ndarray], s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=complex)[:, None]
        length = p["length"]
        q = -(s * s) * (p["rho_a"] * length**4 / p["ei"])
        bending = unit_segment_stiffness(q)
        scale = np.stack([np.ones_like(length), length, np.ones_like(length), length], axis=-1)
        bending *= (p["ei"] / length**3)[:, None, None] * scale[:, :, None] * scale[:, None, :]
        z = s * length * np.sqrt(p["rho_a"] / p["ea"])
        coth, csch = axial_entries(z)
        axial = p["ea"] / length
        out = np.zeros((s.shape[0], length.size, 6, 6), dtype=complex)
        bend = (1, 2, 4, 5)
        for i, a in enumerate(bend):
            for j, b in enumerate(bend):
                out[:, :, a, b] = bending[:, :, i, j]
        out[:, :, 0, 0] = out[:, :, 3, 3] = axial * coth
        out[:, :, 0, 3] = out[:, :, 3, 0] = -axial * csch
        return out

    def member_denominators(self, s: np.ndarray) -> np.ndarray:
        """Entire functions whose zeros are the members' clamped–clamped poles of D(s),
        ``(nfreq, n_members, 2)``: bending 2e^(−z)(1 − cos z cosh z) (z = (−s²ρAL⁴/EI)^¼,
        bounded form) and axial sinh(z)/z (z = sL/c); in 3-D ``(…, 4)``: both bending
        planes, axial and torsion. det D(s) times their product is
        free of poles, so Newton's method on it is not repelled by a member pole next to
        a root (:mod:`waveabsorb.structure.closed_loop`)."""
        p = self._properties
        s = np.asarray(s, dtype=complex)[:, None]
        if self.spatial:  # both bending planes, axial and torsion
            return np.stack([_bending_denominator(p, p["ei_y"], s),
                             _bending_denominator(p, p["ei_z"], s),
                             _rod_denominator(s * p["length"] * np.sqrt(p["rho_a"] / p["ea"])),
                             _rod_denominator(s * p["length"] * np.sqrt(p["rho_ip"] / p["gj"]))],
                            axis=-1)  # fmt: skip
        za = s * p["length"] * np.sqrt(p["rho_a"] / p["ea"])
        return np.stack([_bending_denominator(p, p["ei"], s), _rod_denominator(za)], axis=-1)

    def _summed(self, local: np.ndarray) -> np.ndarray:
        """The global matrix's distinct nonzero entries (:attr:`_assembly`'s targets) from
        local member matrices ``(nfreq, n_members, k, k)``: ``(nfreq, n_targets)``."""
        if self.spatial:  # rotated by batched products first: 9× fewer gathered terms
            t = self.joints.transformation()
            rotated = np.swapaxes(t, 1, 2)[None] @ local @ t[None]
            source, starts = self._rotated_assembly
            flat = rotated.reshape(local.shape[0], -1)
            return np.add.reduceat(flat[:, source], starts, axis=1)
        source, values, starts, _ = self._assembly
        flat = local.reshape(local.shape[0], -1)
        return np.add.reduceat(flat[:, source] * values, starts, axis=1)

    @cached_property
    def _rotated_assembly(self) -> tuple[np.ndarray, np.ndarray]:
        """3-D: how the rotated member matrices TᵀDT ``(n_members, g, g)`` sum into the
        global one — their flat entries sorted by target and each target's start, on
        :attr:`_assembly`'s targets (an entry whose every weight is zero is zero, and left
        out). In 3-D a local entry spreads over up to nine global ones, so the gather of
        :attr:`_assembly` moves nine times the data the rotation's batched products do
        (three quarters of the band loop's time on the 100-bay truss)."""
        n = self.joints.n_dof
        dofs = self.joints.member_dofs
        rows = np.broadcast_to(dofs[:, :, None], (*dofs.shape, dofs.shape[1]))
        cols = np.broadcast_to(dofs[:, None, :], rows.shape)
        flat_target = (rows * n + cols).ravel()
        keep = (rows >= 0).ravel() & (cols >= 0).ravel()
        keep &= np.isin(flat_target, self._assembly[3])
        source = np.flatnonzero(keep)
        target = flat_target[source]
        order = np.argsort(target, kind="stable")
        source, target = source[order], target[order]
        starts = np.flatnonzero(np.r_[True, target[1:] != target[:-1]])
        return source, starts

    @cached_property
    def band(self) -> BandLayout:
        """Where the global matrix's entries go in band storage
        (:mod:`~waveabsorb.structure.banded`)."""
        return band_layout(self.n_dof, self._assembly[3])

    def band_stiffness(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """The real D(ω) in lower band storage in the band's DOF order,
        ``(nfreq, n, b + 1)`` (``[f, j, d]`` = D[j + d, j])."""
        omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        layout = self.band
        n, width = self.n_dof, layout.bandwidth + 1
        sums = self._summed(self.member_stiffness(1j * omega).real)
        keep = layout.targets >= 0
        out = np.zeros((omega.size, n * width))
        out[:, layout.targets[keep]] = sums[:, keep]
        out[:, layout.diagonal] -= (omega * omega)[:, None] * self._lumped
        return out.reshape(omega.size, n, width)

    def window_stiffness(self, s: np.ndarray, layout) -> np.ndarray:
        """The complex D(s) in window storage of ``layout``
        (:class:`~waveabsorb.structure.band_loop.LoopBand`), ``(nfreq, n, 2b + 1)``
        (``[f, i, j − i + b]`` = D[i, j] in the band's order)."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        out = np.zeros((s.size, self.n_dof * layout.width), dtype=complex)
        out[:, layout.targets] = self._summed(self.member_stiffness(s))
        out[:, layout.diagonal] += (s * s)[:, None] * self._lumped
        return out.reshape(s.size, self.n_dof, layout.width)

    def dynamic_stiffness(self, s: np.ndarray) -> np.ndarray:
        """Global dynamic stiffness D(s) over the free joint DOFs, ``(nfreq, n, n)``.

        Raises
        ------
        ValueError
            More than :data:`MAX_DOFS` joint DOFs (dense; the natural frequencies of a
            larger model use :meth:`band_stiffness`).
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        n = self.n_dof
        if n > MAX_DOFS:
            raise ValueError(
                f"structure {self.structure.name!r} has {n:,} joint DOFs; the exact response "
                f"and closed loop take at most {MAX_DOFS:,} (dense matrices; its natural "
                "frequencies are counted on the band)"
            )
        out = np.zeros((s.size, n * n), dtype=complex)
        out[:, self._assembly[3]] = self._summed(self.member_stiffness(s))
        out = out.reshape(s.size, n, n)
        idx = np.arange(n)
        out[:, idx, idx] += (s * s)[:, None] * self._lumped
        return out

    def solve(self, s: np.ndarray, loads: np.ndarray, extra=None) -> np.ndarray:
        """d(s) = (D(s) + E(s))⁻¹ f for load columns ``(n_dof, k)``; returns ``(nfreq, n_dof, k)``.

        ``extra``, if given, is a callable returning added matrices ``(nfreq, n, n)``
        (controllers) at the same s.
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        loads = np.asarray(loads, dtype=float)
        out = np.empty((s.size, self.n_dof, loads.shape[1]), dtype=complex)
        for start in range(0, s.size, CHUNK):
            part = s[start : start + CHUNK]
            matrix = self.dynamic_stiffness(part)
            if extra is not None:
                matrix += extra(part)
            rhs = np.broadcast_to(loads, (part.size, *loads.shape))
            out[start : start + CHUNK] = np.linalg.solve(matrix, rhs)
        return out

    def frequency_response(
        self, omega_rad_s: np.ndarray, inputs: np.ndarray, outputs: np.ndarray
    ) -> np.ndarray:
        """Exact response at ω (rad/s) from input load vectors ``(n_dof, n_in)`` to output
        selection vectors ``(n_dof, n_out)``: ``(nfreq, n_out, n_in)``."""
        omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        if omega.ndim != 1 or omega.size == 0 or not np.all(np.isfinite(omega)):
            raise ValueError("omega_rad_s must be a non-empty 1-D array of finite values")
        x = self.solve(1j * omega, inputs)
        return np.einsum("do,fdi->foi", np.asarray(outputs, dtype=float), x)


MAX_DOFS = 1500
"""Joint DOFs of the exact response and closed loop at most: their global matrices are
dense, n² per frequency (1500 DOFs: 36 MB per frequency, 0.5 s per eigenvalue count)."""
MAX_BANDED_DOFS = 20_000
"""Joint DOFs of the exact model at most: its natural frequencies are counted on the band
(:mod:`waveabsorb.structure.banded`; a 20,000-DOF truss of bandwidth 35 holds 6 MB per
frequency)."""


def exact_frame(structure: Structure) -> ExactFrame:
    """The exact model of ``structure``.

    Raises
    ------
    ValueError
        No free joint DOF, or more than :data:`MAX_DOFS`.
    """
    joints = joint_dofs(structure)
    if joints.n_dof == 0:
        raise ValueError(
            f"structure {structure.name!r} has no free joint DOFs (its supports fix every "
            "joint): the exact model follows the joints; free one, or split a member at a "
            "free node"
        )
    if joints.n_dof > MAX_BANDED_DOFS:
        raise ValueError(
            f"structure {structure.name!r} has {joints.n_dof:,} joint DOFs; the exact model "
            f"takes at most {MAX_BANDED_DOFS:,}"
        )
    return ExactFrame(structure, joints)
