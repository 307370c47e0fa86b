"""The exact closed loop at size: A(s) = D(s) + Σₖ Cₖ(s) bₖ cₖᵀ in band form, and the
derivative of log det A that Newton's method on the closed-loop poles needs.

The dense loop (:mod:`~waveabsorb.structure.closed_loop`) solves A⁻¹A′ for its trace: n³
per mode and step, beyond reach at the 1,800 joint DOFs of a 100-bay space truss. Its
matrix is banded (a truss numbered along its length, each controller coupling a joint to
its own sensor), so d log det A = Σᵢ uᵢᵢ′/uᵢᵢ over the pivots of A = LU follows in
O(n b²): elimination without interchanges, differentiated step by step alongside it
(forward mode: every pivot's derivative exact given A′). Without interchanges every pivot
is an analytic function of s near a closed-loop root (only their product vanishes there),
which is what makes the sum accurate up to the root — a central difference of log det
itself would jump by iπ/h across it, and LAPACK's ``?gbtrf`` may interchange rows
differently at s ± h. A zero pivot (an exactly singular leading block, met with
probability zero) is nudged by the smallest normal number, as in the count
(:mod:`~waveabsorb.structure.banded`).

The elimination is a compiled loop (Numba; importing this module loads it): NumPy has no
banded LU that returns its pivots' derivatives, and a vectorized NumPy version spends its
time in 1,800 × 35 Python-level slice updates per matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class LoopBand:
    """Where the loop matrix's entries go in window storage ``W[i, j − i + b]`` (row i,
    column j, in the band order).

    Attributes
    ----------
    order
        ``(n,)``: the DOF at each position (reverse Cuthill–McKee on the pattern of D and of
        every controller's bₖcₖᵀ).
    bandwidth
        Half-bandwidth b in that order.
    targets
        ``(n_targets,)`` flat window positions of D's entries, one per target of
        :attr:`~waveabsorb.structure.exact.ExactFrame._assembly`.
    diagonal
        ``(n,)`` flat window positions of the diagonal, by DOF.
    controls
        One ``(positions, values)`` pair per controller: the flat window positions of bₖcₖᵀ's
        nonzero entries and those entries.
    """

    order: np.ndarray
    bandwidth: int
    targets: np.ndarray
    diagonal: np.ndarray
    controls: tuple[tuple[np.ndarray, np.ndarray], ...]

    @property
    def n(self) -> int:
        return self.order.size

    @property
    def width(self) -> int:
        return 2 * self.bandwidth + 1


def loop_band(n: int, targets: np.ndarray, b: np.ndarray, c: np.ndarray) -> LoopBand:
    """The window layout of an ``n``-DOF loop matrix: D's nonzero flat entries ``targets``
    (``I·n + J``), the actuators' load vectors ``b`` and sensors' vectors ``c``
    (``(n, n_act)`` each)."""
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    rows, cols = np.divmod(np.asarray(targets), n)
    pairs = []
    for k in range(b.shape[1]):
        i, j = np.nonzero(b[:, k])[0], np.nonzero(c[:, k])[0]
        ii, jj = np.meshgrid(i, j, indexing="ij")
        pairs.append((ii.ravel(), jj.ravel(), np.outer(b[i, k], c[j, k]).ravel()))
    every_row = np.concatenate([rows, np.arange(n), *[p[0] for p in pairs], *[p[1] for p in pairs]])
    every_col = np.concatenate([cols, np.arange(n), *[p[1] for p in pairs], *[p[0] for p in pairs]])
    pattern = coo_array((np.ones(every_row.size), (every_row, every_col)), shape=(n, n)).tocsr()
    order = np.asarray(reverse_cuthill_mckee(pattern, symmetric_mode=True), dtype=np.intp)
    position = np.empty(n, dtype=np.intp)
    position[order] = np.arange(n)
    bandwidth = int(np.abs(position[every_row] - position[every_col]).max(initial=0))
    width = 2 * bandwidth + 1

    def flat(i, j):
        pi, pj = position[i], position[j]
        return pi * width + (pj - pi + bandwidth)

    controls = tuple((flat(i, j), v) for i, j, v in pairs)
    diagonal = flat(np.arange(n), np.arange(n))
    return LoopBand(order, bandwidth, flat(rows, cols), diagonal, controls)


@njit(cache=True)
def _log_det_derivative(w, dw, bandwidth):  # pragma: no cover - compiled
    # w, dw: (nf, n, 2b + 1) window storage of A and A′ (overwritten); returns Σ u′/u.
    nf, n, _ = w.shape
    b = bandwidth
    out = np.zeros(nf, dtype=np.complex128)
    tiny = np.finfo(np.float64).tiny
    for f in range(nf):
        total = 0j
        for k in range(n):
            p = w[f, k, b]
            if p == 0:
                p = tiny
            dp = dw[f, k, b]
            total += dp / p
            last = min(b, n - 1 - k)
            for m in range(1, last + 1):  # row k + m
                i = k + m
                lower = w[f, i, b - m]  # A[k+m, k]
                if lower == 0 and dw[f, i, b - m] == 0:
                    continue
                ell = lower / p
                dell = (dw[f, i, b - m] - ell * dp) / p
                for q in range(1, last + 1):  # column k + q: A[k+m, k+q] at offset q − m + b
                    a_kq = w[f, k, b + q]
                    da_kq = dw[f, k, b + q]
                    w[f, i, q - m + b] -= ell * a_kq
                    dw[f, i, q - m + b] -= dell * a_kq + ell * da_kq
        out[f] = total
    return out


def log_det_derivative(w: np.ndarray, dw: np.ndarray, bandwidth: int) -> np.ndarray:
    """d log det A / ds from A and A′ in window storage, ``(nf,)`` complex.

    Parameters
    ----------
    w, dw
        ``(nf, n, 2b + 1)`` complex: ``w[f, i, j − i + b]`` = A[i, j] at the f-th s, and
        A′ alike; both overwritten.
    bandwidth
        b.
    """
    return _log_det_derivative(
        np.ascontiguousarray(w, dtype=np.complex128),
        np.ascontiguousarray(dw, dtype=np.complex128),
        int(bandwidth),
    )


def null_vectors(windows: np.ndarray, layout: LoopBand, steps: int = 3) -> np.ndarray:
    """A right null vector d (A d ≈ 0) of each nearly singular A in window storage
    ``(nf, n, 2b + 1)``, by inverse iteration on its sparse LU; ``(nf, n)`` over the DOFs
    (not the band's order), unit 2-norm.

    A closed-loop pole makes A(s) singular to the pole's accuracy, so each solve multiplies
    the null direction's share by about 1/σ_min relative to the rest: a few steps from any
    start not orthogonal to it give the mode's shape (the dense loop takes the last right
    singular vector instead)."""
    from scipy.sparse import csc_array
    from scipy.sparse.linalg import splu

    nf, n, width = windows.shape
    b = layout.bandwidth
    rows, offsets = np.divmod(np.arange(n * width), width)
    cols = rows + offsets - b
    inside = (cols >= 0) & (cols < n)
    out = np.empty((nf, n), dtype=complex)
    start = np.linspace(1.0, 2.0, n) + 0.5j * np.cos(np.arange(n))  # no symmetry to miss
    for f in range(nf):
        values = windows[f].reshape(-1)
        keep = inside & (values != 0)
        matrix = csc_array((values[keep], (rows[keep], cols[keep])), shape=(n, n))
        lu = splu(matrix)
        z = start.astype(complex)
        for _ in range(steps):
            z = lu.solve(z)
            z /= np.linalg.norm(z)
        out[f, layout.order] = z
    return out
