"""A controller on every member of a design set (:class:`~waveabsorb.robust.models.ModelSet`):
its poles, damping per mode (each member at its own T′ and gain factor) and gain margins."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.members import member_controller

if TYPE_CHECKING:
    from waveabsorb.robust.models import ModelSet

MARGIN_SEARCH_TOP = 1000.0
"""Gain margins are searched up to a factor 1000 (60 dB)."""


@dataclass(frozen=True)
class SetEvaluation:
    """A controller on every loop of the set.

    Attributes
    ----------
    damping_ratios
        ``(n_models, k)``: elastic modes 1..k (NaN where not computable), each from its
        member's own T′.
    stable
        ``(n_models,)``: every pole of the loop inside the unit circle (at its gain factor).
    spectral_radius
        ``(n_models,)``.
    gain_margin_db
        Nominal loop's gain margin (dB): ``20 log10`` of the largest factor up to which the
        loop stays stable (:func:`~waveabsorb.loop.sweep.gain_sweep` from 1 to
        :data:`MARGIN_SEARCH_TOP`, refined by bisection; ``inf`` if stable beyond it, NaN
        if not computed or unstable at 1). Counted on the poles, not on a Bode crossing: a
        designed controller's loop may cross −180° where the loop gain is far above one.
    gain_margins_db
        ``(n_models,)``: the same for every member, above its own gain factor (``None``
        if not computed).
    """

    damping_ratios: np.ndarray
    stable: np.ndarray
    spectral_radius: np.ndarray
    gain_margin_db: float
    gain_margins_db: np.ndarray | None = None

    @property
    def all_stable(self) -> bool:
        return bool(np.all(self.stable))

    @property
    def worst(self) -> np.ndarray:
        """Per mode, the least damping over the set, ``(k,)``."""
        return np.min(self.damping_ratios, axis=0)

    @property
    def min_gain_margin_db(self) -> float:
        """The least gain margin over the set (dB; NaN if not computed or a loop unstable)."""
        if self.gain_margins_db is None or self.gain_margins_db.size == 0:
            return math.nan
        margins = np.asarray(self.gain_margins_db, dtype=float)
        return math.nan if np.any(np.isnan(margins)) else float(margins.min())


def discrete_controller(controller: Zpk, dt: float) -> Zpk:
    """``controller`` (continuous) by matched pole–zero at ``dt``, as the experiment's laws."""
    from waveabsorb.controllers.discretize import matched

    return matched(controller, dt)


COARSE_MARGIN_GAINS = 41
"""Gain factors, 1 to :data:`MARGIN_SEARCH_TOP` (1.5 dB apart), of a check grid's margin
search before its bisection (``margins="coarse"``, where the verified phase-crossing margin
fails): a loop's margin to ~1e-4 relative for a few closed loops, where
:func:`~waveabsorb.loop.sweep.gain_sweep`'s 121 gains and bisection to 1e-9 cost 0.15 s a
loop (a minute on a 21 × 21 grid)."""


VERIFY_STEP = 1e-4
"""The verified margin's bracket: stable at g*(1 − this), unstable at g*(1 + this)."""
RESONANCE_POINTS = (-3.0, -1.0, -0.3, 0.0, 0.3, 1.0, 3.0)
"""Where the verified margin's grid samples each mode besides the log grid: ω_d(1 + kζ) for
these k, so the phase swing across a resonance of ζ = 2e-4 is not stepped over."""


def _verified_margin(plant, scaled: Zpk) -> float | None:
    """The gain margin (a factor) from the loop gain's phase crossings, verified by two
    closed loops (stable just below it, unstable just above); ``None`` when the check
    fails or no crossing is found (the caller searches instead).

    Every closed-loop pole crosses the unit circle at a g where 1 + g·L(e^{jωT}) = 0, so
    at a crossing of the negative real axis: the least 1/|L| > 1 there is the margin, if
    no crossing was stepped over — which the two loops check."""
    from waveabsorb.loop.frequency import phase_crossings, search_grid
    from waveabsorb.robust.kernels import loop_gain_function

    grid = search_grid(plant, points=3000)
    continuous = getattr(plant, "continuous", plant)
    omega, zeta = continuous.natural_frequencies_rad_s, continuous.damping_ratios
    local = (omega[:, None] * (1.0 + np.outer(zeta, RESONANCE_POINTS))).ravel()
    grid = np.unique(np.concatenate([grid, local[(local > grid[0]) & (local < grid[-1])]]))
    _, values = phase_crossings(loop_gain_function(plant, scaled), grid)
    factors = 1.0 / np.abs(values[(values.real < 0) & (np.abs(values) < 1.0)])
    if not factors.size:
        return None
    g = float(factors.min())
    if _stable_at(plant, scaled, g * (1 - VERIFY_STEP)) and not _stable_at(
        plant, scaled, g * (1 + VERIFY_STEP)
    ):
        return g
    return None


def _stable_at(plant, controller: Zpk, gain: float) -> bool:
    """Whether the loop closed by ``gain``·controller is stable (its spectral radius alone)."""
    from waveabsorb.loop.assembly import close_loop

    loop = close_loop(plant, controller, gain)
    if loop.dt is None:
        return bool(np.all(loop.poles.real < 0))
    return bool(np.all(np.abs(loop.poles) < 1.0))


def _margin_db(
    plant, controller: Zpk, gain: float, coarse: bool, stable: bool | None = None
) -> float:
    """The member's gain margin above ``gain`` (dB; NaN if unstable at it: ``stable``, when
    the caller knows). ``coarse``: the margin from the phase crossings, verified by two
    loops (:func:`_verified_margin`); where that check fails, a coarse search and
    bisection."""
    from waveabsorb.loop.sweep import batched_analysis, gain_sweep

    scaled = Zpk(controller.zeros, controller.poles, controller.gain * gain, controller.dt)
    if stable is None:
        stable = _stable_at(plant, scaled, 1.0)
    if not stable:
        return math.nan
    if coarse and (found := _verified_margin(plant, scaled)) is not None:
        return 20.0 * math.log10(min(found, MARGIN_SEARCH_TOP))
    if not coarse:
        sweep = gain_sweep(plant, scaled, np.geomspace(1.0, MARGIN_SEARCH_TOP, 121))
        if not sweep.stable[0]:
            return math.nan
        return math.inf if sweep.all_stable else 20.0 * math.log10(sweep.max_stable_gain)
    factors = np.geomspace(1.0, MARGIN_SEARCH_TOP, COARSE_MARGIN_GAINS)
    stable = batched_analysis(plant, scaled, factors).stable
    if not stable[0]:
        return math.nan
    if stable.all():
        return math.inf
    bad = int(np.argmin(stable))
    lo, hi = float(factors[bad - 1]), float(factors[bad])
    while hi - lo > 1e-4 * hi:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if batched_analysis(plant, scaled, [mid]).stable[0] else (lo, mid)
    return 20.0 * math.log10(lo)


def evaluate_on_set(
    models: ModelSet,
    controller: Zpk,
    modes: int = 3,
    *,
    gains: np.ndarray | None = None,
    margins: bool | str = True,
) -> SetEvaluation | list[SetEvaluation]:
    """Close each loop of the set with ``g·g_k·controller`` (``g_k`` the member's factor).

    ``gains`` (``None``: just g = 1) returns one :class:`SetEvaluation` per gain (the gain
    margins are then not computed); with one gain the margins are computed unless
    ``margins`` is false: ``True`` every member's by :func:`~waveabsorb.loop.sweep.gain_sweep`,
    ``"nominal"`` the nominal's alone, ``"coarse"`` every member's by a coarse search and
    bisection (:data:`COARSE_MARGIN_GAINS`; the nominal's by the sweep).
    """
    from waveabsorb.loop.sweep import batched_analysis

    if margins not in (True, False, "nominal", "coarse"):
        raise ValueError(f"margins must be True, False, 'nominal' or 'coarse' (got {margins!r})")
    zd = discrete_controller(controller, models.dt)
    factors = np.array([1.0]) if gains is None else np.asarray(gains, dtype=float)
    loop_gains = models.loop_gains
    damping = np.full((factors.size, models.n_models, modes), np.nan)
    stable = np.zeros((factors.size, models.n_models), dtype=bool)
    radius = np.full((factors.size, models.n_models), np.nan)
    for j, plant in enumerate(models.plants):
        batch = batched_analysis(plant, member_controller(zd, plant), factors * loop_gains[j])
        first = batch.first_elastic_mode - 1
        k = min(modes, batch.damping_ratios.shape[1] - first)
        damping[:, j, :k] = batch.damping_ratios[:, first : first + k]
        stable[:, j] = batch.stable
        radius[:, j] = batch.spectral_radius
    margin, per_loop = math.nan, None
    if gains is None and margins:
        per_loop = np.full(models.n_models, np.nan)
        members = range(models.n_models) if margins in (True, "coarse") else range(1)
        for j in members:
            plant = models.plants[j]
            coarse = margins == "coarse" and j > 0
            per_loop[j] = _margin_db(plant, member_controller(zd, plant), loop_gains[j],
                                     coarse, bool(stable[0, j]))  # fmt: skip
        margin = float(per_loop[0])
        if margins == "nominal":
            per_loop = None
    out = [SetEvaluation(damping[i], stable[i], radius[i], margin, per_loop)
           for i in range(factors.size)]  # fmt: skip
    return out[0] if gains is None else out
