"""The C99 target: a header and a source file, re-entrant (all state in a struct the caller
owns), with ``init``, ``reset`` and ``step``; input clipping, output saturation with
tracking anti-windup, a fault policy, the design's provenance and a test vector.

The arithmetic is :mod:`waveabsorb.export.reference`'s, operation for operation, and bit
exact **by construction**: the source turns floating-point contraction off itself
(``#pragma GCC optimize ("fp-contract=off")`` for GCC, which ignores the standard pragma;
``#pragma STDC FP_CONTRACT OFF`` for the others), so ``-std=gnu99 -O2`` and ``-std=c99``
give the same outputs on x86, armhf and Cortex-M4F; it refuses ``-ffast-math``. q31 is
integer arithmetic throughout, with no implementation-defined shift (a floor by 2ᶠ is
taken on a biased unsigned value; :mod:`waveabsorb.export.c_q31`).

Beside them, ``{name}_test.c`` is a program that feeds the test vector through the compiled
controller and exits non-zero unless every output equals the reference's.

The coefficients are also laid out for CMSIS-DSP's transposed direct form II biquads
(``arm_biquad_cascade_df2T_f32`` / ``_f64``): per stage ``{b0, b1, b2, a1, a2}`` with
**a1 and a2 negated** relative to SciPy's (CMSIS computes y = b0·x + s0, s0 = b1·x + a1·y +
s1, …); the header says so beside the array. Without saturation and clipping the cascade is
CMSIS's code for Cortex-M and generic cores (not its Neon kernel), operation for operation:
a test runs CMSIS-DSP's own code on the exported coefficients.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from waveabsorb.export.quantize import StoredController

TEST_VECTOR_SAMPLES = 49
"""Samples of the test vector (:data:`waveabsorb.export.targets.VECTOR_SAMPLES`, + 1)."""

MISRA_DEVIATIONS = (
    (
        "8.7",
        "advisory: init, reset, step and the coefficient tables have external linkage "
        "although this file alone uses them: they are the interface (the tables for the reader "
        "and CMSIS-DSP).",
    ),
    (
        "2.5",
        "advisory: the header's macros (sections, sample period, scales) are unused here: "
        "they are the interface.",
    ),
    (
        "1.2",
        "advisory: #pragma GCC optimize (GCC only) turns floating-point contraction off, "
        "as #pragma STDC FP_CONTRACT OFF does for other compilers (GCC ignores that one).",
    ),
)
"""MISRA C:2012 rules the generated code departs from, with the reason (printed in the
header); cppcheck's misra add-on finds no other (a test checks it)."""


@dataclass(frozen=True)
class CSources:
    """The files of the C target: ``{name}.h``, ``{name}.c`` and the check ``{name}_test.c``."""

    name: str
    header: str
    source: str
    check: str = ""

    @property
    def files(self) -> dict[str, str]:
        """File name → text."""
        files = {f"{self.name}.h": self.header, f"{self.name}.c": self.source}
        if self.check:
            files[f"{self.name}_test.c"] = self.check
        return files


def c_identifier(name: str) -> str:
    """A valid C identifier from a design name (``fss-beam`` → ``fss_beam``)."""
    identifier = re.sub(r"\W", "_", name.strip().lower()) or "controller"
    return identifier if not identifier[0].isdigit() else f"c_{identifier}"


def c_float(value: float, single: bool) -> str:
    """A C literal of ``value`` in the target's type (exact: the shortest decimal that
    rounds to it)."""
    text = repr(float(np.float32(value))) if single else repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text:
        text += ".0"
    return text + ("f" if single else "")


def _check_program(prefix: str, real: str, vector: list[tuple[float, float]]) -> str:
    """A C program that runs the test vector from rest and compares every output exactly."""
    inputs = ", ".join(repr(float(x)) for x, _ in vector)
    outputs = ", ".join(repr(float(y)) for _, y in vector)
    return f"""/* Checks the compiled controller against the test vector of its header:
   cc -std=c99 {prefix}.c {prefix}_test.c -o {prefix}_test && ./{prefix}_test */
#include <stdio.h>
#include "{prefix}.h"

static const double inputs[{len(vector)}] = {{{inputs}}};
static const double expected[{len(vector)}] = {{{outputs}}};

int main(void) {{
    {prefix}_state state;
    int k, bad = 0;
    {prefix}_init(&state);
    for (k = 0; k < {len(vector)}; ++k) {{
        double y = (double){prefix}_step(&state, ({real})inputs[k]);
        if (y != expected[k]) {{
            printf("sample %d: %.17g, expected %.17g\\n", k, y, expected[k]);
            bad = 1;
        }}
    }}
    if (!bad) {{
        printf("{prefix}: %d samples equal the reference\\n", {len(vector)});
    }}
    return bad;
}}
"""


def _provenance(stored: StoredController, vector: list[tuple[float, float]]) -> str:
    p = stored.sections.provenance
    units = p.output_unit
    lines = [
        f"Controller exported by waveabsorb: beam {p.beam!r}, law {p.law}, gain {p.gain:g}",
        f"({p.convention} convention), approximation {p.approximation}, cutoff "
        f"{p.cutoff_rad_s:g} rad/s, sampling period T = {p.dt_s:g} s.",
    ]
    if p.design_file:
        lines.append(f"Designed controller file: {p.design_file} (sha256 {p.design_sha256}).")
    if p.delay_s:
        lines.append(f"The loop's verdict assumed a computation delay of {p.delay_s:g} s "
                     "(sample to D/A).")  # fmt: skip
    lines += [
        f"Input: {p.input_unit}; output: {units}, the actuator command with the loop's",
        "negative sign included (output = -C(z) * input): write it to the D/A as it is.",
        f"Precision: {stored.precision}; {stored.sections.n_sections} second-order sections, "
        "transposed direct form II.",
        "",
        "Bit exactness: the source turns floating-point contraction off itself (GCC:",
        "#pragma GCC optimize; others: #pragma STDC FP_CONTRACT OFF). A compiler that",
        "ignores both needs -ffp-contract=off (or its equivalent); -ffast-math is refused.",
        "",
        "Fault policy, for every input bit pattern:",
        "  * NaN or +-Inf input: output 0 (no actuation), states kept, nonfinite_inputs + 1;",
        (
            f"  * |input| > {stored.input_range:g} {p.input_unit} (the input range): clipped to "
            "it, clipped_inputs + 1;"
            if stored.input_range is not None
            else "  * no input range: inputs are not clipped;"
        ),
        "  * saturated_outputs counts the samples the output limit clipped.",
        "  The counts stop at UINT32_MAX; reset() clears them with the states.",
    ]
    limit = stored.sections.saturation
    if limit is not None and stored.limit is None:
        lines += [
            "",
            f"Output limit +-{limit:g} {units}: never reached, so no saturation code: every",
            f"|output| <= input range x ||h||_1 = {stored.output_bound:.6g} {units}.",
        ]
    elif stored.limit is not None:
        t = stored.tracking
        lines += [
            "",
            f"Output limit +-{stored.limit:.9g} {units}, with tracking anti-windup: while the",
            "output is clipped, each new state s += K * (limit - u) (K per state below),",
            "steering the states to those that give the clipped output. Freezing them",
            "instead would latch the output at the limit. Guarantee (waveabsorb.export.",
            "antiwindup): once the unsaturated controller's output stays inside the limit,",
            f"the difference decays at least as rho^k, rho = {t.contraction:.9g} (just above",
            f"the slowest pole, |z| = {t.spectral_radius:.9g}): tenfold every "
            f"{t.samples_per_decade():.0f} samples.",
        ]
    lines += ["", "Test vector (input -> output, from rest, Python reference):"]
    lines += [f"  {x!r} -> {y!r}" for x, y in vector]
    lines += ["", "MISRA C:2012 (cppcheck's misra add-on), remaining deviations:"]
    lines += [f"  * Rule {rule}, {text}" for rule, text in MISRA_DEVIATIONS]
    return "\n".join(f" * {line}".rstrip() for line in lines)


def comment(stored: StoredController, vector: list[tuple[float, float]], extra: str = "") -> str:
    """The header comment: provenance, policies, guarantees, test vector."""
    body = _provenance(stored, vector)
    if extra:
        body = body.replace(" * Test vector", extra + "\n *\n * Test vector", 1)
    return "/*\n" + body + "\n */\n"


PRAGMAS = """#ifdef __FAST_MATH__
#error "compile without -ffast-math: it breaks the fault checks and the bit exactness"
#endif
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize ("fp-contract=off")
#else
#pragma STDC FP_CONTRACT OFF
#endif
"""
"""Contraction off (bit exactness by construction), fast-math refused."""


def counter(prefix: str) -> str:
    """A static helper that increments a fault count, stopping at its maximum."""
    return f"""static void {prefix}_count(uint32_t *count) {{
    if (*count < UINT32_MAX) {{
        *count += 1U;
    }}
}}
"""


def open_header(guard: str) -> str:
    """The header's guard, includes and C++ linkage."""
    return f"""#ifndef {guard}
#define {guard}

#include <stdint.h>

#ifdef __cplusplus
extern "C" {{
#endif
"""


CLOSE_HEADER = """
#ifdef __cplusplus
}
#endif

#endif
"""


def c_sources(stored: StoredController, name: str, vector: list[tuple[float, float]]) -> CSources:
    """The header and source of the controller in ``stored``'s precision.

    Parameters
    ----------
    stored
        The controller in its precision.
    name
        The C prefix of every symbol (see :func:`c_identifier`); two controllers in one
        program need two prefixes.
    vector
        (input, output) pairs from rest, printed in the header as the expected test vector.

    Returns
    -------
    CSources
    """
    prefix = c_identifier(name)
    if stored.precision == "q31":
        from waveabsorb.export.c_q31 import q31_sources

        header, source = q31_sources(stored, prefix, vector)
        return CSources(prefix, header, source, _check_program(prefix, "float", vector))
    header, source = _float_sources(stored, prefix, vector)
    real = "float" if stored.precision == "float32" else "double"
    return CSources(prefix, header, source, _check_program(prefix, real, vector))


def _float_sources(stored: StoredController, prefix: str, vector) -> tuple[str, str]:
    single = stored.precision == "float32"
    real = "float" if single else "double"
    upper = prefix.upper()
    n = stored.sections.n_sections

    def lit(value: float) -> str:
        return c_float(value, single)

    rows = ",\n".join(
        "    {" + ", ".join(lit(v) for v in (b0, b1, b2, a1, a2)) + "}"
        for b0, b1, b2, _, a1, a2 in stored.effective_sos
    )
    cmsis = ",\n".join(
        "    " + ", ".join(lit(v) for v in (b0, b1, b2, -a1, -a2))
        for b0, b1, b2, _, a1, a2 in stored.effective_sos
    )
    limit = stored.limit
    range_ = stored.input_range
    range_define, clip = "", ""
    if range_ is not None:
        range_define = (
            f"#define {upper}_INPUT_RANGE {lit(range_)} /* inputs beyond +- it are clipped */\n"
        )
        clip = f"""        if (x > {upper}_INPUT_RANGE) {{
            x = {upper}_INPUT_RANGE;
            {prefix}_count(&state->clipped_inputs);
        }} else if (x < -{upper}_INPUT_RANGE) {{
            x = -{upper}_INPUT_RANGE;
            {prefix}_count(&state->clipped_inputs);
        }} else {{
            /* inside the input range */
        }}
"""
    header = f"""{comment(stored, vector)}{open_header(f"{upper}_H")}
#define {upper}_SECTIONS {n}
#define {upper}_SAMPLE_PERIOD_S {stored.sections.dt_s!r}
{range_define}
/* All the controller's state: one per controller instance (the code is re-entrant). */
typedef struct {{
    {real} s[{upper}_SECTIONS][2];
    uint32_t nonfinite_inputs;  /* NaN or +-Inf inputs: output 0, states kept */
    uint32_t clipped_inputs;    /* inputs beyond the input range, clipped */
    uint32_t saturated_outputs; /* outputs clipped at the limit */
}} {prefix}_state;

/* Per section {{b0, b1, b2, a1, a2}}: (b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2). */
extern const {real} {prefix}_coefficients[{upper}_SECTIONS][5];
/* The same for CMSIS-DSP's arm_biquad_cascade_df2T_{"f32" if single else "f64"}: per stage
   {{b0, b1, b2, -a1, -a2}} (CMSIS adds a1*y, a2*y: its a's are negated). */
extern const {real} {prefix}_cmsis_coefficients[5 * {upper}_SECTIONS];

void {prefix}_init({prefix}_state *state);
void {prefix}_reset({prefix}_state *state);
/* One sample: the actuator command for this sensor reading. */
{real} {prefix}_step({prefix}_state *state, {real} input);
{CLOSE_HEADER}"""
    saturate = ""
    if limit is not None:
        gains = ",\n".join(
            "                {" + ", ".join(lit(g) for g in pair) + "}"
            for pair in stored.tracking_stored
        )
        saturate = f"""        if ((u > {lit(limit)}) || (u < -{lit(limit)})) {{
            /* Anti-windup: per section the tracking gains K of its states (the header). */
            static const {real} tracking[{upper}_SECTIONS][2] = {{
{gains}
            }};
            const {real} clipped = (u > {lit(0.0)}) ? {lit(limit)} : -{lit(limit)};
            const {real} excess = clipped - u; /* tracking anti-windup */
            for (k = 0; k < {upper}_SECTIONS; ++k) {{
                state->s[k][0] = state->s[k][0] + (tracking[k][0] * excess);
                state->s[k][1] = state->s[k][1] + (tracking[k][1] * excess);
            }}
            u = clipped;
            {prefix}_count(&state->saturated_outputs);
        }}
"""
    source = f"""{comment(stored, vector)}{PRAGMAS}
#include <math.h>
#include "{prefix}.h"

const {real} {prefix}_coefficients[{upper}_SECTIONS][5] = {{
{rows}
}};

const {real} {prefix}_cmsis_coefficients[5 * {upper}_SECTIONS] = {{
{cmsis}
}};

{counter(prefix)}
void {prefix}_init({prefix}_state *state) {{ {prefix}_reset(state); }}

void {prefix}_reset({prefix}_state *state) {{
    int k;
    for (k = 0; k < {upper}_SECTIONS; ++k) {{
        state->s[k][0] = {lit(0.0)};
        state->s[k][1] = {lit(0.0)};
    }}
    state->nonfinite_inputs = 0U;
    state->clipped_inputs = 0U;
    state->saturated_outputs = 0U;
}}

{real} {prefix}_step({prefix}_state *state, {real} input) {{
    {real} u = {lit(0.0)};
    if (isfinite(input) == 0) {{
        {prefix}_count(&state->nonfinite_inputs);
    }} else {{
        {real} x = input;
        int k;
{clip}        for (k = 0; k < {upper}_SECTIONS; ++k) {{
            const {real} *c = {prefix}_coefficients[k];
            const {real} y = (c[0] * x) + state->s[k][0];
            state->s[k][0] = ((c[1] * x) + state->s[k][1]) - (c[3] * y);
            state->s[k][1] = (c[2] * x) - (c[4] * y);
            x = y;
        }}
        u = x;
{saturate}    }}
    return u;
}}
"""
    return header, source
