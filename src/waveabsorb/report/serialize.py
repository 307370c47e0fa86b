"""Every command's machine-readable output, in one place: typed results → JSON documents.

The lower layers return frozen dataclasses and know nothing of JSON; this module decides
what each command's document holds and how it is named. Conventions: every number carries
its unit in its key (``frequency_hz``, ``gain_margin_db``); NumPy scalars and arrays become
Python numbers and lists; a non-finite number (an undefined quantity, e.g. the steady
amplitude of an unstable loop) becomes ``null``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.beam.modal import ModalModel
    from waveabsorb.controllers.fractional import ApproximationComparison
    from waveabsorb.experiment.identify import DecayEstimate
    from waveabsorb.experiment.runs import ExperimentResult
    from waveabsorb.export.targets import ExportedController
    from waveabsorb.loop.poles import ModeDamping
    from waveabsorb.loop.setup import LoopSettings
    from waveabsorb.loop.study import LoopStudy
    from waveabsorb.loop.truncation import TruncationReport
    from waveabsorb.report.main_job import MainJob
    from waveabsorb.robust.campaign import RobustSummary
    from waveabsorb.simulate.responses import ForcedResponse
    from waveabsorb.waves.summary import RootDesign

Document = dict[str, Any]


def jsonable(value: Any) -> Any:
    """A JSON-clean copy: dataclasses to dicts (by field), NumPy to Python, non-finite to
    ``None``."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(document: Document, *, ensure_ascii: bool = True) -> str:
    """The document as indented JSON text with a final newline.

    With ``ensure_ascii`` (the default, the command line's output) every non-ASCII
    character is written as a backslash-u escape (``§`` as ``\\u00a7``), which any terminal
    or pipe shows; without it (the HTML report's appendix and the report files, UTF-8 text)
    it is written as itself. Both parse to the same document.
    """
    return json.dumps(jsonable(document), indent=2, ensure_ascii=ensure_ascii) + "\n"


# Beam and design --------------------------------------------------------------------------


def modes_document(beam: Beam, modal: ModalModel, shapes: bool) -> Document:
    """``waveabsorb modes``: natural frequencies and, with ``shapes``, mass-normalized shapes."""
    document: Document = {"beam": beam.name, "frequencies_hz": modal.frequencies_hz}
    if shapes:
        displacement, rotation = modal.node_shapes()
        document["node_positions_m"] = beam.node_positions_m
        document["mode_shapes"] = [
            {
                "mode": i + 1,
                "displacement_m_per_sqrt_kg": displacement[:, i],
                "rotation_rad_per_sqrt_kg": rotation[:, i],
            }
            for i in range(modal.n_modes)
        ]
    return document


def design_document(design: RootDesign) -> Document:
    """``waveabsorb design``: every field of the root design."""
    return jsonable(design)


def approximation_document(
    alpha: float, band_rad_s: tuple[float, float], rows: tuple[ApproximationComparison, ...]
) -> Document:
    """``waveabsorb approximation``: worst errors of each approximation over the band."""
    return {
        "alpha": alpha,
        "band_rad_s": list(band_rad_s),
        "approximations": [
            {
                "approximation": row.name,
                "order": row.order,
                "max_magnitude_error_db": row.error.max_magnitude_error_db,
                "max_phase_error_deg": row.error.max_phase_error_deg,
            }
            for row in rows
        ],
    }


# Loops ------------------------------------------------------------------------------------


def mode_document(mode: ModeDamping) -> Document:
    """One mode of a closed loop (its complex pole is left out: JSON has no complex)."""
    return {
        "mode": mode.mode,
        "frequency_hz": mode.frequency_hz,
        "damping_ratio": mode.damping_ratio,
        "open_loop_frequency_hz": mode.open_loop_frequency_hz,
        "open_loop_damping_ratio": mode.open_loop_damping_ratio,
    }


def pairs_document(settings, paired) -> Document:
    """``waveabsorb loop --pairs N``: the decentralized loop's pairs, verdict and poles per
    mode (a MIMO loop has no single gain or phase margin: none is reported)."""
    analysis = paired.analysis
    discretization = None if settings.dt is None else settings.plant_discretization
    return {
        "law": settings.law, "gain": settings.gain, "convention": settings.convention,
        "ts_s": settings.dt, "delay_s": settings.delay_s,
        "plant_discretization": discretization,
        "pairs": [{"input": i, "output": o} for i, o in paired.pairs],
        "stable": analysis.stable, "unstable": list(analysis.unstable),
        "spectral_radius": analysis.spectral_radius,
        "modes": [mode_document(m) for m in analysis.modes],
    }  # fmt: skip


def loop_document(study: LoopStudy) -> Document:
    """``waveabsorb loop``: poles per mode, verdict, margins and the optional sweep."""
    settings, setup, analysis, margin = study.settings, study.setup, study.analysis, study.margins
    discretization = None
    if settings.dt is not None:
        thesis = settings.convention == "thesis"
        discretization = "tustin" if thesis else settings.plant_discretization
    document: Document = {
        "law": settings.law,
        "gain": settings.gain,
        "convention": settings.convention,
        "ts_s": settings.dt,
        "delay_s": settings.delay_s,
        "plant_discretization": discretization,
        "kappa_nm_s05_per_rad": setup.law.kappa_nm_s05_per_rad if setup.law else None,
        "controller_order": setup.unit_controller.order,
        "stable": analysis.stable,
        "unstable": list(analysis.unstable),
        "rigid_modes": list(analysis.rigid_modes),
        "spectral_radius": analysis.spectral_radius,
        "modes": [mode_document(m) for m in analysis.modes],
        "gain_margin_db": margin.gain_margin_db,
        "phase_margin_deg": margin.phase_margin_deg,
        "phase_crossover_rad_s": margin.phase_crossover_rad_s,
        "gain_crossover_rad_s": margin.gain_crossover_rad_s,
    }
    if settings.dt is not None:
        document["modes_above_nyquist"] = setup.modes_above_nyquist
    sweep = study.sweep
    if sweep is not None:
        document["sweep"] = [
            {"gain": g, "stable": s, "damping_ratios": d}
            for g, s, d in zip(sweep.gains, sweep.stable, sweep.damping_ratios, strict=True)
        ]
        document["max_stable_gain"] = sweep.max_stable_gain
        document["max_stable_mode1_damping"] = sweep.max_stable_mode1_damping
        document["all_sweep_gains_stable"] = sweep.all_stable
    return document


def forced_document(response: ForcedResponse) -> Document:
    """The scalar summary of a forced response (the time series go to CSV)."""
    return {
        "stable": response.stable,
        "spectral_radius": response.spectral_radius,
        "disturbance_hz": response.frequency_hz,
        "amplitude_open_rad": response.amplitude_open_rad,
        "amplitude_closed_rad": response.amplitude_closed_rad,
        "reduction_db": response.reduction_db,
        "peak_open_rad": response.peak_open_rad,
        "peak_closed_rad": response.peak_closed_rad,
        "peak_moment_nm": response.peak_moment_nm,
    }


def simulate_document(settings: LoopSettings, response: ForcedResponse) -> Document:
    """``waveabsorb simulate``: the loop's law, gain and sampling with the forced response."""
    return {"law": settings.law, "gain": settings.gain, "ts_s": settings.dt,
            "delay_s": settings.delay_s} | forced_document(response)  # fmt: skip


UNIT_SUFFIXES = {"N·m": "nm", "N": "n", "V": "v", "rad": "rad", "m": "m", "rad/s": "rad_s",
                 "m/s": "m_s"}  # fmt: skip
"""The key suffix of each modal-model unit (:mod:`waveabsorb.modal.description`)."""


def relabelled(document: Document, input_unit: str, output_unit: str) -> Document:
    """``document`` with the beam's unit suffixes (``_nm`` of a moment, ``_rad`` of θ) made
    a modal model's input and output units' (``_n``, ``_m``, …): the keys carry the unit."""

    def key(name: str) -> str:
        for beam_unit, unit in (("_nm", input_unit), ("_rad", output_unit)):
            if name.endswith(beam_unit):
                return name.removesuffix(beam_unit) + "_" + UNIT_SUFFIXES[unit]
        return name

    return {key(name): value for name, value in document.items()}


def forced_csv(response: ForcedResponse, units: tuple[str, str] = ("N·m", "rad")) -> str:
    """The forced response's time series as CSV text (SI units in the header: the beam's,
    or a modal model's ``units``, input and output)."""
    import numpy as np

    names = ["time_s", "disturbance_nm", "theta_open_rad", "theta_closed_rad",
             "moment_closed_nm"]  # fmt: skip
    header = ",".join(relabelled(dict.fromkeys(names), *units))
    columns = np.column_stack(
        [
            response.time_s,
            response.disturbance_nm,
            response.theta_open_rad,
            response.theta_closed_rad,
            response.moment_closed_nm,
        ]
    )
    lines = [header] + [",".join(f"{v:.12g}" for v in row) for row in columns]
    return "\n".join(lines) + "\n"


def exact_document(report: TruncationReport) -> Document:
    """``waveabsorb exact``: exact against FE frequencies and, with a law, closed-loop rows."""
    document: Document = {
        "beam": report.beam_name,
        "frequencies_hz": report.frequencies_hz,
        "fe_frequencies_hz": report.fe_frequencies_hz,
        "relative_error": report.relative_error,
        "fe_mode": [int(k) or None for k in report.fe_mode],
        "fe_modes_retained": report.fe_modes_retained,
    }
    law = report.law
    if law is None:
        return document
    return document | {
        "law": law.law,
        "gain": report.gain,
        "kappa_nm_s05_per_rad": law.kappa_nm_s05_per_rad,
        "cutoff_rad_s": law.cutoff_rad_s,
        "approximation": law.approximation,
        "controller_order": law.rational.order,
        "closed_loop": [_closed_loop_row(report, k) for k in range(report.frequencies_hz.size)],
    }


def _closed_loop_row(report: TruncationReport, k: int) -> Document:
    def hz(p: complex) -> float:
        return abs(p) / (2 * math.pi)

    def zeta(p: complex) -> float:
        return -p.real / abs(p)

    a, b, c = report.poles_exact[k], report.poles_rational[k], report.poles_truncated[k]
    return {
        "mode": k + 1,
        "frequency_hz": hz(a),
        "damping_exact": zeta(a),
        "damping_rational": zeta(b),
        "damping_truncated": zeta(c),
        "frequency_rational_hz": hz(b),
        "frequency_truncated_hz": hz(c),
        "open_loop_frequency_hz": report.frequencies_hz[k],
        "open_loop_damping": report.open_loop_damping[k],
        "fe_mode": int(report.fe_mode[k]) or None,
        "residual_exact": report.residual_exact[k],
        "residual_rational": report.residual_rational[k],
    }


def export_document(exported: ExportedController) -> Document:
    """``waveabsorb export``: what was exported, how stored, and what storing it did."""
    stored = exported.stored
    sections = stored.sections
    return {
        "target": exported.target,
        "precision": stored.precision,
        "sections": stored.effective_sos,
        "sample_period_s": sections.dt_s,
        "input_unit": sections.provenance.input_unit,
        "output_unit": sections.provenance.output_unit,
        "saturation": sections.saturation,
        "input_range": stored.input_range,
        "test_vector": [{"input": x, "output": y} for x, y in exported.test_vector],
        "quantization": jsonable(exported.report),
    }


def robust_document(summary: RobustSummary) -> Document:
    """``waveabsorb robust``: the campaign's summary."""
    return jsonable(summary)


# Experiment and identification ------------------------------------------------------------


def identify_document(file: str, estimate: DecayEstimate) -> Document:
    """``waveabsorb identify``: the record's name and every field of the estimate."""
    return {"file": file} | jsonable(estimate)


def experiment_document(result: ExperimentResult) -> Document:
    """``waveabsorb experiment``: every run beside the thesis' published values."""
    rig = result.rig
    return {
        "beam": rig.beam.name,
        "hub_inertia_kg_m2": rig.hub_beam.hub_inertia_kg_m2,
        "hub_radius_m": rig.hub_beam.hub_radius_m,
        "sample_rate_hz": rig.hardware.sample_rate_hz,
        "elastic_frequencies_hz": rig.elastic_frequencies_hz[:3],
        "gains": dict(rig.gains),
        "stability_limit_gains": dict(rig.stability_limits),
        "free_decay": jsonable(result.free_decay.rows),
        "initial_condition": jsonable(result.initial_condition.rows),
        "initial_condition_gain": result.initial_condition.gain,
        "initial_condition_derivative_own_gain": {"gain": result.initial_condition.own_gain}
        | jsonable(result.initial_condition.own_gain_row),
        "initial_condition_linear": {
            check.law: {k: v for k, v in jsonable(check).items() if k != "law"}
            for check in result.initial_condition.linear
        },
        "forced_frequency_hz": result.forced.frequency_hz,
        "forced": jsonable(result.forced.rows),
        "forced_amplitudes": jsonable(result.forced.amplitudes),
        "forced_1hz": jsonable(result.forced_1hz.rows),
        "forced_1hz_amplitudes": jsonable(result.forced_1hz.amplitudes),
        "wheel_torque_amplitude_nm": result.forced.torque_amplitude_nm,
        "thesis": jsonable(result.published),
    }


# The main job -----------------------------------------------------------------------------


def run_document(job: MainJob) -> Document:
    """``waveabsorb run``: modes, the design, and per law the loop, forced response, limits."""
    document: Document = {
        "beam": job.beam_name,
        "ts_s": job.dt,
        "cutoff_rad_s": job.cutoff_rad_s,
        "frequencies_hz": job.frequencies_hz,
        "modes_above_nyquist": job.modes_above_nyquist,
        "design": design_document(job.design),
    }
    for law in job.laws:
        analysis = law.analysis
        first = analysis.first_elastic_mode - 1
        document[law.law] = {
            "stable": analysis.stable,
            "unstable": list(analysis.unstable),
            "rigid_modes": list(analysis.rigid_modes),
            # The first two elastic modes ("modes 1 and 2" of the thesis).
            "modes": [mode_document(m) for m in analysis.modes[first : first + 2]],
            "forced": forced_document(law.forced),
            "max_stable_gain": law.sweep.max_stable_gain,
            "max_stable_mode1_damping": law.sweep.max_stable_mode1_damping,
            # True: max_stable_gain is only the top of the trade-off grid, a lower bound.
            "all_sweep_gains_stable": law.sweep.all_stable,
        }
    return document
