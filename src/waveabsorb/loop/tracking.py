"""Closed-loop poles along a gain sweep by root tracking (importing this module loads Numba).

Why by hand: LAPACK solves each gain's closed-loop matrix from scratch, O(n³), while along a
sweep the matrices differ by a rank-one term, A(g) = M₀ + α(g)·u·wᵀ with
α = −g/(1 + g·D_c·D_p). Their poles are the roots of

    p(z) = Π_j q_j(z) · Π_c (z − p_c) · (1 + g·C(z)·G(z)),

q_j the characteristic quadratic of mode j's 2×2 block, G the modal sum Σ r_j/q_j + D_p and
C = k·Π(z − z_c)/Π(z − p_c) the controller at gain factor 1. p is evaluated in this factored
form, never through its polynomial coefficients, and its roots are refined from the
previous gain's by the Ehrlich–Aberth iteration (simultaneous Newton steps with mutual
repulsion, as MPSolve solves secular equations; Bini & Robol, J. Comput. Appl. Math. 272,
2014): O(n²) per gain instead of O(n³). No library does this for a modal loop. Each gain's
roots are accepted only if the iteration converged and their first two power sums equal
tr A(g) and tr A(g)² (which catches a root lost to a neighbour); a gain that fails either
test is solved by ``numpy.linalg.eigvals`` instead, and tracking restarts from there.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MAX_ITERATIONS = 40
"""Aberth steps per gain; from the previous gain's roots the iteration converges in a few."""


@njit(cache=True, error_model="numpy")
def _log_derivative(z, g, p11, p12, p21, p22, slope, offset, d, czeros, cpoles, ck):
    """p'(z)/p(z) of the loop's characteristic function at gain factor g."""
    lq = 0.0j  # Σ q_j'/q_j
    gz = d + 0.0j  # G(z)
    dg = 0.0j  # G'(z)
    for j in range(p11.size):
        q = (z - p11[j]) * (z - p22[j]) - p12[j] * p21[j]
        dq = 2.0 * z - p11[j] - p22[j]
        r = slope[j] * z + offset[j]
        lq += dq / q
        gz += r / q
        dg += (slope[j] * q - r * dq) / (q * q)
    c = ck + 0.0j
    lz = 0.0j  # Σ 1/(z − z_c)
    lp = 0.0j  # Σ 1/(z − p_c)
    for zero in czeros:
        c *= z - zero
        lz += 1.0 / (z - zero)
    for pole in cpoles:
        c /= z - pole
        lp += 1.0 / (z - pole)
    loop = 1.0 + g * c * gz
    if loop == 0:  # z is a root to the last bit
        return complex(np.inf, 0.0)
    return lq + lp + g * c * (gz * (lz - lp) + dg) / loop


@njit(cache=True, error_model="numpy")
def _aberth(roots, g, p11, p12, p21, p22, slope, offset, d, czeros, cpoles, ck, scale):
    """Refine ``roots`` in place; True if every correction fell to rounding level."""
    n = roots.size
    tiny = 1e-13 * scale
    for k in range(n):  # a start exactly on a pole or zero of the factors: step off it
        for j in range(p11.size):
            if (roots[k] - p11[j]) * (roots[k] - p22[j]) - p12[j] * p21[j] == 0:
                roots[k] += tiny * (1 + 1j)
        for x in czeros:
            if roots[k] == x:
                roots[k] += tiny * (1 + 1j)
        for x in cpoles:
            if roots[k] == x:
                roots[k] += tiny * (1 + 1j)
        for j in range(k):  # coincident starts (a double root at the previous gain)
            if roots[k] == roots[j]:
                roots[k] += tiny * (1 - 1j) * (k + 1)
    done = np.zeros(n, dtype=np.bool_)
    last = np.zeros(n)
    for _ in range(MAX_ITERATIONS):
        moving = 0
        for k in range(n):
            if done[k]:
                continue
            z = roots[k]
            ratio = _log_derivative(z, g, p11, p12, p21, p22, slope, offset, d, czeros,
                                    cpoles, ck)  # fmt: skip
            if np.isinf(ratio.real):
                done[k] = True
                continue
            if ratio == 0 or not np.isfinite(ratio.real) or not np.isfinite(ratio.imag):
                return False  # a critical point of p or an overflow: solve this gain directly
            newton = 1.0 / ratio
            repulsion = 0.0j
            for j in range(n):
                if j != k:
                    if z == roots[j]:
                        return False
                    repulsion += 1.0 / (z - roots[j])
            denominator = 1.0 - newton * repulsion
            if denominator == 0:
                return False
            step = newton / denominator
            if not np.isfinite(step.real) or not np.isfinite(step.imag):
                return False
            roots[k] = z - step
            size = abs(step)
            last[k] = size
            if size <= 4e-16 * (abs(z) + 1e-6 * scale):
                done[k] = True
            else:
                moving += 1
        if moving == 0:
            return True
    # Roots whose last steps hover at rounding level (ill-conditioned clusters) are kept
    # if those steps are tiny; the power sums below judge the set as a whole.
    for k in range(n):
        if not done[k] and last[k] > 1e-9 * (abs(roots[k]) + 1e-6 * scale):
            return False
    return True


@njit(cache=True, error_model="numpy")
def _track(gains, start, p11, p12, p21, p22, slope, offset, d, czeros, cpoles, ck, scale,
           trace, trace_sq):  # fmt: skip
    """Roots at each of the sorted ``gains`` from the roots ``start`` at ``gains[0]``;
    returns them ``(n_gains, n)`` and how many leading gains were accepted (the rest of
    ``out`` is not computed)."""
    n = start.size
    out = np.empty((gains.size, n), dtype=np.complex128)
    out[0] = start
    roots = start.copy()
    for i in range(1, gains.size):
        trial = roots.copy()
        converged = _aberth(trial, gains[i], p11, p12, p21, p22, slope, offset, d, czeros,
                            cpoles, ck, scale)  # fmt: skip
        if converged:
            s1, s2, size = 0.0j, 0.0j, 0.0
            for z in trial:
                s1 += z
                s2 += z * z
                size += abs(z) * abs(z)
            tolerance = 1e-9 * (size + scale * scale)
            converged = abs(s1 - trace[i]) <= 1e-9 * (np.sqrt(size) + scale) * np.sqrt(n)
            converged = converged and abs(s2 - trace_sq[i]) <= tolerance
        if not converged:
            return out, i  # the caller solves gain i directly and resumes from it
        out[i] = trial
        roots = trial
    return out, gains.size


def track_poles(sections, czeros, cpoles, ck, d, gains, start, trace, trace_sq, solve):
    """Closed-loop poles at each of the sorted ``gains``.

    Parameters
    ----------
    sections
        The plant's ``(p11, p12, p21, p22, slope, offset)``, each ``(n_modes,)`` (see
        :attr:`waveabsorb.plant.sampled.DiscreteModalPlant.siso_sections`).
    czeros, cpoles, ck
        The controller at gain factor 1: zeros, poles (complex) and leading factor.
    d
        The plant's feedthrough D_p.
    gains
        Sorted gain factors ``(n_gains,)``.
    start
        All roots at ``gains[0]`` ``(n,)``.
    trace, trace_sq
        tr A(g) and tr A(g)² at each gain ``(n_gains,)``: the acceptance test.
    solve
        ``solve(i) -> roots`` at gain index i directly (``numpy.linalg.eigvals``), for the
        gains the tracking does not accept.

    Returns
    -------
    numpy.ndarray
        ``(n_gains, n)`` poles (each row in tracking order) and the number of gains solved
        directly.
    """
    scale = max(float(np.max(np.abs(start))), 1e-300)
    args = (*(np.ascontiguousarray(a, dtype=float) for a in sections), float(d),
            np.asarray(czeros, dtype=np.complex128), np.asarray(cpoles, dtype=np.complex128),
            float(ck), scale)  # fmt: skip
    out = np.empty((gains.size, start.size), dtype=complex)
    first, roots, direct = 0, np.asarray(start, dtype=complex), 0
    while True:
        part, stop = _track(gains[first:], roots, *args, trace[first:], trace_sq[first:])
        out[first : first + stop] = part[:stop]
        first += stop
        if first == gains.size:
            return out, direct
        roots = np.asarray(solve(first), dtype=complex)  # tracking restarts from here
        direct += 1
