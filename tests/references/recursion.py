"""The plain state recursion x⁺ = Ax + Bu, y = Cx + Du, one sample at a time: the reference
for every time-response route of the package (lifted, compiled), written without any of
their structure."""

from __future__ import annotations

import numpy as np


def plain_recursion(system, u, x0=None) -> np.ndarray:
    """Outputs ``(n_steps, n_out)`` for a single input ``u`` ``(n_steps,)``."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in system)
    x = np.zeros(a.shape[0]) if x0 is None else np.asarray(x0, dtype=float).copy()
    b, d = b[:, 0], d[:, 0]
    out = np.empty((len(u), c.shape[0]))
    for k, uk in enumerate(np.asarray(u, dtype=float)):
        out[k] = c @ x + d * uk
        x = a @ x + b * uk
    return out
