"""A robustness campaign in one call: sample, evaluate on Dask, store, summarize.

The summary answers what a design review asks: how likely is instability (with an exact
95 % confidence interval), how is each mode's damping and the gain margin distributed,
which design found is worst, and how much worse it gets nearby (a bounded local search
from the worst sample inside the parameter box).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.modal.description import ModalDescription
from waveabsorb.robust import store
from waveabsorb.robust.evaluate import Campaign, evaluate_chunk
from waveabsorb.robust.sampling import check_samples, chunks, grid_chunks
from waveabsorb.robust.uncertainty import Uncertain, check_delay, check_unique

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.loop.setup import LoopSettings

CHUNK_SIZE = 50
MAX_PARTS = 20_000
"""Chunks in one study: each is a Dask task, a file and a line of its journal. The default
chunk reaches the largest study (``MAX_SAMPLES`` / ``CHUNK_SIZE``)."""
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
    invalid_reasons
        Why the others could not be built: each reason (one line) with how many designs it
        refused, most common first (at most five).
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
    figures
        The figures written beside it.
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
    invalid_reasons: dict[str, int] = field(default_factory=dict)
    figures: tuple[str, ...] = ()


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
    outputs: Callable[[RobustSummary], Mapping[str, bytes]] | None = None,
    write: store.Writer | None = None,
) -> RobustSummary:
    """Sample (or grid) the uncertain parameters, evaluate every design, summarize.

    Parameters
    ----------
    beam, settings
        The nominal design (a sampled loop); ``beam`` may be a modal model
        (:class:`~waveabsorb.modal.description.ModalDescription`: every mode kept unless
        ``settings.modes`` says otherwise).
    uncertain
        The parameters that vary (:func:`waveabsorb.robust.uncertainty.parse_uncertain`),
        each once; ignored with a ``grid``.
    samples, method, seed
        How many designs, drawn how (``mc``, ``lhs``, ``sobol``, ``vertices``), from which seed.
    scheduler
        ``"serial"``, ``"processes"`` (a local Dask cluster) or a scheduler address.
    folder
        Where the Parquet results and the study record go (:mod:`waveabsorb.robust.store`).
    resume, force
        Continue the study in ``folder`` / replace a study there (only once the new one is
        complete).
    grid
        Instead of sampling: axes ``(name, values)`` of a full factorial design map.
    chunk_size
        Designs per task (at most :data:`MAX_PARTS` tasks).
    refine
        Search for a worse design near the worst sample.
    outputs
        Files to write with the results (the figures), made from the summary.
    write
        ``write(folder, {name: bytes}) -> paths``: how the results go into ``folder``, all
        at once (default: file by file, each atomically).

    Returns
    -------
    RobustSummary

    Raises
    ------
    ValueError
        Bad specs (a parameter twice, a delay beyond its bound), too many tasks, a folder
        that cannot be used as asked, or no design that could be built (then nothing is
        kept).
    """
    from waveabsorb.robust.evaluate import result_columns
    from waveabsorb.robust.execute import check_scheduler

    if settings.dt is None:
        raise ValueError("robust needs a sampled loop: give a sampling period")
    check_scheduler(scheduler)
    option = "vary" if grid is None else "grid"
    modal = beam if isinstance(beam, ModalDescription) else None  # its own modes
    if modal is None:
        modes = min(settings.modes or 16, 2 * beam.n_elements + 2)
    else:
        modes = min(settings.modes or modal.n_modes, modal.n_modes)
    names = tuple(u.name for u in uncertain) if grid is None else tuple(n for n, _ in grid)
    check_unique(names, option)
    loop = {"ts_s": settings.dt, "delay_s": settings.delay_s}
    ranges = {u.name: u.support() for u in uncertain} if grid is None else {
        n: (float(np.min(v)), float(np.max(v))) for n, v in grid}  # fmt: skip
    check_delay(ranges, loop, option)
    if grid is None:
        check_samples(samples)
    _check_chunking(samples if grid is None else math.prod(len(v) for _, v in grid), chunk_size)
    if modal is None:
        campaign = Campaign(beam.model_dump(), settings, names, modes)
        model = {"beam": beam.model_dump(mode="json")}
    else:
        from waveabsorb.modal.parse import modal_toml

        campaign = Campaign({}, settings, names, modes, modal=modal)
        model = {"modal": modal_toml(modal)}
    common = {"version": store.code_version(), **model, "settings": repr(settings),
              "names": list(names), "modes": modes, "chunk": chunk_size}  # fmt: skip
    if grid is None:
        work = chunks(uncertain, samples, method, seed, chunk_size)
        description = common | {"uncertain": [u.__dict__ for u in uncertain],
                                 "samples": samples, "method": method, "seed": seed}  # fmt: skip
    else:
        work = grid_chunks(grid, chunk_size)
        description = common | {"grid": [(n, [float(x) for x in v]) for n, v in grid]}
    folder = Path(folder)
    study = store.open_study(folder, description, work, result_columns(names, modes),
                             resume=resume, force=force)  # fmt: skip
    try:
        return _finish(study, campaign, scheduler, option, refine and grid is None, uncertain,
                       outputs, write)  # fmt: skip
    except OSError as exc:  # a full disk, say: name the file, and what is kept
        kept = len(study.finished) if study.complete is None and study.parts.is_dir() else 0
        if not (kept and exc.filename):
            raise
        raise OSError(
            exc.errno,
            f"{exc.strerror}; the {kept} finished chunks are kept: --resume continues",
            exc.filename,
        ) from None


def _finish(study, campaign, scheduler, option, refine, uncertain, outputs, write):
    """Evaluate what is pending, summarize, write: :func:`run_campaign` past its checks."""
    from waveabsorb.robust.execute import connect, run_chunks

    folder, modes, names = study.folder, campaign.modes, campaign.names
    if study.complete is not None:  # resumed a complete study: its verified results
        table, data = store.read_samples(folder), None
    else:
        pending = [c for c in study.chunks if c.index not in study.finished]
        with connect(scheduler, len(pending)) as client:
            try:
                store.begin(study)
                run_chunks(campaign, pending, client, lambda k, c: store.write_part(study, k, c))
            except BaseException:
                store.abandon(study)
                raise
        table, data = store.consolidate(study)
    summary = _summarize(table, modes, names, str(folder / store.SAMPLES))
    if summary.valid == 0:
        store.abandon(study, everything=True)
        raise ValueError(f"{option}: {_none_valid(summary)}")
    if refine and summary.worst is not None:
        summary = _refined(summary, campaign, uncertain)
    staged = str((folder if data is None else study.parts) / store.SAMPLES)
    extra = dict(outputs(replace(summary, results_path=staged))) if outputs else {}
    figures = store.commit(study, data, extra, write)
    return replace(summary, figures=tuple(figures))


def _check_chunking(designs: int, chunk_size: int) -> None:
    if (
        isinstance(chunk_size, bool)
        or not isinstance(chunk_size, int | np.integer)
        or chunk_size < 1
    ):
        raise ValueError(f"chunk_size must be a whole number >= 1 (got {chunk_size!r})")
    tasks = math.ceil(designs / chunk_size)
    if tasks > MAX_PARTS:
        raise ValueError(
            f"chunk_size {chunk_size} cuts {designs} designs into {tasks} parts, but a study "
            f"has at most {MAX_PARTS} (each is a file and a task): give "
            f"{math.ceil(designs / MAX_PARTS)} or more"
        )


def _none_valid(summary: RobustSummary) -> str:
    return (
        f"none of the {summary.samples} designs could be built, so the study has no answer "
        f"({reasons_text(summary.invalid_reasons)}); nothing was kept"
    )


def reasons_text(reasons: dict[str, int]) -> str:
    """The most common reason a design was refused, as a phrase."""
    reason, count = next(iter(reasons.items()), ("no reason recorded", 1))
    return f"most often, {count} of them: {reason}" if count > 1 else f"for example: {reason}"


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
    reasons = table.column("reason").to_numpy(zero_copy_only=False).astype(str)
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
        invalid_reasons=dict(Counter(reasons[~valid].tolist()).most_common(5)),
    )


def _refined(summary: RobustSummary, campaign: Campaign, uncertain) -> RobustSummary:
    """A bounded local search (Powell, inside the parameter box) from the worst sample."""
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
