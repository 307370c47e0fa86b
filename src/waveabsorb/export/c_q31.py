"""The q31 C target: integer-only step, compile-time shifts, error feedback, saturation and
tracking anti-windup in Q31, and a float32 wrapper in physical units (no double anywhere).

Every section is written out with its own literal fractional bits, so no shift count is
read at run time. Quantizing a node floors its 64-bit accumulator by 2ᶠ on a biased
unsigned value — ``((uint64_t)v + 2⁶³) >> f`` minus ``2⁶³ >> f`` — exact for every
|v| < 2⁶³ and free of the implementation-defined right shift of a negative value; the
dropped bits are kept per node and added back on the next sample (error feedback,
:mod:`waveabsorb.export.reference`).
"""

from __future__ import annotations

from waveabsorb.export.c_code import (
    CLOSE_HEADER,
    PRAGMAS,
    c_float,
    comment,
    counter,
    open_header,
)
from waveabsorb.export.quantize import StoredController
from waveabsorb.export.rounding import zero_input_residue_lsb


def _section(k: int, frac: int) -> str:
    """The straight-line code of section ``k`` with ``frac`` fractional bits."""
    one = f"{1 << frac}LL"
    mask = f"{(1 << frac) - 1}ULL"
    return f"""    /* section {k}: {frac} fractional bits */
    acc = ((int64_t)c[{k}][0] * x) + ((int64_t)state->s[{k}][0] * {one}) + state->r[{k}][0];
    low = (uint64_t)acc & {mask};
    state->r[{k}][0] = (int32_t)low;
    y = sat32(floor_shift(acc, {frac}U));
    acc = (((int64_t)c[{k}][1] * x) - ((int64_t)c[{k}][3] * y))
          + ((int64_t)state->s[{k}][1] * {one}) + state->r[{k}][1];
    low = (uint64_t)acc & {mask};
    state->r[{k}][1] = (int32_t)low;
    state->s[{k}][0] = sat32(floor_shift(acc, {frac}U));
    acc = (((int64_t)c[{k}][2] * x) - ((int64_t)c[{k}][4] * y)) + state->r[{k}][2];
    low = (uint64_t)acc & {mask};
    state->r[{k}][2] = (int32_t)low;
    state->s[{k}][1] = sat32(floor_shift(acc, {frac}U));
    x = y;
"""


def _tracking(stored: StoredController, limit_code: int) -> str:
    lines = [
        f"    if ((x > {limit_code}) || (x < -{limit_code})) {{",
        f"        const int64_t excess = ((x > 0) ? {limit_code}LL : -{limit_code}LL) - x;",
    ]
    for k, pair in enumerate(stored.tracking_stored):
        for j, (gain, frac) in enumerate(pair):
            lines.append(
                f"        state->s[{k}][{j}] = sat32((int64_t)state->s[{k}][{j}] + "
                f"floor_shift({gain}LL * excess, {frac}U));"
            )
    lines += [
        f"        x = (x > 0) ? {limit_code} : -{limit_code};",
        "        saturated = 1;",
        "    }",
    ]
    return "\n".join(lines) + "\n"


def q31_sources(stored: StoredController, prefix: str, vector) -> tuple[str, str]:
    """The header and source of the q31 target (see the module docstring)."""
    fp = stored.fixed_point
    upper = prefix.upper()
    n = stored.sections.n_sections
    rows = ",\n".join("    {" + ", ".join(str(v) for v in c) + "}" for c in fp.coefficients)
    limit_code = fp.limit_code(stored.limit)
    residue = zero_input_residue_lsb(stored)
    units = stored.sections.provenance
    extra = (
        f" * Fixed point: input full scale {fp.input_scale:g} {units.input_unit}"
        f" (|input| <= it cannot overflow any node); output full scale {fp.output_scale:g}\n"
        f" * {units.output_unit}. Nodes are floored with error feedback: "
        f"after any excitation, zero input\n * leaves |output| <= {residue:.0f} LSB "
        "(a bound: Sum ||(1 - z^-1) g_node||_1 over the nodes)."
    )
    header = f"""{comment(stored, vector, extra)}{open_header(f"{upper}_H")}
#define {upper}_SECTIONS {n}
#define {upper}_SAMPLE_PERIOD_S {stored.sections.dt_s!r}
#define {upper}_INPUT_SCALE {fp.input_scale!r}  /* input units per full scale */
#define {upper}_OUTPUT_SCALE {fp.output_scale!r} /* output units per full scale */

typedef struct {{
    int32_t s[{upper}_SECTIONS][2]; /* states, Q31 of each section's full scale */
    int32_t r[{upper}_SECTIONS][3]; /* bits each node dropped (error feedback) */
    uint32_t nonfinite_inputs;      /* {prefix}_step: NaN or +-Inf inputs, output 0 */
    uint32_t clipped_inputs;        /* {prefix}_step: inputs beyond the full scale */
    uint32_t saturated_outputs;     /* outputs clipped at the limit */
}} {prefix}_state;

/* Per section {{b0, b1, b2, a1, a2}} as integers with the section's fractional bits (in
   the source); signals are Q31 fractions of each section's full scale. */
extern const int32_t {prefix}_coefficients[{upper}_SECTIONS][5];

void {prefix}_init({prefix}_state *state);
void {prefix}_reset({prefix}_state *state);
/* One sample in Q31 (input / INPUT_SCALE, output / OUTPUT_SCALE, as 2^31 fractions):
   integer arithmetic only. */
int32_t {prefix}_step_q31({prefix}_state *state, int32_t input);
/* The same in physical units, in float32: the input rounded to Q31 (clipped at the full
   scale), the output scaled back. */
float {prefix}_step({prefix}_state *state, float input);
{CLOSE_HEADER}"""
    sections = "".join(_section(k, frac) for k, frac in enumerate(fp.fracs))
    saturate = _tracking(stored, limit_code) if limit_code is not None else ""
    flag = "    int saturated = 0;\n" if saturate else ""
    count = (
        f"    if (saturated != 0) {{\n        {prefix}_count(&state->saturated_outputs);\n    }}\n"
        if saturate
        else ""
    )
    source = f"""{comment(stored, vector, extra)}{PRAGMAS}
#include <math.h>
#include "{prefix}.h"

const int32_t {prefix}_coefficients[{upper}_SECTIONS][5] = {{
{rows}
}};

static int32_t sat32(int64_t v) {{
    int32_t result;
    if (v > (int64_t)INT32_MAX) {{
        result = INT32_MAX;
    }} else if (v < (int64_t)INT32_MIN) {{
        result = (int32_t)INT32_MIN;
    }} else {{
        result = (int32_t)v;
    }}
    return result;
}}

/* floor(v / 2^bits) for |v| < 2^63 and 1 <= bits <= 62: on a biased unsigned value, so no
   negative value is shifted (its right shift is implementation-defined). */
static int64_t floor_shift(int64_t v, unsigned int bits) {{
    const uint64_t biased = (uint64_t)v + 0x8000000000000000ULL;
    const uint64_t shifted = biased >> bits;
    const uint64_t offset = 0x8000000000000000ULL >> bits;
    return (int64_t)shifted - (int64_t)offset;
}}

{counter(prefix)}
void {prefix}_init({prefix}_state *state) {{ {prefix}_reset(state); }}

void {prefix}_reset({prefix}_state *state) {{
    int k;
    for (k = 0; k < {upper}_SECTIONS; ++k) {{
        state->s[k][0] = 0;
        state->s[k][1] = 0;
        state->r[k][0] = 0;
        state->r[k][1] = 0;
        state->r[k][2] = 0;
    }}
    state->nonfinite_inputs = 0U;
    state->clipped_inputs = 0U;
    state->saturated_outputs = 0U;
}}

int32_t {prefix}_step_q31({prefix}_state *state, int32_t input) {{
    const int32_t (*c)[5] = {prefix}_coefficients;
    int32_t x = input;
    int32_t y;
    int64_t acc;
    uint64_t low;
{flag}{sections}{saturate}{count}    return x;
}}

float {prefix}_step({prefix}_state *state, float input) {{
    float u = 0.0f;
    if (isfinite(input) == 0) {{
        {prefix}_count(&state->nonfinite_inputs);
    }} else {{
        const float q = input * {c_float(fp.input_factor(), True)};
        int32_t code;
        if (q >= 2147483648.0f) {{
            code = INT32_MAX;
            {prefix}_count(&state->clipped_inputs);
        }} else if (q <= -2147483648.0f) {{
            code = (int32_t)INT32_MIN;
            {prefix}_count(&state->clipped_inputs);
        }} else if (q >= 0.0f) {{
            code = (int32_t)(q + 0.5f);
        }} else {{
            code = (int32_t)(q - 0.5f);
        }}
        u = (float){prefix}_step_q31(state, code) * {c_float(fp.output_factor(), True)};
    }}
    return u;
}}
"""
    return header, source
