"""The reference stepping of an exported controller: what every target must compute.

Pure Python without any import, so that the ``python`` target is this code itself (its
functions are copied into the exported module) and the C target is checked against it
sample by sample.

Per sample, for each section in turn (transposed direct form II), with x the section's
input and s0, s1 its states::

    y   = b0·x + s0
    s0' = (b1·x − a1·y) + s1
    s1' = b2·x − a2·y

and the last section's y is the output. With a saturation limit L, an output beyond ±L is
clipped and — the anti-windup — no state is updated on that sample (conditional
integration: the near-integrator poles of a √s approximation cannot wind up while the
actuator is at its limit).

Precisions:

* ``float64``: IEEE double, in exactly that order of operations.
* ``float32``: every operation rounded to IEEE single. Rounding a double result to single
  is the correctly rounded single operation for +, − and × (double has more than twice
  single's 24 bits plus two), so this equals C's ``float`` arithmetic bit for bit.
* ``q31``: signals and states are 32-bit two's-complement fractions of each section's
  full scale, coefficients 32-bit integers with ``frac`` fractional bits (at most 30, so
  the three products of a step sum without 64-bit overflow); products are accumulated in
  64 bits and rounded half up by an arithmetic shift; every store saturates to 32 bits.
"""

import struct

_PACK = struct.Struct("f")
Q31_MAX = 2147483647
Q31_MIN = -2147483648


def f32(value):
    """The IEEE single nearest ``value``, as a Python float."""
    return _PACK.unpack(_PACK.pack(value))[0]


def _commit(states, new, y, limit):
    """Clip ``y`` at ``limit``, or else commit the ``new`` states; return the output.

    Shared by both arithmetics: a saturated sample leaves every state as it was, the
    same rule the generated C follows.
    """
    if limit is not None and (y > limit or y < -limit):
        return limit if y > 0 else -limit
    for state, (n0, n1) in zip(states, new, strict=True):
        state[0] = n0
        state[1] = n1
    return y


def step_float(coefficients, states, x, limit, single):
    """One sample through the cascade in float64 (``single`` false) or float32.

    ``coefficients``: a list of ``(b0, b1, b2, a1, a2)``; ``states``: a list of
    ``[s0, s1]``, updated in place unless the output saturates; ``limit``: the output
    limit or ``None``. Returns the output.
    """
    r = f32 if single else float
    new = []
    for (b0, b1, b2, a1, a2), (s0, s1) in zip(coefficients, states, strict=True):
        y = r(r(b0 * x) + s0)
        n0 = r(r(r(b1 * x) - r(a1 * y)) + s1)
        n1 = r(r(b2 * x) - r(a2 * y))
        new.append((n0, n1))
        x = y
    return _commit(states, new, x, limit)


def _saturate(value):
    return Q31_MAX if value > Q31_MAX else Q31_MIN if value < Q31_MIN else value


def _round_shift(value, bits):
    return (value + (1 << (bits - 1))) >> bits


def step_q31(coefficients, fracs, states, x, limit):
    """One sample through the cascade in fixed point (see the module docstring).

    ``coefficients``: a list of integer ``(b0, b1, b2, a1, a2)``; ``fracs``: each
    section's fractional bits; ``states``: integer ``[s0, s1]`` per section; ``x``: the
    input in Q31 of the first section's input scale; ``limit``: the output limit in Q31
    of the last section's scale, or ``None``. Returns the output in that Q31.
    """
    new = []
    for (b0, b1, b2, a1, a2), frac, (s0, s1) in zip(coefficients, fracs, states, strict=True):
        y = _saturate(_round_shift(b0 * x + (s0 << frac), frac))
        n0 = _saturate(_round_shift(b1 * x - a1 * y + (s1 << frac), frac))
        n1 = _saturate(_round_shift(b2 * x - a2 * y, frac))
        new.append((n0, n1))
        x = y
    return _commit(states, new, x, limit)
