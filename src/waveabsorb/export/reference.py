"""The reference stepping of an exported controller: what every target must compute.

Pure Python with only the standard library, so that the ``python`` target is this code
itself (its functions are copied into the exported module) and the C target is checked
against it sample by sample.

Per sample, for each section in turn (transposed direct form II), with x the section's
input and s0, s1 its states::

    y   = b0·x + s0
    s0' = (b1·x + s1) − a1·y
    s1' = b2·x − a2·y

in that order of operations, which is CMSIS-DSP's (``arm_biquad_cascade_df2T_f32/_f64``
for Cortex-M and generic cores, with its a's negated), and the last section's y is the
output u.

**Saturation and anti-windup** (:mod:`waveabsorb.export.antiwindup`): with a limit L, an
output beyond ±L is clipped, and every new state is corrected by its tracking gain times
the excess, ``s' += K·(sat(u) − u)``: the states follow the ones that would have given the
clipped output, so the output comes off the limit as soon as the unsaturated controller's
would (within the bound the module proves).

**Fault policy** (every input bit pattern has a defined result):

* a non-finite input (NaN, ±Inf) is not used: the output is 0 (no actuation: the structure
  is passive without it), the states are kept, and ``faults[0]`` counts it;
* a finite input beyond the input range ±R (the sensor's full scale) is clipped to ±R and
  ``faults[1]`` counts it;
* ``faults[2]`` counts saturated outputs. Each count stops at 2³² − 1.

Precisions:

* ``float64``: IEEE double, in exactly that order of operations.
* ``float32``: every operation rounded to IEEE single. Rounding a double result to single
  is the correctly rounded single operation for +, − and × (double has more than twice
  single's 24 bits plus two), so this equals C's ``float`` arithmetic bit for bit.
* ``q31``: signals and states are 32-bit two's-complement fractions of each section's
  full scale, coefficients 32-bit integers with ``frac`` fractional bits (at most 30, so a
  node's products sum without 64-bit overflow); products are accumulated in 64 bits and
  quantized by flooring **with error feedback**: the bits a node drops are kept and added
  to that node's next accumulation, so a node's rounding error is a first difference
  (it has no DC part) and zero input decays to within a few LSB instead of sticking at a
  near-integrator's dead band; every store saturates to 32 bits. ``step_q31_float`` is the
  physical-units wrapper in float32 (no double arithmetic).
"""

import math
import struct

_PACK = struct.Struct("f")
Q31_MAX = 2147483647
Q31_MIN = -2147483648
COUNT_MAX = 4294967295


def f32(value):
    """The IEEE single nearest ``value``, as a Python float (±inf beyond single's range,
    as C's conversion gives)."""
    try:
        return _PACK.unpack(_PACK.pack(value))[0]
    except OverflowError:
        return math.copysign(math.inf, value)


def _count(faults, index):
    if faults[index] < COUNT_MAX:
        faults[index] += 1


def _store(states, new):
    """The sections' new states, in place."""
    for state, (n0, n1) in zip(states, new, strict=True):
        state[0] = n0
        state[1] = n1


def step_float(coefficients, tracking, states, x, limit, input_range, single, faults):
    """One sample through the cascade in float64 (``single`` false) or float32.

    ``coefficients``: a list of ``(b0, b1, b2, a1, a2)``; ``tracking``: per section the
    anti-windup gains ``(k0, k1)`` of its states; ``states``: a list of ``[s0, s1]``,
    updated in place; ``limit``: the output limit or ``None``; ``input_range``: R or
    ``None`` (no clipping); ``faults``: the three counters, updated in place. Every value
    is already of the target's type. Returns the output.
    """
    r = f32 if single else float
    if not math.isfinite(x):
        _count(faults, 0)
        return 0.0
    if input_range is not None and (x > input_range or x < -input_range):
        x = input_range if x > 0 else -input_range
        _count(faults, 1)
    new = []
    for (b0, b1, b2, a1, a2), (s0, s1) in zip(coefficients, states, strict=True):
        y = r(r(b0 * x) + s0)
        n0 = r(r(r(b1 * x) + s1) - r(a1 * y))
        n1 = r(r(b2 * x) - r(a2 * y))
        new.append((n0, n1))
        x = y
    if limit is not None and (x > limit or x < -limit):
        clipped = limit if x > 0 else -limit
        excess = r(clipped - x)
        new = [
            (r(n0 + r(k0 * excess)), r(n1 + r(k1 * excess)))
            for (n0, n1), (k0, k1) in zip(new, tracking, strict=True)
        ]
        x = clipped
        _count(faults, 2)
    _store(states, new)
    return x


def _saturate(value):
    return Q31_MAX if value > Q31_MAX else Q31_MIN if value < Q31_MIN else value


def _node(accumulator, frac, remainders, index):
    """Floor ``accumulator`` by ``frac`` bits with error feedback: the dropped bits of the
    previous sample are added first, this sample's are kept (``remainders[index]``)."""
    accumulator += remainders[index]
    remainders[index] = accumulator & ((1 << frac) - 1)
    return _saturate(accumulator >> frac)


def step_q31(coefficients, fracs, tracking, states, remainders, x, limit, faults):
    """One sample through the cascade in fixed point (see the module docstring).

    ``coefficients``: a list of integer ``(b0, b1, b2, a1, a2)``; ``fracs``: each
    section's fractional bits; ``tracking``: per section ``((k0, f0), (k1, f1))``, the
    anti-windup gains as integers with their fractional bits; ``states``: integer
    ``[s0, s1]`` per section; ``remainders``: per section the dropped bits ``[ry, r0, r1]``
    of its three nodes; ``x``: the input in Q31 of the first section's input scale;
    ``limit``: the output limit in Q31 of the last section's scale, or ``None``.
    Returns the output in that Q31.
    """
    new = []
    for (b0, b1, b2, a1, a2), frac, (s0, s1), rest in zip(
        coefficients, fracs, states, remainders, strict=True
    ):
        y = _node(b0 * x + (s0 << frac), frac, rest, 0)
        n0 = _node(b1 * x - a1 * y + (s1 << frac), frac, rest, 1)
        n1 = _node(b2 * x - a2 * y, frac, rest, 2)
        new.append((n0, n1))
        x = y
    if limit is not None and (x > limit or x < -limit):
        clipped = limit if x > 0 else -limit
        excess = clipped - x
        new = [
            (_saturate(n0 + ((k0 * excess) >> f0)), _saturate(n1 + ((k1 * excess) >> f1)))
            for (n0, n1), ((k0, f0), (k1, f1)) in zip(new, tracking, strict=True)
        ]
        x = clipped
        _count(faults, 2)
    _store(states, new)
    return x


def q31_code(value, input_scale, faults):
    """A physical float32 input as its Q31 code (``input_scale``: f32(2³¹/R)), or ``None``
    for a non-finite one (counted). Beyond the full scale it clips (counted); inside, it
    rounds half away from zero, every operation in float32."""
    if not math.isfinite(value):
        _count(faults, 0)
        return None
    q = f32(value * input_scale)
    if q >= 2147483648.0:
        _count(faults, 1)
        return Q31_MAX
    if q <= -2147483648.0:
        _count(faults, 1)
        return Q31_MIN
    return math.trunc(f32(q + 0.5)) if q >= 0.0 else math.trunc(f32(q - 0.5))


def q31_value(code, output_scale):
    """A Q31 output code in physical units, in float32 (``output_scale``: f32(U/2³¹))."""
    return f32(f32(float(code)) * output_scale)
