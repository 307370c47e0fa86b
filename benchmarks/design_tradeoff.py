"""Issue 15's headline, measured: robust damping of the FSS band on the emulated experiment.

Model set: the hub loop (100 Hz, ZOH, 30 rad/s filter) for E × {0.85, 1.05} × tip mass ×
{0.9, 1.1} and the nominal. Three controller families, each reduced to points of the robust
trade-off (worst mode-1 ζ over the set against the worst of modes 2–3), only where every loop
of the set is stable and the nominal loop has a 6 dB gain margin (stable at twice the gain):

* √s+filter at gain factors g (the thesis' law);
* the weighted wave design (filter, ZOH inside the minimization; order-4 fit) at factors g;
* fixed-order controllers searched over the set (``--objective max-damping``) for a range of
  target ratios ζ1/ζ23, from the wave design.

Then the acceptance-target design (ζ1 0.037, ζ2,3 0.01) runs on the emulated experiment
(noise and quantization on) on every beam of the set, its mode-1 ζ identified from the decay.
Writes docs/images/design_tradeoff.png and prints the numbers (JSON) quoted in docs/design.md.

    python benchmarks/design_tradeoff.py [--quick] [--order=4] [--maxiter=60] [--ratios=1,3.7]
        [--no-figure] [--figure-from=RUN.json [--extra='RUN.json:LABEL;…']] [--fit-top=0.8]
        [--seed=0] [--refine-runs=0] [--reflect='FILE.json:LABEL;…']

``--extra`` files hold ``searched`` points (``worst_mode1``, ``worst_mode2``, ``worst_mode3``,
``all_stable``), as a run writes them; ``--reflect`` adds controller files to the |r(ω)| panel.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

import waveabsorb as wa
from waveabsorb.controllers.designed import DesignedController
from waveabsorb.controllers.laws import make_law
from waveabsorb.robust.models import GAIN_MARGIN_PROBE, discrete_controller, evaluate_on_set
from waveabsorb.robust.synthesis import DesignSpec, design_controller

QUICK = "--quick" in sys.argv
ORDER = int(next((a.split("=")[1] for a in sys.argv if a.startswith("--order=")), 4))
MAXITER = int(next((a.split("=")[1] for a in sys.argv if a.startswith("--maxiter=")), 60))
MAXITER = 5 if QUICK else MAXITER
RATIOS = next((a.split("=")[1] for a in sys.argv if a.startswith("--ratios=")), None)
FIT_TOP = float(next((a.split("=")[1] for a in sys.argv if a.startswith("--fit-top=")), 0.8))
SEED = int(next((a.split("=")[1] for a in sys.argv if a.startswith("--seed=")), 0))
# 0: the population search alone, as the table's "searched" rows of docs/design.md §6 were
# made (before the epigraph refinement); 12 is `waveabsorb design`'s default.
REFINE = int(next((a.split("=")[1] for a in sys.argv if a.startswith("--refine-runs=")), 0))
FROM = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--figure-from=")), None)
EXTRA = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--extra=")), None)
# controller files (FILE:LABEL;…) whose |r(ω)| the middle panel adds
REFLECT = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--reflect=")), None)
OUT = Path(__file__).resolve().parents[1] / "docs" / "images" / "design_tradeoff.png"
if "--no-figure" in sys.argv:
    OUT = None


def sweep(models, controller, gains):
    """Per gain: worst ζ1, worst min(ζ2, ζ3), all stable, nominal stable at 2g, nominal ζ1, ζ2."""
    at = evaluate_on_set(models, controller, 3, gains=gains)
    probe = evaluate_on_set(models, controller, 3, gains=GAIN_MARGIN_PROBE * np.asarray(gains))
    rows = []
    for g, e, p in zip(gains, at, probe, strict=True):
        rows.append(
            {
                "gain": float(g),
                "worst_mode1": float(e.worst[0]),
                "worst_mode23": float(min(e.worst[1], e.worst[2])),
                "all_stable": e.all_stable,
                "margin_6db": bool(p.stable[0]),
                "nominal_mode1": float(e.damping_ratios[0, 0]),
                "nominal_mode2": float(e.damping_ratios[0, 1]),
            }
        )
    return rows


def feasible(rows):
    return [r for r in rows if r["all_stable"] and r["margin_6db"]]


def reflection(junction, medium, omega, zd, dt):
    """|r(ω)| with the sampled controller as the junction sees it: C(e^{jωT})·ZOH(jω)."""
    from waveabsorb.waves.power import reflection_coefficient
    from waveabsorb.waves.weighted import FixedPart

    values = zd.frequency_response(omega) * FixedPart(ts_s=dt).response(1j * omega)
    return np.abs(reflection_coefficient(junction, medium, omega, lambda s: values))


def redraw() -> None:
    """The figure again from a saved run (``--figure-from=RUN.json``), with another run's
    searched points (``--extra=RUN.json``, e.g. another order) added."""
    from waveabsorb.controllers.zpk import Zpk

    results = json.loads(Path(FROM).read_text())
    base = design_controller(wa.fss(), DesignSpec())
    spec = results["acceptance_design"]
    acceptance = Zpk([complex(*z) for z in spec["zeros_rad_s"]],
                     [complex(*p) for p in spec["poles_rad_s"]], spec["gain"])  # fmt: skip
    extra = []  # "FILE:LABEL;FILE:LABEL"
    for item in [] if EXTRA is None else EXTRA.split(";"):
        path, _, label = item.partition(":")
        extra.append((json.loads(Path(path).read_text()), label or path))
    figure(results, base, acceptance, base.models, extra)


def main() -> None:
    if FROM is not None:
        redraw()
        return
    t0 = time.perf_counter()
    beam = wa.fss()
    base = design_controller(beam, DesignSpec())
    models = base.models
    gains = np.geomspace(0.05, 12.0, 80 if not QUICK else 20)
    sqrt_filter = make_law(beam, "sqrt-filter").rational
    results = {"sqrt_filter": sweep(models, sqrt_filter, gains)}
    results["wave_design"] = sweep(models, base.controller, gains)
    ratios = (1.0, 2.0, 3.7, 8.0, 20.0, 80.0) if not QUICK else (3.7,)
    if RATIOS is not None:
        ratios = tuple(float(r) for r in RATIOS.split(","))
    searched = []
    acceptance = None
    previous = None  # each search starts from the last one's result: a continuation
    for ratio in ratios:
        spec = DesignSpec(
            objective="max-damping", targets=(0.01 * ratio, 0.01, 0.01),
            maxiter=MAXITER, popsize=12 if not QUICK else 5, seed=SEED, order=ORDER,
            fit_root_top=FIT_TOP, refine_runs=REFINE,
        )  # fmt: skip
        d = design_controller(beam, spec, start=previous)
        previous = d.search.parameters
        worst = d.evaluation.worst
        point = {
            "target_ratio": ratio,
            "worst_mode1": float(worst[0]),
            "worst_mode2": float(worst[1]),
            "worst_mode3": float(worst[2]),
            "all_stable": d.evaluation.all_stable,
            "gain_margin_db": float(d.evaluation.gain_margin_db),
            "evaluations": d.search.evaluations,
            "value": d.search.value,
        }
        searched.append(point)
        if ratio == 3.7:
            acceptance = d
        print(json.dumps(point), file=sys.stderr)
    results["searched"] = searched
    # The acceptance design on the emulated experiment, every beam of the set.
    from waveabsorb.robust.models import _beam_with

    designed = DesignedController(acceptance.controller, "acceptance design")
    emulated = []
    for row in models.values:
        b = _beam_with(beam, models.names, row)
        run = wa.run_experiment(b, seed=0, designed=designed)
        rows = {r.law: r for r in run.initial_condition.rows}
        emulated.append(
            {
                **{n: float(v) for n, v in zip(models.names, row, strict=True)},
                "designed_identified_mode1": rows["designed"].damping_ratio,
                "designed_mode2_growing": rows["designed"].mode2_growing,
                "sqrt_filter_identified_mode1": rows["sqrt-filter"].damping_ratio,
            }
        )
    results["emulated"] = emulated
    results["acceptance_design"] = {
        "zeros_rad_s": [[z.real, z.imag] for z in acceptance.controller.zeros],
        "poles_rad_s": [[p.real, p.imag] for p in acceptance.controller.poles],
        "gain": acceptance.controller.gain,
        "worst": acceptance.evaluation.worst.tolist(),
        "gain_margin_db": acceptance.evaluation.gain_margin_db,
        "search_parameters": acceptance.search.parameters.tolist(),
        "order": ORDER,
        "fit_root_top": FIT_TOP,
    }
    if OUT is not None:
        figure(results, base, acceptance.controller, models)
    results["seconds"] = time.perf_counter() - t0
    print(json.dumps(results, indent=1, default=float))


def _reflect_files() -> list:
    from waveabsorb.controllers.designed import load_controller

    out = []
    for item in [] if REFLECT is None else REFLECT.split(";"):
        path, _, label = item.partition(":")
        out.append((label or path, load_controller(path).zpk))
    return out


def figure(results, base, acceptance, models, extra=None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from waveabsorb.waves.basis import WaveMedium

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    ax = axes[0]
    for key, label, color in (
        ("sqrt_filter", "√s+filter", "C0"),
        ("wave_design", "wave design", "C1"),
    ):
        rows = results[key]
        g = [r["gain"] for r in rows]
        m1 = [r["nominal_mode1"] if r["all_stable"] else np.nan for r in rows]
        m2 = [r["nominal_mode2"] if r["all_stable"] else np.nan for r in rows]
        ax.semilogx(g, m1, color=color, label=f"{label}, mode 1")
        ax.semilogx(g, m2, color=color, ls="--", label=f"{label}, mode 2")
    ax.axhline(0.0036, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("gain factor (1 = as designed)")
    ax.set_ylabel("ζ (nominal FSS hub loop, 100 Hz)")
    ax.set_title("Damping vs gain (stable on the whole set)")
    ax.legend(fontsize=8)
    ax = axes[1]
    beam = wa.fss()
    junction = base.wave.junction
    medium = WaveMedium.from_beam(beam)
    omega = 2 * np.pi * np.geomspace(0.1, 49.0, 300)
    from waveabsorb.experiment.rig import build_rig

    sqrt_gain = build_rig(beam).gains["sqrt-filter"]  # the experiment's (6 dB) gain
    for label, c in (
        (f"√s+filter × {sqrt_gain:.3g}", make_law(beam, "sqrt-filter").rational * sqrt_gain),
        ("wave design × 1", base.controller),
        ("searched (ζ targets 0.037/0.01)", acceptance),
        *_reflect_files(),
    ):
        r = reflection(junction, medium, omega, discrete_controller(c, models.dt), models.dt)
        ax.semilogx(omega / (2 * np.pi), r, label=label)
    ax.axhline(1 / np.sqrt(2), color="grey", lw=0.8, ls=":")
    ax.set_xlabel("frequency (Hz)")
    ax.set_yscale("log")
    ax.set_ylabel("|r(ω)| (power-wave reflection; > 1: the junction feeds the waves)")
    ax.set_title("Reflected wave, sampled controller with its hold")
    ax.legend(fontsize=8)
    ax = axes[2]
    for key, label, marker in (("sqrt_filter", "√s+filter, gain sweep", "o"),
                               ("wave_design", "wave design, gain sweep", "s")):  # fmt: skip
        rows = feasible(results[key])
        ax.plot([r["worst_mode1"] for r in rows], [r["worst_mode23"] for r in rows], marker,
                ms=3, label=label)  # fmt: skip
    pts = [p for p in results["searched"] if p["all_stable"]]
    ax.plot([p["worst_mode1"] for p in pts], [min(p["worst_mode2"], p["worst_mode3"]) for p in pts],
            "k^", label=f"fixed order {ORDER}, searched over the set")  # fmt: skip
    for (run, label), marker in zip(extra or [], ("rv", "gD", "m<"), strict=False):
        pts = [p for p in run["searched"] if p["all_stable"]]
        ax.plot([p["worst_mode1"] for p in pts],
                [min(p["worst_mode2"], p["worst_mode3"]) for p in pts], marker,
                label=label)  # fmt: skip
    ax.axvline(0.037, color="red", lw=0.8)
    ax.axhline(0.01, color="red", lw=0.8)
    ax.axhline(0.0036, color="grey", lw=0.8, ls=":")
    ax.set_xscale("log")
    top = max(
        float(np.nanmax(line.get_ydata())) for line in ax.lines if line.get_linestyle() == "None"
    )
    ax.set_ylim(top=1.45 * top)  # room for the legend above the points
    ax.set_xlabel("worst mode-1 ζ over the set")
    ax.set_ylabel("worst ζ of modes 2–3 over the set")
    ax.set_title("Robust trade-off (6 dB nominal margin); red: target")
    ax.legend(fontsize=8)
    fig.tight_layout()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=110)


if __name__ == "__main__":
    main()
