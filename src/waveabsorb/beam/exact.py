"""The exact (non-truncated) beam: build it from a :class:`Beam`, evaluate, find its modes.

This is the public entry point of the distributed-parameter model:

* :func:`exact_beam` — a :class:`Beam` → :class:`ExactBeam` (uniform segments between the
  nodes that matter, lumped masses, end conditions, patch, Rayleigh damping fitted to
  the beam's modal ζ);
* :meth:`ExactBeam.evaluate` / :meth:`ExactBeam.frequency_response` — exact transfer
  functions at any complex s, ``(nfreq, n_out, n_in)``;
* :func:`exact_modes` / :func:`natural_frequencies` — exact natural frequencies
  (Wittrick–Williams counting + Brent) and nodal mode shapes.

See :mod:`waveabsorb.beam.exact_segment` for the segment formulation and
:mod:`waveabsorb.beam.exact_core` for the damping model.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from waveabsorb.beam.description import Beam
from waveabsorb.beam.exact_core import ExactBeam, check_s
from waveabsorb.beam.exact_modes import (
    ExactModes,
    exact_modes,
    mode_count,
    natural_frequencies,
    rigid_body_modes,
)

__all__ = [
    "ExactBeam",
    "ExactModes",
    "check_s",
    "exact_beam",
    "exact_modes",
    "mode_count",
    "natural_frequencies",
    "rayleigh_fit",
    "rigid_body_modes",
]

SUPPORTED_ENDS = ("clamped", "pinned", "free", "guided")
"""End conditions of the exact model (others, e.g. a rigid hub, raise ValueError)."""

# The condition left at the root once its springs (k_w, k_θ) take over w₀ = 0 or θ₀ = 0.
_ROOT_WITH_SPRINGS = {
    (root, kw, kt): root for root in SUPPORTED_ENDS for kw in (False, True) for kt in (False, True)
} | {
    ("clamped", False, True): "pinned",
    ("clamped", True, False): "guided",
    ("clamped", True, True): "free",
    ("guided", False, True): "free",
    ("pinned", True, False): "free",
}

DEFAULT_FIT_MODES = (1, 6)
"""Elastic modes at which the Rayleigh damping matches the beam's ζ by default."""


def rayleigh_fit(
    frequencies_rad_s: Sequence[float], damping_ratios: Sequence[float]
) -> tuple[float, float]:
    """Rayleigh coefficients (α in 1/s, τ in s) with ζ = α/(2ω) + τω/2 at two frequencies.

    Raises
    ------
    ValueError
        If the frequencies are not two distinct positive values, or the fit needs a
        negative coefficient (ζ falling faster than 1/ω or rising faster than ω).
    """
    w = np.asarray(frequencies_rad_s, dtype=float)
    z = np.asarray(damping_ratios, dtype=float)
    if w.shape != (2,) or z.shape != (2,) or np.any(w <= 0) or w[0] == w[1]:
        raise ValueError(
            f"frequencies_rad_s must be two distinct positive values (got {frequencies_rad_s})"
        )
    if np.any(z < 0) or not np.all(np.isfinite(z)):
        raise ValueError(f"damping_ratios must be non-negative (got {damping_ratios})")
    matrix = np.array([[1.0 / (2.0 * w[0]), w[0] / 2.0], [1.0 / (2.0 * w[1]), w[1] / 2.0]])
    alpha, tau = np.linalg.solve(matrix, z)
    tol = 1e-12 * max(abs(alpha), abs(tau) * w.max() ** 2, 1e-300)
    if alpha < -tol or tau * w.max() ** 2 < -tol:
        raise ValueError(
            f"damping_ratios {tuple(z)} at {tuple(w)} rad/s cannot be matched by non-negative "
            "Rayleigh damping"
        )
    return max(float(alpha), 0.0), max(float(tau), 0.0)


def exact_beam(
    beam: Beam,
    *,
    keep_nodes: Sequence[int] = (),
    damping: Literal["fit", "none"] | tuple[float, float] = "fit",
    fit_modes: tuple[int, int] = DEFAULT_FIT_MODES,
    merge: bool = True,
) -> ExactBeam:
    """The exact model of a beam.

    Parameters
    ----------
    beam
        The beam description; its elements become uniform segments.
    keep_nodes
        Beam nodes that must stay nodes of the exact model (to read or load them).
    damping
        ``"fit"`` (default): Rayleigh α, τ matching ``beam.damping_ratios`` at the elastic
        modes ``fit_modes`` (1-based) of the exact beam — modes in between get less
        damping, modes outside more (ζ = α/2ω + τω/2); ``"none"``; or ``(α, τ)``
        explicitly (1/s, s).
    fit_modes
        The two elastic modes of the fit.
    merge
        Merge adjacent elements into one segment where no lumped mass, patch end or kept
        node sits between them (EI and ρA are uniform, so this is exact and makes the
        system smaller). ``False`` keeps every element node.

    Returns
    -------
    ExactBeam

    Examples
    --------
    >>> import numpy as np, waveabsorb as wa
    >>> model = wa.exact_beam(wa.fss())
    >>> model.evaluate(1j * np.array([1.0, 10.0])).shape  # θ/M at s = jω: (nfreq, out, in)
    (2, 1, 1)
    """
    for end in ("root", "tip"):
        condition = getattr(beam, end)
        if condition not in SUPPORTED_ENDS:
            raise ValueError(
                f"exact_beam: {end} = {condition!r} is not supported by the exact model "
                f"(supported end conditions: {', '.join(SUPPORTED_ENDS)})"
            )
    n = beam.n_elements
    kept = {0, n}
    for lumped in beam.lumped_masses:
        kept.add(lumped.node)
    if beam.patch is not None:
        kept |= {beam.patch.start_node, beam.patch.end_node}
    for node in keep_nodes:
        if isinstance(node, bool) or not isinstance(node, int | np.integer) or not 0 <= node <= n:
            raise ValueError(f"keep_nodes: node {node!r} does not exist (nodes are 0..{n})")
        kept.add(int(node))
    nodes = tuple(range(n + 1)) if not merge else tuple(sorted(kept))
    positions = beam.node_positions_m[list(nodes)]
    mass = np.zeros(len(nodes))
    inertia = np.zeros(len(nodes))
    for lumped in beam.lumped_masses:
        mass[nodes.index(lumped.node)] += lumped.mass_kg
        inertia[nodes.index(lumped.node)] += lumped.rotary_inertia_kg_m2
    patch = None
    if beam.patch is not None:
        patch = (nodes.index(beam.patch.start_node), nodes.index(beam.patch.end_node))
    translational, rotational = beam.root_springs
    root = _ROOT_WITH_SPRINGS[beam.root, translational > 0.0, rotational > 0.0]
    model = ExactBeam(
        node_positions_m=positions,
        beam_nodes=nodes,
        flexural_rigidity_n_m2=beam.flexural_rigidity_n_m2,
        linear_density_kg_m=beam.linear_density_kg_m,
        node_mass_kg=mass,
        node_inertia_kg_m2=inertia,
        root=root,
        tip=beam.tip,
        patch_nodes=patch,
        root_translational_stiffness_n_per_m=translational,
        root_rotational_stiffness_nm_per_rad=rotational,
    )
    if isinstance(damping, str):
        if damping == "none":
            return model
        if damping != "fit":
            raise ValueError(f"damping must be 'fit', 'none' or (alpha, tau) (got {damping!r})")
        i, j = fit_modes
        if not (isinstance(i, int) and isinstance(j, int) and 1 <= i < j <= 1000):
            raise ValueError(f"fit_modes must be two increasing mode numbers (got {fit_modes})")
        zeta = beam.damping_ratios(j)[[i - 1, j - 1]]
        if np.all(zeta == 0.0):
            return model
        rigid = rigid_body_modes(model)
        omega = natural_frequencies(model, rigid + j)[[rigid + i - 1, rigid + j - 1]]
        return model.with_damping(*rayleigh_fit(omega, zeta))
    try:
        alpha, tau = (float(v) for v in damping)
    except (TypeError, ValueError):
        raise ValueError(
            f"damping must be 'fit', 'none' or (alpha, tau) (got {damping!r})"
        ) from None
    return model.with_damping(alpha, tau)
