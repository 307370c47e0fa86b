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


def textbook_element(ei: float, rho_a: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Hermite-cubic K and consistent M, typed from the textbook form (e.g. Cook et al.)."""
    k = (
        ei
        / h**3
        * np.array(
            [
                [12, 6 * h, -12, 6 * h],
                [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                [-12, -6 * h, 12, -6 * h],
                [6 * h, 2 * h * h, -6 * h, 4 * h * h],
            ]
        )
    )
    m = (
        rho_a
        * h
        / 420
        * np.array(
            [
                [156, 22 * h, 54, -13 * h],
                [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                [54, 13 * h, 156, -22 * h],
                [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
            ]
        )
    )
    return k, m


def textbook_free_free(ei: float, rho_a: float, lengths: np.ndarray) -> tuple[np.ndarray, ...]:
    """Dense free-free K, M assembled from :func:`textbook_element`."""
    n = 2 * (lengths.size + 1)
    k_full, m_full = np.zeros((n, n)), np.zeros((n, n))
    for e, h in enumerate(lengths):
        k, m = textbook_element(ei, rho_a, h)
        part = slice(2 * e, 2 * e + 4)
        k_full[part, part] += k
        m_full[part, part] += m
    return k_full, m_full


def refined(beam, split: int):
    """The same beam with every element split into ``split`` equal parts (lumped masses
    and the patch moved to the matching nodes)."""
    from waveabsorb.beam.description import Beam

    data = beam.model_dump()
    data.update(element_lengths_m=tuple(np.repeat(beam.lengths_m / split, split)))
    data.update(length_m=None, elements=None)
    data["lumped_masses"] = [dict(m, node=m["node"] * split) for m in data["lumped_masses"]]
    if data["patch"] is not None:
        patch = data["patch"]
        data["patch"] = dict(
            patch, start_node=patch["start_node"] * split, end_node=patch["end_node"] * split
        )
    return Beam.model_validate(data)
