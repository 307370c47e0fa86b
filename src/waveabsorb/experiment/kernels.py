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


@njit(cache=True)
def advance_controller(ac, bc, xc, xc_new, e):  # pragma: no cover - compiled
    """x_c ← A_c x_c + B_c e (in place; ``xc_new`` is scratch)."""
    n_c = ac.shape[0]
    for i in range(n_c):
        acc = bc[i] * e
        for j in range(n_c):
            acc += ac[i, j] * xc[j]
        xc_new[i] = acc
    for i in range(n_c):
        xc[i] = xc_new[i]


@njit(cache=True)
def clip(value, limit, counts, index):  # pragma: no cover - compiled
    """``value`` limited to ±``limit``; a clip increments ``counts[index]``."""
    if value > limit:
        counts[index] += 1
        return limit
    if value < -limit:
        counts[index] += 1
        return -limit
    return value


@njit(cache=True)
def modal_loop(phi, gamma, c_plant, d_plant, ac, bc, cc, dc, x0, xc0, dist, y_out, u_out):
    """The sampled loop M = −C θ on a block-diagonal plant, one sample at a time.

    Plant per mode i: x_i⁺ = Φ_i x_i + Γ_i (u + d), θ = Σ c_i·x_i + D_p (u + d); controller
    x_c⁺ = A_c x_c + B_c θ, u = −(C_c x_c + D_c θ). The algebraic loop through D_c D_p is
    solved exactly each sample. Writes θ and u per sample.
    """  # pragma: no cover - compiled
    n_modes = phi.shape[0]
    n_c = ac.shape[0]
    x = x0.copy()
    xc = xc0.copy()
    xc_new = np.empty(n_c)
    loop = 1.0 + dc * d_plant
    for k in range(dist.shape[0]):
        theta_free = 0.0
        for i in range(n_modes):
            theta_free += c_plant[i, 0] * x[i, 0] + c_plant[i, 1] * x[i, 1]
        ctrl = 0.0
        for j in range(n_c):
            ctrl += cc[j] * xc[j]
        dk = dist[k]
        u = -(ctrl + dc * (theta_free + d_plant * dk)) / loop
        theta = theta_free + d_plant * (u + dk)
        y_out[k] = theta
        u_out[k] = u
        f = u + dk
        for i in range(n_modes):
            a0 = phi[i, 0, 0] * x[i, 0] + phi[i, 0, 1] * x[i, 1] + gamma[i, 0] * f
            a1 = phi[i, 1, 0] * x[i, 0] + phi[i, 1, 1] * x[i, 1] + gamma[i, 1] * f
            x[i, 0] = a0
            x[i, 1] = a1
        advance_controller(ac, bc, xc, xc_new, theta)
