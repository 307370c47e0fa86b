"""The exact (distributed-parameter) beam: global dynamic stiffness and transfer functions.

The beam is a chain of uniform segments between nodes; each node carries two DOFs
``[w, θ]`` and possibly a lumped mass and rotary inertia. The global dynamic stiffness
``D(s)`` is assembled from the segment matrices of :mod:`waveabsorb.beam.exact_segment`;
a constrained DOF keeps its place with a unit diagonal and no coupling (so every node
is a 2×2 block, determinants and inertia are unchanged, and loads on it vanish).

Damping is Rayleigh (proportional) damping of the continuum,

    ρA (ẅ + α ẇ) + EI (1 + τ ∂ₜ) w'''' = 0,   lumped masses and inertias damped by α too,

chosen because it is analytic in s (so closed-loop poles are well-posed roots) and because
it is exact mode by mode: with σ² = (s² + αs)/(1 + τs), ``D(s) = (1 + τs)·D₀(σ)`` where
D₀ is the undamped dynamic stiffness, so every exact mode ωₙ becomes the pole pair of
``s² + (α + τωₙ²)s + ωₙ² = 0``, i.e. ζₙ = α/(2ωₙ) + τωₙ/2. Hysteretic damping
(E(1 + jη sign ω)) would match a constant ζ better but is not analytic in s.

Linear solves are batched over frequency: dense LAPACK (partial pivoting) for up to
:data:`DENSE_LIMIT` DOFs, otherwise a block-tridiagonal (2×2 node blocks) elimination,
whose cost is linear in the number of nodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from waveabsorb._display import Rows, Summary, count, num
from waveabsorb.beam.exact_segment import unit_segment_stiffness

DENSE_LIMIT = 40
"""Global systems with at most this many DOFs (20 nodes) are solved densely."""

CHUNK = 8192
"""Frequencies per batch (bounds the memory of the dense path)."""

_CONSTRAINED = {"clamped": (0, 1), "pinned": (0,), "guided": (1,), "free": ()}


@dataclass(frozen=True, repr=False)
class ExactBeam(Summary):
    """A beam of uniform segments, described for the exact (non-truncated) model.

    Attributes
    ----------
    node_positions_m
        x of each kept node (m), strictly increasing, root first.
    beam_nodes
        For each kept node, its index in the originating :class:`~waveabsorb.beam.Beam`.
    flexural_rigidity_n_m2, linear_density_kg_m
        EI (N·m²) and ρA (kg/m), the same on every segment.
    node_mass_kg, node_inertia_kg_m2
        Lumped mass and rotary inertia at each kept node.
    root, tip
        End conditions.
    patch_nodes
        ``(start, end)`` kept-node indices of the actuator/sensor patch, or ``None``.
    rayleigh_alpha_per_s, rayleigh_tau_s
        Rayleigh damping α (1/s, mass-proportional) and τ (s, stiffness-proportional).
    root_translational_stiffness_n_per_m, root_rotational_stiffness_nm_per_rad
        Grounded springs on the root's w₀ (N/m) and θ₀ (N·m/rad), 0 for none; a spring on
        a DOF the ``root`` condition holds is refused. They are part of D₀ (so the damped
        D(s) = (1 + τs)(D₀ + springs) keeps ζₙ = α/2ωₙ + τωₙ/2 exact: the springs carry the
        stiffness-proportional damping of the continuum).
    """

    node_positions_m: np.ndarray
    beam_nodes: tuple[int, ...]
    flexural_rigidity_n_m2: float
    linear_density_kg_m: float
    node_mass_kg: np.ndarray
    node_inertia_kg_m2: np.ndarray
    root: str
    tip: str
    patch_nodes: tuple[int, int] | None
    rayleigh_alpha_per_s: float = 0.0
    rayleigh_tau_s: float = 0.0
    root_translational_stiffness_n_per_m: float = 0.0
    root_rotational_stiffness_nm_per_rad: float = 0.0

    def __post_init__(self) -> None:
        x = np.asarray(self.node_positions_m, dtype=float)
        if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)):
            raise ValueError(f"node_positions_m must be ≥ 2 finite values (got {x})")
        lengths = np.diff(x)
        if np.any(lengths <= 0.0):
            k = int(np.argmax(lengths <= 0.0))
            raise ValueError(
                f"segment {k} has length {lengths[k]!r} m: node positions must be strictly "
                "increasing (zero-length segments are not allowed)"
            )
        for name in ("flexural_rigidity_n_m2", "linear_density_kg_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite (got {value!r})")
        for name in ("rayleigh_alpha_per_s", "rayleigh_tau_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative and finite (got {value!r})")
        for name in ("root", "tip"):
            if getattr(self, name) not in _CONSTRAINED:
                raise ValueError(f"{name} must be one of {list(_CONSTRAINED)}")
        for local, name in enumerate(
            ("root_translational_stiffness_n_per_m", "root_rotational_stiffness_nm_per_rad")
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative and finite (got {value!r})")
            if value > 0.0 and local in _CONSTRAINED[self.root]:
                raise ValueError(f"{name}: the {self.root} root already holds that DOF")

    def _summary(self) -> tuple[str, Rows]:
        x = np.asarray(self.node_positions_m, dtype=float)
        head = (
            f"ExactBeam: {count(x.size - 1, 'segment')} over {num(x[-1] - x[0])} m, "
            f"{self.root} root, {self.tip} tip"
        )
        rows = [
            (
                "EI, ρA",
                f"{num(self.flexural_rigidity_n_m2)} N·m², {num(self.linear_density_kg_m)} kg/m",
            )
        ]
        masses = np.asarray(self.node_mass_kg, dtype=float)
        if np.any(masses > 0):
            rows.append(
                ("lumped masses", f"{int(np.sum(masses > 0))}, {num(masses.sum())} kg in all")
            )
        springs = (
            self.root_translational_stiffness_n_per_m,
            self.root_rotational_stiffness_nm_per_rad,
        )
        if any(springs):
            rows.append(
                ("root springs", f"k_w {num(springs[0])} N/m, k_θ {num(springs[1])} N·m/rad")
            )
        if self.patch_nodes is not None:
            rows.append(("patch", f"kept nodes {self.patch_nodes[0]}–{self.patch_nodes[1]}"))
        rows.append(
            (
                "Rayleigh damping",
                f"α = {num(self.rayleigh_alpha_per_s)} 1/s, τ = {num(self.rayleigh_tau_s)} s",
            )
        )
        return head, rows

    # Geometry ---------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return int(np.asarray(self.node_positions_m).size)

    @property
    def n_dof(self) -> int:
        """Size of the global system (2 per node, constrained DOFs included as identity)."""
        return 2 * self.n_nodes

    @property
    def segment_lengths_m(self) -> np.ndarray:
        return np.diff(np.asarray(self.node_positions_m, dtype=float))

    @property
    def constrained_dofs(self) -> tuple[int, ...]:
        last = 2 * (self.n_nodes - 1)
        return tuple(_CONSTRAINED[self.root]) + tuple(last + c for c in _CONSTRAINED[self.tip])

    def node_index(self, beam_node: int) -> int:
        """Kept-node index of a node of the originating beam."""
        try:
            return self.beam_nodes.index(int(beam_node))
        except ValueError:
            raise ValueError(
                f"node {beam_node} is not a node of the exact model (kept nodes: "
                f"{list(self.beam_nodes)}; pass it in keep_nodes)"
            ) from None

    def with_damping(self, alpha_per_s: float, tau_s: float) -> ExactBeam:
        """The same beam with other Rayleigh coefficients."""
        from dataclasses import replace

        return replace(self, rayleigh_alpha_per_s=float(alpha_per_s), rayleigh_tau_s=float(tau_s))

    def damping_ratios(self, natural_frequencies_rad_s: np.ndarray) -> np.ndarray:
        """ζₙ = α/(2ωₙ) + τωₙ/2 at the exact ωₙ (rad/s); rigid modes: 0, or 1 if α > 0."""
        omega = np.asarray(natural_frequencies_rad_s, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            zeta = self.rayleigh_alpha_per_s / (2.0 * omega) + self.rayleigh_tau_s * omega / 2.0
        return np.where(omega > 0.0, zeta, 0.0 if self.rayleigh_alpha_per_s == 0.0 else 1.0)

    # Signals ----------------------------------------------------------------------------
    def signal_vector(self, name: str) -> tuple[np.ndarray, bool]:
        """Load/selection vector of a named signal over the global DOFs, and whether it is a rate.

        Names follow :mod:`waveabsorb.plant`: ``"actuator"``/``"sensor"`` (the patch moment
        pair / rotation difference), ``"moment:N"``, ``"force:N"``, ``"theta:N"``, ``"w:N"``,
        ``"tip"``; a ``_rate`` suffix on an output kind gives its time derivative. ``N`` is a
        node of the originating beam.
        """
        head, sep, tail = name.partition(":")
        rate = head.endswith("_rate")
        kind = head.removesuffix("_rate")
        vec = np.zeros(self.n_dof)
        if kind in ("actuator", "sensor") and not sep:
            if self.patch_nodes is None:
                raise ValueError("the beam has no patch: add a [beam.patch] table")
            start, end = self.patch_nodes
            vec[2 * end + 1] += 1.0
            vec[2 * start + 1] -= 1.0
        elif kind == "tip" and not sep:
            vec[2 * (self.n_nodes - 1)] = 1.0
        elif kind in ("moment", "force", "theta", "w") and sep:
            try:
                node = self.node_index(int(tail))
            except ValueError as exc:
                if "not a node" in str(exc):
                    raise
                raise ValueError(f"signal {name!r}: node must be an integer") from None
            vec[2 * node + (1 if kind in ("moment", "theta") else 0)] = 1.0
        else:
            raise ValueError(
                f"unknown signal {name!r}: use actuator, sensor, tip, moment:N, force:N, "
                "theta:N or w:N"
            )
        vec[list(self.constrained_dofs)] = 0.0
        return vec, rate

    # Dynamic stiffness ----------------------------------------------------------------
    def _sigma_squared(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """σ² = (s² + αs)/(1 + τs) and the factor 1 + τs (see the module docstring)."""
        factor = 1.0 + self.rayleigh_tau_s * s
        return (s * s + self.rayleigh_alpha_per_s * s) / factor, factor

    def blocks(self, sigma2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Node blocks of the undamped dynamic stiffness D₀ at σ² (rad²/s²).

        Returns
        -------
        diagonal, upper
            ``(nfreq, n_nodes, 2, 2)`` and ``(nfreq, n_nodes − 1, 2, 2)`` (coupling of node
            k to node k + 1); the lower blocks are the transposes (D₀ is complex symmetric).
            Constrained DOFs have a unit diagonal and no coupling.
        """
        ei, rho_a = self.flexural_rigidity_n_m2, self.linear_density_kg_m
        h = self.segment_lengths_m
        q = -sigma2[:, None] * (rho_a * h**4 / ei)  # (nfreq, nseg)
        scale = np.stack([np.ones_like(h), h, np.ones_like(h), h], axis=-1)  # S = diag(1,h,1,h)
        factor = (ei / h**3)[:, None, None] * scale[:, :, None] * scale[:, None, :]
        seg = unit_segment_stiffness(q)
        seg *= factor
        nf = sigma2.size
        diag = np.zeros((nf, self.n_nodes, 2, 2), dtype=complex)
        diag[:, :-1] += seg[:, :, :2, :2]
        diag[:, 1:] += seg[:, :, 2:, 2:]
        upper = seg[:, :, :2, 2:].copy()
        diag[:, :, 0, 0] += sigma2[:, None] * self.node_mass_kg
        diag[:, :, 1, 1] += sigma2[:, None] * self.node_inertia_kg_m2
        diag[:, 0, 0, 0] += self.root_translational_stiffness_n_per_m
        diag[:, 0, 1, 1] += self.root_rotational_stiffness_nm_per_rad
        for dof in self.constrained_dofs:
            node, local = divmod(dof, 2)
            diag[:, node, local, :] = 0.0
            diag[:, node, :, local] = 0.0
            diag[:, node, local, local] = 1.0
            if node < self.n_nodes - 1:
                upper[:, node, local, :] = 0.0
            if node > 0:
                upper[:, node - 1, :, local] = 0.0
        return diag, upper

    def dynamic_stiffness(self, s: np.ndarray) -> np.ndarray:
        """Dense global dynamic stiffness D(s) (N/m, N, N·m per unit DOF), ``(nfreq, n, n)``.

        Includes the damping factor: ``D(s) = (1 + τs)·D₀(σ)``. Constrained DOFs appear as
        identity rows (scaled by 1 + τs).
        """
        s = check_s(s)
        sigma2, factor = self._sigma_squared(s)
        return blocks_to_dense(*self.blocks(sigma2)) * factor[:, None, None]

    def solve(self, s: np.ndarray, loads: np.ndarray) -> np.ndarray:
        """Nodal displacements d(s) = D(s)⁻¹ f, shape ``(nfreq, n_dof, k)``, for load
        columns f ``(n_dof, k)`` (the same at every s) or ``(nfreq, n_dof, k)`` (one set
        per s)."""
        s = check_s(s)
        loads = np.asarray(loads, dtype=float)
        per_frequency = loads.ndim == 3
        if per_frequency and loads.shape[0] != s.size:
            raise ValueError(f"loads must have {s.size} sets, one per s (got {loads.shape[0]})")
        out = np.empty((s.size, self.n_dof, loads.shape[-1]), dtype=complex)
        for start in range(0, s.size, CHUNK):
            part = s[start : start + CHUNK]
            sigma2, factor = self._sigma_squared(part)
            diag, upper = self.blocks(sigma2)
            rhs = loads[start : start + CHUNK] if per_frequency else loads
            if self.n_dof <= DENSE_LIMIT:
                if not per_frequency:
                    rhs = rhs[None].repeat(part.size, 0)
                x = np.linalg.solve(blocks_to_dense(diag, upper), rhs)
            else:
                x = block_tridiagonal_solve(diag, upper, rhs)
            out[start : start + CHUNK] = x / factor[:, None, None]
        return out

    def evaluate(
        self,
        s: np.ndarray,
        inputs: Sequence[str] = ("actuator",),
        outputs: Sequence[str] = ("sensor",),
    ) -> np.ndarray:
        """Exact transfer matrix at complex s (rad/s), shape ``(len(s), n_out, n_in)``.

        For the default signals this is the patch rotation difference (rad) per unit
        actuator moment pair (N·m), the plant G(s) of the loop ``M = −C(s)·θ``. The value is
        infinite at the beam's poles.
        """
        s = check_s(s)
        if not inputs or not outputs:
            raise ValueError("inputs and outputs must each name at least one signal")
        b = np.column_stack([self.signal_vector(name)[0] for name in inputs])
        selections = [self.signal_vector(name) for name in outputs]
        c = np.vstack([vec for vec, _ in selections])
        rate = np.array([r for _, r in selections])
        with np.errstate(all="ignore"):
            x = self.solve(s, b)
        response = np.einsum("od,fdi->foi", c, x)
        return np.where(rate[None, :, None], s[:, None, None] * response, response)

    def frequency_response(
        self,
        omega_rad_s: np.ndarray,
        inputs: Sequence[str] = ("actuator",),
        outputs: Sequence[str] = ("sensor",),
    ) -> np.ndarray:
        """Exact frequency response at ω (rad/s), shape ``(nfreq, n_out, n_in)``."""
        omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        if omega.size == 0 or omega.ndim != 1:
            raise ValueError(f"omega_rad_s must be a non-empty 1-D array (got shape {omega.shape})")
        if not np.all(np.isfinite(omega)):
            raise ValueError("omega_rad_s must be finite")
        return self.evaluate(1j * omega, inputs, outputs)


def check_s(s: np.ndarray) -> np.ndarray:
    """``s`` as a non-empty 1-D complex array of finite values (raises ValueError otherwise)."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    if s.ndim != 1 or s.size == 0:
        raise ValueError(f"s must be a non-empty 1-D array (got shape {s.shape})")
    if not np.all(np.isfinite(s)):
        bad = s[~np.isfinite(s)][0]
        raise ValueError(f"s must be finite (got {bad})")
    return s


def blocks_to_dense(diag: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Dense ``(nfreq, 2n, 2n)`` matrix from node blocks (symmetric: lower = upperᵀ)."""
    nf, n = diag.shape[:2]
    dense = np.zeros((nf, 2 * n, 2 * n), dtype=diag.dtype)
    for k in range(n):
        dense[:, 2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = diag[:, k]
    for k in range(n - 1):
        dense[:, 2 * k : 2 * k + 2, 2 * k + 2 : 2 * k + 4] = upper[:, k]
        dense[:, 2 * k + 2 : 2 * k + 4, 2 * k : 2 * k + 2] = np.swapaxes(upper[:, k], -1, -2)
    return dense


def _inv2(a: np.ndarray) -> np.ndarray:
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    inv = np.empty_like(a)
    inv[..., 0, 0] = a[..., 1, 1]
    inv[..., 1, 1] = a[..., 0, 0]
    inv[..., 0, 1] = -a[..., 0, 1]
    inv[..., 1, 0] = -a[..., 1, 0]
    return inv / det[..., None, None]


def block_pivots(diag: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Block LDLᵀ elimination without interchanges: the 2×2 pivot blocks ``(nfreq, n, 2, 2)``.

    Also returns the multipliers ``Lₖ = Uₖᵀ Pₖ⁻¹`` used by the solve. By Haynsworth's
    inertia additivity the pivots carry the inertia and the determinant of the whole
    matrix; they are singular only where a left sub-chain (its next node clamped) is at
    a natural frequency, a set of isolated frequencies.
    """
    n = diag.shape[1]
    pivots = np.empty_like(diag)
    pivots[:, 0] = diag[:, 0]
    multipliers = []
    for k in range(1, n):
        coupling = upper[:, k - 1]
        lower = np.swapaxes(coupling, -1, -2) @ _inv2(pivots[:, k - 1])
        multipliers.append(lower)
        pivots[:, k] = diag[:, k] - lower @ coupling
    return pivots, multipliers


def block_tridiagonal_solve(diag: np.ndarray, upper: np.ndarray, loads: np.ndarray) -> np.ndarray:
    """Solve the block-tridiagonal system for load columns ``(2n, k)`` or ``(nfreq, 2n, k)``;
    returns ``(nfreq, 2n, k)``."""
    nf, n = diag.shape[:2]
    pivots, multipliers = block_pivots(diag, upper)
    columns = loads.shape[-1]
    rhs = np.broadcast_to(loads.reshape(-1, n, 2, columns), (nf, n, 2, columns)).astype(complex)
    y = rhs.copy()
    for k in range(1, n):
        y[:, k] -= multipliers[k - 1] @ y[:, k - 1]
    x = np.empty_like(y)
    x[:, n - 1] = np.linalg.solve(pivots[:, n - 1], y[:, n - 1])
    for k in range(n - 2, -1, -1):
        x[:, k] = np.linalg.solve(pivots[:, k], y[:, k] - upper[:, k] @ x[:, k + 1])
    return x.reshape(nf, 2 * n, -1)
