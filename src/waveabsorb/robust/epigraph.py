"""Multi-model damping design as a smooth nonlinear program: the epigraph of the worst ratio.

The ``max-damping`` objective maximizes ``min over members k and modes i of ζ_ki / target_i``,
a minimum of smooth functions, subject to every loop of the set stable (each member at its
gain factor g_k, its ζ from its own sampling period) and every member stable at every
factor g_k·p up to the margin's. A population search
(:func:`waveabsorb.robust.synthesis.design_controller`'s first stage) treats that minimum as
a black box. Here it is written as its epigraph, the standard form for fixed-order
multi-model design (as HIFOO and the nonsmooth-synthesis literature pose it):

    maximize t   subject to   ζ_ki(x)/target_i ≥ t,        every member k, mode i
                              1 − |λ|(x; k, g) ≥ δ,        the largest few other moduli of
                                                            every loop (and of every member
                                                            at its worst margin probes)
                              section margins(x) ≥ 0        (poles inside 0.995, real roots > 0)

over the designed part D(z) in z-sections (:mod:`waveabsorb.controllers.discrete_sections`;
zeros anywhere, so non-minimum-phase controllers are in the class). Each constraint is a
smooth function of one eigenvalue, so SciPy's SLSQP gets exact first derivatives from
first-order eigenvalue perturbation, dλ = wᴴ(∂A/∂x)v / wᴴv (left and right eigenvectors of
one ``scipy.linalg.eig`` per loop). Only the controller's blocks of the closed-loop matrix
depend on x, so the product is formed blockwise from the derivatives of the controller's
realization (central differences of a polynomial of the section coefficients: exact to
rounding). Modes are matched to closed-loop poles as
:func:`waveabsorb.loop.sweep.batched_analysis` matches them, so the ζ constrained are the ζ
reported. The largest moduli are order statistics (continuous, piecewise smooth); where the
active set changes SLSQP may stop on a line search, so the search restarts from the best
*feasible* point it has seen (restarting the quasi-Newton model; after a run that gained
nothing, from a point drawn ``jitter`` around it with ``seed``), until ``patience`` runs in
a row gain less than ``tol``. Reproducible with its seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.discrete_sections import (
    POLE_RADIUS,
    parameter_count,
    section_margins,
    sections_realization,
)
from waveabsorb.controllers.zpk import Zpk

STABILITY_MARGIN = 1e-3
"""Default δ: every pole of a loop of the set other than the targeted modes' (held by their
ζ) of modulus ≤ 1 − δ, a decay of at least 0.1 % per sample (a time constant ≤ 10 s at
T = 0.01 s). Not ≈ 0: a loop the search holds at |z| = 1 − 1e-5 (an aliased mode at its
limit) is stable only on the loops it was checked on, not between them. The design passes
its own (:func:`decay_margin`)."""


def decay_margin(min_decay_per_s: float, dt: float) -> float:
    """δ = 1 − e^{−σ T}: a pole of modulus ≤ 1 − δ decays at least at σ (1/s)."""
    return float(-math.expm1(-min_decay_per_s * dt))


PROBE_MARGIN = 1e-5
"""δ at the gain-margin probes: there only stability is asked."""
CONSTRAINED_MODULI = 6
"""Largest moduli constrained per loop: the poles that can reach the unit circle in a step."""
PROBE_CASES = 2
"""Gain-margin probes of each member whose moduli are constrained: the two of largest pole
modulus (two, not one, so that the constraint does not jump wholesale where the worst probe
changes)."""
ZERO_BOX = 3.0
"""Search box for the zero sections' (c, h): zeros within |z| ≲ 4."""
GAIN_BOX_DECADES = 2.0
"""Search box of log10|k| per restart: ± two decades around its start."""
DIFFERENCE_STEP = 1e-7


@dataclass(frozen=True)
class _Loop:
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    open_poles: np.ndarray
    scale: np.ndarray


@dataclass(frozen=True)
class EpigraphResult:
    """What the epigraph search reached.

    Attributes
    ----------
    parameters
        The best feasible ``x`` (z-sections of ``order``; sign ``sign``).
    sign, order
        Sign of D's gain and the sections' order (even).
    value, start_value
        The worst ratio ``min ζ_ki/target_i`` at ``parameters`` and at the start (−∞ if the
        start is infeasible).
    restarts, iterations, evaluations
        SLSQP runs, their iterations, and loop-set evaluations (with derivatives).
    """

    parameters: np.ndarray
    sign: float
    order: int
    value: float
    start_value: float
    restarts: int
    iterations: int
    evaluations: int


def _loops(plants) -> list[_Loop]:
    from waveabsorb.loop.sweep import loop_core

    out = []
    for plant in plants:
        core = loop_core(plant, Zpk([], [], 1.0, plant.dt))
        if core.d_sensor != 0.0:  # the sampled (ZOH) loops are strictly proper
            raise ValueError("the epigraph search needs a strictly proper plant (D = 0)")
        out.append(_Loop(core.a_plant, core.b_plant, core.c_sensor, core.open_poles,
                         core.scale))  # fmt: skip
    return out


class _Problem:
    """The constraint functions of one search (caches the last evaluation: SLSQP asks for
    the values and the derivatives of the same point separately).

    Every member k of the set is closed at its gain factor g_k (``models.loop_gains``), its
    ζ computed from its own sampling period T′_k (s = ln λ / T′_k; the controller's
    coefficients are those of the design's T whatever T′_k). The gain margin holds on every
    member: at each evaluation each member is closed at g_k·p for every probe p (eigenvalues
    only), and the moduli constraints are written at its :data:`PROBE_CASES` worst probes
    (the largest pole moduli) — a maximum over the probes, piecewise smooth as the order
    statistics of the moduli are. Every member, not the worst few: a clock, delay or gain
    corner can have the least margin while its damping is not the worst (the shipped order-10
    design: 6.08 dB nominal, 1.38 dB at a corner of its own set)."""

    def __init__(
        self, models, targets, order, sign, fixed: Zpk | None, probes,
        margin: float = STABILITY_MARGIN,
    ) -> None:  # fmt: skip
        self.margin = float(margin)
        self.loops = _loops(models.plants)
        self.dt = models.dt
        self.periods = np.array([float(p.dt) for p in models.plants])
        self.gains = np.asarray(models.loop_gains, dtype=float)
        self.targets = np.asarray(targets, dtype=float)
        self.order, self.sign = order, sign
        self.fixed = None if fixed is None else fixed.state_space()
        self.probes = np.asarray(probes, dtype=float).reshape(-1)
        self.evaluations = 0
        self._key = None
        self._value = None

    def controller(self, x):
        a, b, c, d = sections_realization(x, self.order, self.sign, self.dt)
        if self.fixed is None:
            return a, b, c, d
        af, bf, cf, df = self.fixed  # D first, then the fixed part: F·D
        n, m = a.shape[0], af.shape[0]
        big = np.zeros((n + m, n + m))
        big[:n, :n] = a
        big[n:, :n] = np.outer(bf[:, 0], c)
        big[n:, n:] = af
        return (big, np.concatenate([b, bf[:, 0] * d]),
                np.concatenate([df[0, 0] * c, cf[0]]), float(df[0, 0] * d))  # fmt: skip

    @staticmethod
    def closed(loop: _Loop, controller, g: float) -> np.ndarray:
        """The closed loop's state matrix, u = −g·K(y), as
        :func:`~waveabsorb.loop.assembly.feedback` closes it around a plant with D = 0."""
        ac, bc, cc, dc = controller
        n, m = loop.a.shape[0], ac.shape[0]
        a = np.empty((n + m, n + m))
        a[:n, :n] = loop.a - (g * dc) * np.outer(loop.b, loop.c)
        a[:n, n:] = -g * np.outer(loop.b, cc)
        a[n:, :n] = np.outer(bc, loop.c)
        a[n:, n:] = ac
        return a

    def controller_derivatives(self, x):
        """∂(A_c, b_c, c_c, d_c)/∂x by central differences, ``(p, m, m)``, ``(p, m)``,
        ``(p, m)``, ``(p,)``: the realization is a polynomial in x, so exact to rounding."""
        out = [[], [], [], []]
        for p in range(x.size):
            e = np.zeros(x.size)
            e[p] = DIFFERENCE_STEP
            plus, minus = self.controller(x + e), self.controller(x - e)
            for j in range(4):
                out[j].append((np.asarray(plus[j]) - np.asarray(minus[j])) / (2 * DIFFERENCE_STEP))
        return tuple(np.array(v) for v in out)

    def evaluate(self, x: np.ndarray):
        """``(ratios, moduli slack, their derivatives)``, cached for the last ``x``."""
        key = x.tobytes()
        if key == self._key:
            return self._value
        self.evaluations += 1
        rows = ([], [], [], [])
        controller = self.controller(x)
        derivatives = self.controller_derivatives(x)
        for k, loop in enumerate(self.loops):  # the members at their gains, then the probes
            self._rows(loop, controller, derivatives, float(self.gains[k]), self.periods[k],
                       True, rows)  # fmt: skip
        for k, loop in enumerate(self.loops if self.probes.size else ()):
            g = float(self.gains[k])
            stack = np.array([self.closed(loop, controller, g * p) for p in self.probes])
            radius = np.abs(np.linalg.eigvals(stack)).max(axis=1)
            for j in np.argsort(-radius)[:PROBE_CASES]:
                self._rows(loop, controller, derivatives, g * float(self.probes[j]),
                           self.periods[k], False, rows)  # fmt: skip
        ratio, slack, d_ratio, d_slack = rows
        self._key = key
        self._value = (np.array(ratio), np.array(slack), np.array(d_ratio), np.array(d_slack))
        return self._value

    def _rows(self, loop: _Loop, controller, derivatives, g: float, period: float,
              targeted: bool, rows) -> None:  # fmt: skip
        """One closed loop's constraint rows appended to ``rows`` (ratios, slack, their
        derivatives): with ``targeted`` the ζ ratios of the targeted modes (from ``period``)
        and δ on the other moduli, else :data:`PROBE_MARGIN` on the largest moduli."""
        import scipy.linalg

        from waveabsorb.loop.sweep import assign_modes

        d_ac, d_bc, d_cc, d_dc = derivatives
        ratio, slack, d_ratio, d_slack = rows
        a = self.closed(loop, controller, g)
        lam, left, right = scipy.linalg.eig(a, left=True, right=True)
        n = loop.a.shape[0]

        def derivative(i: int) -> np.ndarray:
            # wᴴ(∂A)v / wᴴv with ∂A = [[−g ∂d_c b cᵀ, −g b ∂c_cᵀ], [∂b_c cᵀ, ∂A_c]]:
            # only the controller's blocks move, so blockwise, O(p m²).
            u, v = left[:, i].conj(), right[:, i]
            ub, cv = u[:n] @ loop.b, loop.c @ v[:n]
            u2, v2 = u[n:], v[n:]
            value = -g * ub * (d_dc * cv + d_cc @ v2) + cv * (d_bc @ u2)
            value = value + np.einsum("pij,i,j->p", d_ac, u2, v2)
            return value / (u @ v)

        modulus = np.abs(lam)
        margin, excluded = PROBE_MARGIN, set()
        if targeted:  # the targeted modes: constrained by their ζ, not by the margin
            margin = self.margin
            upper = lam.imag >= -1e-12 * np.maximum(1.0, modulus)
            cost = np.abs(np.where(upper, lam, np.inf)[None, :] - loop.open_poles[:, None])
            picked = assign_modes((cost / loop.scale[:, None])[None])[0]
            for mode in range(self.targets.size):
                i = int(picked[mode])
                excluded |= {i, int(np.argmin(np.abs(lam - np.conj(lam[i]))))}
                s = np.log(lam[i]) / period
                ds = derivative(i) / (lam[i] * period)
                size = abs(s)
                # ζ = −σ/|s|: dζ = −dσ/|s| + σ(σ dσ + ω dω)/|s|³
                dz = -ds.real / size + s.real * (s.real * ds.real + s.imag * ds.imag) / size**3
                ratio.append(-s.real / size / self.targets[mode])
                d_ratio.append(dz / self.targets[mode])
        rest = [i for i in np.argsort(-modulus) if i not in excluded][:CONSTRAINED_MODULI]
        for i in rest:
            slack.append(1.0 - modulus[i] - margin)
            d_slack.append(-np.real(np.conj(lam[i]) * derivative(i)) / modulus[i])


def _feasible(problem: _Problem, x: np.ndarray) -> float:
    """The worst ratio at ``x`` if every constraint holds, else −∞."""
    try:
        ratio, slack, *_ = problem.evaluate(x)
    except (ValueError, np.linalg.LinAlgError):
        return -math.inf
    ok = slack.min() >= 0.0 and section_margins(x, problem.order).min() >= 0.0
    ok = ok and np.all(np.isfinite(ratio)) and ratio.min() > 0.0  # the targeted modes stable
    return float(ratio.min()) if ok else -math.inf


def _slsqp(problem: _Problem, x0: np.ndarray, maxiter: int, best: list) -> int:
    from scipy.optimize import minimize

    n = x0.size
    half = problem.order // 2
    bounds = [(x0[0] - GAIN_BOX_DECADES, x0[0] + GAIN_BOX_DECADES)]
    bounds += [(-POLE_RADIUS, POLE_RADIUS)] * (2 * half) + [(-ZERO_BOX, ZERO_BOX)] * (2 * half)
    x0 = np.clip(x0, *np.array(bounds).T)
    try:
        ratio0, slack0, *_ = problem.evaluate(x0)
    except (ValueError, np.linalg.LinAlgError):
        return 0  # no run from a point no loop can be solved at
    size = ratio0.size + slack0.size  # SLSQP needs as many constraints at every point

    def values(y):
        try:
            ratio, slack, *_ = problem.evaluate(y[:-1])
        except (ValueError, np.linalg.LinAlgError):  # a point no loop can be solved at
            return np.full(size, -1e3)
        value = _feasible(problem, y[:-1])
        if value > best[0]:
            best[0], best[1] = value, y[:-1].copy()
        return np.concatenate([ratio - y[-1], slack])

    def jacobian(y):
        try:
            _, _, d_ratio, d_slack = problem.evaluate(y[:-1])
        except (ValueError, np.linalg.LinAlgError):
            return np.zeros((size, n + 1))
        top = np.hstack([d_ratio, -np.ones((d_ratio.shape[0], 1))])
        return np.vstack([top, np.hstack([d_slack, np.zeros((d_slack.shape[0], 1))])])

    start = _feasible(problem, x0)
    t0 = min(start, 1e3) if math.isfinite(start) else 0.0
    result = minimize(
        lambda y: -y[-1], np.concatenate([x0, [t0]]), jac=lambda y: -np.eye(n + 1)[-1],
        method="SLSQP", bounds=[*bounds, (-1.0, 5.0)],  # t ≤ 5: five times every target
        constraints=[{"type": "ineq", "fun": values, "jac": jacobian},
                     {"type": "ineq", "fun": lambda y: section_margins(y[:-1], problem.order)}],
        options={"maxiter": maxiter, "ftol": 1e-9},
    )  # fmt: skip
    return int(result.nit)


def epigraph_search(
    models,
    targets,
    x0: np.ndarray,
    sign: float,
    order: int,
    *,
    fixed: Zpk | None,
    probes,
    maxiter: int = 200,
    restarts: int = 8,
    tol: float = 1e-3,
    patience: int = 3,
    jitter: float = 0.02,
    seed: int = 0,
    margin: float = STABILITY_MARGIN,
) -> EpigraphResult:
    """Maximize the worst damping ratio over a model set (module docstring).

    Parameters
    ----------
    models
        :class:`~waveabsorb.robust.models.ModelSet` (sampled loops at ``models.dt``).
    targets
        ``(k,)``: ζ targets of elastic modes 1..k.
    x0, sign, order
        The start in z-sections
        (:func:`~waveabsorb.controllers.discrete_sections.discrete_sections`).
    fixed
        The fixed discrete part in series (the sensor filter as the loop runs it), or ``None``.
    probes
        Gain factors (> 1) at which every member must be stable too, above its own gain
        factor (the margin, :class:`_Problem`).
    maxiter, restarts, tol
        SLSQP iterations per run, most runs, least gain of a run to go on.
    patience, jitter, seed
        Runs in a row without gain that end the search; the spread (in the parameters) of a
        restart after one, and its seed.
    margin
        δ on the moduli of the poles other than the targeted modes' (:func:`decay_margin`).

    Returns
    -------
    EpigraphResult
        Never worse than the start when the start is feasible.
    """
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (parameter_count(order),):
        raise ValueError(f"x0 must have {parameter_count(order)} entries (got {x0.shape})")
    problem = _Problem(models, targets, order, sign, fixed, np.asarray(probes, dtype=float),
                       margin)  # fmt: skip
    start = _feasible(problem, x0)
    best = [start, x0.copy()]
    rng = np.random.default_rng(seed)
    runs = iterations = stalls = 0
    point = x0.copy()
    for _ in range(restarts):
        before = best[0]
        iterations += _slsqp(problem, point, maxiter, best)
        runs += 1
        stalls = stalls + 1 if not best[0] > before + tol else 0
        if stalls >= patience:
            break
        point = best[1]
        if stalls:  # stuck where the active set changes: restart from a nearby point
            point = best[1] + jitter * rng.standard_normal(best[1].size)
    return EpigraphResult(best[1], float(sign), order, float(best[0]), float(start), runs,
                          iterations, problem.evaluations)  # fmt: skip
