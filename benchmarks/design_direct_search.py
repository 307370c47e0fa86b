"""Issue 15's band target, searched directly over discrete controllers (non-minimum phase allowed).

The shipped design (docs/controllers/fss_order6_max_damping.json) was searched over stable,
minimum-phase controllers parametrized from a continuous fit. Here the designed part is a
discrete D(z) at T = 0.01 s in second-order sections, biproper (as many zeros as poles):

* each pole section is a complex pair ``c ± j|h|`` (h < 0) or a real pair ``c ± h`` (h ≥ 0),
  every pole of modulus ≤ 0.995 and every real pole positive;
* each zero section likewise, anywhere in the plane (|z| > 1: non-minimum phase), real zeros
  positive;
* the gain is ``sign · 10^x`` with the sections normalized to unit modulus at 5 Hz.

Real roots are kept positive so that D is the matched pole–zero image of a continuous C_d(s)
(s = ln z / T), which is the form the controller file holds and every loop command runs. The
30 rad/s filter is a fixed factor in series. Each candidate is judged by
:func:`waveabsorb.robust.models.evaluate_on_set` on the acceptance's set (E × {0.85, 1.05} ×
tip mass × {0.9, 1.1} corners and the nominal), with
:func:`waveabsorb.robust.synthesis.damping_score` (the worst of ζ1/0.037, ζ2/0.01, ζ3/0.01 over
the five beams, plus a tenth of the mean ratio capped at 1) subject to every loop stable and the
nominal loop stable at every gain factor up to twice the gain (15 factors from 1 to 2: a loop
can lose and regain stability between them). Search: SciPy's ``differential_evolution`` (fixed seed,
workers=1), warm-started from the shipped controller (converted into this parametrization)
and, for larger orders, the same with extra sections near the identity, then Nelder–Mead.

    python benchmarks/design_direct_search.py [--orders=6,8] [--maxiter=200] [--popsize=10]
        [--seed=0] [--out=FILE.json] [--quick] [--start=RUN.json --spread=0.03]
        [--targets=0.037,0.01,0.01] [--single-probe]

``--start`` starts from a previous run's best (``--out``) of the same or a lower order (padded
with cancelling pole–zero pairs), ``--spread`` draws DE's population around the start
(Gaussian, that standard deviation in the parameters) instead of over the whole box.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import waveabsorb as wa
from waveabsorb.controllers.designed import load_controller
from waveabsorb.controllers.laws import low_pass
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.models import (
    GAIN_MARGIN_PROBE,
    ModelSet,
    evaluate_on_set,
    model_set,
)
from waveabsorb.robust.synthesis import DEFAULT_TARGETS, damping_score


def _arg(name, default):
    return next((a.split("=", 1)[1] for a in sys.argv if a.startswith(f"--{name}=")), default)


QUICK = "--quick" in sys.argv
ORDERS = tuple(int(o) for o in _arg("orders", "6,8").split(","))
MAXITER = int(_arg("maxiter", 5 if QUICK else 200))
POPSIZE = int(_arg("popsize", 4 if QUICK else 10))
SEED = int(_arg("seed", 0))
OUT = _arg("out", None)
TARGETS = tuple(float(t) for t in _arg("targets", ",".join(map(str, DEFAULT_TARGETS))).split(","))
START = _arg("start", None)
SPREAD = float(_arg("spread", 0.0))
DT = 0.01
RADIUS = 0.995
Z_REF = np.exp(1j * 2 * math.pi * 5.0 * DT)
PROBE_GAINS = np.geomspace(1.0, GAIN_MARGIN_PROBE, 16)[1:]
if "--single-probe" in sys.argv:  # as the first runs of docs/design.md §6 did: only at 2
    PROBE_GAINS = np.array([GAIN_MARGIN_PROBE])
ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "docs" / "controllers" / "fss_order6_max_damping.json"


def section_roots(c: float, h: float) -> np.ndarray:
    """The two roots of a section: ``c ± j|h|`` for h < 0, ``c ± h`` for h ≥ 0."""
    return np.array([c + 1j * h, c - 1j * h]) if h < 0 else np.array([c + h, c - h], complex)


def discrete_part(x: np.ndarray, order: int, sign: float):
    """``(zeros, poles, gain)`` of D(z) from ``x = [log10|k|, pole sections…, zero sections…]``."""
    n = order // 2
    poles = np.concatenate([section_roots(*x[1 + 2 * i : 3 + 2 * i]) for i in range(n)])
    zeros = np.concatenate([section_roots(*x[1 + 2 * (n + i) : 3 + 2 * (n + i)]) for i in range(n)])
    scale = np.prod(np.abs(Z_REF - poles)) / np.prod(np.abs(Z_REF - zeros))
    return zeros, poles, sign * 10.0 ** x[0] * scale


def admissible(zeros: np.ndarray, poles: np.ndarray) -> bool:
    """Poles of modulus ≤ RADIUS, real roots positive (a matched image), no root at 0 or 1."""
    real = np.concatenate([r[np.abs(r.imag) < 1e-12] for r in (zeros, poles)]).real
    return (
        bool(np.all(np.abs(poles) <= RADIUS))
        and bool(np.all(real > 1e-3))
        and bool(np.all(np.abs(zeros) > 1e-3))
        and bool(np.all(np.abs(zeros - 1.0) > 1e-9))
    )


def continuous_controller(zeros: np.ndarray, poles: np.ndarray, gain: float) -> Zpk:
    """The continuous C(s) = C_d(s)·F(s) whose matched image at DT is D(z)·F_d(z)."""
    from waveabsorb.controllers.discretize import matched

    def log_roots(r):
        s = np.log(r.astype(complex)) / DT
        s[np.abs(r.imag) < 1e-12] = s[np.abs(r.imag) < 1e-12].real  # real roots stay real
        return s

    unit = Zpk(log_roots(zeros), log_roots(poles), 1.0)
    k = gain / matched(unit, DT).gain
    return Zpk(unit.zeros, unit.poles, float(k)) * low_pass(30.0)


def from_shipped(order: int) -> tuple[np.ndarray, float]:
    """The shipped controller's designed part in this parametrization (+ identity sections)."""
    from waveabsorb.controllers.discretize import matched

    doc = json.loads(SHIPPED.read_text())["designed_part"]
    cz = np.array([complex(*z) for z in doc["zeros_rad_s"]])
    cp = np.array([complex(*p) for p in doc["poles_rad_s"]])
    d = matched(Zpk(cz, cp, doc["gain"]), DT)

    def sections(roots):
        roots = list(roots)
        out = []
        cplx = [r for r in roots if r.imag > 1e-12]
        real = sorted(r.real for r in roots if abs(r.imag) <= 1e-12)
        for r in cplx:
            out += [r.real, -r.imag]
        for a, b in zip(real[::2], real[1::2], strict=True):
            out += [(a + b) / 2, (a - b) / 2 if a > b else (b - a) / 2]
        return out

    zs, ps = sections(d.zeros), sections(d.poles)
    extra = (order - 6) // 2  # pole–zero pairs that cancel: a neutral start
    for i in range(extra):
        ps += [0.5, 0.1 + 0.05 * i]
        zs += [0.5, 0.1 + 0.05 * i]
    n = order // 2
    x = np.zeros(1 + 4 * n)
    x[1 : 1 + 2 * n] = ps
    x[1 + 2 * n :] = zs
    *_, unit = discrete_part(np.concatenate([[0.0], x[1:]]), order, 1.0)
    x[0] = math.log10(abs(d.gain / unit))
    return x, float(np.sign(d.gain))


def make_objective(models: ModelSet, order: int, sign: float, count: list):
    nominal = ModelSet(models.names, models.values[:1], models.plants[:1], models.dt,
                       models.elastic_frequencies_hz)  # fmt: skip

    def objective(x: np.ndarray) -> float:
        count[0] += 1
        zeros, poles, gain = discrete_part(x, order, sign)
        if not admissible(zeros, poles):
            return 5.0
        try:
            c = continuous_controller(zeros, poles, gain)
            at_one = evaluate_on_set(models, c, 3, margins=False)
            if not at_one.all_stable:
                return damping_score(at_one, TARGETS, False)
            # Stable all the way to twice the gain, not only at 2: a loop can lose and regain
            # stability in between, and the search finds such loops if only 2 is probed.
            probe = evaluate_on_set(nominal, c, 3, gains=PROBE_GAINS)
        except (ValueError, np.linalg.LinAlgError):
            return 10.0
        return damping_score(at_one, TARGETS, all(bool(p.stable[0]) for p in probe))

    return objective


def bounds_for(x0: np.ndarray, order: int) -> list[tuple[float, float]]:
    n = order // 2
    b = [(x0[0] - 3.0, x0[0] + 3.0)]
    b += [(-RADIUS, RADIUS), (-RADIUS, RADIUS)] * n  # poles
    b += [(-3.0, 3.0), (-3.0, 3.0)] * n  # zeros: anywhere (|z| > 1 allowed)
    return [(min(lo, v), max(hi, v)) for (lo, hi), v in zip(b, x0, strict=True)]


def search(models: ModelSet, order: int) -> dict:
    from scipy.optimize import differential_evolution, minimize

    x0, sign = from_shipped(order)
    if START is not None:  # a previous run's result (same order, or padded with neutral pairs)
        previous = json.loads(Path(START).read_text())["runs"]
        run = max((r for r in previous if r["order"] <= order), key=lambda r: r["value"])
        x0 = np.asarray(run["parameters"], dtype=float)
        sign = run["sign"]
        n_old = run["order"] // 2
        pad = [[0.5, 0.1 + 0.05 * i] for i in range((order - run["order"]) // 2)]
        poles = [*x0[1 : 1 + 2 * n_old], *np.ravel(pad)]
        zeros = [*x0[1 + 2 * n_old :], *np.ravel(pad)]
        x0 = np.array([x0[0], *poles, *zeros])
    count = [0]
    objective = make_objective(models, order, sign, count)
    start = objective(x0)
    t0 = time.perf_counter()
    bounds = bounds_for(x0, order)
    init = "sobol"
    if SPREAD > 0:  # a population around the start (the start itself included)
        lo, hi = np.array(bounds).T
        rng = np.random.default_rng(SEED)
        size = POPSIZE * x0.size
        init = np.clip(x0 + SPREAD * rng.standard_normal((size, x0.size)), lo, hi)
        init[0] = x0
    result = differential_evolution(
        objective, bounds, x0=None if SPREAD > 0 else x0, seed=SEED, maxiter=MAXITER,
        popsize=POPSIZE, tol=1e-10, polish=False, updating="immediate", workers=1, init=init,
    )  # fmt: skip
    x, best = (result.x, float(result.fun)) if result.fun < start else (x0, start)
    polish = minimize(objective, x, method="Nelder-Mead",
                      options={"maxiter": 3000 if not QUICK else 100, "xatol": 1e-9,
                               "fatol": 1e-12, "adaptive": True})  # fmt: skip
    if polish.fun < best:
        x, best = polish.x, float(polish.fun)
    return report(models, order, sign, x, best, start, count[0], time.perf_counter() - t0)


def report(models, order, sign, x, best, start, evaluations, seconds) -> dict:
    zeros, poles, gain = discrete_part(x, order, sign)
    c = continuous_controller(zeros, poles, gain)
    e = evaluate_on_set(models, c, 3)
    ratio = e.damping_ratios / np.asarray(TARGETS)[None, :]
    return {
        "order": order,
        "seed": SEED,
        "targets": list(TARGETS),
        "spread": SPREAD,
        "value": -best,
        "start_value": -start,
        "worst_ratio": float(np.min(ratio)),
        "worst_damping": e.worst.tolist(),
        "damping_per_beam": e.damping_ratios.tolist(),
        "all_stable": e.all_stable,
        "gain_margin_db": float(e.gain_margin_db),
        "max_zero_modulus": float(np.max(np.abs(zeros))),
        "max_pole_modulus": float(np.max(np.abs(poles))),
        "evaluations": evaluations,
        "seconds": seconds,
        "parameters": np.asarray(x).tolist(),
        "sign": sign,
        "controller": {
            "zeros_rad_s": [[z.real, z.imag] for z in c.zeros],
            "poles_rad_s": [[p.real, p.imag] for p in c.poles],
            "gain": c.gain,
        },
    }


def main() -> None:
    models = model_set(wa.fss(), None, DT)
    shipped = load_controller(SHIPPED).zpk
    e = evaluate_on_set(models, shipped, 3)
    print(json.dumps({"shipped_worst_damping": e.worst.tolist(),
                      "shipped_gain_margin_db": e.gain_margin_db}), file=sys.stderr)  # fmt: skip
    runs = []
    for order in ORDERS:
        run = search(models, order)
        runs.append(run)
        brief = {k: run[k] for k in ("order", "value", "worst_damping", "gain_margin_db",
                                     "max_zero_modulus", "evaluations", "seconds")}  # fmt: skip
        print(json.dumps(brief), file=sys.stderr)
    best = max(runs, key=lambda r: r["value"])
    out = {"runs": runs, "best_order": best["order"]}
    if OUT is not None:
        Path(OUT).write_text(json.dumps(out, indent=1))
    print(json.dumps({k: best[k] for k in ("order", "worst_damping", "gain_margin_db")}))


if __name__ == "__main__":
    main()
