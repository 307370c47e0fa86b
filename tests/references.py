"""Reference values computed independently of the package (mpmath), shared by tests."""

from __future__ import annotations

import mpmath
import numpy as np


def cantilever_roots(count: int) -> np.ndarray:
    """βL roots of cos βL cosh βL = −1, refined in 30-digit arithmetic.

    Solved in the equivalent bounded form cos x + 1/cosh x = 0, whose residual does not
    grow like cosh x for the higher roots.
    """
    mpmath.mp.dps = 30
    roots = [
        mpmath.findroot(lambda x: mpmath.cos(x) + 1 / mpmath.cosh(x), (k + 0.5) * mpmath.pi)
        for k in range(count)
    ]
    return np.array([float(r) for r in roots])
