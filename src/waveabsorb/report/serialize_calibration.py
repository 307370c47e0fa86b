"""JSON documents of ``waveabsorb frf`` and ``waveabsorb calibrate`` (conventions of
:mod:`waveabsorb.report.serialize`: units in the key names, non-finite numbers as null)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.report.serialize import Document, jsonable

if TYPE_CHECKING:
    from waveabsorb.calibrate.fit import Calibration
    from waveabsorb.experiment.frf import FrfEstimate


def frf_document(file: str, estimate: FrfEstimate, figures: list[str]) -> Document:
    """``waveabsorb frf``: the modal fit, the coherence, and H1 on the Welch grid."""
    return {
        "file": file,
        "input": estimate.input_name,
        "output": estimate.output_name,
        "sample_rate_hz": estimate.sample_rate_hz,
        "segment_s": estimate.segment_s,
        "segments": estimate.segments,
        "band_hz": list(estimate.band_hz),
        "modes": jsonable(estimate.modes),
        "mean_coherence_in_band": estimate.mean_coherence_in_band,
        "fit_relative_error": estimate.fit_relative_error,
        "residual_constant": estimate.model.constant,
        "residual_mass_line": estimate.model.mass_line,
        "stability": jsonable(estimate.stability),
        "frequency_hz": estimate.frequency_hz,
        "h1_real": estimate.h1.real,
        "h1_imag": estimate.h1.imag,
        "coherence": estimate.coherence,
        "figures": figures,
    }


def calibration_document(result: Calibration, updated_config: str | None) -> Document:
    """``waveabsorb calibrate``: parameters with standard errors, correlation, identifiability,
    measured against model modes, the updated config's path and ``vary`` specs for robust."""
    names = [p.name for p in result.parameters]
    return {
        "parameters": {
            # A parameter the data cannot separate has no value worth reporting (it is
            # wherever the optimizer stopped along the unseen direction).
            p.name: {
                "value": p.value if p.determined else None,
                "standard_error": p.standard_error if p.determined else None,
                "start": p.start,
                "relative_change": p.value / p.start - 1.0 if p.start else None,
                "lower_bound": p.lower,
                "upper_bound": p.upper,
            }
            for p in result.parameters
        },
        "correlation": {
            a: {b: float(result.correlation[i, j]) for j, b in enumerate(names)}
            for i, a in enumerate(names)
        },
        "identifiable": result.identifiable,
        "identifiability_reason": result.reason,
        "condition_number": result.condition_number,
        "singular_values": np.asarray(result.singular_values),
        "unseparated": [list(group) for group in result.unseparated],
        "at_bounds": list(result.at_bounds),
        "error_scale": result.error_scale,
        "residual_variance": result.residual_variance,
        "modes": [
            {
                "mode": row.mode,
                "measured_hz": row.measured_hz,
                "model_hz": row.model_hz,
                "residual": row.residual,
                "weight": row.weight,
                "model_mode": row.model_mode,
                "mac": row.mac,
            }
            for row in result.modes
        ],
        "damping": jsonable(result.damping),
        "model": result.model,
        "cost": result.cost,
        "evaluations": result.evaluations,
        "success": result.success,
        "vary": list(result.vary_specs()),
        "updated_config": updated_config,
    }


def study_toml(study, comment: str) -> str:
    """A config file (TOML) of a whole study, every value explicit, headed by ``comment``.

    Floats are written by ``repr`` (tomli-w), so reading the file back gives the same
    numbers bit for bit."""
    import tomli_w

    data = study.model_dump(exclude_none=True, mode="json")
    lines = "".join(f"# {line}\n" for line in comment.splitlines())
    return lines + "\n" + tomli_w.dumps(data)
