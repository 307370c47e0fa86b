"""Closed-loop damping against the controller gain factor.

The sweep is batched. What does not depend on the gain (the realizations, the open-loop
poles and their branch references, the rigid-mode check) is computed once; the closed-loop
state matrices of all gains are assembled as one stack with the arithmetic of
:func:`waveabsorb.loop.assembly.feedback` (the controller realization's output scaled by g,
the algebraic loop 1 + g·D_c·D_p solved exactly), so each matrix equals the one
:func:`waveabsorb.loop.poles.analyse` builds bit for bit; their eigenvalues come from one
``numpy.linalg.eigvals`` call per chunk, and the per-gain work (verdict, spectral radius,
nearest-first mode matching, s = ln(z)/T and its unaliasing) is vectorized over the gains.
A long ``gain_sweep`` (``TRACK_MIN_GAINS`` gains or more) instead tracks the poles from gain
to gain (:mod:`waveabsorb.loop.tracking`): O(n²) per gain, each gain's roots checked against
tr A(g) and tr A(g)², and any gain that fails the check solved by ``eigvals``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._display import Rows, Summary, count, num
from waveabsorb.controllers.laws import MAX_GAIN
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.poles import RESOLVED_RADIUS, _unalias
from waveabsorb.loop.sweep_core import (
    _assemble,
    _Core,
    _core,
    _tracked,
)
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import DiscreteModalPlant

TRADE_OFF_GAINS = (0.0, 40.0, 81)
"""The gain trade-off of the main job and the lab's gain limits: 0 to 40 in 81 steps
(every stability limit of the FSS laws lies inside, each refined by bisection)."""

_CHUNK_BYTES = 1 << 25
"""Memory for one chunk's stack of closed-loop matrices (and its mode-to-pole costs)."""


@dataclass(frozen=True, repr=False)
class SweepResult(Summary):
    """Damping of every mode against the controller gain factor.

    Attributes
    ----------
    gains
        The gain factors, shape ``(n_gains,)``.
    damping_ratios
        ``(n_gains, n_modes)``.
    stable
        ``(n_gains,)`` verdicts.
    max_stable_gain
        Largest gain with every pole stable (bisection-refined between the last stable and
        first unstable grid gains; the top of the grid if all are stable; 0 if none).
    max_stable_mode1_damping
        Largest damping ratio of the first elastic mode ("mode 1" of a clamped beam; the
        mode after the rigid rotation of a free hub) over the stable gains of the grid (and
        at ``max_stable_gain``).
    first_elastic_mode
        Its mode number.
    """

    gains: np.ndarray
    damping_ratios: np.ndarray
    stable: np.ndarray
    max_stable_gain: float
    max_stable_mode1_damping: float
    all_stable: bool
    first_elastic_mode: int = 1

    def _summary(self) -> tuple[str, Rows]:
        n, k = self.gains.size, self.first_elastic_mode
        grid = (
            f"{count(n, 'gain')} {num(self.gains[0])} to {num(self.gains[-1])}" if n else "no gain"
        )
        if self.all_stable:
            top = f"≥ {num(self.max_stable_gain)} (every gain of the grid is stable)"
        else:
            top = (
                f"{num(self.max_stable_gain)} ({int(np.sum(self.stable))} of {n} grid gains stable)"
            )
        return f"SweepResult: {grid}, {self.damping_ratios.shape[1]} modes", [
            ("max stable gain", top),
            (
                f"best ζ of mode {k}",
                f"{num(self.max_stable_mode1_damping)} (over the stable gains)",
            ),
            ("arrays", ".gains, .stable, .damping_ratios (gain × mode)"),
        ]


@dataclass(frozen=True)
class BatchedAnalysis:
    """The closed loop at many gain factors: :func:`waveabsorb.loop.poles.analyse` per gain,
    as arrays (read-only).

    Attributes
    ----------
    gains
        The gain factors, shape ``(n_gains,)``, in the order given.
    poles
        All closed-loop poles per gain, ``(n_gains, n_poles)``: z (discrete) or s
        (continuous), in the order ``analyse`` reports them (``LoopAnalysis.poles``; the
        loop without its uncoupled rigid modes when there are some, as there).
    stable
        ``(n_gains,)``: every pole strictly inside the unit circle (discrete) or in the
        left half-plane (continuous); uncoupled rigid modes left out.
    spectral_radius
        ``(n_gains,)``: max |z| (discrete) or max Re s (continuous).
    damping_ratios, frequencies_hz
        ``(n_gains, n_modes)``: −Re s/|s| and |s|/2π of each mode's closed-loop pole
        (s = ln(z)/T, unaliased for a zero-order-hold plant); 0 for uncoupled rigid modes.
    mode_poles
        ``(n_gains, n_modes)``: that pole in the loop's domain (``ModeDamping.pole``).
    dt
        Sampling period (s), or ``None`` for a continuous loop.
    rigid_modes
        Mode numbers of the uncoupled rigid-body modes (``LoopAnalysis.rigid_modes``).
    first_elastic_mode
        Number of the first mode that is not one of them.
    """

    gains: np.ndarray
    poles: np.ndarray
    stable: np.ndarray
    spectral_radius: np.ndarray
    damping_ratios: np.ndarray
    frequencies_hz: np.ndarray
    mode_poles: np.ndarray
    dt: float | None
    rigid_modes: tuple[int, ...] = ()
    first_elastic_mode: int = 1


def _assign(cost: np.ndarray) -> np.ndarray:
    """Per gain, the greedy nearest-first assignment of ``_match``: each mode (row) gets the
    free candidate (column) of the globally smallest remaining cost. ``cost`` is
    ``(k, n_modes, n_poles)``, infinite for non-candidates; returns ``(k, n_modes)``."""
    nearest = cost.argmin(axis=2)
    ordered = np.sort(nearest, axis=1)
    clash = np.flatnonzero(np.any(ordered[:, 1:] == ordered[:, :-1], axis=1))
    if clash.size:  # distinct nearest candidates are the greedy result; the rest in full
        left = cost[clash].copy()
        rows = np.arange(clash.size)
        chosen = np.empty((clash.size, cost.shape[1]), dtype=nearest.dtype)
        for _ in range(cost.shape[1]):
            i, j = np.divmod(left.reshape(clash.size, -1).argmin(axis=1), cost.shape[2])
            chosen[rows, i] = j
            left[rows, i, :] = np.inf
            left[rows, :, j] = np.inf
        nearest[clash] = chosen
    return nearest


def assign_modes(cost: np.ndarray) -> np.ndarray:
    """The mode-to-pole matching every analysis reports: per gain, each mode (row) gets the
    free closed-loop pole (column) of the globally smallest remaining cost. ``cost`` is
    ``(k, n_modes, n_poles)`` (∞ for non-candidates); returns indices ``(k, n_modes)``."""
    return _assign(cost)


def loop_core(plant: ModalPlant | DiscreteModalPlant, controller: Zpk) -> _Core:
    """The gain-independent part of a loop (realizations, open-loop poles per mode, rigid
    modes set aside), as every sweep and search of it starts."""
    return _core(plant, controller)


def _evaluate(core: _Core, gains: np.ndarray, track: bool = False) -> BatchedAnalysis:
    """The loop at each of ``gains`` (1-D, finite), in chunks that fit ``_CHUNK_BYTES``;
    with ``track`` (sorted gains) the poles come from :func:`_tracked` when it applies."""
    size = core.a_plant.shape[0] + core.a_ctrl.shape[0]
    per_gain = 8 * size * size + 16 * core.open_poles.size * size
    step = max(1, _CHUNK_BYTES // per_gain)
    tracked = _tracked(core, gains) if track else None
    parts = [
        _chunk(core, gains[k : k + step], None if tracked is None else tracked[k : k + step])
        for k in range(0, max(gains.size, 1), step)
    ]
    poles, stable, radius, damping, frequency, mode_poles = (
        np.concatenate(arrays) for arrays in zip(*parts, strict=True)
    )
    rigid_pole = 1.0 + 0j if core.dt is not None else 0j  # analyse's rigid-mode pole
    for rigid in reversed(core.set_aside):  # back to the full numbering, as analyse does
        damping = _expand(damping, rigid, 0.0)
        frequency = _expand(frequency, rigid, 0.0)
        mode_poles = _expand(mode_poles, rigid, rigid_pole)
    arrays = (gains.copy(), poles, stable, radius, damping, frequency, mode_poles)
    for array in arrays:
        array.setflags(write=False)
    return BatchedAnalysis(*arrays, core.dt, core.rigid_modes, core.first_elastic_mode)


def _expand(values: np.ndarray, rigid: np.ndarray, fill) -> np.ndarray:
    full = np.full((values.shape[0], rigid.size), fill, dtype=values.dtype)
    full[:, ~rigid] = values
    return full


def _chunk(
    core: _Core, gains: np.ndarray, poles: np.ndarray | None = None
) -> tuple[np.ndarray, ...]:
    """Poles, verdicts, radii and per-mode damping, frequency and pole of a few gains (the
    poles solved here unless given)."""
    if poles is None:
        poles = np.linalg.eigvals(_assemble(core, gains)).astype(complex)  # one LAPACK call
    if not np.all(np.isfinite(poles)):
        raise ValueError(
            "the closed loop's poles could not be computed (non-finite values): the model's "
            "scales are outside what double precision resolves (docs/limits.md)"
        )
    magnitude = np.abs(poles)
    upper = poles.imag >= -1e-12 * np.maximum(1.0, magnitude)
    candidates = np.where(upper, poles, np.inf)  # the upper half-plane; others cost ∞
    cost = np.abs(candidates[:, None, :] - core.open_poles[None, :, None]) / core.scale[:, None]
    mode_poles = np.take_along_axis(poles, _assign(cost), axis=1)
    if core.dt is not None:
        s = np.log(mode_poles) / core.dt
        if core.reference_imag is not None:
            s = _unalias(s, core.reference_imag[None, :], core.dt)
        radius = magnitude.max(axis=1, initial=0.0)
        stable = ~np.any(magnitude >= 1.0, axis=1)
    else:
        s = mode_poles
        radius = poles.real.max(axis=1, initial=-np.inf)
        stable = ~np.any(poles.real >= 0.0, axis=1)
    size = np.abs(s)
    damping = np.divide(-s.real, size, out=np.zeros(size.shape), where=size > 0)
    frequency = size / (2 * np.pi)
    if core.dt is not None:  # as analyse: a pole at z ≈ 0 has no resolvable angle
        unresolved = np.abs(mode_poles) < RESOLVED_RADIUS
        damping = np.where(unresolved, np.nan, damping)
        frequency = np.where(unresolved, np.nan, frequency)
    return poles, stable, radius, damping, frequency, mode_poles


def batched_analysis(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, gains
) -> BatchedAnalysis:
    """Close M = −g·C θ at every gain factor g and describe each loop's poles mode by mode.

    Equal to :func:`waveabsorb.loop.poles.analyse` gain by gain (the same closed-loop
    matrices, the same eigenvalue routine, the same nearest-first matching of poles to modes
    and the same rigid-mode handling), at the cost of little more than the eigenvalues: the
    gain-independent work is done once and the matrices of all gains are solved as a stack.

    Parameters
    ----------
    plant
        Continuous or discrete modal plant (first output: the sensor).
    controller
        The controller C at gain factor 1, in the plant's domain (N·m/rad), e.g.
        ``setup.unit_controller``.
    gains
        Gain factors g, shape ``(n_gains,)``, finite, in any order (kept).

    Returns
    -------
    BatchedAnalysis
        Poles ``(n_gains, n_poles)``, verdicts and spectral radii ``(n_gains,)``, damping
        ratios and frequencies ``(n_gains, n_modes)``.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> from waveabsorb.loop.sweep import batched_analysis
    >>> setup = wa.build_loop(wa.fss(), wa.LoopSettings())
    >>> batch = batched_analysis(setup.plant, setup.unit_controller, [0.0, 1.0, 20.0])
    >>> batch.stable.tolist(), batch.damping_ratios.shape
    ([True, True, False], (3, 16))
    >>> round(float(batch.damping_ratios[1, 0]), 4)  # mode 1 at g = 1, as analyse says
    0.0071
    """
    gains = np.asarray(gains, dtype=float)
    if gains.ndim != 1 or not np.all(np.isfinite(gains)):
        raise ValueError(f"gains must be a 1-D list of finite values (got {gains})")
    return _evaluate(_core(plant, controller), gains)


def gain_sweep(
    plant: ModalPlant | DiscreteModalPlant, controller: Zpk, gains: np.ndarray
) -> SweepResult:
    """Analyse the loop at each gain factor g (closed by g·``controller``).

    Parameters
    ----------
    plant, controller
        The loop at gain factor 1 (e.g. ``setup.plant`` and ``setup.unit_controller``).
    gains
        Gain factors ``(n_gains,)``, finite and ≥ 0 (sorted here).

    Returns
    -------
    SweepResult

    Examples
    --------
    >>> import numpy as np, waveabsorb as wa
    >>> setup = wa.build_loop(wa.fss(), wa.LoopSettings())
    >>> sweep = wa.gain_sweep(setup.plant, setup.unit_controller, np.linspace(0, 20, 5))
    >>> round(sweep.max_stable_gain, 2)
    10.86
    """
    gains = np.asarray(gains, dtype=float)
    if (
        gains.ndim != 1
        or gains.size == 0
        or np.any(~np.isfinite(gains))
        or np.any(gains < 0)
        or np.any(gains > MAX_GAIN)
    ):
        raise ValueError(
            f"gains must be a non-empty list of values in [0, {MAX_GAIN:g}] (got {gains})"
        )
    gains = np.sort(gains)
    core = _core(plant, controller)  # one realization of C, its output scaled per gain

    def at(g: float) -> BatchedAnalysis:
        return _evaluate(core, np.array([g]))

    batch = _evaluate(core, gains, track=True)
    damping = batch.damping_ratios.copy()
    stable = batch.stable.copy()
    if stable.all():
        max_gain = float(gains[-1])
    elif not stable[0]:
        max_gain = 0.0
    else:
        first_bad = int(np.argmin(stable))
        lo, hi = float(gains[first_bad - 1]), float(gains[first_bad])
        for _ in range(200):  # to a relative tolerance, whatever the grid's span
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if at(mid).stable[0] else (lo, mid)
            if hi - lo <= 1e-9 * hi:
                break
        max_gain = lo
    first = batch.first_elastic_mode - 1
    stable_damping = damping[stable, first] if stable.any() else np.array([np.nan])
    best = float(np.nanmax(stable_damping))
    if 0 < max_gain and not stable.all():
        edge = at(max_gain)
        if edge.stable[0]:
            best = max(best, float(edge.damping_ratios[0, first]))
    return SweepResult(gains, damping, stable, max_gain, best, bool(stable.all()), first + 1)
