"""The exported controller as a Python object (the reference), and the three targets: C99,
JSON and a dependency-free Python module, each with the same test vector."""

from __future__ import annotations

import keyword
import re
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._checks import shown
from waveabsorb._display import Rows, Summary, num
from waveabsorb.export import reference
from waveabsorb.export.c_code import c_identifier, c_sources
from waveabsorb.export.fidelity import QuantizationReport, quantization_report
from waveabsorb.export.quantize import PRECISIONS, StoredController, store
from waveabsorb.export.sections import check_scale, export_sections

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.loop.setup import LoopSettings

TARGETS: tuple[str, ...] = ("c", "json", "python")
DEFAULT_INPUT_RANGE_V = 10.0
"""The A/D's ±10 V (thesis §IV.A): the input range with transducer scaling (inputs beyond
are clipped; q31's input full scale)."""
VECTOR_SAMPLES = (16, 24, 8)
"""The test vector: step and ramp, a burst towards the output's bound, zero input."""
MAX_NAME_CHARACTERS = 40
"""Longest ``name``: with the longest suffix (``_cmsis_coefficients``) a symbol stays within
the 63 initial characters C99 guarantees significant in an identifier."""
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_STANDARD_MODULES = frozenset(m.lower() for m in sys.stdlib_module_names)


def check_options(
    *, saturation, input_range, precision: str, name: str | None, target: str
) -> tuple[float | None, float | None]:
    """The checks of :func:`export_controller`'s options that need no beam: the target and
    precision known, ``saturation`` and ``input_range`` within
    :data:`~waveabsorb.export.sections.EXPORT_SCALE`, a given ``name`` an identifier
    (:func:`check_name`). Returns the two numbers as floats."""
    if target not in TARGETS:
        raise ValueError(f"target must be one of {TARGETS} (got {shown(target)})")
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS} (got {shown(precision)})")
    if saturation is not None:
        saturation = check_scale(saturation, "saturation", "output limit")
    if input_range is not None:
        input_range = check_scale(input_range, "input_range", "input full scale")
    if name is not None:
        check_name(name, "", target)
    return saturation, input_range


def check_name(name: str | None, beam_name: str, target: str) -> str:
    """The symbol prefix and file name of an export: ``name`` (lower-cased), or the beam's
    name made an identifier (``fss-beam`` → ``fss_beam``) when ``name`` is ``None``.

    A given ``name`` must be an ASCII identifier of at most :data:`MAX_NAME_CHARACTERS`;
    for the Python target the module must not be a keyword or shadow a standard-library
    module (``os.py`` would be imported instead of ``os`` by every script beside it; the
    comparison ignores case, as macOS and Windows file systems do).
    """
    if name is not None:
        if not isinstance(name, str) or not _IDENTIFIER.fullmatch(name):
            raise ValueError(
                f"name must be an identifier: ASCII letters, digits and _, not starting with a "
                f"digit (got {shown(name)})"
            )
        if len(name) > MAX_NAME_CHARACTERS:
            raise ValueError(
                f"name must be at most {MAX_NAME_CHARACTERS} characters (got {len(name)})"
            )
    prefix = c_identifier(name if name is not None else beam_name)
    if target == "python" and (keyword.iskeyword(prefix) or prefix in _STANDARD_MODULES):
        what = "a Python keyword" if keyword.iskeyword(prefix) else "a standard-library module"
        given = f"name {name!r}" if name is not None else f"the beam's name {beam_name!r}"
        advice = "choose another" if name is not None else "pass --name"
        raise ValueError(
            f"{given} would write {prefix}.py, which is {what}: {advice} (e.g. {prefix}_ctl)"
        )
    return prefix


class ReferenceController:
    """The exported controller stepped by :mod:`waveabsorb.export.reference`: what every
    target computes, sample for sample (output = −C(z)·input, clipped input, saturated
    output with anti-windup, faults counted).

    Examples
    --------
    >>> import waveabsorb as wa
    >>> from waveabsorb.export.targets import ReferenceController, export_controller
    >>> exported = export_controller(wa.fss(), wa.LoopSettings(), target="json")
    >>> controller = ReferenceController(exported.stored)
    >>> round(controller.step(1e-3), 9), round(controller.step(0.0), 9)
    (-3.3798e-05, -0.000104298)
    >>> controller.step(float("nan")), controller.faults
    (0.0, [1, 0, 0])
    """

    def __init__(self, stored: StoredController) -> None:
        self.stored = stored
        fixed = stored.fixed_point
        self._tracking = list(stored.tracking_stored) or None
        if fixed is None:
            self._coefficients = [
                (b0, b1, b2, a1, a2) for b0, b1, b2, _, a1, a2 in stored.effective_sos.tolist()
            ]
            self._single = stored.precision == "float32"
        else:
            self._coefficients = [tuple(c) for c in fixed.coefficients]
            self._fracs = list(fixed.fracs)
            self._limit = fixed.limit_code(stored.limit)
            self._in, self._out = fixed.input_factor(), fixed.output_factor()
        self.reset()

    def reset(self) -> None:
        """Back to rest: states, kept bits and fault counts zero."""
        zero = 0 if self.stored.fixed_point is not None else 0.0
        self._states = [[zero, zero] for _ in self._coefficients]
        self._remainders = [[0, 0, 0] for _ in self._coefficients]
        self.faults = [0, 0, 0]
        """Non-finite inputs, clipped inputs, saturated outputs (as the C state's counts)."""

    @property
    def states(self) -> list[list[float]]:
        """The sections' states ``[[s0, s1], …]`` (the target's type: ints for q31)."""
        return [list(s) for s in self._states]

    def step(self, value: float) -> float:
        """One sample: the output for this input (physical units)."""
        stored = self.stored
        if stored.fixed_point is None:
            x = reference.f32(value) if self._single else float(value)
            return reference.step_float(
                self._coefficients, self._tracking, self._states, x, stored.limit,
                stored.input_range, self._single, self.faults,
            )  # fmt: skip
        code = reference.q31_code(reference.f32(value), self._in, self.faults)
        if code is None:
            return 0.0
        return reference.q31_value(self.step_q31(code), self._out)

    def step_q31(self, code: int) -> int:
        """q31: one sample in codes (the target's ``step_q31``)."""
        return reference.step_q31(
            self._coefficients, self._fracs, self._tracking, self._states, self._remainders,
            code, self._limit, self.faults,
        )  # fmt: skip

    def run(self, inputs) -> np.ndarray:
        """Outputs for a sequence of inputs (the state carries on)."""
        return np.array([self.step(float(v)) for v in np.asarray(inputs, dtype=float).ravel()])


def test_inputs(count: int, amplitude: float) -> np.ndarray:
    """A deterministic test input: a step, then a sinusoid with a slow ramp (inputs units)."""
    k = np.arange(count)
    values = amplitude * (0.5 + 0.4 * np.sin(0.3 * k) * (k / max(count, 1)))
    values[: max(1, count // 4)] = amplitude
    return values


def vector_inputs(stored: StoredController, amplitude: float) -> np.ndarray:
    """The test vector's inputs: :func:`test_inputs`, then a burst of ±R whose signs match
    the impulse response reversed (the input that drives the output hardest: it saturates
    whenever a limit is reachable in that many samples), one input of 10³⁰ (clipped: the
    fault policy), then zero input (the recovery)."""
    from scipy.signal import sosfilt

    ramp, burst, rest = VECTOR_SAMPLES
    impulse = np.zeros(burst)
    impulse[0] = 1.0
    signs = np.sign(sosfilt(stored.effective_sos, impulse))[::-1]
    full = stored.input_range if stored.input_range is not None else 2 * amplitude
    return np.concatenate([test_inputs(ramp, amplitude), full * signs, [1e30], np.zeros(rest)])


@dataclass(frozen=True, repr=False)
class ExportedController(Summary):
    """An export: the stored controller, its quantization report, the files of the target."""

    target: str
    stored: StoredController
    report: QuantizationReport
    test_vector: tuple[tuple[float, float], ...]
    files: dict[str, str]

    def _summary(self) -> tuple[str, Rows]:
        r = self.report
        stable = "stable" if r.loop_stable else "UNSTABLE"
        return f"ExportedController: {self.target} target, {r.precision}", [
            ("files", ", ".join(self.files) + " (.files: name → text)"),
            (
                "stored controller",
                f"poles moved ≤ {num(r.max_pole_shift)}, zeros ≤ "
                f"{num(r.max_zero_shift)}, |C| within {num(r.max_magnitude_error_db)} dB",
            ),
            (
                "closed loop",
                f"{stable}, mode-1 ζ {num(r.mode1_damping)} "
                f"(designed {num(r.mode1_damping_design)})",
            ),
            ("test vector", f"{len(self.test_vector)} input/output pairs"),
        ]


def export_controller(
    beam: Beam,
    settings: LoopSettings,
    *,
    target: str = "c",
    precision: str = "float64",
    saturation: float | None = None,
    transducers: bool = False,
    input_range: float | None = None,
    name: str | None = None,
) -> ExportedController:
    """Export the loop's discrete controller (see :mod:`waveabsorb.export.sections`).

    Parameters
    ----------
    beam, settings
        The design: the loop :func:`waveabsorb.loop.setup.build_loop` builds (sampled).
    target
        ``"c"`` (C99 header and source), ``"json"`` or ``"python"``.
    precision
        ``"float64"``, ``"float32"`` or ``"q31"``.
    saturation
        Output limit (output units) with anti-windup, or ``None``; in
        :data:`~waveabsorb.export.sections.EXPORT_SCALE`.
    transducers
        Sensor volts in, actuator volts out (the patch's gains), instead of rad and N·m.
    input_range
        R: inputs beyond ±R are clipped, and q31's input full scale (input units), in
        :data:`~waveabsorb.export.sections.EXPORT_SCALE`; default ±10 V of the A/D with
        transducers, else the angle the sensor reads at 10 V.
    name
        The symbol prefix and file name (default: the beam's name); see :func:`check_name`.

    Returns
    -------
    ExportedController
        With its quantization report; the caller decides what a changed verdict means.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> exported = wa.export_controller(wa.fss(), wa.LoopSettings(), precision="float32")
    >>> sorted(exported.files), exported.report.loop_stable
    (['fss.c', 'fss.h', 'fss_test.c'], True)
    """
    from waveabsorb.loop.setup import build_loop

    saturation, input_range = check_options(
        saturation=saturation, input_range=input_range, precision=precision, name=name,
        target=target,
    )  # fmt: skip
    prefix = check_name(name, beam.name, target)
    setup = build_loop(beam, settings)
    sections = export_sections(setup, beam, transducers=transducers, saturation=saturation)
    if input_range is None:
        sensor = abs(beam.patch.sensor_gain_rad_per_v) if beam.patch is not None else 1e-3
        input_range = DEFAULT_INPUT_RANGE_V * (1.0 if transducers else sensor)
    stored = store(sections, precision, input_range)
    report = quantization_report(stored, setup)
    controller = ReferenceController(stored)
    inputs = vector_inputs(stored, 0.05 * stored.input_range)
    vector = tuple((float(x), float(controller.step(x))) for x in inputs)
    from waveabsorb.export.writers import json_text, python_module

    if target == "c":
        files = c_sources(stored, prefix, list(vector)).files
    elif target == "json":
        files = {f"{prefix}.json": json_text(stored, report, vector)}
    else:
        files = {f"{prefix}.py": python_module(stored, vector)}
    return ExportedController(target, stored, report, vector, files)
