"""A robustness campaign in one call: sample, evaluate on Dask, store, summarize.

The summary answers what a design review asks: how likely is instability (with an exact
95 % confidence interval), how is each mode's damping and the gain margin distributed,
which design found is worst, and how much worse it gets nearby (a bounded local search
from the worst sample inside the parameter box).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.robust import store
from waveabsorb.robust.evaluate import Campaign, evaluate_chunk
from waveabsorb.robust.sampling import chunks, grid_chunks
from waveabsorb.robust.uncertainty import Uncertain

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.loop.setup import LoopSettings

CHUNK_SIZE = 50
SCHEDULERS = ("serial", "processes")
REFINEMENT_EVALUATIONS = 60


@dataclass(frozen=True)
class Worst:
    """The worst design: its parameters, smallest damping ratio over its modes, mode-1's."""

    parameters: dict[str, float]
    min_damping_ratio: float
    mode1_damping_ratio: float
    stable: bool


@dataclass(frozen=True)
class RobustSummary:
    """What the campaign found (see the module docstring).

    Attributes
    ----------
    samples, valid
        Designs evaluated, and of those the ones whose model could be built.
    probability_unstable, probability_unstable_ci
        The fraction of valid designs that are unstable and its exact (Clopper–Pearson)
        95 % interval.
    damping_quantiles
        Per mode (``mode_1`` …): ``q05``, ``q50``, ``q95`` of the damping ratio.
    gain_margin_db_quantiles
        ``q05``, ``q50``, ``q95`` of the gain margin (dB) over the stable designs.
    worst, worst_refined
        The worst sample, and the worst found by a local search from it (``None`` for a
        grid).
    results_path
        The Parquet file with every sample.
    """

    samples: int
    valid: int
    probability_unstable: float
    probability_unstable_ci: tuple[float, float]
    damping_quantiles: dict[str, dict[str, float]]
    gain_margin_db_quantiles: dict[str, float]
    worst: Worst | None
    worst_refined: Worst | None
    results_path: str


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact binomial confidence interval for k successes in n trials."""
    from scipy.stats import beta

    if n == 0:
        return (math.nan, math.nan)
    alpha = 1.0 - level
    low = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
    high = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
    return low, high


def _quantiles(values: np.ndarray) -> dict[str, float]:
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"q05": math.nan, "q50": math.nan, "q95": math.nan}
    q = np.quantile(values, [0.05, 0.5, 0.95])
    return {"q05": float(q[0]), "q50": float(q[1]), "q95": float(q[2])}


def run_campaign(
    beam: Beam,
    settings: LoopSettings,
    uncertain: tuple[Uncertain, ...],
    *,
    samples: int,
    method: str = "mc",
    seed: int = 0,
    scheduler: str = "processes",
    folder: str | Path,
    resume: bool = False,
    force: bool = False,
    grid: tuple[tuple[str, np.ndarray], ...] | None = None,
    chunk_size: int = CHUNK_SIZE,
    refine: bool = True,
) -> RobustSummary:
    """Sample (or grid) the uncertain parameters, evaluate every design, summarize.

    Parameters
    ----------
    beam, settings
        The nominal design (a sampled loop).
    uncertain
        The parameters that vary (:func:`waveabsorb.robust.uncertainty.parse_uncertain`).
    samples, method, seed
        How many designs, drawn how (``mc``, ``lhs``, ``sobol``), from which seed.
    scheduler
        ``"serial"``, ``"processes"`` (a local Dask cluster) or a scheduler address.
    folder
        Where the Parquet results and the study record go.
    resume, force
        Continue the study in ``folder`` / replace a study there.
    grid
        Instead of sampling: axes ``(name, values)`` of a full factorial design map.
    chunk_size
        Designs per task.
    refine
        Search for a worse design near the worst sample.

    Returns
    -------
    RobustSummary
    """
    if settings.dt is None:
        raise ValueError("robust needs a sampled loop: give a sampling period")
    modes = min(settings.modes or 16, 2 * beam.n_elements + 2)
    names = tuple(u.name for u in uncertain) if grid is None else tuple(n for n, _ in grid)
    delay = 0.0
    campaign = Campaign(beam.model_dump(), settings, names, modes, delay)
    if grid is None:
        work = chunks(uncertain, samples, method, seed, chunk_size)
        description = {"beam": beam.model_dump(mode="json"), "settings": repr(settings),
                       "uncertain": [u.__dict__ for u in uncertain], "samples": samples,
                       "method": method, "seed": seed, "chunk": chunk_size}  # fmt: skip
    else:
        work = grid_chunks(grid, chunk_size)
        description = {"beam": beam.model_dump(mode="json"), "settings": repr(settings),
                       "grid": [(n, list(v)) for n, v in grid], "chunk": chunk_size}  # fmt: skip
    folder = Path(folder)
    finished = store.prepare(folder, description, resume, force)
    pending = [c for c in work if c.index not in finished]
    from waveabsorb.robust.execute import run_chunks

    run_chunks(campaign, pending, scheduler, lambda k, cols: store.write_part(folder, k, cols))
    path = store.consolidate(folder)
    table = store.read_samples(folder)
    summary = _summarize(table, modes, names, str(path))
    if refine and grid is None and summary.worst is not None:
        summary = _refined(summary, campaign, uncertain)
    return summary


def _columns(table, names):
    return {name: table.column(name).to_numpy(zero_copy_only=False) for name in names}


def _worst_of(columns: dict, names, modes: int) -> Worst | None:
    valid = columns["valid"]
    if not valid.any():
        return None
    damping = np.column_stack([columns[f"damping_ratio_mode_{k + 1}"] for k in range(modes)])
    smallest = np.nanmin(np.where(valid[:, None], damping, np.inf), axis=1)
    i = int(np.argmin(smallest))
    return Worst(
        {n: float(columns[n][i]) for n in names}, float(smallest[i]), float(damping[i, 0]),
        bool(columns["stable"][i]),
    )  # fmt: skip


def _summarize(table, modes: int, names, path: str) -> RobustSummary:
    keys = [*names, "valid", "stable", "gain_margin_db"]
    keys += [f"damping_ratio_mode_{k + 1}" for k in range(modes)]
    columns = _columns(table, keys)
    valid = columns["valid"]
    n_valid = int(valid.sum())
    unstable = int((valid & ~columns["stable"]).sum())
    stable = valid & columns["stable"]
    return RobustSummary(
        samples=int(valid.size),
        valid=n_valid,
        probability_unstable=unstable / n_valid if n_valid else math.nan,
        probability_unstable_ci=clopper_pearson(unstable, n_valid),
        damping_quantiles={
            f"mode_{k + 1}": _quantiles(columns[f"damping_ratio_mode_{k + 1}"][valid])
            for k in range(modes)
        },
        gain_margin_db_quantiles=_quantiles(columns["gain_margin_db"][stable]),
        worst=_worst_of(columns, names, modes),
        worst_refined=None,
        results_path=path,
    )


def _refined(summary: RobustSummary, campaign: Campaign, uncertain) -> RobustSummary:
    """A bounded local search (Powell, inside the parameter box) from the worst sample."""
    from dataclasses import replace

    from scipy.optimize import minimize

    lows = np.array([u.support()[0] for u in uncertain])
    highs = np.array([u.support()[1] for u in uncertain])
    span = np.where(highs > lows, highs - lows, 1.0)
    start = np.array([summary.worst.parameters[u.name] for u in uncertain])

    def objective(unit: np.ndarray) -> float:
        values = lows + np.clip(unit, 0.0, 1.0) * span
        columns = evaluate_chunk(campaign, 0, values[None, :])
        if not columns["valid"][0]:
            return math.inf
        damping = [columns[f"damping_ratio_mode_{k + 1}"][0] for k in range(campaign.modes)]
        return float(np.nanmin(damping))

    result = minimize(
        objective, (start - lows) / span, method="Powell",
        bounds=[(0.0, 1.0)] * len(uncertain),
        options={"maxfev": REFINEMENT_EVALUATIONS, "xtol": 1e-3, "ftol": 1e-6},
    )  # fmt: skip
    values = lows + np.clip(result.x, 0.0, 1.0) * span
    columns = evaluate_chunk(campaign, 0, values[None, :])
    worst = _worst_of(columns, campaign.names, campaign.modes)
    if worst is None or worst.min_damping_ratio >= summary.worst.min_damping_ratio:
        worst = summary.worst
    return replace(summary, worst_refined=worst)
