"""Uncertainty and identifiability of a least-squares fit from its Jacobian at the optimum.

cov(x) = σ²·(JᵀJ)⁺ (σ²: a stated noise, or the residual variance Σr²/(m − n)); the
singular values of J tell which parameter combinations the data determine.
"""

from __future__ import annotations

import numpy as np

CONDITION_LIMIT = 1e3
"""Largest ratio s_max/s_min of the weighted Jacobian's singular values for which every
fitted parameter counts as determined: at 0.1 % frequency noise a direction 10³ times
weaker is known to ±100 %, i.e. not at all."""
MEMBERSHIP = 0.2
"""A parameter belongs to a weak direction if its share of the singular vector exceeds this."""


def jacobian_statistics(names, jac: np.ndarray, r: np.ndarray, noise_percent) -> dict:
    """Covariance, correlation and identifiability from the Jacobian (module docstring)."""
    n, m = len(names), r.size
    if n == 0:
        return dict(log_errors=np.zeros(0), determined=[], correlation=np.zeros((0, 0)),
                    identifiable=True, reason="no frequency parameters fitted",
                    condition=1.0, singular=(), unseparated=(), error_scale="none",
                    variance=float("nan"))  # fmt: skip
    _, singular, vt = np.linalg.svd(jac, full_matrices=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0.0 else float("inf")
    weak = singular < singular[0] / CONDITION_LIMIT
    groups = []
    for k in np.flatnonzero(weak):
        share = vt[k] ** 2
        members = tuple(names[j] for j in np.flatnonzero(share > MEMBERSHIP))
        if members and members not in groups:
            groups.append(members)
    unseparated = {name for group in groups for name in group}
    determined = [name not in unseparated for name in names]
    if noise_percent is not None:
        variance, scale = (noise_percent / 100.0) ** 2, f"stated noise ({noise_percent:g} %)"
    elif m > n:
        variance, scale = float(r @ r) / (m - n), "residual variance"
    else:
        variance, scale = float("nan"), "none: as many data as parameters (give noise_percent)"
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = np.where(singular > 0.0, 1.0 / singular**2, np.inf)
        covariance = (vt.T * inverse) @ vt
        log_errors = np.sqrt(variance * np.diag(covariance))
        deviation = np.sqrt(np.diag(covariance))
        correlation = covariance / np.outer(deviation, deviation)
    log_errors = np.where(determined, log_errors, np.inf)
    if not np.all(np.isfinite(correlation)):  # an exactly null direction: from its vectors
        correlation = _correlation_from_vectors(singular, vt)
    if groups:
        reason = (
            f"condition number {condition:.3g} > {CONDITION_LIMIT:g}: the data cannot tell "
            + "; ".join(
                " and ".join(g) + " apart" if len(g) > 1 else f"{g[0]} (no effect)" for g in groups
            )
        )
    else:
        reason = f"condition number {condition:.3g} ≤ {CONDITION_LIMIT:g}"
    return dict(log_errors=log_errors, determined=determined, correlation=correlation,
                identifiable=not groups, reason=reason, condition=condition,
                singular=tuple(float(s) for s in singular), unseparated=tuple(groups),
                error_scale=scale, variance=variance)  # fmt: skip


def _correlation_from_vectors(singular: np.ndarray, vt: np.ndarray) -> np.ndarray:
    """Correlation dominated by the weakest direction when JᵀJ is exactly singular."""
    floor = max(singular[0] * 1e-16, 1e-300)
    covariance = (vt.T / np.maximum(singular, floor) ** 2) @ vt
    deviation = np.sqrt(np.diag(covariance))
    return covariance / np.outer(deviation, deviation)
