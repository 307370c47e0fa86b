"""Compiled inner loops of :mod:`waveabsorb.simulate` (imported on first use: it loads Numba)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def diagonal(lam, beta, q0, c_modal, d, u, out):  # pragma: no cover - compiled
    """y[k] = Re(C q[k]) + d u[k],  q[k+1] = λ ∘ q[k] + β u[k]."""
    q = q0.copy()
    n, n_out = lam.size, c_modal.shape[0]
    for k in range(u.size):
        uk = u[k]
        for o in range(n_out):
            acc = 0.0
            for i in range(n):
                acc += (c_modal[o, i] * q[i]).real
            out[k, o] = acc + d[o] * uk
        for i in range(n):
            q[i] = lam[i] * q[i] + beta[i] * uk


@njit(cache=True)
def dense(a, b, c, d, u, x0, out):  # pragma: no cover - compiled
    """y[k] = C x[k] + d u[k],  x[k+1] = A x[k] + b u[k]."""
    x = x0.copy()
    for k in range(u.size):
        uk = u[k]
        out[k] = c @ x + d * uk
        x = a @ x + b * uk


def warm_up() -> None:
    """Compile both kernels (or load them from Numba's cache)."""
    one = np.ones(1)
    out = np.empty((1, 1))
    diagonal(one + 0j, one + 0j, one + 0j, np.ones((1, 1)) + 0j, one, one, out)
    dense(np.eye(1), one, np.ones((1, 1)), one, one, one, out)
    assert np.isfinite(out).all()
