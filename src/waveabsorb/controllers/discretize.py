"""Discretization of zero-pole-gain controllers: matched pole–zero and Tustin.

Both map roots one by one, never polynomials. python-control's ``sample_system(...,
'matched')`` works on transfer-function coefficients and fails for poles at s = 0, and
SciPy's ``cont2discrete`` costs a 1.3 s import of ``scipy.signal``; mapping roots is a few
lines and exact, so it is done here. The public functions check their arguments; the
private cores (``_matched``, ``_tustin``) trust them, for callers that checked already.
"""

from __future__ import annotations

import numpy as np

from waveabsorb._checks import bilinear_constant, check_dt
from waveabsorb.controllers.zpk import Zpk

_ORIGIN_TOLERANCE = 1e-12
MAX_EXPONENT = 700.0
"""Largest Re(r)·T of a root the matched map e^{rT} takes: e^709.8 is double's largest value."""


def _continuous(tf: Zpk) -> Zpk:
    if tf.dt is not None:
        raise ValueError("expected a continuous transfer function (dt is None)")
    return tf


def _split_origin(roots: np.ndarray) -> tuple[int, np.ndarray]:
    at_origin = np.abs(roots) <= _ORIGIN_TOLERANCE
    return int(np.count_nonzero(at_origin)), roots[~at_origin]


def matched(tf: Zpk, dt: float) -> Zpk:
    """Matched pole–zero discretization of a continuous ``tf`` at sampling period ``dt`` (s);
    see :func:`_matched` (the core, on checked arguments)."""
    return _matched(_continuous(tf), check_dt(dt))


def beyond_matched(roots, dt: float) -> int | None:
    """Index of the first root whose matched image e^{rT} overflows (Re(r)·T above
    :data:`MAX_EXPONENT`), or ``None``."""
    roots = np.asarray(roots, dtype=complex)
    beyond = np.flatnonzero(roots.real * dt > MAX_EXPONENT)
    return int(beyond[0]) if beyond.size else None


def matched_overflow(root: complex, dt: float) -> str:
    """Why ``root`` (rad/s) has no matched discretization at ``dt``: the end of a message."""
    where = f"{root.real:g}" if root.imag == 0 else f"{root.real:g}{root.imag:+g}j"
    return (
        f"at {where} rad/s has no matched discretization at T = {dt:g} s: e^(rT) = "
        f"e^{root.real * dt:.4g} overflows (Re(r)·T must be at most {MAX_EXPONENT:g})"
    )


def _matched(tf: Zpk, dt: float) -> Zpk:
    """Matched pole–zero discretization (thesis §III.B, eq. 3.18 with corrected signs).

    Each root r maps to e^{rT} (so a factor s + a becomes z − e^{−aT}); zeros at infinity
    map to z = −1. The gain matches the low-frequency behaviour: the DC gain
    ``H(z=1) = H(s=0)`` when that is finite, and in general the leading term
    ``A·s^{−m}`` (m = poles minus zeros at the origin) against ``A·((z − 1)/T)^{−m}``,
    so integrators and differentiators are matched too.
    """
    for kind, roots in (("zero", tf.zeros), ("pole", tf.poles)):
        index = beyond_matched(roots, dt)
        if index is not None:
            raise ValueError(f"a controller {kind} {matched_overflow(roots[index], dt)}")
    m_poles, poles = _split_origin(tf.poles)
    m_zeros, zeros = _split_origin(tf.zeros)
    excess = tf.poles.size - tf.zeros.size
    z_zeros = np.concatenate([np.exp(tf.zeros * dt), -np.ones(excess)])
    z_poles = np.exp(tf.poles * dt)
    # Leading low-frequency coefficient of the continuous function (origin roots removed).
    continuous_lead = tf.gain * np.prod(-zeros) / np.prod(-poles)
    finite_zeros = np.concatenate([np.exp(zeros * dt), -np.ones(excess)])
    discrete_lead = np.prod(1.0 - finite_zeros) / np.prod(1.0 - np.exp(poles * dt))
    m = m_poles - m_zeros
    gain = continuous_lead * dt**m / discrete_lead
    return Zpk(z_zeros, z_poles, float(np.real(gain)), dt, name=f"matched {tf.name}".strip())


def tustin(tf: Zpk, dt: float, *, prewarp_rad_s: float | None = None) -> Zpk:
    """Tustin discretization of a continuous ``tf`` at ``dt`` (s), optionally prewarped; see
    :func:`_tustin` (the core, on checked arguments)."""
    return _tustin(_continuous(tf), check_dt(dt), prewarp_rad_s=prewarp_rad_s)


def _tustin(tf: Zpk, dt: float, *, prewarp_rad_s: float | None = None) -> Zpk:
    """Tustin (bilinear) discretization, optionally prewarped to match at ``prewarp_rad_s``.

    With c = T/2 (or tan(ω₀T/2)/ω₀ when prewarped), s = (1/c)(z − 1)/(z + 1), so each factor
    s − r becomes ((1 − cr)/c)·(z − z_r)/(z + 1) with z_r = (1 + cr)/(1 − cr); zeros at
    infinity land at z = −1. Exact, root by root.
    """
    c = bilinear_constant(dt, prewarp_rad_s)
    for roots, name in ((tf.zeros, "zeros"), (tf.poles, "poles")):
        if np.any(np.isclose(c * roots, 1.0, rtol=0, atol=1e-14)):
            raise ValueError(f"{name} at s = 1/c cannot be mapped by Tustin at dt={dt}")
    excess = tf.poles.size - tf.zeros.size
    z_zeros = np.concatenate([(1 + c * tf.zeros) / (1 - c * tf.zeros), -np.ones(excess)])
    z_poles = (1 + c * tf.poles) / (1 - c * tf.poles)
    gain = tf.gain * np.prod((1 - c * tf.zeros) / c) / np.prod((1 - c * tf.poles) / c)
    return Zpk(z_zeros, z_poles, float(np.real(gain)), dt, name=f"tustin {tf.name}".strip())
