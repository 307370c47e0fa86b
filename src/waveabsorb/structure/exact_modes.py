"""Exact natural frequencies of a frame by Wittrick–Williams counting: none missed.

The number of undamped natural frequencies strictly below ω is

    J(ω) = Σ_members J₀(ω) + s{D(ω)},

with s{D} the number of negative eigenvalues of the real symmetric global dynamic stiffness
at ω and J₀ a member's count of clamped–clamped frequencies below ω: the bending count of
:func:`waveabsorb.beam.exact_segment.clamped_count` at βL plus the axial count ⌈ωL/(πc)⌉ − 1
(fixed–fixed rod frequencies kπc/L). Every mode is then isolated by a vectorized
bisection on J: once a bracket holds exactly that mode and no member pole, det D changes
sign there exactly once and a vectorized Illinois (regula falsi) iteration on the sign and
log of det D finishes it; a bracket that cannot be so isolated (a double root, a root on a
member's pole: coincident member and structure frequencies, common in a truss of identical
members) is finished by the bisection on J alone, which does not care.
"""

from __future__ import annotations

import numpy as np

from waveabsorb.beam.exact_modes import isolate_modes
from waveabsorb.beam.exact_segment import clamped_count
from waveabsorb.structure.banded import BANDED_FROM, ldl_pivots
from waveabsorb.structure.exact import ExactFrame
from waveabsorb.structure.space_exact import space_clamped_count

MAX_MODES = 500
_RELATIVE_TOLERANCE = 1e-13
"""Bisection stops when the bracket is this narrow relative to ω (~450 ulp: the count's
own resolution near a crossing, where an eigenvalue of D passes zero linearly)."""
_ILLINOIS_STEPS = 100
_LOW_FACTOR = 1e-4
"""The search starts at this fraction of the stiffest member's √(EI/ρAL⁴), or, where a mode
lies below that, of the structure's own scale (:func:`lowest_scale_rad_s`); a mode below
both is a rigid-body motion or a mechanism."""


_SINGULAR = 1e-14
"""Smallest over largest |eigenvalue| of the joint stiffness at the search's start below
which it is singular to rounding: a mechanism gives 1e-19…4e-16 (a hinged cantilever, an
L-frame with a hinge, a four-bar), elastic frames ≥ 1.7e-12 (a cantilever cut into 400
members, 1,200 DOFs; a truss 4.7e-5). A mechanism's mode sits at zero, below any start of
the count; when ω²m there is below rounding the count cannot see it, this does."""


def lowest_scale_rad_s(frame: ExactFrame) -> float:
    """A frequency no elastic mode of the structure lies far below: √(EI_min / (m L³)),
    with L the farthest any node is from a support along the members and m the whole mass
    (members, lumped masses, rotary inertias as J/L²) — a cantilever that long, of the
    softest section, all the mass at its tip. Not the stiffest member's √(EI/ρAL⁴): a
    cantilever cut into 200 members has its first mode at 1/200² of that."""
    p = frame._properties
    structure = frame.structure
    reach = _reach_m(structure, p["length"])
    mass = float((p["rho_a"] * p["length"]).sum())
    for lumped in structure.lumped_masses:
        mass += lumped.mass_kg + lumped.rotary_inertia_kg_m2 / reach**2
    return float(np.sqrt(p["ei"].min() / (mass * reach**3)))


def _reach_m(structure, lengths: np.ndarray) -> float:
    """The largest distance along the members from a supported node to any node (m)."""
    import heapq

    links: dict[str, list[tuple[str, float]]] = {n.id: [] for n in structure.nodes}
    for member, length in zip(structure.members, lengths, strict=True):
        links[member.start].append((member.end, float(length)))
        links[member.end].append((member.start, float(length)))
    distance = {n.id: 0.0 for n in structure.nodes if n.support != "free"}
    queue = [(0.0, node) for node in distance]
    while queue:
        here, node = heapq.heappop(queue)
        if here > distance[node]:
            continue
        for other, length in links[node]:
            if here + length < distance.get(other, np.inf):
                distance[other] = here + length
                heapq.heappush(queue, (here + length, other))
    return max(max(distance.values(), default=0.0), float(lengths.max()))


def member_clamped_count(frame: ExactFrame, omega: np.ndarray) -> np.ndarray:
    """Σ over members of J₀(ω) (bending + axial clamped–clamped frequencies below each ω;
    in 3-D both bending planes, axial and torsion)."""
    p = frame._properties
    if frame.spatial:
        return space_clamped_count(p, omega)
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
    if frame.n_dof >= BANDED_FROM:  # Sylvester's inertia from the band's LDLᵀ pivots
        parts = np.array_split(omega, -(-omega.size // 64))
        negative = np.concatenate(
            [(ldl_pivots(frame.band_stiffness(part)) < 0.0).sum(axis=1) for part in parts]
        )
    else:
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
        # Below the members' own scale (far below it, their exact stiffness loses digits,
        # so only where needed): the structure's, of many members end to end.
        lower = _LOW_FACTOR * lowest_scale_rad_s(frame)
        if not lower < low or mode_count(frame, np.array([lower]))[0] != 0:
            raise ValueError(
                f"structure {frame.structure.name!r} is not supported: it has a mode below "
                f"{min(low, lower):.3g} rad/s (a rigid-body motion or a mechanism)"
            )
        low = lower
    if frame.n_dof >= BANDED_FROM:  # the pivots' spread stands for the eigenvalues'
        static = np.abs(ldl_pivots(frame.band_stiffness(np.array([low])))[0])
    else:
        static = np.abs(np.linalg.eigvalsh(frame.dynamic_stiffness(np.array([1j * low])).real[0]))
    if static.min() < _SINGULAR * static.max():
        raise ValueError(
            f"structure {frame.structure.name!r} is not supported: its stiffness is singular "
            "to rounding (a mechanism, e.g. a pinned joint free to turn, or members whose "
            "stiffnesses span more than 14 orders of magnitude)"
        )
    high = reference
    while mode_count(frame, np.array([high]))[0] < count:
        high *= 2.0
    wanted = np.arange(1, count + 1)
    lo = np.full(count, low)
    hi = np.full(count, high)
    j_lo, j_hi = np.zeros(count, dtype=np.int64), np.full(count, count, dtype=np.int64)
    p_lo = np.repeat(member_clamped_count(frame, np.array([low])), count)
    p_hi = np.repeat(member_clamped_count(frame, np.array([high])), count)
    # Isolated: exactly this mode in (lo, hi] and no member pole: det D changes sign once
    # there, and the Illinois iteration below takes over from the bisection.
    lo, hi, j_lo, j_hi, p_lo, p_hi = isolate_modes(
        lambda w: mode_count(frame, w), lambda w: member_clamped_count(frame, w), wanted,
        (lo, hi, j_lo, j_hi, p_lo, p_hi), _RELATIVE_TOLERANCE, steps=10_000,
    )  # fmt: skip
    isolated = (j_lo == wanted - 1) & (j_hi == wanted) & (p_lo == p_hi)
    isolated &= hi - lo > _RELATIVE_TOLERANCE * hi
    if np.any(isolated):
        lo[isolated], hi[isolated] = _illinois(frame, lo[isolated], hi[isolated])
    return 0.5 * (lo + hi)


def _determinant(frame: ExactFrame, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sign and log|det D(ω)| of the real global matrix (no overflow)."""
    if frame.n_dof >= BANDED_FROM:
        pivots = ldl_pivots(frame.band_stiffness(omega))
        return np.prod(np.sign(pivots), axis=1), np.log(np.abs(pivots)).sum(axis=1)
    return np.linalg.slogdet(frame.dynamic_stiffness(1j * omega).real)


def _illinois(frame: ExactFrame, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, ...]:
    """Shrink brackets that hold one sign change of det D (one root, no pole) by the
    Illinois variant of regula falsi, all at once: superlinear, and the bracket is kept."""
    sign_lo, log_lo = _determinant(frame, lo)
    sign_hi, log_hi = _determinant(frame, hi)
    offset = np.maximum(log_lo, log_hi)  # values scaled by the bracket's own magnitude
    f_lo = sign_lo * np.exp(log_lo - offset)
    f_hi = sign_hi * np.exp(log_hi - offset)
    side = np.zeros(lo.size, dtype=np.int64)  # which end was kept last (Illinois halving)
    for _ in range(_ILLINOIS_STEPS):
        active = hi - lo > _RELATIVE_TOLERANCE * hi
        if not np.any(active):
            break
        a, b, fa, fb = lo[active], hi[active], f_lo[active], f_hi[active]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = b - fb * (b - a) / (fb - fa)
        bad = ~np.isfinite(x) | (x <= a) | (x >= b)
        x = np.where(bad, 0.5 * (a + b), x)
        sign, log = _determinant(frame, x)
        fx = sign * np.exp(log - offset[active])
        index = np.flatnonzero(active)
        same_as_lo = np.sign(fx) == np.sign(fa)
        keep_hi, keep_lo = index[same_as_lo], index[~same_as_lo]
        lo[keep_hi], f_lo[keep_hi] = x[same_as_lo], fx[same_as_lo]
        hi[keep_lo], f_hi[keep_lo] = x[~same_as_lo], fx[~same_as_lo]
        f_hi[keep_hi[side[keep_hi] == 1]] *= 0.5  # the same end kept twice: halve it
        f_lo[keep_lo[side[keep_lo] == -1]] *= 0.5
        side[keep_hi], side[keep_lo] = 1, -1
        exact = fx == 0.0
        lo[index[exact]] = hi[index[exact]] = x[exact]
    return lo, hi
