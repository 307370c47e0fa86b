"""Exact natural frequencies of a frame by Wittrick–Williams counting: none missed.

The number of undamped natural frequencies strictly below ω is

    J(ω) = Σ_members J₀(ω) + s{D(ω)},

with s{D} the number of negative eigenvalues of the real symmetric global dynamic stiffness
at ω and J₀ a member's count of clamped–clamped frequencies below ω: the bending count of
:func:`waveabsorb.beam.exact_segment.clamped_count` at βL plus the axial count ⌈ωL/(πc)⌉ − 1
(fixed–fixed rod frequencies kπc/L). Every mode is then isolated and refined by a
vectorized bisection on J alone: a count does not care whether the determinant has a pole
or a double root nearby, so coincident member and structure frequencies (common in a
truss of identical members) are found as reliably as any other.
"""

from __future__ import annotations

import numpy as np

from waveabsorb.beam.exact_segment import clamped_count
from waveabsorb.structure.exact import ExactFrame

MAX_MODES = 500
_RELATIVE_TOLERANCE = 1e-13
"""Bisection stops when the bracket is this narrow relative to ω (~450 ulp: the count's
own resolution near a crossing, where an eigenvalue of D passes zero linearly)."""
_LOW_FACTOR = 1e-4
"""The search starts at this fraction of the stiffest member's √(EI/ρAL⁴)."""


def member_clamped_count(frame: ExactFrame, omega: np.ndarray) -> np.ndarray:
    """Σ over members of J₀(ω) (bending + axial clamped–clamped frequencies below each ω)."""
    p = frame._properties
    omega = np.asarray(omega, dtype=float)[:, None]
    beta_l = (omega**2 * p["rho_a"] / p["ei"]) ** 0.25 * p["length"]
    axial = omega * p["length"] * np.sqrt(p["rho_a"] / p["ea"]) / np.pi
    j0 = clamped_count(beta_l) + np.maximum(np.ceil(axial) - 1.0, 0.0).astype(np.int64)
    return j0.sum(axis=1)


def mode_count(frame: ExactFrame, omega_rad_s: np.ndarray) -> np.ndarray:
    """Wittrick–Williams count J(ω): natural frequencies strictly below each ω > 0 (rad/s)."""
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if omega.ndim != 1 or not np.all(np.isfinite(omega)) or np.any(omega <= 0.0):
        raise ValueError(f"omega_rad_s must be positive and finite (got {omega_rad_s!r})")
    matrix = frame.dynamic_stiffness(1j * omega).real
    negative = (np.linalg.eigvalsh(matrix) < 0.0).sum(axis=1)
    return member_clamped_count(frame, omega) + negative


def natural_frequencies(frame: ExactFrame, count: int) -> np.ndarray:
    """The first ``count`` undamped natural frequencies ωₙ (rad/s), ascending.

    Raises
    ------
    ValueError
        If ``count`` is not in 1..MAX_MODES, or if the structure is not supported (a mode
        below the start of the search: a rigid-body motion or a mechanism).
    """
    if isinstance(count, bool) or not isinstance(count, int | np.integer):
        raise ValueError(f"count must be a positive integer (got {count!r})")
    if not 1 <= count <= MAX_MODES:
        raise ValueError(f"count must be in 1..{MAX_MODES} (got {count})")
    p = frame._properties
    reference = float(np.max(np.sqrt(p["ei"] / (p["rho_a"] * p["length"] ** 4))))
    low = _LOW_FACTOR * reference
    if mode_count(frame, np.array([low]))[0] != 0:
        raise ValueError(
            f"structure {frame.structure.name!r} is not supported: it has a mode below "
            f"{low:.3g} rad/s (a rigid-body motion or a mechanism)"
        )
    high = reference
    while mode_count(frame, np.array([high]))[0] < count:
        high *= 2.0
    wanted = np.arange(1, count + 1)
    lo = np.full(count, low)
    hi = np.full(count, high)
    while True:
        active = hi - lo > _RELATIVE_TOLERANCE * hi
        if not np.any(active):
            break
        mid = 0.5 * (lo[active] + hi[active])
        above = mode_count(frame, mid) >= wanted[active]
        index = np.flatnonzero(active)
        hi[index[above]] = mid[above]
        lo[index[~above]] = mid[~above]
    return 0.5 * (lo + hi)
