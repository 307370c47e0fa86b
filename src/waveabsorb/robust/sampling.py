"""Sample points of the uncertain parameters: Monte Carlo, Latin hypercube, Sobol, the box's
vertices, or a grid.

Points are drawn in the unit cube and mapped through each parameter's inverse CDF.
Monte Carlo draws chunk by chunk from ``numpy.random.SeedSequence(seed).spawn(n_chunks)``,
one independent stream per chunk; Latin hypercube and Sobol are space-filling over the
whole campaign, so they are drawn at once (SciPy's ``qmc``, seeded) and then cut into the
same chunks. Either way a chunk's points depend only on the seed and the chunk's index:
serial, local and distributed runs evaluate the same points. ``"vertices"`` is the corner
check of a robust analysis: the 2^d vertices of the box of d uniform parameters first (a
loop's worst member is often a corner), then scrambled Sobol points of the same seed up to
``samples``, which sample its inside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb.robust.uncertainty import Uncertain

METHODS: tuple[str, ...] = ("mc", "lhs", "sobol", "vertices")
MAX_SAMPLES = 1_000_000
MAX_VERTEX_PARAMETERS = 16
"""The most parameters ``"vertices"`` takes: 2^16 = 65,536 corners."""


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
        ``"mc"``, ``"lhs"``, ``"sobol"`` or ``"vertices"`` (module docstring; the vertices
        need uniform parameters and ``samples`` ≥ 2^d).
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

        corners = _vertices(uncertain, samples) if method == "vertices" else np.empty((0, dims))
        if method == "lhs":
            sampler = qmc.LatinHypercube(d=dims, seed=np.random.default_rng(seed))
        else:
            sampler = qmc.Sobol(d=dims, scramble=True, seed=np.random.default_rng(seed))
        cube = np.vstack([corners, sampler.random(samples - corners.shape[0])])
        units = [cube[k * size : (k + 1) * size] for k in range(count)]
    return [
        Chunk(k, k * size, np.column_stack([u.values(unit[:, j]) for j, u in enumerate(uncertain)]))
        for k, unit in enumerate(units)
    ]


def _vertices(uncertain: tuple[Uncertain, ...], samples: int) -> np.ndarray:
    """The box's 2^d corners in the unit cube, ``(2^d, d)``: 0 is a parameter's low end."""
    unbounded = [u for u in uncertain if u.kind != "uniform"]
    if unbounded:
        raise ValueError(
            f"sampling vertices: {unbounded[0].name} is {unbounded[0].kind}, not uniform; the "
            "vertices need bounded (uniform) parameters"
        )
    dims = len(uncertain)
    if dims > MAX_VERTEX_PARAMETERS:
        raise ValueError(
            f"sampling vertices: {dims} parameters have 2^{dims} vertices; at most "
            f"{MAX_VERTEX_PARAMETERS} parameters"
        )
    if samples < 2**dims:
        raise ValueError(
            f"samples = {samples} is fewer than the {2**dims} vertices of {dims} "
            f"parameter{'s' if dims > 1 else ''} (sampling vertices)"
        )
    bits = (np.arange(2**dims)[:, None] >> np.arange(dims)[None, :]) & 1
    return bits.astype(float)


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
