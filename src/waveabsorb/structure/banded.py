"""The exact model's global dynamic stiffness in band form, and its inertia by LDLᵀ.

A truss numbered along its length couples each joint DOF only to a few neighbours: its
global matrix D(ω) is banded (the 100-bay space truss: 1,800 DOFs, half-bandwidth 35 after
reverse Cuthill–McKee). The Wittrick–Williams count needs only the number of negative
eigenvalues of the real symmetric D(ω), which Sylvester's law of inertia gives from the
signs of the pivots of D = LΔLᵀ; the same pivots give sign(det D) and log|det D| for the
root polish. Gaussian elimination without interchanges keeps the band (O(n b²) instead of
the dense eigenvalues' O(n³): 50 modes of the 100-bay truss in seconds, not hours) and is
the algorithm Wittrick and Williams gave with the count (1971): it fails only at an exact
zero pivot, which is nudged by one unit of rounding (a zero pivot is an exactly singular
leading block, met with probability zero at a bisection's ω, and the nudge moves the
count's crossing by an ω of rounding).

NumPy has no banded symmetric-indefinite factorization (LAPACK's ``?sbtrf`` is Cholesky,
positive definite only, and ``?gbtrf``'s row interchanges lose the inertia), hence this
one, vectorized over frequencies: one fancy-indexed rank-1 update of the b×b window per
pivot.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

BANDED_FROM = 400
"""Joint DOFs from which the exact count and determinant use the band (below: the dense
eigenvalues and ``slogdet``, bit for bit as before)."""


@dataclass(frozen=True)
class BandLayout:
    """Where each global entry goes in band storage.

    Attributes
    ----------
    order
        ``(n,)``: the DOF at each position (reverse Cuthill–McKee).
    bandwidth
        Half-bandwidth b in that order.
    targets
        Flat band positions ``column·(b + 1) + offset`` of the lower entries, one per
        target of :attr:`~waveabsorb.structure.exact.ExactFrame._assembly`
        (``−1``: an upper entry, not stored).
    diagonal
        Band positions of the diagonal, by DOF.
    """

    order: np.ndarray
    bandwidth: int
    targets: np.ndarray
    diagonal: np.ndarray


def band_layout(n: int, targets: np.ndarray) -> BandLayout:
    """The layout of an ``n``-DOF matrix whose nonzero flat entries are ``targets``
    (``I·n + J``)."""
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    rows, cols = np.divmod(targets, n)
    pattern = coo_array((np.ones(rows.size), (rows, cols)), shape=(n, n)).tocsr()
    order = np.asarray(reverse_cuthill_mckee(pattern, symmetric_mode=True), dtype=np.intp)
    position = np.empty(n, dtype=np.intp)
    position[order] = np.arange(n)
    i, j = position[rows], position[cols]
    bandwidth = int(np.abs(i - j).max(initial=0))
    flat = np.where(i >= j, j * (bandwidth + 1) + (i - j), -1)
    return BandLayout(order, bandwidth, flat, position * (bandwidth + 1))


@cache
def _window(bandwidth: int) -> tuple[np.ndarray, np.ndarray]:
    """The (m, d) pairs of a pivot's rank-1 update: column k+1+m, offset d, d ≤ b−1−m."""
    m, d = np.triu_indices(bandwidth)
    return m, d - m


def ldl_pivots(band: np.ndarray) -> np.ndarray:
    """The pivots Δ of D = LΔLᵀ without interchanges, ``(nfreq, n)``.

    Parameters
    ----------
    band
        ``(nfreq, n, b + 1)`` real: ``band[f, j, d]`` = D[j + d, j] (lower band by column);
        overwritten.
    """
    nf, n, width = band.shape
    b = width - 1
    work = np.zeros((nf, n + b, width))
    work[:, :n] = band
    m, d = _window(b)
    pivots = np.empty((nf, n))
    tiny = np.finfo(float).tiny
    for k in range(n):
        pivot = work[:, k, 0]
        pivot = np.where(pivot == 0.0, tiny, pivot)  # an exact zero pivot: rounding's nudge
        pivots[:, k] = pivot
        if b:
            column = work[:, k, 1:]  # D[k+1 … k+b, k]
            work[:, k + 1 + m, d] -= column[:, m] * column[:, m + d] / pivot[:, None]
    return pivots
