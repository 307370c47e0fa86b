"""How a placement study walks the sets of joints: every set (exhaustive) or one joint at a
time (greedy). Pure search: the evaluation of a set is passed in."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

METHODS = ("exhaustive", "greedy")
"""Placement searches: every C(n, k) set, or k greedy steps of n, n − 1, … evaluations."""
SCORE_TIE = 1e-10
"""Damping ratios closer than this are equal: a mode no controller reaches (a twin of a
symmetric truss's bending pair, orthogonal to every actuator so far) keeps ζ at the rounding
of its eigenvalue, 1e-16…1e-12 (measured on truss3d-100: 7e-16…1.1e-15 for every single
joint), the same bar as :data:`~waveabsorb.structure.closed_loop.MARGINAL`."""


def check_method(method) -> str:
    if method not in METHODS:
        raise ValueError(f"method must be 'exhaustive' or 'greedy' (got {method!r})")
    return method


def evaluation_count(candidates: int, actuators: int, method: str) -> int:
    """Sets a search evaluates: C(n, k) exhaustive, Σᵢ₌₀ᵏ⁻¹ (n − i) greedy."""
    if method == "greedy":
        return sum(candidates - i for i in range(actuators))
    return math.comb(candidates, actuators)


def better(damping: np.ndarray, than: np.ndarray) -> bool:
    """Whether a set damps better than another: the larger smallest ζ (the score); where the
    two are equal to :data:`SCORE_TIE`, the larger next-smallest ζ, and so on (leximin).
    Without the refinement a greedy's first steps on a symmetric truss choose by rounding:
    one joint never reaches both twins of a bending pair, so every single set scores ζ ≈ 0."""
    for a, b in zip(np.sort(damping), np.sort(than), strict=True):
        if abs(a - b) > SCORE_TIE:
            return bool(a > b)
    return False


Evaluate = Callable[[tuple[str, ...]], object]
"""``evaluate(nodes) -> Placement``: a set's damping of the followed modes (``.damping``)."""


def greedy_search(
    candidates: tuple[str, ...],
    actuators: int,
    evaluate: Evaluate,
    report: Callable[[int], None],
) -> list:
    """Add one joint at a time: at each step the candidate whose set (the joints so far
    plus it) damps best (:func:`better`; equal sets: the earlier candidate).

    ``report(done)`` is called after each evaluation. Returns the set after each step,
    ``actuators`` placements, the first a single joint; each set lists its joints in the
    order they were chosen.
    """
    chosen: list[str] = []
    steps = []
    done = 0
    for _ in range(actuators):
        best = None
        for node in candidates:
            if node in chosen:
                continue
            trial = evaluate((*chosen, node))
            done += 1
            report(done)
            if best is None or better(trial.damping, best.damping):
                best = trial
        chosen = list(best.nodes)
        steps.append(best)
    return steps
