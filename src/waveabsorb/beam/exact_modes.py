"""Exact natural frequencies and nodal mode shapes by Wittrick–Williams counting and Brent.

The undamped natural frequencies are the ω > 0 at which the global dynamic stiffness
D₀(ω) is singular. D₀ also has poles (the clamped–clamped frequencies of each segment),
so sign changes of det D₀ alone would also bracket poles. The Wittrick–Williams count

    J(ω) = Σ_segments J₀(ω) + s{D₀(ω)}     (modes strictly below ω)

(J₀ the clamped–clamped count of a segment, s{·} the number of negative eigenvalues)
tells exactly how many modes lie below any ω. Bisection on J isolates every mode in an
interval that holds exactly one mode and no pole; there det D₀ — evaluated as sign and
log-magnitude, which never overflows — changes sign exactly once, and Brent's method
refines it. A double root, or a mode that coincides with a segment's clamped–clamped
frequency (both rare, but W–W still counts them), is returned from the bisection itself.
Nothing is missed or duplicated, by construction of the count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._display import Rows, Summary, count, listing
from waveabsorb.beam.exact_core import (
    ExactBeam,
    block_pivots,
    blocks_to_dense,
)
from waveabsorb.beam.exact_segment import clamped_count

MAX_MODES = 10_000
MAX_SEGMENT_WAVE_NUMBER = 6.0
"""Root finding subdivides segments so that βh ≤ this at the highest frequency sought.

A long segment's clamped–clamped poles approach the beam's own roots exponentially
(both tend to (k + ½)π/h), and a pole next to a root spoils the determinant's zero
(a single-segment cantilever loses 8 digits by mode 7). Subdividing a uniform segment
changes nothing physically and keeps poles and roots apart.
"""
MODE_DENSE_LIMIT = 240
"""Counts and determinants use dense symmetric LAPACK (exact inertia from eigenvalues) up
to this many DOFs; block elimination beyond (faster, but less accurate near the poles of
its intermediate pivots)."""
MIN_FREQUENCY_FACTOR = 1e-3
"""Bisection starts at this fraction of √(EI/ρAL⁴)."""
_BISECTION_STEPS = 200


@dataclass(frozen=True, repr=False)
class ExactModes(Summary):
    """Exact natural frequencies and nodal mode shapes of the undamped beam.

    Attributes
    ----------
    natural_frequencies_rad_s
        ωₙ (rad/s), ascending (rigid-body modes are 0).
    nodal_shapes
        ``(n_dof, n_modes)``: w (m) and θ (rad) at each kept node, node by node, each
        column scaled to unit Euclidean norm with its largest-magnitude entry positive
        (rigid-body modes: zeros).
    """

    beam: ExactBeam
    natural_frequencies_rad_s: np.ndarray
    nodal_shapes: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.natural_frequencies_rad_s / (2.0 * np.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        """ζₙ of each mode under the beam's Rayleigh damping (exact, see exact_core)."""
        return self.beam.damping_ratios(self.natural_frequencies_rad_s)

    def _summary(self) -> tuple[str, Rows]:
        n = self.natural_frequencies_rad_s.size
        return f"ExactModes: {count(n, 'mode')} of the exact beam", [
            ("frequencies", listing(self.frequencies_hz, "Hz")),
            ("damping ratios", listing(self.damping_ratios)),
            ("shapes", f"{self.nodal_shapes.shape[0]} × {n} nodal w, θ (.nodal_shapes)"),
        ]


def rigid_body_modes(beam: ExactBeam) -> int:
    """Number of rigid-body (ω = 0) modes: 2 minus the rank of the end constraints on a + bx."""
    rows = []
    for end, x in ((beam.root, beam.node_positions_m[0]), (beam.tip, beam.node_positions_m[-1])):
        if end in ("clamped", "pinned"):
            rows.append([1.0, x])
        if end in ("clamped", "guided"):
            rows.append([0.0, 1.0])
    # A root spring stores energy in any rigid motion that moves its DOF: it restrains it.
    if beam.root_translational_stiffness_n_per_m > 0.0:
        rows.append([1.0, beam.node_positions_m[0]])
    if beam.root_rotational_stiffness_nm_per_rad > 0.0:
        rows.append([0.0, 1.0])
    rank = np.linalg.matrix_rank(np.array(rows)) if rows else 0
    return 2 - int(rank)


def _undamped(beam: ExactBeam, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    diag, upper = beam.blocks(-(omega**2))
    return diag.real, upper.real


def mode_count(beam: ExactBeam, omega_rad_s: np.ndarray) -> np.ndarray:
    """Wittrick–Williams count J(ω): undamped natural frequencies strictly below each ω > 0.

    Parameters
    ----------
    omega_rad_s
        Angular frequencies (rad/s), positive and finite, any 1-D shape.
    """
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if omega.ndim != 1 or not np.all(np.isfinite(omega)) or np.any(omega <= 0.0):
        raise ValueError(f"omega_rad_s must be positive and finite (got {omega_rad_s!r})")
    h = beam.segment_lengths_m
    z = (
        omega[:, None] ** 2 * beam.linear_density_kg_m * h**4 / beam.flexural_rigidity_n_m2
    ) ** 0.25
    j0 = clamped_count(z).sum(axis=1)
    diag, upper = _undamped(beam, omega)
    if beam.n_dof <= MODE_DENSE_LIMIT:
        eig = np.linalg.eigvalsh(blocks_to_dense(diag, upper))
        negative = (eig < 0.0).sum(axis=1)
    else:
        pivots, _ = block_pivots(diag, upper)
        negative = (np.linalg.eigvalsh(pivots) < 0.0).sum(axis=(1, 2))
    return j0 + negative


def _segment_poles_count(beam: ExactBeam, omega: np.ndarray) -> np.ndarray:
    h = beam.segment_lengths_m
    z = (
        omega[:, None] ** 2 * beam.linear_density_kg_m * h**4 / beam.flexural_rigidity_n_m2
    ) ** 0.25
    return clamped_count(z).sum(axis=1)


def log_determinant(beam: ExactBeam, omega_rad_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sign and natural log of |det D₀(ω)| of the undamped beam (real on the real ω axis)."""
    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    diag, upper = _undamped(beam, omega)
    if beam.n_dof <= MODE_DENSE_LIMIT:
        return np.linalg.slogdet(blocks_to_dense(diag, upper))
    pivots, _ = block_pivots(diag, upper)
    sign, log = np.linalg.slogdet(pivots)
    return sign.prod(axis=1), log.sum(axis=1)


def subdivided(beam: ExactBeam, omega_rad_s: float) -> ExactBeam:
    """The same beam with segments split so that βh ≤ MAX_SEGMENT_WAVE_NUMBER at ω."""
    from dataclasses import replace

    h = beam.segment_lengths_m
    beta = (omega_rad_s**2 * beam.linear_density_kg_m / beam.flexural_rigidity_n_m2) ** 0.25
    parts = np.maximum(1, np.ceil(beta * h / MAX_SEGMENT_WAVE_NUMBER)).astype(int)
    if np.all(parts == 1):
        return beam
    x = np.asarray(beam.node_positions_m, dtype=float)
    positions, mass, inertia, index = (
        [x[0]],
        [beam.node_mass_kg[0]],
        [beam.node_inertia_kg_m2[0]],
        [0],
    )
    for k, m in enumerate(parts):
        inner = x[k] + h[k] * np.arange(1, m + 1) / m
        inner[-1] = x[k + 1]
        positions += list(inner)
        mass += [0.0] * (m - 1) + [beam.node_mass_kg[k + 1]]
        inertia += [0.0] * (m - 1) + [beam.node_inertia_kg_m2[k + 1]]
        index.append(len(positions) - 1)
    patch = None if beam.patch_nodes is None else tuple(index[n] for n in beam.patch_nodes)
    return replace(
        beam,
        node_positions_m=np.array(positions),
        beam_nodes=tuple(range(len(positions))),
        node_mass_kg=np.array(mass),
        node_inertia_kg_m2=np.array(inertia),
        patch_nodes=patch,
    )


def _reference_frequency(beam: ExactBeam) -> float:
    length = beam.node_positions_m[-1] - beam.node_positions_m[0]
    return float(np.sqrt(beam.flexural_rigidity_n_m2 / (beam.linear_density_kg_m * length**4)))


def isolate_modes(count, poles, wanted, brackets, tolerance, steps=_BISECTION_STEPS):
    """Vectorized Wittrick–Williams bisection: shrink each bracket (lo, hi] of mode
    ``wanted[k]`` until it holds that mode alone and no pole of the clamped parts (det D
    then changes sign once inside: a root finder takes over) or is narrower than
    ``tolerance·hi`` (a double root, or a root on a pole: the count has located it).

    Parameters
    ----------
    count, poles
        ``f(omega_rad_s) -> int array``: the mode count J(ω) and the clamped parts' poles
        below ω (J₀), for an array of frequencies.
    wanted
        Mode numbers, ``(n,)``.
    brackets
        ``(lo, hi, j_lo, j_hi, p_lo, p_hi)``, each ``(n,)``: the ends (rad/s) and their
        counts; refined copies are returned in the same order.
    tolerance
        Relative width below which a bracket is left as it is.
    steps
        Bisection steps at most.

    Returns
    -------
    tuple of numpy.ndarray
        The refined ``(lo, hi, j_lo, j_hi, p_lo, p_hi)``.
    """
    lo, hi, j_lo, j_hi, p_lo, p_hi = (np.array(b) for b in brackets)
    for _ in range(steps):
        isolated = (j_lo == wanted - 1) & (j_hi == wanted) & (p_lo == p_hi)
        active = ~isolated & (hi - lo > tolerance * hi)
        if not np.any(active):
            break
        mid = 0.5 * (lo[active] + hi[active])
        j_mid, p_mid = count(mid), poles(mid)
        upper = j_mid >= wanted[active]
        index = np.flatnonzero(active)
        up, down = index[upper], index[~upper]
        hi[up], j_hi[up], p_hi[up] = mid[upper], j_mid[upper], p_mid[upper]
        lo[down], j_lo[down], p_lo[down] = mid[~upper], j_mid[~upper], p_mid[~upper]
    return lo, hi, j_lo, j_hi, p_lo, p_hi


def natural_frequencies(beam: ExactBeam, count: int) -> np.ndarray:
    """The first ``count`` undamped natural frequencies ωₙ (rad/s), ascending, rigid modes as 0.

    Raises
    ------
    ValueError
        If ``count`` is not an integer in 1..MAX_MODES.
    """
    from scipy.optimize import brentq

    if isinstance(count, bool) or not isinstance(count, int | np.integer):
        raise ValueError(f"count must be a positive integer (got {count!r})")
    if not 1 <= count <= MAX_MODES:
        raise ValueError(f"count must be in 1..{MAX_MODES} (got {count})")
    rigid = rigid_body_modes(beam)
    result = np.zeros(count)
    elastic = np.arange(rigid + 1, count + 1)  # 1-based mode numbers to find
    if elastic.size == 0:
        return result
    # An upper bound: grow until J(ω) ≥ count.
    hi_value = _reference_frequency(beam)
    while mode_count(beam, np.array([hi_value]))[0] < count:
        hi_value *= 2.0
    beam = subdivided(beam, hi_value)
    # Below ω_min only rigid-body modes are assumed (an elastic mode there would need a
    # lumped mass ~10⁶ times the beam's); the count checks it.
    lo_value = MIN_FREQUENCY_FACTOR * _reference_frequency(beam)
    if mode_count(beam, np.array([lo_value]))[0] != rigid:
        raise ValueError(f"an elastic mode lies below {lo_value:.3g} rad/s; rescale the problem")
    lo = np.full(elastic.size, lo_value)
    hi = np.full(elastic.size, hi_value)
    j_lo = np.full(elastic.size, rigid)
    j_hi = np.full(elastic.size, mode_count(beam, np.array([hi_value]))[0])
    p_lo = np.full(elastic.size, _segment_poles_count(beam, np.array([lo_value]))[0])
    p_hi = np.full(elastic.size, _segment_poles_count(beam, np.array([hi_value]))[0])
    lo, hi, j_lo, j_hi, p_lo, p_hi = isolate_modes(
        lambda w: mode_count(beam, w), lambda w: _segment_poles_count(beam, w), elastic,
        (lo, hi, j_lo, j_hi, p_lo, p_hi), 4.0 * np.finfo(float).eps,
    )  # fmt: skip
    for k, mode in enumerate(elastic):
        isolated = j_lo[k] == mode - 1 and j_hi[k] == mode and p_lo[k] == p_hi[k]
        if not isolated:  # double root or a root on a segment pole: the count located it
            result[mode - 1] = 0.5 * (lo[k] + hi[k])
            continue
        _, ref = log_determinant(beam, np.array([lo[k], hi[k]]))
        offset = float(np.max(ref))

        def char(omega: float, offset: float = offset) -> float:
            sign, log = log_determinant(beam, np.array([omega]))
            return float(sign[0] * np.exp(log[0] - offset))

        a, b = lo[k], hi[k]
        fa, fb = char(a), char(b)
        if fa == 0.0 or fb == 0.0 or np.sign(fa) == np.sign(fb):
            result[mode - 1] = a if fa == 0.0 else (b if fb == 0.0 else 0.5 * (a + b))
            continue
        result[mode - 1] = brentq(char, a, b, xtol=1e-300, rtol=4 * np.finfo(float).eps)
    return result


def natural_frequencies_near(
    beam: ExactBeam, guesses_rad_s: np.ndarray, spread: float = 0.05
) -> np.ndarray | None:
    """The elastic natural frequencies next to known ones (e.g. of a slightly changed beam),
    or ``None`` where the guesses do not isolate them.

    Each guess ωₖ of elastic mode k (ascending, ``(n,)``) is bracketed by ωₖ(1 ± spread),
    clipped halfway to its neighbours; the Wittrick–Williams count at the two ends must
    prove exactly mode k inside (and no segment pole), and Brent's method refines it, as in
    :func:`natural_frequencies` — without its bisection from zero, and with a vectorized
    Illinois step for all modes at once instead of Brent per mode. Returns the first
    ``rigid + n`` frequencies (rigid modes as 0) like :func:`natural_frequencies`.
    """
    guess = np.asarray(guesses_rad_s, dtype=float)
    if guess.ndim != 1 or guess.size == 0 or np.any(guess <= 0.0) or np.any(np.diff(guess) <= 0):
        return None
    rigid = rigid_body_modes(beam)
    middle = np.sqrt(guess[1:] * guess[:-1])
    lo = np.maximum(guess * (1.0 - spread), np.concatenate([[0.0], middle]))
    hi = np.minimum(guess * (1.0 + spread), np.concatenate([middle, [np.inf]]))
    beam = subdivided(beam, float(hi.max()))
    ends = np.concatenate([lo, hi])
    counts = mode_count(beam, ends)
    poles = _segment_poles_count(beam, ends)
    modes = rigid + np.arange(1, guess.size + 1)
    n = guess.size
    if not (np.all(counts[:n] == modes - 1) and np.all(counts[n:] == modes)):
        return None
    if not np.all(poles[:n] == poles[n:]):
        return None
    # All modes at once: a vectorized Illinois (regula falsi) iteration on det D₀, scaled per
    # mode by its value at the bracket ends (sign and log-magnitude: never overflows).
    sign, log = log_determinant(beam, ends)
    offset = np.maximum(log[:n], log[n:])
    a, b = lo.copy(), hi.copy()
    fa, fb = sign[:n] * np.exp(log[:n] - offset), sign[n:] * np.exp(log[n:] - offset)
    if np.any(fa == 0.0) or np.any(fb == 0.0) or np.any(np.sign(fa) == np.sign(fb)):
        return None
    for _ in range(_BISECTION_STEPS):
        open_ = np.abs(b - a) > 4.0 * np.finfo(float).eps * b
        if not np.any(open_):
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(open_, b - fb * (b - a) / (fb - fa), b)
        c = np.where(np.isfinite(c), c, 0.5 * (a + b))  # equal end values: bisect
        sign_c, log_c = log_determinant(beam, c)
        fc = sign_c * np.exp(log_c - offset)
        crossed = np.sign(fc) != np.sign(fb)
        # Illinois: the root lies between b and c (c's end moves) or between a and c (a is
        # kept and its value halved, so that a stuck end cannot slow the step to linear).
        a, fa = (
            np.where(open_ & crossed, b, a),
            np.where(open_ & crossed, fb, np.where(open_, fa / 2.0, fa)),
        )
        b, fb = np.where(open_, c, b), np.where(open_, fc, fb)
        exact = open_ & (fc == 0.0)
        a, fa = np.where(exact, c, a), np.where(exact, fc, fa)
    result = np.zeros(rigid + n)
    result[rigid:] = b
    return result


def nodal_shapes(beam: ExactBeam, frequencies_rad_s: np.ndarray) -> np.ndarray:
    """Null vectors of D₀(ωₙ) at given natural frequencies, ``(n_dof, n_modes)``.

    Rigid-body modes (ω = 0) get zero columns; elastic columns have unit norm and their
    largest-magnitude entry positive. Computed by two steps of inverse iteration at
    ωₙ(1 + 1e-11), which converge to the null vector since ωₙ is accurate to ~1e-15.
    """
    omega = np.asarray(frequencies_rad_s, dtype=float)
    shapes = np.zeros((beam.n_dof, omega.size))
    elastic = omega > 0.0
    if not np.any(elastic):
        return shapes
    shifted = omega[elastic] * (1.0 + 1e-11)
    rng = np.random.default_rng(0)  # a fixed start vector; any generic one works
    vector = rng.standard_normal((beam.n_dof, 1))
    free = np.ones(beam.n_dof, dtype=bool)
    free[list(beam.constrained_dofs)] = False
    vector[~free] = 0.0
    undamped = beam.with_damping(0.0, 0.0)
    x = undamped.solve(1j * shifted, vector).real[:, :, 0]  # (n_modes, n_dof)
    x = x / np.linalg.norm(x, axis=1, keepdims=True)
    # Second step: each mode its own right-hand side, all in one sweep.
    refined = undamped.solve(1j * shifted, x[:, :, None]).real[:, :, 0]
    refined /= np.linalg.norm(refined, axis=1, keepdims=True)
    largest = refined[np.arange(refined.shape[0]), np.argmax(np.abs(refined), axis=1)]
    shapes[:, elastic] = (refined * np.sign(largest)[:, None]).T
    return shapes


def exact_modes(beam: ExactBeam, count: int) -> ExactModes:
    """Natural frequencies and nodal shapes of the first ``count`` modes (see the module doc)."""
    omega = natural_frequencies(beam, count)
    return ExactModes(
        beam=beam, natural_frequencies_rad_s=omega, nodal_shapes=nodal_shapes(beam, omega)
    )
