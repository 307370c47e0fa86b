"""The JSON and Python targets' texts: the stored controller, its units, provenance,
quantization report and test vector; the Python module is the reference stepping itself."""

from __future__ import annotations

import inspect
import json
import math
from dataclasses import asdict

from waveabsorb.export import reference
from waveabsorb.export.fidelity import QuantizationReport
from waveabsorb.export.quantize import StoredController


def json_text(stored: StoredController, report: QuantizationReport, vector) -> str:
    """The JSON target: sections, units, provenance, quantization report and test vector."""
    sections = stored.sections
    document = {
        "format": "waveabsorb controller, second-order sections, transposed direct form II",
        "precision": stored.precision,
        "sample_period_s": sections.dt_s,
        "input_unit": sections.provenance.input_unit,
        "output_unit": sections.provenance.output_unit,
        "sign": "output = -C(z) * input (the loop's negative feedback included)",
        "saturation": sections.saturation,
        "input_range": stored.input_range,
        "output_bound": stored.output_bound,
        "saturation_applied": stored.limit,
        "antiwindup": {
            "scheme": "tracking: new states += gains * (sat(u) - u) while saturated",
            "gains": [list(pair) for pair in stored.tracking_stored],
        },
        "fault_policy": "non-finite input: output 0, states kept, counted; beyond "
        "±input_range: clipped, counted",
        "sections_sos": stored.effective_sos.tolist(),
        "sections_layout": "[b0, b1, b2, 1, a1, a2] as scipy.signal.sosfilt",
        "provenance": asdict(sections.provenance),
        "quantization": asdict(report),
        "test_vector": [{"input": x, "output": y} for x, y in vector],
    }
    if stored.fixed_point is not None:
        fp = stored.fixed_point
        document["fixed_point"] = {
            "coefficients": [list(c) for c in fp.coefficients],
            "fractional_bits": list(fp.fracs),
            "input_scale": fp.input_scale,
            "section_scales": list(fp.scales),
        }
    return json.dumps(_finite(document), indent=1, allow_nan=False, default=str) + "\n"


def _finite(value):
    """JSON has no infinity or NaN: such a number (a gain-0 controller's magnitude error,
    an undefined damping ratio) is written as ``null``."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def python_module(stored: StoredController, vector) -> str:
    """The Python target: the reference stepping itself, the coefficients, a Controller."""
    source = inspect.getsource(reference)
    fixed = stored.fixed_point
    p = stored.sections.provenance
    data = {
        "PRECISION": stored.precision,
        "SAMPLE_PERIOD_S": stored.sections.dt_s,
        "SATURATION": stored.limit,
        "INPUT_RANGE": stored.input_range,
        "COEFFICIENTS": (
            [list(c) for c in fixed.coefficients]
            if fixed
            else [[b0, b1, b2, a1, a2] for b0, b1, b2, _, a1, a2 in stored.effective_sos.tolist()]
        ),
        "TRACKING": [[list(g) if fixed else g for g in pair] for pair in stored.tracking_stored]
        or None,
        "FRACS": list(fixed.fracs) if fixed else None,
        "INPUT_FACTOR": fixed.input_factor() if fixed else None,
        "OUTPUT_FACTOR": fixed.output_factor() if fixed else None,
        "SATURATION_Q31": fixed.limit_code(stored.limit) if fixed else None,
        "TEST_VECTOR": [list(v) for v in vector],
    }
    constants = "\n".join(f"{k} = {v!r}" for k, v in data.items())
    return f'''"""Controller exported by waveabsorb: beam {p.beam!r}, law {p.law}, gain {p.gain:g},
T = {p.dt_s:g} s; input {p.input_unit}, output {p.output_unit} (output = -C(z) * input).
Dependency-free: ``Controller().step(x)`` per sample; ``Controller().faults`` counts
non-finite inputs, clipped inputs and saturated outputs.
"""
{source.split('"""', 2)[2]}

{constants}


class Controller:
    """The exported controller; one instance per loop (no shared state)."""

    def __init__(self):
        self.reset()

    def reset(self):
        zero = 0 if PRECISION == "q31" else 0.0
        self.states = [[zero, zero] for _ in COEFFICIENTS]
        self.remainders = [[0, 0, 0] for _ in COEFFICIENTS]
        self.faults = [0, 0, 0]

    def step(self, value):
        if PRECISION != "q31":
            single = PRECISION == "float32"
            x = f32(value) if single else float(value)
            return step_float(COEFFICIENTS, TRACKING, self.states, x, SATURATION, INPUT_RANGE,
                              single, self.faults)
        code = q31_code(f32(value), INPUT_FACTOR, self.faults)
        if code is None:
            return 0.0
        tracking = [tuple(tuple(g) for g in pair) for pair in TRACKING] if TRACKING else None
        y = step_q31(COEFFICIENTS, FRACS, tracking, self.states, self.remainders, code,
                     SATURATION_Q31, self.faults)
        return q31_value(y, OUTPUT_FACTOR)


def self_test():
    """True if the module reproduces its own test vector from rest."""
    controller = Controller()
    return all(controller.step(x) == y for x, y in TEST_VECTOR)
'''
