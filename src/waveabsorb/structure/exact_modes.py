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

The brackets start at a frequency where J = 0. A structure with a zero-frequency mode (a
rigid-body motion, a mechanism) has none — J(ω) ≥ 1 for every ω > 0 — and is refused first,
from its topology and supports (:mod:`waveabsorb.structure.rigidity`); every other
structure has a positive first frequency, and halving from a start finds J = 0 below it
(:data:`MAX_HALVINGS`). No frequency threshold decides what is a mechanism.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from waveabsorb.beam.exact_modes import isolate_modes
from waveabsorb.beam.exact_segment import clamped_count
from waveabsorb.structure.banded import BANDED_FROM, ldl_pivots
from waveabsorb.structure.bounds import MAX_ELEMENTS_PER_MEMBER
from waveabsorb.structure.description import Member, Node, Structure
from waveabsorb.structure.dofs import joint_dofs
from waveabsorb.structure.exact import ExactFrame, exact_frame
from waveabsorb.structure.space_exact import space_clamped_count

MAX_MODES = 500
_RELATIVE_TOLERANCE = 1e-13
"""Bisection stops when the bracket is this narrow relative to ω (~450 ulp: the count's
own resolution near a crossing, where an eigenvalue of D passes zero linearly)."""
_ILLINOIS_STEPS = 100
_LOW_FACTOR = 1e-4
"""Where the search for the lower end of the first bracket starts: this fraction of the
stiffest member's √(EI/ρAL⁴), below most structures' first mode. A start, not a test:
the count there decides, and the search halves it until no mode is left below (counted
member by member, a cantilever cut into 300 members has its first mode at 0.39 of this
start, an L-frame with a 5-mm stub at 0.35: two halvings each)."""
MAX_HALVINGS = 200
"""Halvings of the lower end at most, a factor 2²⁰⁰ ≈ 1.6e60 below the start. A structure
that passed :attr:`~waveabsorb.structure.description.Structure.zero_frequency_modes` and
the static check (:data:`_SINGULAR`) has a positive first frequency, and the count is 0
below it; the bounds of :mod:`waveabsorb.structure.bounds` (EI ≥ 1e-15 N·m², masses ≤ 1e12
kg, the static stiffness within 1e14 of its largest eigenvalue) put that frequency within
~1e-22 of the start (ω₁² ≥ λ_min(K)/λ_max(M)), 2⁻⁷³. Each halving is one count (one
eigenvalue decomposition of the joint matrix), so the bound also bounds the work: a count
still nonzero after it is a zero-frequency mode to rounding, and the structure is refused."""
_SINGULAR = 1e-14
"""Smallest over largest eigenvalue of the static joint stiffness (D at ω = 0) below which
the count cannot resolve the lowest modes: the eigenvalues of D carry an error of ~ε times
the largest, so the softest mode's ω² is then known to 2 % at best. Not a test for
mechanisms (:attr:`~waveabsorb.structure.description.Structure.zero_frequency_modes` is,
from the topology): an elastic frame whose members' stiffnesses span more than 14 orders
of magnitude (the L-frame preset with a stub standing on its tip C: 3.2e-10 for a 5-mm stub,
6.6e-12 for 1 mm, 6.6e-15 for 0.1 mm — refused — and 1.7e-17 for 1e-5 m; it goes as the
stub's length cubed, so 0.12 mm is the shortest computed). Other elastic frames: a
cantilever cut into 300 members, counted member by member, 4.7e-12; a truss 4.7e-5."""
_COLLINEAR = 1e-12
"""|sin| of the angle between two members below which :func:`merged_runs` takes them for
one straight line. Their direction cosines, from rounded coordinates, differ by up to
5e-14 on a 1-m chain of 300 members slanted at 30°, 47° or 73° (measured); a kink that
small changes no frequency: the spectrum is even in a kink's angle (the mirror image has
the same one), so it moves by the angle squared, 1e-24. The same chain 1 km from the
origin differs by 5e-11 and is counted member by member (correct, to 1e-6 rather than
1e-13)."""


def merged_runs(structure: Structure, *, keep_actuators: bool = False, keep_nodes=()) -> Structure:
    """``structure`` with each straight run of like members made one member, for its
    natural frequencies: exact, as for a beam's elements (:func:`waveabsorb.beam.exact.
    exact_beam` ``merge``), since each member is one uniform beam.

    A node is merged away where exactly two members meet at it end to end, in line
    (:data:`_COLLINEAR`), with the same EI, EA and ρA, at a rigid joint with no support
    and no lumped mass. A run's member keeps the first one's id and section and the sum
    of their elements (at most :data:`~waveabsorb.structure.bounds.MAX_ELEMENTS_PER_MEMBER`).
    Actuators are dropped (the open-loop frequencies do not depend on them), or, with
    ``keep_actuators`` (the closed loop), kept: their nodes end runs, and each names its
    run's member. The nodes ``keep_nodes`` (sensors') end runs too. Where the merged
    description is outside the bounds (a run longer than 1e4 m), or has no free joint DOF
    (a run between two clamps), ``structure`` is returned unchanged.

    Why: a cantilever cut into 300 members has a joint stiffness whose eigenvalues span
    ~1e12, and the count near its first mode is noise at 8e-7 relative; as one member it is
    exact to the count's 1e-13.
    """
    if structure.is_spatial:  # the planar runs only (a 3-D run would also need its axes)
        return structure
    ends: dict[str, list[int]] = {n.id: [] for n in structure.nodes}
    for k, member in enumerate(structure.members):
        ends[member.start].append(k)
        ends[member.end].append(k)
    loaded = {lumped.node for lumped in structure.lumped_masses}
    loaded |= set(keep_nodes)
    if keep_actuators:
        loaded |= {actuator.node for actuator in structure.actuators}

    def section(member: Member) -> tuple[float, float, float]:
        return (member.flexural_rigidity_n_m2, member.axial_rigidity_n, member.linear_density_kg_m)

    def far_end(k: int, node: str) -> str:
        member = structure.members[k]
        return member.end if member.start == node else member.start

    def through(node: Node) -> bool:
        here = ends[node.id]
        if node.support != "free" or node.joint != "rigid" or node.id in loaded or len(here) != 2:
            return False
        first, second = (structure.members[k] for k in here)
        if section(first) != section(second):
            return False
        p, q = structure.node(far_end(here[0], node.id)), structure.node(far_end(here[1], node.id))
        a = np.array([node.x_m - p.x_m, node.y_m - p.y_m])
        b = np.array([q.x_m - node.x_m, q.y_m - node.y_m])
        a /= np.hypot(*a)
        b /= np.hypot(*b)
        return bool(a @ b > 0.0 and abs(a[0] * b[1] - a[1] * b[0]) <= _COLLINEAR)

    passing = {node.id for node in structure.nodes if through(node)}
    if not passing:
        return structure
    seen: set[int] = set()
    members = []
    renamed: dict[str, str] = {}  # each member's id → its run's
    for k, member in enumerate(structure.members):
        if k in seen:
            continue
        run, tips = [k], []
        for node in (member.start, member.end):  # walk both ways through passing nodes
            current = k
            while node in passing:
                (current,) = (j for j in ends[node] if j != current)
                run.append(current)
                node = far_end(current, node)
            tips.append(node)
        seen.update(run)
        elements = min(sum(structure.members[j].elements for j in run), MAX_ELEMENTS_PER_MEMBER)
        members.append(replace(member, start=tips[0], end=tips[1], elements=elements))
        renamed.update({structure.members[j].id: members[-1].id for j in run})
    nodes = tuple(node for node in structure.nodes if node.id not in passing)
    actuators = ()
    if keep_actuators:
        actuators = tuple(replace(a, member=renamed[a.member]) for a in structure.actuators)
    try:
        merged = Structure(structure.name, nodes, tuple(members), structure.lumped_masses,
                           actuators)  # fmt: skip
    except ValueError:  # outside the bounds: the count runs on the members as given
        return structure
    return merged if joint_dofs(merged).n_dof > 0 else structure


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


def natural_frequencies(frame: ExactFrame, count: int, *, merge: bool = True) -> np.ndarray:
    """The first ``count`` undamped natural frequencies ωₙ (rad/s), ascending.

    A zero-frequency mode (a rigid-body motion or a mechanism) is found from the
    structure's topology and supports
    (:meth:`~waveabsorb.structure.description.Structure.require_supported`), never from a
    frequency. The count then starts from a frequency at which it is 0, found by halving
    from a start (:data:`_LOW_FACTOR`) — that ends, since every mode is elastic — and
    brackets every mode from there (module docstring).

    Parameters
    ----------
    frame
        The exact model.
    count
        How many modes, 1..:data:`MAX_MODES`.
    merge
        Count on the structure with its straight runs of like members merged
        (:func:`merged_runs`; exact, and accurate where a chain of many members is not).
        ``False`` counts on ``frame`` as given.

    Raises
    ------
    ValueError
        If ``count`` is not in 1..MAX_MODES; if the structure is not supported (a
        rigid-body motion its supports leave free, or a mechanism); if its static stiffness
        spans more than the count resolves (:data:`_SINGULAR`), or the count is still
        nonzero :data:`MAX_HALVINGS` halvings below the start (a zero-frequency mode to
        rounding).
    """
    if isinstance(count, bool) or not isinstance(count, int | np.integer):
        raise ValueError(f"count must be a positive integer (got {count!r})")
    if not 1 <= count <= MAX_MODES:
        raise ValueError(f"count must be in 1..{MAX_MODES} (got {count})")
    frame.structure.require_supported()
    if merge:
        merged = merged_runs(frame.structure)
        if merged is not frame.structure:
            frame = exact_frame(merged)
    if frame.n_dof >= BANDED_FROM:  # the pivots' spread stands for the eigenvalues' there
        static = np.sort(ldl_pivots(frame.band_stiffness(np.zeros(1)))[0])
    else:
        static = np.linalg.eigvalsh(frame.dynamic_stiffness(np.zeros(1, dtype=complex)).real[0])
    if static[0] < _SINGULAR * np.abs(static).max():
        raise ValueError(
            f"structure {frame.structure.name!r} is not supported: its stiffness is singular "
            f"to rounding (smallest/largest eigenvalue {static[0] / np.abs(static).max():.2g}, "
            f"below {_SINGULAR:g}: members whose stiffnesses span more than 14 orders of "
            "magnitude, e.g. a very short stiff member)"
        )
    p = frame._properties
    reference = float(np.max(np.sqrt(p["ei"] / (p["rho_a"] * p["length"] ** 4))))
    low = _LOW_FACTOR * reference
    for _ in range(MAX_HALVINGS):
        if mode_count(frame, np.array([low]))[0] == 0:
            break
        low *= 0.5
    else:
        raise ValueError(
            f"structure {frame.structure.name!r} is not supported: it has a mode below "
            f"{low:.3g} rad/s (a zero-frequency mode to rounding)"
        )
    high = reference
    while (j_high := int(mode_count(frame, np.array([high]))[0])) < count:
        high *= 2.0
    wanted = np.arange(1, count + 1)
    lo = np.full(count, low)
    hi = np.full(count, high)
    # The count at the top as it is, not as asked: where it exceeds ``count`` (the last mode
    # asked for one of a repeated pair), a stale ``count`` there would make the last
    # bracket look isolated before it is, and the root finder would converge on whatever
    # sign change of det D the bracket holds (seen: 13.49 Hz for a twin at 12.81 Hz).
    j_lo, j_hi = np.zeros(count, dtype=np.int64), np.full(count, j_high, dtype=np.int64)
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
