"""Compiled pieces of the lab emulator's per-sample loop, and the flat arrays they read
(importing this module loads Numba).

The kernel's data are structures of arrays: one contiguous row per field, so the loop over
the modes is a run of independent element-wise products the compiler vectorizes.

* Plant (:func:`plant_layout`): ``phi[r, i]`` = Φᵢ entries (r = 00, 01, 10, 11),
  ``gamma[r, j, i]`` = Γᵢ[r, j], ``cout[r, o, i]`` = C[o, 2i + r], padded with zero modes
  to a multiple of :data:`LANES` (a zero mode adds exact zeros).
* Controller (:func:`cascade_layout`): the cascade of first- and second-order sections of
  :meth:`Zpk.state_space <waveabsorb.controllers.zpk.Zpk.state_space>`, read back from
  its block lower-triangular A. Each section s (states ``start[s]``, one or two) is
  driven by the output of the sections before it, w_s·x + b_s e, where w_s (the first row
  of the block, left of it) is λ_{s−1} w_{s−1} followed by the previous section's output
  row v_{s−1}. So the input's free part (the e = 0 part) obeys
  F_s = λ_{s−1} F_{s−1} + v_{s−1}·x_{s−1}: O(n) per sample instead of the dense O(n²),
  and the controller output is u = F_S + D e with F_S known before e.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Mode arrays are padded to a multiple of this many (zero) modes: the partial sums of the
#: output run in this many lanes, whatever the machine's vector width.
LANES = 8
#: Relative mismatch (in units of the float64 epsilon) tolerated between the matrix and its
#: section reading; beyond it the dense controller step is used.
ULPS = 4.0


def plant_layout(blocks, input_blocks, output):
    """``(phi, gamma, cout, g_out)``: the plant as per-field rows (see the module).

    ``g_out[o]`` = Σᵢ C_o,i Γᵢ[:, 0]: the step of output o one sample after a unit moment.
    """
    n_modes, _, n_in = input_blocks.shape
    n_out = output.shape[0]
    n_pad = -(-n_modes // LANES) * LANES
    phi = np.zeros((4, n_pad))
    phi[:, :n_modes] = blocks.reshape(n_modes, 4).T
    gamma = np.zeros((2, n_in, n_pad))
    gamma[:, :, :n_modes] = np.transpose(input_blocks, (1, 2, 0))
    cout = np.zeros((2, n_out, n_pad))
    cout[:, :, :n_modes] = np.transpose(output.reshape(n_out, n_modes, 2), (2, 0, 1))
    g_out = cout[0] @ gamma[0, 0] + cout[1] @ gamma[1, 0]
    return phi, gamma, cout, g_out


def cascade_layout(a, b, c, d):
    """The section reading of a controller ``(A, b, c, d)`` (b, c vectors, d scalar).

    Returns ``(start, size, coef)`` with ``coef[s]`` = (a₀₀, a₀₁, a₁₀, a₁₁, b_s, λ_s, v₀, v₁)
    of section s (zeros where a first-order section has no entry), or ``None`` when A is
    not such a cascade to within :data:`ULPS` (then the dense step is used).
    """
    n = a.shape[0]
    sections = []
    i = 0
    while i < n:
        size = 2 if i + 1 < n and b[i + 1] == 0.0 and not np.any(a[i + 1, :i]) else 1
        if np.any(a[i : i + size, i + size :]):
            return None
        sections.append((i, size))
        i += size
    rows = [a[o, :o] for o, _ in sections] + [c]
    start, size, coef = [], [], []
    for s, (o, k) in enumerate(sections):
        w, nxt = rows[s], rows[s + 1]
        ref = int(np.argmax(np.abs(w))) if o else 0
        lam = nxt[ref] / w[ref] if o and w[ref] != 0.0 else 0.0
        if np.any(np.abs(nxt[:o] - lam * w) > ULPS * np.finfo(float).eps * np.abs(nxt[:o])):
            return None
        block = np.zeros((2, 2))
        block[:k, :k] = a[o : o + k, o : o + k]
        v = np.zeros(2)
        v[:k] = nxt[o : o + k]
        start.append(o)
        size.append(k)
        coef.append([*block.ravel(), b[o], lam, *v])
    return (np.array(start, dtype=np.int64), np.array(size, dtype=np.int64),
            np.array(coef, dtype=float).reshape(len(start), 8))  # fmt: skip


@njit(inline="always")
def lane_sum(q):  # pragma: no cover - compiled
    """Σ q in :data:`LANES` partial sums (``q.size`` a multiple of them), then a tree."""
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    for i in range(0, q.size, LANES):
        s0 += q[i]
        s1 += q[i + 1]
        s2 += q[i + 2]
        s3 += q[i + 3]
        s4 += q[i + 4]
        s5 += q[i + 5]
        s6 += q[i + 6]
        s7 += q[i + 7]
    return ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))


@njit(inline="always")
def advance_plant(phi, gamma, active, dist, kd, m, x0, x1, p0, p1):  # pragma: no cover
    """x ← p + Γ₀ m (the state one sample on), then p ← Φ x + Σ Γ_j d_j (the next free
    motion, with the disturbance row ``kd``); inputs ``active`` are those with one."""
    for i in range(x0.size):
        a0 = p0[i] + gamma[0, 0, i] * m
        a1 = p1[i] + gamma[1, 0, i] * m
        x0[i] = a0
        x1[i] = a1
        p0[i] = phi[0, i] * a0 + phi[1, i] * a1
        p1[i] = phi[2, i] * a0 + phi[3, i] * a1
    for j in active:
        dj = dist[kd, j]
        for i in range(x0.size):
            p0[i] += gamma[0, j, i] * dj
            p1[i] += gamma[1, j, i] * dj


@njit(inline="always")
def predict_outputs(cout, p0, p1, q, s):  # pragma: no cover - compiled
    """s[o] ← C_o p (each output one sample on, before the moment's share)."""
    for o in range(s.size):
        for i in range(q.size):
            q[i] = cout[0, o, i] * p0[i] + cout[1, o, i] * p1[i]
        s[o] = lane_sum(q)


@njit(inline="always")
def cascade_free(start, size, coef, xc, free):  # pragma: no cover - compiled
    """``free[s]`` ← F_s for every section; returns F_S (the output's free part)."""
    f = 0.0
    for s in range(start.size):
        free[s] = f
        i = start[s]
        if size[s] == 2:
            f = coef[s, 5] * f + coef[s, 6] * xc[i] + coef[s, 7] * xc[i + 1]
        else:
            f = coef[s, 5] * f + coef[s, 6] * xc[i]
    return f


@njit(inline="always")
def cascade_advance(start, size, coef, xc, free, e):  # pragma: no cover - compiled
    """x_s ← A_s x_s + e₁ (F_s + b_s e) for every section; then ``free`` for the new state
    (returns F_S)."""
    f = 0.0
    for s in range(start.size):
        drive = free[s] + coef[s, 4] * e
        free[s] = f
        i = start[s]
        if size[s] == 2:
            x0, x1 = xc[i], xc[i + 1]
            n0 = coef[s, 0] * x0 + coef[s, 1] * x1 + drive
            n1 = coef[s, 2] * x0 + coef[s, 3] * x1
            xc[i] = n0
            xc[i + 1] = n1
            f = coef[s, 5] * f + coef[s, 6] * n0 + coef[s, 7] * n1
        else:
            n0 = coef[s, 0] * xc[i] + drive
            xc[i] = n0
            f = coef[s, 5] * f + coef[s, 6] * n0
    return f


@njit(inline="always")
def dense_advance(ac, bc, cc, xc, xc_new, e):  # pragma: no cover - compiled
    """x_c ← A_c x_c + B_c e (``xc_new`` is scratch); returns C_c x_c of the new state."""
    n_c = ac.shape[0]
    for i in range(n_c):
        acc = bc[i] * e
        for j in range(n_c):
            acc += ac[i, j] * xc[j]
        xc_new[i] = acc
    f = 0.0
    for i in range(n_c):
        xc[i] = xc_new[i]
        f += cc[i] * xc_new[i]
    return f


@njit(inline="always")
def dense_free(cc, xc):  # pragma: no cover - compiled
    """C_c x_c."""
    f = 0.0
    for i in range(xc.size):
        f += cc[i] * xc[i]
    return f
