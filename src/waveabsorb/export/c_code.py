"""The C99 target: a header and a source file, re-entrant (all state in a struct the caller
owns), with ``init``, ``reset`` and ``step``, output saturation with anti-windup, the
design's provenance and a test vector.

The arithmetic is :mod:`waveabsorb.export.reference`'s, operation for operation; compiled
without floating-point contraction (``-std=c99``, ISO mode, does that for GCC; otherwise
``-ffp-contract=off``: a fused multiply-add rounds differently) the float64 and float32
targets equal the reference bit for bit, and q31 is integer arithmetic throughout (``>>``
of a negative 64-bit value is taken to be arithmetic, as on every mainstream compiler; the
header checks it).

Beside them, ``{name}_test.c`` is a program that feeds the test vector through the compiled
controller and exits non-zero unless every output equals the reference's.

The coefficients are also laid out for CMSIS-DSP's transposed direct form II biquads
(``arm_biquad_cascade_df2T_f32`` / ``_f64``): per stage ``{b0, b1, b2, a1, a2}`` with
**a1 and a2 negated** relative to SciPy's (CMSIS computes y = b0·x + s0, s0 = b1·x + a1·y +
s1, …); the header says so beside the array.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from waveabsorb.export.quantize import StoredController

TEST_VECTOR_SAMPLES = 16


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


def c_identifier(name: str) -> str:
    """A valid C identifier from a design name (``fss-beam`` → ``fss_beam``)."""
    identifier = re.sub(r"\W", "_", name.strip().lower()) or "controller"
    return identifier if not identifier[0].isdigit() else f"c_{identifier}"


def _float(value: float, single: bool) -> str:
    text = repr(float(np.float32(value))) if single else repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text:
        text += ".0"
    return text + ("f" if single else "")


def _saturate_block(limit: str | None) -> str:
    """The C lines that clip ``x`` at the literal ``limit`` before any state update.

    Shared by the float and Q31 targets; the rule matches ``reference._commit``.
    """
    if limit is None:
        return ""
    return f"""    if (x > {limit} || x < -{limit}) {{
        return x > 0 ? {limit} : -{limit}; /* saturated: no state update (anti-windup) */
    }}
"""


def _provenance(stored: StoredController, vector: list[tuple[float, float]]) -> str:
    p = stored.sections.provenance
    lines = [
        f"Controller exported by waveabsorb: beam {p.beam!r}, law {p.law}, gain {p.gain:g}",
        f"({p.convention} convention), approximation {p.approximation}, cutoff "
        f"{p.cutoff_rad_s:g} rad/s, sampling period T = {p.dt_s:g} s.",
        f"Input: {p.input_unit}; output: {p.output_unit}, the actuator command with the loop's",
        "negative sign included (output = -C(z) * input): write it to the D/A as it is.",
        f"Precision: {stored.precision}; {stored.sections.n_sections} second-order sections, "
        "transposed direct form II.",
        "Compile as ISO C99 (e.g. cc -std=c99) or with -ffp-contract=off: a fused",
        "multiply-add would round differently from the reference.",
    ]
    if stored.sections.saturation is not None:
        lines.append(
            f"Output saturation +-{stored.sections.saturation:g} {p.output_unit}; while "
            "saturated no state is updated (anti-windup)."
        )
    if stored.fixed_point is not None:
        fp = stored.fixed_point
        lines.append(
            f"Fixed point: input full scale {fp.input_scale:g} {p.input_unit} (|input| <= it "
            f"cannot overflow any node); output full scale {fp.output_scale:g} {p.output_unit}."
        )
    lines.append("Test vector (input -> output, from rest, Python reference):")
    lines += [f"  {x!r} -> {y!r}" for x, y in vector]
    return "\n".join(f" * {line}".rstrip() for line in lines)


def c_sources(stored: StoredController, name: str, vector: list[tuple[float, float]]) -> CSources:
    """The header and source of the controller in ``stored``'s precision.

    Parameters
    ----------
    stored
        The controller in its precision.
    name
        The C prefix of every symbol (see :func:`c_identifier`).
    vector
        (input, output) pairs from rest, printed in the header as the expected test vector.

    Returns
    -------
    CSources
    """
    prefix = c_identifier(name)
    n = stored.sections.n_sections
    comment = "/*\n" + _provenance(stored, vector) + "\n */\n"
    guard = f"{prefix.upper()}_H"
    if stored.precision == "q31":
        q31 = _q31_sources(stored, prefix, n, comment, guard)
        return CSources(prefix, q31.header, q31.source, _check_program(prefix, "double", vector))
    single = stored.precision == "float32"
    real = "float" if single else "double"
    coefficients = stored.effective_sos
    rows = ",\n".join(
        "    {" + ", ".join(_float(v, single) for v in (b0, b1, b2, a1, a2)) + "}"
        for b0, b1, b2, _, a1, a2 in coefficients
    )
    cmsis = ",\n".join(
        "    " + ", ".join(_float(v, single) for v in (b0, b1, b2, -a1, -a2))
        for b0, b1, b2, _, a1, a2 in coefficients
    )
    limit = stored.sections.saturation
    header = f"""{comment}#ifndef {guard}
#define {guard}

#define {prefix.upper()}_SECTIONS {n}
#define {prefix.upper()}_SAMPLE_PERIOD_S {stored.sections.dt_s!r}

/* All the controller's state: one per controller instance (the code is re-entrant). */
typedef struct {{
    {real} s[{prefix.upper()}_SECTIONS][2];
}} {prefix}_state;

/* Per section {{b0, b1, b2, a1, a2}}: (b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2). */
extern const {real} {prefix}_coefficients[{prefix.upper()}_SECTIONS][5];
/* The same for CMSIS-DSP's arm_biquad_cascade_df2T_{"f32" if single else "f64"}: per stage
   {{b0, b1, b2, -a1, -a2}} (CMSIS adds a1*y, a2*y: its a's are negated). */
extern const {real} {prefix}_cmsis_coefficients[5 * {prefix.upper()}_SECTIONS];

void {prefix}_init({prefix}_state *state);
void {prefix}_reset({prefix}_state *state);
/* One sample: the actuator command for this sensor reading. */
{real} {prefix}_step({prefix}_state *state, {real} input);

#endif
"""
    saturate = _saturate_block(None if limit is None else _float(limit, single))
    source = f"""{comment}#include "{prefix}.h"

const {real} {prefix}_coefficients[{prefix.upper()}_SECTIONS][5] = {{
{rows}
}};

const {real} {prefix}_cmsis_coefficients[5 * {prefix.upper()}_SECTIONS] = {{
{cmsis}
}};

void {prefix}_init({prefix}_state *state) {{ {prefix}_reset(state); }}

void {prefix}_reset({prefix}_state *state) {{
    int k;
    for (k = 0; k < {prefix.upper()}_SECTIONS; ++k) {{
        state->s[k][0] = 0;
        state->s[k][1] = 0;
    }}
}}

{real} {prefix}_step({prefix}_state *state, {real} input) {{
    {real} next[{prefix.upper()}_SECTIONS][2];
    {real} x = input;
    int k;
    for (k = 0; k < {prefix.upper()}_SECTIONS; ++k) {{
        const {real} *c = {prefix}_coefficients[k];
        {real} y = c[0] * x + state->s[k][0];
        next[k][0] = (c[1] * x - c[3] * y) + state->s[k][1];
        next[k][1] = c[2] * x - c[4] * y;
        x = y;
    }}
{saturate}    for (k = 0; k < {prefix.upper()}_SECTIONS; ++k) {{
        state->s[k][0] = next[k][0];
        state->s[k][1] = next[k][1];
    }}
    return x;
}}
"""
    return CSources(prefix, header, source, _check_program(prefix, real, vector))


def _q31_sources(stored: StoredController, prefix: str, n: int, comment: str, guard: str):
    fp = stored.fixed_point
    upper = prefix.upper()
    rows = ",\n".join("    {" + ", ".join(str(v) for v in c) + "}" for c in fp.coefficients)
    fracs = ", ".join(str(f) for f in fp.fracs)
    limit = stored.sections.saturation
    limit_q = fp.limit_code(limit)
    header = f"""{comment}#ifndef {guard}
#define {guard}

#include <stdint.h>

#define {upper}_SECTIONS {n}
#define {upper}_SAMPLE_PERIOD_S {stored.sections.dt_s!r}
#define {upper}_INPUT_SCALE {fp.input_scale!r}  /* input units per full scale */
#define {upper}_OUTPUT_SCALE {fp.output_scale!r} /* output units per full scale */

/* The arithmetic needs >> of a negative int64_t to be arithmetic (it is on GCC, Clang, MSVC). */
typedef char {prefix}_arithmetic_shift_check[((-3LL) >> 1) == -2LL ? 1 : -1];

typedef struct {{
    int32_t s[{upper}_SECTIONS][2];
}} {prefix}_state;

/* Per section {{b0, b1, b2, a1, a2}} as integers with {prefix}_fracs[k] fractional bits;
   signals are Q31 fractions of each section's full scale. */
extern const int32_t {prefix}_coefficients[{upper}_SECTIONS][5];
extern const int {prefix}_fracs[{upper}_SECTIONS];

void {prefix}_init({prefix}_state *state);
void {prefix}_reset({prefix}_state *state);
/* One sample in Q31 (input / INPUT_SCALE, output / OUTPUT_SCALE, as 2^31 fractions). */
int32_t {prefix}_step_q31({prefix}_state *state, int32_t input);
/* The same in physical units (the input rounded to Q31, clipped to the full scale). */
double {prefix}_step({prefix}_state *state, double input);

#endif
"""
    saturate = _saturate_block(None if limit_q is None else str(limit_q))
    source = f"""{comment}#include "{prefix}.h"

const int32_t {prefix}_coefficients[{upper}_SECTIONS][5] = {{
{rows}
}};

const int {prefix}_fracs[{upper}_SECTIONS] = {{{fracs}}};

static int32_t saturate32(int64_t v) {{
    return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int32_t)v;
}}

static int64_t round_shift(int64_t v, int bits) {{
    return (v + ((int64_t)1 << (bits - 1))) >> bits;
}}

void {prefix}_init({prefix}_state *state) {{ {prefix}_reset(state); }}

void {prefix}_reset({prefix}_state *state) {{
    int k;
    for (k = 0; k < {upper}_SECTIONS; ++k) {{
        state->s[k][0] = 0;
        state->s[k][1] = 0;
    }}
}}

int32_t {prefix}_step_q31({prefix}_state *state, int32_t input) {{
    int32_t next[{upper}_SECTIONS][2];
    int32_t x = input;
    int k;
    for (k = 0; k < {upper}_SECTIONS; ++k) {{
        const int32_t *c = {prefix}_coefficients[k];
        const int f = {prefix}_fracs[k];
        const int64_t one = (int64_t)1 << f; /* states scaled by a product: a shift of a
                                                 negative value is undefined in C */
        int32_t y = saturate32(round_shift((int64_t)c[0] * x + (int64_t)state->s[k][0] * one, f));
        next[k][0] = saturate32(round_shift((int64_t)c[1] * x - (int64_t)c[3] * y
                                            + (int64_t)state->s[k][1] * one, f));
        next[k][1] = saturate32(round_shift((int64_t)c[2] * x - (int64_t)c[4] * y, f));
        x = y;
    }}
{saturate}    for (k = 0; k < {upper}_SECTIONS; ++k) {{
        state->s[k][0] = next[k][0];
        state->s[k][1] = next[k][1];
    }}
    return x;
}}

double {prefix}_step({prefix}_state *state, double input) {{
    double q = input / {upper}_INPUT_SCALE * 2147483648.0;
    int64_t code;
    q = q >= 0 ? q + 0.5 : q - 0.5;
    code = q > 2147483647.0 ? INT32_MAX : q < -2147483648.0 ? INT32_MIN : (int64_t)q;
    return {prefix}_step_q31(state, (int32_t)code) / 2147483648.0 * {upper}_OUTPUT_SCALE;
}}
"""
    return CSources(prefix, header, source)
