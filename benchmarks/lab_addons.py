"""Issue 27, part 3: can modes 2 and 3 be damped over the lab set at all? Measured on
``docs/controllers/fss_robust_lab.json`` and controllers built from it.

The lab set: the FSS hub loop, E × [0.85, 1.05] × tip mass ± 10 % × delay 0–5 ms × clock
± 2 % × loop gain ± 2 dB (33 loops: nominal and corners), as ``waveabsorb design`` builds it.

1. **First-order sensitivity** of ζ2, ζ3 of every member to a small change δK of the
   discrete controller at the member's own mode (two probes with known values at z_k; the
   damping change is Re(g·δK) to first order, g complex per member). If, among members with
   one pole z_k (the same beam and clock: only delay and gain differ), the directions of g
   span more than 180°, no controller raises that mode's damping on all of them (to first
   order); printed: each group's span.
2. **A structured search**: the shipped design times a gain, plus a band-pass at mode 2
   (gain, phase, width, centre) and a lead high-pass for mode 3 (corner, lead, gain,
   roll-off): nine parameters, SciPy's differential evolution (seeded) on the worst target
   ratio, every member stable at factors 1 … 1.585 (4 dB). Then every member's gain margin
   and the 3⁵ check grid.

    python benchmarks/lab_addons.py [--maxiter=40] [--seed=1]

Prints JSON. Quoted in docs/lab_design.md.
"""

from __future__ import annotations

import json
import sys
import time
import warnings

import numpy as np
import scipy.signal as sig
from scipy.optimize import differential_evolution

from waveabsorb.cli.controller_plant import design_beam, embedded_study
from waveabsorb.controllers.designed import load_controller
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.models import grid_set, model_set
from waveabsorb.robust.set_evaluation import discrete_controller, evaluate_on_set

ARGS = dict(a.lstrip("-").split("=") for a in sys.argv[1:] if "=" in a)
MAXITER = int(ARGS.get("maxiter", 40))
SEED = int(ARGS.get("seed", 1))
TARGETS = np.array([0.037, 0.01, 0.01])
PROBE_GAINS = np.array([1.0, 1.12, 1.26, 1.41, 1.585])
VARY = (
    "youngs_modulus_pa=60.35e9:74.55e9",
    "lumped_masses[0].mass_kg=0.42048:0.51392",
    "delay_s=0:0.005",
    "ts_s=±2%",
    "loop_gain_db=-2:2",
)


def parallel(a: Zpk, b: Zpk) -> Zpk:
    """a + b, through a state-space parallel connection (no polynomial products); zeros
    beyond 1e7 rad/s are rounding's, from a strictly proper sum: folded into the gain."""
    blocks = [sig.zpk2ss(t.zeros, t.poles, t.gain) for t in (a, b)]
    (a1, b1, c1, d1), (a2, b2, c2, d2) = blocks
    n1, n2 = a1.shape[0], a2.shape[0]
    matrix = np.block([[a1, np.zeros((n1, n2))], [np.zeros((n2, n1)), a2]])
    zeros, poles, gain = sig.ss2zpk(matrix, np.vstack([b1, b2]), np.hstack([c1, c2]), d1 + d2)
    big = np.abs(zeros) >= 1e7
    return Zpk(zeros[~big], poles, float((gain * np.prod(-zeros[big])).real))


def band_pass(omega: float, width: float, value: complex) -> Zpk:
    """value·(2ζωs + 2ζω²·j-part)/(s² + 2ζωs + ω²): ``value`` at s = jω."""
    num = [2 * width * omega * value.real, 2 * width * omega * omega * value.imag]
    zeros, poles, gain = sig.tf2zpk(num, [1.0, 2 * width * omega, omega * omega])
    return Zpk(zeros, poles, float(gain))


def lead_high_pass(corner_hz: float, lead: float, gain: float, roll: float) -> Zpk:
    """gain·s²/(s² + 1.4ω₀s + ω₀²)·(1 + lead·s/ω₀)/(1 + s/(roll·ω₀))."""
    w0 = 2 * np.pi * corner_hz
    poles = [*np.roots([1.0, 1.4 * w0, w0 * w0]), -roll * w0]
    return Zpk([0.0, 0.0, -w0 / lead], poles, gain * lead * roll)


def controller(base: Zpk, frequencies_hz, x) -> Zpk:
    w2 = 2 * np.pi * frequencies_hz[1] * x[3]
    out = parallel(base * float(10 ** x[8]), band_pass(w2, x[2], 10 ** x[0] * np.exp(1j * x[1])))
    return parallel(out, lead_high_pass(x[4], x[5], -(10 ** x[6]), x[7]))


def sensitivity_spans(models, base: Zpk, mode: int) -> dict[str, float]:
    """Largest angular span of the first-order damping directions g among members with
    one open-loop pole (same E, tip mass, clock), in degrees, per group."""
    eps = 1e-3
    probes = (Zpk([], [-2 * np.pi * 400], eps * 2 * np.pi * 400),
              Zpk([0.0], [-2 * np.pi * 400], eps * 2 * np.pi * 400 / (2 * np.pi * 46)))  # fmt: skip
    zeta0 = evaluate_on_set(models, base, 3, margins=False).damping_ratios[:, mode]
    changes = [evaluate_on_set(models, parallel(base, p), 3, margins=False).damping_ratios[:, mode]
               - zeta0 for p in probes]  # fmt: skip
    groups: dict[tuple, list[float]] = {}
    for j, plant in enumerate(models.plants):
        z = _open_loop_pole(plant, mode)
        values = [discrete_controller(p, models.dt).evaluate(z) for p in probes]
        m = np.array([[v.real, -v.imag] for v in values])
        g = np.linalg.solve(m, [changes[0][j], changes[1][j]])
        key = tuple(np.round(models.values[j, [0, 1, 3]], 9))
        groups.setdefault(key, []).append(float(np.degrees(np.arctan2(g[1], g[0]))))
    return {str(k): _span(v) for k, v in groups.items()}


def _open_loop_pole(plant, elastic_index: int) -> complex:
    """The member's own open-loop pole of elastic mode ``elastic_index + 1`` (upper half
    plane): its modal block (block 0 is the hub's rigid rotation)."""
    poles = np.linalg.eigvals(plant.blocks[elastic_index + 1])
    return complex(poles[np.argmax(poles.imag)])


def _span(angles: list[float]) -> float:
    """The smallest arc (degrees) holding every angle."""
    a = np.sort(np.mod(angles, 360.0))
    gaps = np.diff(np.r_[a, a[0] + 360.0])
    return float(360.0 - gaps.max())


def main() -> None:
    warnings.filterwarnings("ignore")  # SciPy's conditioning notes on the section products
    shipped = load_controller("docs/controllers/fss_robust_lab.json")
    study = embedded_study(shipped)
    beam = design_beam(study)
    models = model_set(beam, VARY, 0.01, study.experiment)
    f = models.elastic_frequencies_hz
    out = {"spans_deg": {f"mode {k + 1}": sensitivity_spans(models, shipped.zpk, k)
                         for k in (1, 2)}}  # fmt: skip

    def score(x) -> float:
        try:
            evaluations = evaluate_on_set(models, controller(shipped.zpk, f, x), 3,
                                          gains=PROBE_GAINS)  # fmt: skip
        except (ValueError, np.linalg.LinAlgError):
            return 10.0
        unstable = sum(int((~e.stable).sum()) for e in evaluations)
        if unstable:
            return 1.0 + 0.01 * unstable
        ratio = evaluations[0].damping_ratios / TARGETS
        return -(np.min(ratio) + 0.1 * np.mean(np.minimum(ratio, 1.0)))

    bounds = [(-2, 0.7), (-np.pi, np.pi), (0.02, 0.4), (0.85, 1.15), (10, 60), (0.2, 4),
              (-2, 0.5), (2, 20), (-0.3, 0.3)]  # fmt: skip
    start = time.perf_counter()
    result = differential_evolution(score, bounds, seed=SEED, maxiter=MAXITER, popsize=10,
                                    polish=False)  # fmt: skip
    found = controller(shipped.zpk, f, result.x)
    on_set = evaluate_on_set(models, found, 3, margins="coarse")
    grid = grid_set(beam, VARY, 0.01, 3, study.experiment)
    on_grid = evaluate_on_set(grid, found, 3, margins="coarse")
    base_set = evaluate_on_set(models, shipped.zpk, 3, margins="coarse")
    out.update(
        search_s=round(time.perf_counter() - start, 1),
        evaluations=int(result.nfev),
        parameters=[float(v) for v in result.x],
        shipped={"worst_zeta": base_set.worst.tolist(),
                 "least_gain_margin_db": base_set.min_gain_margin_db},
        structured_set={"worst_zeta": on_set.worst.tolist(), "all_stable": on_set.all_stable,
                        "least_gain_margin_db": on_set.min_gain_margin_db},
        structured_grid={"loops": grid.n_models, "worst_zeta": on_grid.worst.tolist(),
                         "all_stable": on_grid.all_stable,
                         "least_gain_margin_db": on_grid.min_gain_margin_db},
    )  # fmt: skip
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
