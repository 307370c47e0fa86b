"""What ``waveabsorb design`` asks for (:class:`DesignSpec`, every field checked) and what
its objective's search reached (:class:`SearchResult`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from waveabsorb.waves.weighted import FixedPart, Weight

OBJECTIVES: tuple[str, ...] = ("none", "max-damping", "absorbed-power")
DEFAULT_TARGETS = (0.037, 0.01, 0.01)
"""Issue 15's targets: mode 1 at the thesis' lab ζ (Table 4), modes 2 and 3 at ζ = 0.01."""
MAX_DESIGN_ORDER = 32
MARGIN_PROBES = 15
"""Gain factors, 1 to the margin's, at which every loop of the set (times its own gain
factor) must be stable during a search."""
_DE = "scipy differential_evolution"
_EPIGRAPH = "SLSQP on the epigraph of the worst ratio (z-sections, exact eigenvalue derivatives)"
SEARCH_HALF_WIDTH = 4.0
"""The search box: each log-parameter of the fit ± 4 (a factor e⁴ ≈ 55 in a root's scale)."""


@dataclass(frozen=True)
class DesignSpec:
    """What ``waveabsorb design`` asks for (every field checked when built).

    Attributes
    ----------
    fmin_hz, fmax_hz, points
        Design and fit band (Hz) and its log-spaced points.
    reflected, effort
        Weights on the reflected waves and the normalized effort (``None``: no effort term).
    filter_cutoff_rad_s, ts_s, delay_s
        The fixed part: the sensor filter (rad/s; ``None`` for none), the sampling period
        (s; the ZOH and the loop's T) and a computation delay (s).
    sensor_offset_m
        Sensor offset (m) outboard of the actuator, at most the patch element's length.
    order
        Order of the fitted designed part, 1 … 32.
    objective
        One of :data:`OBJECTIVES`.
    modes, targets, gain_margin_db
        ``max-damping``: modes 1..k, their ζ targets, and the gain margin (dB) every
        loop of the set must keep above its own gain factor.
    vary
        The model set's ``NAME=SPEC`` texts (``None``: the default set): beam parameters and
        ``delay_s``, ``ts_s``, ``loop_gain_db`` (:mod:`~waveabsorb.robust.members`).
    seed, maxiter, popsize
        The search's seed and size.
    check_points
        Points per uncertain parameter of the check grid over the set's box (``None``: the
        most, up to 21, with at most 4096 loops; 0: no grid). ``max-damping`` adds the
        grid's worst loop to the design set while the grid finds one unstable or worse.
    min_decay_per_s
        ``max-damping`` refinement: the least decay rate σ (1/s) of every closed-loop pole
        other than the targeted modes' (aliased modes, the controller's own), on the set and
        over the box (``None``: the first target's, ζ₁·ω₁ of the nominal beam: no pole may
        ring longer than mode 1 is asked to).
    refine_runs
        ``max-damping``: most SLSQP runs of the epigraph refinement after the population
        search (:mod:`~waveabsorb.robust.epigraph`; 0: no refinement).
    refine_rounds
        ``max-damping`` with a check grid: most design–check rounds of the refinement, each
        adding the box's worst loop to the design set and searching again (0: the grid only
        checks).
    fit_root_top
        Top of the fit's root band as a fraction of Nyquist (0.8: matched mapping faithful;
        up to 0.98).
    """

    fmin_hz: float = 0.3
    fmax_hz: float = 8.0
    points: int = 60
    reflected: Weight = field(default_factory=Weight)
    effort: Weight | None = None
    filter_cutoff_rad_s: float | None = 30.0
    ts_s: float = 0.01
    delay_s: float = 0.0
    sensor_offset_m: float = 0.0
    order: int = 4
    objective: str = "none"
    modes: int = 3
    targets: tuple[float, ...] = DEFAULT_TARGETS
    gain_margin_db: float = 6.0
    vary: tuple[str, ...] | None = None
    seed: int = 0
    maxiter: int = 60
    popsize: int = 12
    fit_root_top: float = 0.8
    refine_runs: int = 12
    refine_rounds: int = 8
    check_points: int | None = None
    min_decay_per_s: float | None = None

    def __post_init__(self) -> None:
        from waveabsorb._checks import check_count, check_positive

        check_positive(self.fmin_hz, "fmin_hz", "Hz")
        check_positive(self.fmax_hz, "fmax_hz", "Hz")
        if not self.fmin_hz < self.fmax_hz:
            raise ValueError(f"fmin_hz ({self.fmin_hz:g}) must be below fmax_hz ({self.fmax_hz:g})")
        check_positive(self.ts_s, "ts_s", "s")
        if 2 * math.pi * self.fmax_hz >= math.pi / self.ts_s:
            raise ValueError(
                f"fmax_hz = {self.fmax_hz:g} Hz is not below the Nyquist frequency "
                f"{0.5 / self.ts_s:g} Hz of ts_s = {self.ts_s:g} s"
            )
        check_count(self.order, "order", 1, MAX_DESIGN_ORDER)
        check_count(self.points, "points", 2 * self.order + 1, 2000)
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES} (got {self.objective!r})")
        check_count(self.modes, "modes", 1, 16)
        targets = tuple(float(t) for t in self.targets)
        if len(targets) < self.modes:  # the last target holds for the remaining modes
            targets = (*targets, *[targets[-1]] * (self.modes - len(targets)))
        object.__setattr__(self, "targets", targets[: self.modes])
        for t in self.targets:
            if not (math.isfinite(t) and 0 < t < 1):
                raise ValueError(f"damping targets must lie in (0, 1) (got {t!r})")
        check_positive(self.gain_margin_db, "gain_margin_db", "dB")
        check_count(self.seed, "seed", 0)
        check_count(self.maxiter, "maxiter", 1, 10_000)
        check_count(self.popsize, "popsize", 2, 200)
        check_count(self.refine_runs, "refine_runs", 0, 200)
        check_count(self.refine_rounds, "refine_rounds", 0, 64)
        if self.min_decay_per_s is not None:
            check_positive(self.min_decay_per_s, "min_decay_per_s", "1/s")
        if self.check_points is not None and self.check_points != 0:
            check_count(self.check_points, "check_points", 2, 64)
        if not 0.1 <= self.fit_root_top <= 0.98:
            raise ValueError(f"fit_root_top must lie in [0.1, 0.98] (got {self.fit_root_top!r})")
        FixedPart(self.filter_cutoff_rad_s, ts_s=self.ts_s, delay_s=self.delay_s)

    def decay_per_s(self, mode1_frequency_hz: float) -> float:
        """The refinement's least decay rate (1/s) of the other poles (``min_decay_per_s``)."""
        if self.min_decay_per_s is not None:
            return float(self.min_decay_per_s)
        return float(self.targets[0] * 2.0 * math.pi * mode1_frequency_hz)

    def grid_points(self, n_parameters: int) -> int:
        """Points per parameter of the check grid for ``n_parameters`` (see ``check_points``)."""
        from waveabsorb.robust.models import MAX_GRID_MODELS

        if self.check_points:
            return self.check_points
        return max(2, min(21, int(MAX_GRID_MODELS ** (1.0 / max(n_parameters, 1)) + 1e-9)))

    @property
    def fixed_part(self) -> FixedPart:
        """The sensor filter as the loop runs it (digital, matched at T), the ZOH, the delay."""
        return FixedPart(self.filter_cutoff_rad_s, ts_s=self.ts_s, delay_s=self.delay_s,
                         digital_filter=True)  # fmt: skip

    @property
    def omega_rad_s(self) -> np.ndarray:
        return 2 * math.pi * np.geomspace(self.fmin_hz, self.fmax_hz, self.points)

    @property
    def root_band_rad_s(self) -> tuple[float, float]:
        """Where the designed part's roots may lie (rad/s): a decade below the band, and up
        to a decade above it but below ``fit_root_top`` × Nyquist (0.8: where matched
        pole–zero mapping keeps a root's response; a root beyond Nyquist aliases)."""
        omega = self.omega_rad_s
        top = self.fit_root_top * math.pi / self.ts_s
        return float(omega[0] / 10.0), float(min(omega[-1] * 10.0, top))

    @property
    def search_root_band_rad_s(self) -> tuple[float, float]:
        """The search's root band (rad/s): as the fit's, but up to 0.98 × Nyquist. The search
        judges each candidate on the sampled loops themselves, so a root near Nyquist (where
        matched mapping is no longer faithful to the continuous response) is judged by what
        it does, and it is what reaches the modes just below Nyquist."""
        return self.root_band_rad_s[0], float(0.98 * math.pi / self.ts_s)


@dataclass(frozen=True)
class SearchResult:
    """The objective's search: what was run and what it reached."""

    objective: str
    optimizer: str
    value: float
    evaluations: int
    seed: int
    start_value: float
    parameters: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """The population search's best ``[log|g|, sections…]``
    (:func:`~waveabsorb.controllers.fit.sections_zpk`), before any refinement."""
    refinement: object = None
    """``max-damping``: the :class:`~waveabsorb.robust.epigraph.EpigraphResult` of the
    refinement (the designed part is its result when it raised the worst ratio), or ``None``."""
