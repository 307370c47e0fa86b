"""Calibration of a beam to measured natural frequencies by bounded nonlinear least squares.

The residual of measured mode i is ``rᵢ = √wᵢ·(f_model,ᵢ/f_measured,ᵢ − 1)`` (relative, so a
0.95 Hz and a 17 Hz mode count alike), the model frequencies come from the exact
(distributed-parameter) model — no mesh error, 4–16 ms per evaluation — and modes are
paired by number (elastic mode i of the model with measured mode i). Parameters are fitted
as xⱼ = ln(pⱼ/pⱼ⁰): scale-free, positive by construction, bounds are ln(bound/pⱼ⁰).
:func:`scipy.optimize.least_squares` (trust-region reflective, bounded) minimizes ½Σrᵢ².

Uncertainty is linearized at the optimum from the Jacobian J = ∂r/∂x:
cov(x) = σ²·(JᵀJ)⁺ with σ² either the *stated noise* (``noise_percent``: the relative
standard deviation of a frequency of unit weight) or, without it, the *residual variance*
Σrᵢ²/(m − n) (needs more data than parameters). The standard error of pⱼ is pⱼ·√cov(x)ⱼⱼ.

Identifiability is judged on the singular values sₖ of J (columns in log parameters, so
they compare): where sₖ < s_max/:data:`CONDITION_LIMIT`, the data move that combination of
parameters (the right singular vector) 10³ times less than the best-determined one; its
parameters are named as inseparable and their values are not reported as determined
(:mod:`waveabsorb.calibrate.statistics`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import shown
from waveabsorb._display import Rows, Summary, num
from waveabsorb.beam.description import Beam
from waveabsorb.calibrate.measured import MAX_MODE, MeasuredMode
from waveabsorb.calibrate.parameters import (
    DAMPING,
    beam_data,
    frequency_parameters,
    start_value,
    with_values,
)
from waveabsorb.calibrate.shapes import MODELS, SPARE_MODES, model_modes, pair_by_mac, shape_nodes
from waveabsorb.calibrate.statistics import jacobian_statistics

DEFAULT_BOUND_FACTOR = 100.0
"""Without --bounds a parameter may move a factor 100 either way from its start."""
NOISE_PERCENT = (1e-6, 100.0)
"""Accepted stated noise (%): a frequency known to 1e-8 is beyond any lab's resolution (and
the variances it gives, ~1e-16 of the frequency², stay normal doubles); above 100 % a
measurement says nothing. A value of 1e308 overflowed the variance."""
DIFF_STEP = 1e-6
"""Finite-difference step in ln p: exact-model frequencies are accurate to ~1e-14, so the
Jacobian is accurate to ~1e-8."""


@dataclass(frozen=True)
class FittedParameter:
    """A fitted parameter: value and standard error (its unit), start and bounds; ``determined``
    is False where the data cannot separate it from another (then the value is arbitrary)."""

    name: str
    value: float
    standard_error: float
    start: float
    lower: float
    upper: float
    determined: bool


@dataclass(frozen=True)
class ModeRow:
    """Measured against calibrated model: frequencies (Hz), the relative residual, weight;
    the model mode it is paired with (by number, or by MAC when shapes were measured)."""

    mode: int
    measured_hz: float
    model_hz: float
    residual: float
    weight: float
    start_model_hz: float
    model_mode: int
    mac: float | None = None


@dataclass(frozen=True)
class DampingRow:
    """A measured damping ratio against the model's before and after the calibration."""

    mode: int
    measured: float
    start_model: float
    model: float


@dataclass(frozen=True, repr=False)
class Calibration(Summary):
    """Result of :func:`calibrate` (see the module docstring for every statistic)."""

    parameters: tuple[FittedParameter, ...]
    correlation: np.ndarray
    identifiable: bool
    reason: str
    condition_number: float
    singular_values: tuple[float, ...]
    unseparated: tuple[tuple[str, ...], ...]
    error_scale: str
    residual_variance: float
    modes: tuple[ModeRow, ...]
    damping: tuple[DampingRow, ...]
    cost: float
    evaluations: int
    success: bool
    beam: Beam
    model: str
    at_bounds: tuple[str, ...] = ()

    def _summary(self) -> tuple[str, Rows]:
        verdict = "identifiable" if self.identifiable else "NOT identifiable"
        head = (
            f"Calibration of {self.beam.name} ({self.model} model): {verdict}, "
            f"{len(self.modes)} modes, {self.evaluations} evaluations"
        )
        rows = []
        for p in self.parameters[:5]:
            se = f" ± {num(p.standard_error)}" if p.determined else " (not determined)"
            rows.append((p.name, f"{num(p.value, 6)}{se}, from {num(p.start, 6)}"))
        if len(self.parameters) > 5:
            rows.append(("", f"… {len(self.parameters) - 5} more in .parameters"))
        worst = max((abs(m.residual) for m in self.modes), default=float("nan"))
        rows.append(
            (
                "fit",
                f"largest |residual| {num(worst)}, condition number {num(self.condition_number)}",
            )
        )
        if not self.identifiable and self.reason:
            rows.append(("why", self.reason))
        return head, rows

    def vary_specs(self) -> tuple[str, ...]:
        """``--vary`` specs for ``waveabsorb robust`` from the fit: lognormal(value, se/value)
        (the fit is linear in ln p), for each determined parameter with a standard error."""
        return tuple(
            f"{p.name}=lognormal({p.value:.6g},{p.standard_error / p.value:.4g})"
            for p in self.parameters
            if p.determined and np.isfinite(p.standard_error) and p.standard_error > 0.0
        )


def model_frequencies_hz(
    beam: Beam, modes: int, model: str = "exact", near_hz: np.ndarray | None = None
) -> np.ndarray:
    """The first ``modes`` elastic natural frequencies (Hz) of the undamped beam
    (:func:`waveabsorb.calibrate.shapes.model_modes`)."""
    return model_modes(beam, modes, model, near_hz=near_hz)[0]


def _check_request(beam: Beam, measured, fit, bounds) -> tuple[list[str], bool]:
    valid = frequency_parameters(beam)
    if not fit:
        raise ValueError(f"fit: name at least one parameter (valid: {', '.join(valid)})")
    if len(set(fit)) != len(fit):
        raise ValueError(f"fit: a parameter is named twice ({', '.join(fit)})")
    for name in fit:
        if name not in (*valid, DAMPING):
            raise ValueError(
                f"fit: unknown parameter {name!r} (valid: {', '.join([*valid, DAMPING])})"
            )
    for name in bounds:
        if name not in fit:
            raise ValueError(f"bounds: {name!r} is not a fitted parameter (--fit {name})")
    names = [n for n in fit if n != DAMPING]
    damping = DAMPING in fit
    if damping and any(m.damping_ratio is None for m in measured):
        raise ValueError("fit damping_ratio needs a damping_ratio for every measured mode")
    if len(measured) < len(names):
        raise ValueError(
            f"the measured file has {len(measured)} frequencies for {len(names)} fitted "
            f"parameters ({', '.join(names)}): at least as many data as parameters"
        )
    return names, damping


def _start_and_bounds(beam, names, bounds) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    start = np.array([start_value(beam, n) for n in names])
    low, high = start / DEFAULT_BOUND_FACTOR, start * DEFAULT_BOUND_FACTOR
    for k, name in enumerate(names):
        if not start[k] > 0.0:
            raise ValueError(
                f"fit {name}: its start is {start[k]:g}; a fit in ln p needs a positive "
                "start value in the config"
            )
        if name in bounds:
            low[k], high[k] = bounds[name]
            if not (0.0 < low[k] < high[k]):
                raise ValueError(f"bounds {name}={low[k]:g}:{high[k]:g} needs 0 < LO < HI")
            if not low[k] <= start[k] <= high[k]:
                raise ValueError(
                    f"bounds {name}={low[k]:g}:{high[k]:g} exclude the start {start[k]:g}"
                )
    return start, low, high


def calibrate(
    beam: Beam,
    measured: Sequence[MeasuredMode],
    fit: Sequence[str],
    *,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    noise_percent: float | None = None,
    model: str = "exact",
    mount: Callable[[Beam], Beam] | None = None,
) -> Calibration:
    """Fit beam parameters to measured natural frequencies (and damping ratios).

    Parameters
    ----------
    beam
        The nominal beam (the start); its root must be clamped, pinned, guided or free.
    measured
        Measured modes (:func:`~waveabsorb.calibrate.measured.read_measured`).
    fit
        Config keys to fit (:func:`~waveabsorb.calibrate.parameters.frequency_parameters`),
        and/or ``damping_ratio`` (set per mode to the measured ratios).
    bounds
        ``{name: (low, high)}`` in the parameter's unit; default a factor 100 around the start.
    noise_percent
        Stated relative standard deviation (%) of a measured frequency of unit weight, in
        :data:`NOISE_PERCENT`; the standard errors then scale with it instead of with the
        residual variance.
    model
        ``"exact"`` (default; no mesh error) or ``"fe"`` (the config's mesh; needed for a
        hub root).
    mount
        Maps each candidate beam to the structure that was measured (e.g. the beam on the
        experiment's hub, :func:`waveabsorb.experiment.rig.hub_variant`); the fitted
        parameters stay those of the unmounted beam.

    Returns
    -------
    Calibration

    Examples
    --------
    The FSS beam fitted to the thesis' Table 3 (0.95 Hz, 17.0 Hz) by its second moment of
    area and tip mass (on the exact clamped model):

    >>> import waveabsorb as wa
    >>> from waveabsorb.calibrate.measured import load_measured
    >>> result = wa.calibrate_beam(wa.fss(), load_measured("preset:fss-table3"),
    ...                            ["second_moment_m4", "lumped_masses[0].mass_kg"],
    ...                            noise_percent=0.5)
    >>> [round(row.model_hz, 4) for row in result.modes], result.identifiable
    ([0.95, 17.0], True)
    >>> [round(p.value / p.start - 1, 3) for p in result.parameters]  # relative changes
    [-0.082, 0.048]
    """
    from scipy.optimize import least_squares

    bounds = dict(bounds or {})
    names, damping = _check_request(beam, measured, fit, bounds)
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS} (got {shown(model)})")
    mounted = (lambda b: b) if mount is None else mount
    if model == "exact" and mounted(beam).root == "hub":
        raise ValueError("the exact model has no hub: calibrate a hub root with model 'fe'")
    low_noise, high_noise = NOISE_PERCENT
    if noise_percent is not None and not (
        isinstance(noise_percent, int | float | np.number)
        and not isinstance(noise_percent, bool)
        and low_noise <= noise_percent <= high_noise
    ):
        raise ValueError(
            f"noise_percent must be positive, {low_noise:g} … {high_noise:g} % "
            f"(got {shown(noise_percent)})"
        )
    start, low, high = _start_and_bounds(beam, names, bounds)
    data = beam_data(beam)
    numbers = np.array([m.mode for m in measured])
    target = np.array([m.frequency_hz for m in measured])
    root_weight = np.sqrt([m.weight for m in measured])
    dofs = measured[0].shape_dofs
    shapes = None
    if dofs:
        shape_nodes(dofs, beam)  # names checked before any model is built
        shapes = np.column_stack([m.shape for m in measured])
    count = min(int(numbers.max()) + (SPARE_MODES if dofs else 0), MAX_MODE)
    calls = [0]

    def beam_at(x: np.ndarray) -> Beam:
        return with_values(data, dict(zip(names, start * np.exp(x), strict=True)))

    last: list[np.ndarray | None] = [None]  # the previous evaluation's frequencies (Hz)

    def paired(candidate: Beam, near=None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Model frequencies of the measured modes, their model mode indices, MACs."""
        every, at_dofs = model_modes(mounted(candidate), count, model, dofs, near)
        last[0] = every
        if shapes is None:
            return every[numbers - 1], numbers - 1, None
        index, macs = pair_by_mac(shapes, at_dofs, numbers)
        return every[index], index, macs

    def residuals(x: np.ndarray) -> np.ndarray:
        calls[0] += 1
        return root_weight * (paired(beam_at(x), last[0])[0] / target - 1.0)

    start_hz = paired(beam)[0]
    last[0] = None
    if names:
        solution = least_squares(
            residuals, np.zeros(len(names)), bounds=(np.log(low / start), np.log(high / start)),
            method="trf", diff_step=DIFF_STEP, x_scale=1.0,
        )  # fmt: skip
        x, jac, r = solution.x, solution.jac, solution.fun
        success, cost = bool(solution.success), float(solution.cost)
    else:
        x, jac, r = np.zeros(0), np.zeros((len(measured), 0)), residuals(np.zeros(0))
        success, cost = True, float(0.5 * r @ r)
    values = start * np.exp(x)
    updates = dict(zip(names, values, strict=True))
    if damping:
        updates[DAMPING] = _damping_list(beam, measured)
    fitted_beam = with_values(data, updates)
    model_hz, model_index, macs = paired(fitted_beam)
    stats = jacobian_statistics(names, jac, r, noise_percent)
    # A parameter stopped by its bound is not a fit: its standard error means nothing.
    at_bounds = tuple(
        n for n, v, lo, hi in zip(names, values, low, high, strict=True)
        if v <= lo * (1 + 1e-6) or v >= hi * (1 - 1e-6)
    )  # fmt: skip
    if at_bounds:
        stats["reason"] += f"; {', '.join(at_bounds)} stopped at a bound (widen --bounds)"
    parameters = tuple(
        FittedParameter(n, float(v), float(v * se), float(s), float(lo), float(hi), ok)
        for n, v, se, s, lo, hi, ok in zip(
            names,
            values,
            stats["log_errors"],
            start,
            low,
            high,
            stats["determined"],
            strict=True,
        )
    )
    rows = tuple(
        ModeRow(int(m.mode), m.frequency_hz, float(f), float(f / m.frequency_hz - 1.0),
                m.weight, float(f0), int(k) + 1, None if macs is None else float(macs[i]))
        for i, (m, f, f0, k) in enumerate(zip(measured, model_hz, start_hz, model_index,
                                              strict=True))
    )  # fmt: skip
    damping_rows = tuple(
        DampingRow(
            m.mode,
            m.damping_ratio,
            float(beam.damping_ratios(m.mode)[-1]),
            float(fitted_beam.damping_ratios(m.mode)[-1]),
        )
        for m in measured
        if m.damping_ratio is not None
    )
    return Calibration(
        parameters=parameters,
        correlation=stats["correlation"],
        identifiable=stats["identifiable"],
        reason=stats["reason"],
        condition_number=stats["condition"],
        singular_values=stats["singular"],
        unseparated=stats["unseparated"],
        error_scale=stats["error_scale"],
        residual_variance=stats["variance"],
        modes=rows,
        damping=damping_rows,
        cost=cost,
        evaluations=calls[0],
        success=success,
        beam=fitted_beam,
        model=model,
        at_bounds=at_bounds,
    )


def _damping_list(beam: Beam, measured: Sequence[MeasuredMode]) -> list[float]:
    """Per-mode ζ: the measured ratios where measured, the configured ones elsewhere (as many
    modes as the FE model has, so every later use finds its mode)."""
    count = 2 * (beam.n_elements + 1)
    if isinstance(beam.damping_ratio, tuple):
        count = max(count, len(beam.damping_ratio))
        zeta = list(beam.damping_ratios(len(beam.damping_ratio)))
        zeta += [zeta[-1]] * (count - len(zeta))
    else:
        zeta = [float(beam.damping_ratio)] * count
    for m in measured:
        zeta[m.mode - 1] = float(m.damping_ratio)
    return zeta
