"""Sample points of the uncertain parameters: Monte Carlo, Latin hypercube, Sobol, or a grid.

Points are drawn in the unit cube and mapped through each parameter's inverse CDF.
Monte Carlo draws chunk by chunk from ``numpy.random.SeedSequence(seed).spawn(n_chunks)``,
one independent stream per chunk; Latin hypercube and Sobol are space-filling over the
whole campaign, so they are drawn at once (SciPy's ``qmc``, seeded) and then cut into the
same chunks. Either way a chunk's points depend only on the seed and the chunk's index:
serial, local and distributed runs evaluate the same points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb.robust.uncertainty import Uncertain

METHODS: tuple[str, ...] = ("mc", "lhs", "sobol")
MAX_SAMPLES = 1_000_000


@dataclass(frozen=True)
class Chunk:
    """One unit of work: its index, the global index of its first sample, and its points
    ``(n, n_parameters)`` in parameter units."""

    index: int
    first: int
    values: np.ndarray


def chunks(
    uncertain: tuple[Uncertain, ...], samples: int, method: str, seed: int, size: int
) -> list[Chunk]:
    """The campaign's points, cut into chunks of ``size``.

    Parameters
    ----------
    uncertain
        The parameters that vary.
    samples
        How many designs, 1 … :data:`MAX_SAMPLES`.
    method
        ``"mc"``, ``"lhs"`` or ``"sobol"`` (module docstring).
    seed
        Integer ≥ 0.
    size
        Samples per chunk.

    Returns
    -------
    list of Chunk
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS} (got {method!r})")
    check_samples(samples)
    if not uncertain:
        raise ValueError("vary: give at least one uncertain parameter")
    count = math.ceil(samples / size)
    dims = len(uncertain)
    if method == "mc":
        streams = np.random.SeedSequence(seed).spawn(count)
        units = [
            np.random.default_rng(stream).random((min(size, samples - k * size), dims))
            for k, stream in enumerate(streams)
        ]
    else:
        from scipy.stats import qmc

        if method == "lhs":
            sampler = qmc.LatinHypercube(d=dims, seed=np.random.default_rng(seed))
        else:
            sampler = qmc.Sobol(d=dims, scramble=True, seed=np.random.default_rng(seed))
        cube = sampler.random(samples)
        units = [cube[k * size : (k + 1) * size] for k in range(count)]
    return [
        Chunk(k, k * size, np.column_stack([u.values(unit[:, j]) for j, u in enumerate(uncertain)]))
        for k, unit in enumerate(units)
    ]


def check_samples(samples: int) -> int:
    """A number of designs: a whole number 1 … :data:`MAX_SAMPLES`."""
    if isinstance(samples, bool) or not isinstance(samples, int | np.integer):
        raise ValueError(f"samples must be a whole number (got {type(samples).__name__})")
    if not 1 <= int(samples) <= MAX_SAMPLES:
        raise ValueError(f"samples must be in 1..{MAX_SAMPLES} (got {int(samples)})")
    return int(samples)


def grid_chunks(axes: tuple[tuple[str, np.ndarray], ...], size: int) -> list[Chunk]:
    """The points of a full factorial grid (every combination of the axes' values)."""
    mesh = np.meshgrid(*(values for _, values in axes), indexing="ij")
    points = np.column_stack([m.ravel() for m in mesh])
    return [
        Chunk(k, start, points[start : start + size])
        for k, start in enumerate(range(0, points.shape[0], size))
    ]
