"""A digital controller's designed part in second-order sections of z, smooth in its parameters.

The designed part is a biproper D(z) at a sampling period T, ``n = order/2`` pole sections
and as many zero sections, with the parameter vector ``x = [log10|k|, (c, h) of each pole
section…, (c, h) of each zero section…]``:

* a section ``(c, h)`` has the roots ``c ± j|h|`` for h < 0 (a complex pair) and ``c ± h``
  for h ≥ 0 (two real roots); its monic polynomial ``z² − 2c z + c² − h|h|`` is
  continuously differentiable in (c, h), across the change from complex to real roots,
  which a root parametrization is not;
* the gain is ``sign · 10^x₀`` times the factor that gives the sections unit modulus at
  :data:`REFERENCE_HZ`, so that moving a root does not also move the loop gain.

Zeros may lie anywhere (|z| > 1: a non-minimum-phase controller). For D to be the matched
pole–zero image of a continuous C_d(s) (s = ln z / T, the form the controller file holds and
every loop command runs), its real roots must be positive: :func:`section_margins` states
that, and the poles' modulus bound, as inequalities a search keeps.
"""

from __future__ import annotations

import math

import numpy as np

from waveabsorb.controllers.zpk import Zpk

REFERENCE_HZ = 5.0
"""Frequency (Hz) at which the sections are normalized to unit modulus."""
POLE_RADIUS = 0.995
"""Largest modulus of a designed pole (ζ ≳ 0.005 at 16 Hz for T = 0.01 s)."""
REAL_ROOT_MIN = 1e-3
"""Least value of a real root: positive, so that ln z is real."""


def check_section_order(order: int) -> int:
    """An even order of at least 2 (the sections' count is ``order // 2``)."""
    if isinstance(order, bool) or not isinstance(order, int) or order < 2 or order % 2:
        raise ValueError(f"order must be an even integer ≥ 2 for z-sections (got {order!r})")
    return order


def parameter_count(order: int) -> int:
    """Entries of ``x`` for ``order`` (even): the gain and two per section on each side."""
    return 1 + 2 * check_section_order(order)


def _split(x: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    if x.shape != (parameter_count(order),):
        raise ValueError(f"x must have {parameter_count(order)} entries (got shape {x.shape})")
    n = order // 2
    return x[1 : 1 + 2 * n].reshape(n, 2), x[1 + 2 * n :].reshape(n, 2)


def section_polynomials(sections: np.ndarray) -> np.ndarray:
    """``(a1, a0)`` of ``z² + a1 z + a0`` per section ``(c, h)``; ``(n, 2)`` → ``(n, 2)``."""
    c, h = sections[:, 0], sections[:, 1]
    return np.column_stack([-2.0 * c, c * c - h * np.abs(h)])


def section_roots(sections: np.ndarray) -> np.ndarray:
    """The ``2n`` roots of the sections (conjugate pairs, or two real roots each)."""
    out = []
    for c, h in sections:
        out += [complex(c, h), complex(c, -h)] if h < 0 else [complex(c + h), complex(c - h)]
    return np.array(out, dtype=complex)


def _gain(x: np.ndarray, poles: np.ndarray, zeros: np.ndarray, sign: float, dt: float) -> float:
    z_ref = np.exp(2j * math.pi * REFERENCE_HZ * dt)
    p, q = section_polynomials(poles), section_polynomials(zeros)
    scale = np.prod(np.abs(z_ref**2 + p[:, 0] * z_ref + p[:, 1]))
    scale /= np.prod(np.abs(z_ref**2 + q[:, 0] * z_ref + q[:, 1]))
    return float(sign * 10.0 ** x[0] * scale)


def sections_discrete(x: np.ndarray, order: int, sign: float, dt: float) -> Zpk:
    """D(z) of ``x`` (module docstring) as a discrete ``Zpk`` at ``dt``."""
    poles, zeros = _split(x, order)
    gain = _gain(x, poles, zeros, sign, dt)
    return Zpk(section_roots(zeros), section_roots(poles), gain, dt, name=f"z-sections {order}")


def sections_realization(
    x: np.ndarray, order: int, sign: float, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``(A, b, c, d)`` of D(z): the biquads in series, each in controllable canonical form.

    Written out rather than taken from :meth:`Zpk.state_space` because a search
    differentiates the closed loop with respect to ``x``: this realization is a polynomial in
    the section coefficients, where one from the roots is not differentiable when a pair of
    roots turns from complex to real.
    """
    poles, zeros = _split(x, order)
    p, q = section_polynomials(poles), section_polynomials(zeros)
    n = p.shape[0]
    # Section i: (z² + q1 z + q0)/(z² + p1 z + p0) = 1 + r_i·(state), r_i = (q1 − p1, q0 − p0);
    # with unit feedthroughs, section i's input is u + Σ_{j<i} r_j·x_j and the output
    # u + Σ_j r_j·x_j.
    r = q - p
    a = np.zeros((2 * n, 2 * n))
    for i in range(n):
        a[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = [[-p[i, 0], -p[i, 1]], [1.0, 0.0]]
        a[2 * i, : 2 * i] = r[:i].ravel()
    b = np.zeros(2 * n)
    b[::2] = 1.0
    c, d = r.ravel(), 1.0
    gain = _gain(x, poles, zeros, sign, dt)
    return a, b, gain * c, gain * d


def section_margins(x: np.ndarray, order: int, radius: float = POLE_RADIUS) -> np.ndarray:
    """Inequalities ``≥ 0`` of an admissible ``x``: every pole of modulus ≤ ``radius``, every
    real root (pole or zero) ≥ :data:`REAL_ROOT_MIN`. One entry per pole section (modulus)
    and one per section (real roots; 1 for a complex pair)."""
    poles, zeros = _split(x, order)
    modulus = np.where(
        poles[:, 1] < 0,
        radius**2 - poles[:, 0] ** 2 - poles[:, 1] ** 2,
        radius - np.abs(poles[:, 0]) - poles[:, 1],
    )
    both = np.vstack([poles, zeros])
    real = np.where(both[:, 1] < 0, 1.0, both[:, 0] - both[:, 1] - REAL_ROOT_MIN)
    return np.concatenate([modulus, real])


def _pair_up(roots: np.ndarray, pad: list[float]) -> list[tuple[float, float]]:
    """Sections of ``roots`` (conjugate pairs and real roots), odd real roots paired with
    ``pad`` values."""
    upper = [r for r in roots if r.imag > 1e-12 * max(1.0, abs(r))]
    real = [float(r.real) for r in roots if abs(r.imag) <= 1e-12 * max(1.0, abs(r))]
    real = sorted(real + pad[: len(real) % 2])
    out = [(float(r.real), -float(r.imag)) for r in upper]
    for lo, hi in zip(real[::2], real[1::2], strict=True):
        out.append(((lo + hi) / 2.0, (hi - lo) / 2.0))
    return out


def discrete_sections(d: Zpk, order: int) -> tuple[np.ndarray, float]:
    """``(x, sign)`` of a biproper discrete ``d`` in sections of ``order`` (≥ d's, even):
    an odd real root is paired with a cancelling pole–zero pair at z = 0.5, and missing
    sections are such pairs too (neutral: the same D(z))."""
    check_section_order(order)
    if not d.is_discrete or d.zeros.size != d.poles.size:
        raise ValueError("d must be a biproper discrete transfer function")
    if d.poles.size > order:
        raise ValueError(f"d has {d.poles.size} poles: more than order = {order}")
    if d.gain == 0.0:
        raise ValueError("d has zero gain: no sections to start from")
    pads = [0.5 + 0.02 * i for i in range(order)]
    odd = bool(d.poles.size % 2)
    poles = _pair_up(d.poles, pads[:1] if odd else [])
    zeros = _pair_up(d.zeros, pads[:1] if odd else [])
    for i in range(order // 2 - len(poles)):
        poles.append((0.5, 0.1 + 0.05 * i))
        zeros.append((0.5, 0.1 + 0.05 * i))
    x = np.concatenate([[0.0], np.ravel(poles), np.ravel(zeros)])
    unit = _gain(x, *_split(x, order), 1.0, d.dt)
    # D's gain against the unit-normalized sections' (the padded pairs cancel exactly)
    x[0] = math.log10(abs(d.gain / unit))
    return x, float(np.sign(d.gain))


def continuous_image(d: Zpk) -> Zpk:
    """The biproper continuous C_d(s) whose matched pole–zero image at ``d.dt`` is ``d``:
    roots s = ln z / T (real for real z, which must be positive), gain matched at DC."""
    from waveabsorb.controllers.discretize import matched

    def logs(roots: np.ndarray) -> np.ndarray:
        real = np.abs(roots.imag) <= 1e-12 * np.maximum(1.0, np.abs(roots))
        if np.any(real & (roots.real <= 0.0)):
            raise ValueError("a real root of d is not positive: d is no matched image")
        s = np.log(roots.astype(complex)) / d.dt
        s[real] = s[real].real
        return s

    if d.zeros.size != d.poles.size:
        raise ValueError("d must be biproper")
    unit = Zpk(logs(d.zeros), logs(d.poles), 1.0)
    return Zpk(unit.zeros, unit.poles, d.gain / matched(unit, d.dt).gain, name="designed")
