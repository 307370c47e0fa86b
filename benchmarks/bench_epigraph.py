"""The epigraph refinement's derivatives: exact eigenvalue sensitivities vs finite differences.

SLSQP needs the Jacobian of every constraint (the ζ ratios of modes 1–3 on the five loops of
the FSS design set and the largest other moduli of those loops and of the nominal loop at the
14 margin gains). Baseline: what SciPy does when no Jacobian is given — forward differences
of the constraint vector, one full evaluation (19 eigenvalue problems) per parameter
(``scipy.optimize.approx_fprime``, step √ε·max(1, |x|) as SLSQP's default). waveabsorb: one
``scipy.linalg.eig`` with left and right eigenvectors per loop, dλ = wᴴ(∂A)v / wᴴv, ∂A from
the controller's blocks only. Both at the same point, order-6 designed part (13 parameters);
printed: time per Jacobian, the ratio, and the largest difference between the two on the ζ
rows (on the moduli rows a difference step can reorder the largest moduli, so forward
differences of an order statistic are not a reference there).

    python benchmarks/bench_epigraph.py
"""

from __future__ import annotations

import numpy as np

from _timing import best_of
from waveabsorb.config import default_beam
from waveabsorb.controllers.discrete_sections import discrete_sections
from waveabsorb.controllers.laws import low_pass
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.epigraph import _Problem
from waveabsorb.robust.models import discrete_controller, model_set

DT = 0.01


def main() -> None:
    from scipy.optimize import approx_fprime

    models = model_set(default_beam(), None, DT)
    designed = Zpk(
        [-2.0, -60.0, -30 + 80j, -30 - 80j], [-20.0, -250.0, -90 + 120j, -90 - 120j], 0.08
    )
    x, sign = discrete_sections(discrete_controller(designed, DT), 6)
    fixed = discrete_controller(low_pass(30.0), DT)
    problem = _Problem(models, (0.037, 0.01, 0.01), 6, sign, fixed, np.geomspace(1, 2, 15)[1:])

    def values(y):
        ratio, slack, *_ = problem.evaluate(y)
        return np.concatenate([ratio, slack])

    def exact():
        problem._key = None  # no cache: a fresh evaluation with derivatives
        _, _, d_ratio, d_slack = problem.evaluate(x)
        return np.vstack([d_ratio, d_slack])

    eps = np.sqrt(np.finfo(float).eps) * np.maximum(1.0, np.abs(x))
    t_fd, fd = best_of(lambda: approx_fprime(x, values, eps), 5)
    t_ex, ex = best_of(exact, 5)
    k = problem.evaluate(x)[0].size  # the ratio rows; then the moduli, an order statistic
    scale = np.max(np.abs(ex[:k]))
    print(f"Jacobian of {ex.shape[0]} constraints in {x.size} parameters, {models.n_models} loops "
          f"+ {len(problem.cases) - models.n_models} margin probes")  # fmt: skip
    print(f"  baseline forward differences (approx_fprime): {1e3 * t_fd:.1f} ms")
    print(f"  exact eigenvalue derivatives (with the values): {1e3 * t_ex:.1f} ms")
    print(f"  ratio: {t_fd / t_ex:.1f}x")
    gap = np.max(np.abs(fd[:k] - ex[:k])) / scale
    print(f"  ζ-ratio rows: largest difference {gap:.1e} of the largest entry (the forward "
          "differences' rounding at a step of 1.5e-8; central differences at 1e-4 agree with "
          "the exact ones to 1e-8, tests/test_epigraph.py)")  # fmt: skip


if __name__ == "__main__":
    main()
