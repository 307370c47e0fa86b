"""Compiled pieces of the lab emulator's per-sample loop (importing this module loads Numba)."""

from __future__ import annotations

from numba import njit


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
