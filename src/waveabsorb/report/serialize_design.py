"""JSON of a controller design (``waveabsorb design`` with its design options) and of the
controller file ``controller.json`` it writes (read back by
:mod:`waveabsorb.controllers.designed`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from waveabsorb.controllers.design_plant import DesignPlant, text_sha256
from waveabsorb.controllers.designed import FORMAT, VERSION, roots_to_json
from waveabsorb.controllers.zpk import Zpk

Document = dict[str, Any]


def _number(value: float) -> float | None:
    """A finite float, or None (JSON has no inf/NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


def zpk_document(zpk: Zpk) -> Document:
    """Zeros and poles as ``[re, im]`` pairs (rad/s), the leading gain."""
    return {
        "zeros_rad_s": roots_to_json(zpk.zeros),
        "poles_rad_s": roots_to_json(zpk.poles),
        "gain": float(zpk.gain),
    }


def _weight(weight) -> Document | None:
    if weight is None:
        return None
    return {"gain": weight.gain, "zero_rad_s": weight.zero_rad_s, "pole_rad_s": weight.pole_rad_s}


def predicted_document(design) -> Document:
    """``predicted``: the nominal loop (mode 1, gain margin) and stability over the set and
    its check grid."""
    evaluation = design.evaluation
    nominal = evaluation.damping_ratios[0]
    return {
        "stable": design.predicted_stable,
        "mode1_damping": _number(nominal[0]),
        "gain_margin_db": _number(evaluation.gain_margin_db),
    }


def _unit(name: str) -> str:
    name = name.split("[", 1)[0]  # a modal model's frequency_hz[3]: its base name's unit
    for suffix, unit in (("_db", "dB"), ("_pa", "Pa"), ("_kg_m2", "kg·m²"), ("_kg_m", "kg/m"),
                         ("_kg", "kg"), ("_m4", "m⁴"), ("_hz", "Hz"), ("_s", "s"),
                         ("_m", "m")):  # fmt: skip
        if name.endswith(suffix):
            return unit
    return ""


_KINDS = {"delay_s": "computation delay", "ts_s": "clock (plant sampled at T′, controller "
          "coefficients of T)", "loop_gain_db": "loop gain (sensor × actuator error)"}  # fmt: skip


def dimensions_document(models) -> list[Document]:
    """The set's dimensions: each parameter, what it is, its range over the set's corners."""
    corners = models.values[1 : 1 + 2 ** len(models.names)]
    return [
        {"name": name, "kind": _KINDS.get(name, "modal" if not models.fe_dof else "beam"),
         "unit": _unit(name),
         "low": float(corners[:, j].min()), "high": float(corners[:, j].max()),
         "nominal": float(models.values[0, j])}
        for j, name in enumerate(models.names)
    ]  # fmt: skip


def modes_document(models) -> Document:
    """How many modes the set's loops keep, and whether any is truncated."""
    kept, dof = models.modes_retained, models.fe_dof
    if not dof:  # a modal model's loops: its modes, as given
        note = (f"every loop keeps all {kept} modes of the modal model, as given (modes it "
                "leaves out are not in the loop: it has no residual term)")  # fmt: skip
    elif kept >= dof:
        note = (f"every loop keeps all {kept} modes of the finite-element model ({dof} degrees "
                "of freedom, the rigid rotation included): no mode is truncated, so no "
                "residual term")  # fmt: skip
    else:
        note = (f"the loops keep {kept} of the finite-element model's {dof} modes "
                "(experiment.rig.MAX_RIG_MODES), without a residual term")  # fmt: skip
    return {"retained": kept, "fe_degrees_of_freedom": dof, "note": note}


def set_document(design) -> Document:
    """The model set: its dimensions, the controller's damping and gain margin on each of its
    loops (each at its own T′, delay and gain factor), the worst ζ per mode and the least
    margin."""
    models, evaluation = design.models, design.evaluation
    margins = evaluation.gain_margins_db
    db = 20.0 * np.log10(models.loop_gains)
    return {
        "parameters": list(models.names),
        "dimensions": dimensions_document(models),
        "models": [
            {
                **{name: float(v) for name, v in zip(models.names, row, strict=True)},
                "sample_period_s": float(models.periods[i]),
                "delay_s": float(models.delays[i]),
                "loop_gain_db": float(db[i]),
                "stable": bool(evaluation.stable[i]),
                "damping_ratios": [_number(z) for z in evaluation.damping_ratios[i]],
                "gain_margin_db": None if margins is None else _number(margins[i]),
            }
            for i, row in enumerate(models.values)
        ],
        "worst_damping_ratios": [_number(z) for z in evaluation.worst],
        "targets": list(design.spec.targets),
        "min_gain_margin_db": _number(evaluation.min_gain_margin_db),
        "gain_margin_db_required": design.spec.gain_margin_db,
        "modes": modes_document(models),
    }


def grid_document(design) -> Document | None:
    """The check grid over the set's box: its size and the controller's worst on it."""
    check, evaluation = design.check, design.check_evaluation
    if check is None:
        return None
    return {
        "parameters": list(check.names),
        "points_per_parameter": round(check.n_models ** (1.0 / len(check.names))),
        "loops": check.n_models,
        "all_stable": evaluation.all_stable,
        "unstable_loops": int(np.count_nonzero(~evaluation.stable)),
        "max_spectral_radius": _number(np.max(evaluation.spectral_radius)),
        "worst_damping_ratios": [_number(z) for z in np.nanmin(evaluation.damping_ratios, 0)],
        "min_gain_margin_db": _number(evaluation.min_gain_margin_db),
        "loops_below_gain_margin": _below(evaluation.gain_margins_db, design.spec.gain_margin_db),
        "box_search": _box_worst(design),
    }


def _below(margins, required_db: float) -> int | None:
    """Loops whose gain margin is below ``required_db`` (or unstable), or ``None``."""
    if margins is None:
        return None
    margins = np.asarray(margins, dtype=float)
    return int(np.count_nonzero(np.isnan(margins) | (margins < required_db - 1e-9)))


def _box_worst(design) -> Document | None:
    """The refinement's check of the whole box (grid and local searches), if it ran."""
    refinement = None if design.search is None else design.search.refinement
    worst = None if refinement is None else refinement.worst
    if worst is None:
        return None
    return {
        "loops_closed": worst.loops,
        "worst_ratio": _number(worst.ratio),
        "worst_at": {n: float(v) for n, v in zip(design.check.names, worst.row, strict=True)},
        "max_other_radius": _number(worst.other_radius),
    }


PLANT_DESCRIPTION = (
    "the loop the design set was built from: the config's beam on the experiment's hub "
    "([experiment.hub]; a hub root as it is), every mode, actuator to sensor, exact ZOH at "
    "loop.ts_s; commands given this file without a config analyse it"
)
MODAL_PLANT_DESCRIPTION = (
    "the loop the design set was built from: the config's modal model ([modal]), every mode, "
    "its first input driven from its first output, exact ZOH at loop.ts_s; commands given "
    "this file without a config analyse it"
)


def design_plant(
    design, config_toml: str, source: str, name: str, mount: str = "hub"
) -> DesignPlant:
    """The plant of a design (:mod:`waveabsorb.controllers.design_plant`): the config it read
    (``config_toml``, from ``source``), the beam's (or modal model's) ``name``, how the set
    holds it (``mount``) and the set's nominal loop."""
    return DesignPlant(
        name=name, mount=mount, source=source, config_toml=config_toml,
        sha256=text_sha256(config_toml), ts_s=float(design.models.dt),
        modes=int(design.models.plants[0].n_modes),
        delay_s=float(design.models.delays[0]),  # the nominal member's computation delay
    )  # fmt: skip


def card_document(card) -> Document | None:
    """The robustness card (:mod:`waveabsorb.robust.card`): per axis the stable interval
    around nominal over the set's loops; ``None`` without one."""
    if card is None:
        return None
    return {
        "set_parameters": list(card.set_names),
        "set_loops": int(1 if card.set_values is None else len(card.set_values)),
        "dt_s": card.dt,
        "limits": [
            {"name": a.name, "nominal": a.nominal, "low": a.low, "high": a.high,
             "searched": list(a.searched), "bounded_low": a.bounded_low,
             "bounded_high": a.bounded_high}
            for a in card.limits
        ],
    }  # fmt: skip


def controller_document(design, plant: DesignPlant | None = None, card=None) -> Document:
    """The file ``controller.json``: the implemented controller, its design record, (if
    given) the plant it was designed for, and its robustness card."""
    spec = design.spec
    a, b, c, d = design.controller.state_space()
    record = {
        "format": FORMAT,
        "version": VERSION,
        "law": "designed",
        "convention": "M = -C(s) theta (N·m/rad), continuous; sampled loops use matched "
        "pole-zero at their T",
        "controller": zpk_document(design.controller),
        "state_space": {
            "a": np.asarray(a).tolist(),
            "b": np.asarray(b).tolist(),
            "c": np.asarray(c).tolist(),
            "d": np.asarray(d).tolist(),
        },
        "designed_part": zpk_document(design.designed_part),
        "fixed_part": {
            "filter_cutoff_rad_s": spec.filter_cutoff_rad_s,
            "ts_s": spec.ts_s,
            "delay_s": spec.delay_s,
            "zero_order_hold": "exact (1 - e^{-sT})/(sT)",
            "filter": "digital, matched pole-zero at ts_s (in the controller above)",
        },
        "design": design_record(design),
        "set": set_document(design),
        "grid": grid_document(design),
        "predicted": predicted_document(design),
    }
    if card is not None:
        record["card"] = card_document(card)
    if plant is not None:
        # A modal design's plant is no beam on a hub: its reader is told what it is.
        modal = plant.mount == "modal"
        record["plant"] = plant.document(MODAL_PLANT_DESCRIPTION if modal else PLANT_DESCRIPTION)
    return record


def design_record(design) -> Document:
    """The request and the steps' numbers (wave bound, fit, search)."""
    spec, fit, search = design.spec, design.fit, design.search
    return {
        "junction": design.wave.junction.name,
        "sensor_offset_m": spec.sensor_offset_m,
        "frequency_min_hz": spec.fmin_hz,
        "frequency_max_hz": spec.fmax_hz,
        "points": spec.points,
        "weights": {"reflected": _weight(spec.reflected), "effort": _weight(spec.effort)},
        "sigma_bound": design.wave.sigma_max,
        "sigma_fit": design.fit_sigma_max,
        "fit_method": fit.method,
        "fit_order": spec.order,
        "fit_max_relative_error": fit.max_relative_error,
        "fit_rms_relative_error": fit.rms_relative_error,
        "fit_poles_in_lhp": fit.poles_in_lhp,
        "fit_zeros_in_lhp": fit.zeros_in_lhp,
        "root_band_rad_s": list(spec.root_band_rad_s),
        "search_root_band_rad_s": list(spec.search_root_band_rad_s),
        "objective": spec.objective,
        "search": None
        if search is None
        else {
            "optimizer": search.optimizer,
            "value": search.value,
            "start_value": search.start_value,
            "evaluations": search.evaluations,
            "seed": search.seed,
            "maxiter": spec.maxiter,
            "popsize": spec.popsize,
            "refine_runs": spec.refine_runs,
            "refine_rounds": spec.refine_rounds,
            "refinement": _refinement(search.refinement),
            "min_decay_per_s": spec.decay_per_s(design.models.elastic_frequencies_hz[0]),
        },
        "modes": spec.modes,
        "gain_margin_db_required": spec.gain_margin_db,
    }


def _refinement(refinement) -> dict | None:
    """The epigraph refinement's record (``None`` if it did not run)."""
    if refinement is None:
        return None
    result = refinement.search
    return {
        "optimizer": "scipy SLSQP (epigraph of the worst ratio, z-sections)",
        "order": result.order,
        "start_worst_ratio": _number(result.start_value),
        "worst_ratio": _number(result.value),
        "runs": result.restarts,
        "iterations": result.iterations,
        "evaluations": result.evaluations,
        "grid_rounds": refinement.rounds,
        "added_models": [
            {name: float(v) for name, v in zip(refinement.models.names, row, strict=True)}
            for row in refinement.added
        ],
        "z_sections": [float(v) for v in result.parameters],
        "sign": result.sign,
    }


def design_controller_document(design, files: list[str], card=None) -> Document:
    """``waveabsorb design`` with its design options: the record, the set, the predictions,
    the robustness card (``null`` without a search)."""
    return {
        "beam": None,
        **design_record(design),
        "controller": zpk_document(design.controller),
        "set": set_document(design),
        "grid": grid_document(design),
        "predicted": predicted_document(design),
        "card": card_document(card),
        "files": files,
    }
