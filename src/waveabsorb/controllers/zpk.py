"""Zero-pole-gain transfer functions, evaluated and realized without polynomials.

A :class:`Zpk` is continuous (``dt is None``, roots in rad/s) or discrete (``dt`` in s,
roots in the z-plane). Evaluation is the product of root factors; realization is a cascade
of first- and second-order real sections. Neither ever forms a high-order polynomial,
whose coefficients would lose the clustered roots of a √s approximation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from waveabsorb._checks import read_only, shown
from waveabsorb._display import Rows, Summary, count, num, roots

_PAIR_TOLERANCE = 1e-9


def _as_roots(values, name: str) -> np.ndarray:
    roots = np.atleast_1d(np.asarray(values, dtype=complex)).ravel()
    if not np.all(np.isfinite(roots)):
        raise ValueError(f"{name} must be finite (got {shown(values)})")
    return roots


def _pair_conjugates(roots: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Split roots into real ones and one representative (Im > 0) of each conjugate pair."""
    if not roots.imag.any():  # the common case (√s approximations): all real
        return np.sort(roots.real), roots[:0]
    tol = _PAIR_TOLERANCE * np.maximum(1.0, np.abs(roots))
    real = roots[np.abs(roots.imag) <= tol].real
    upper = np.sort_complex(roots[roots.imag > tol])
    lower = np.sort_complex(roots[roots.imag < -tol].conj())
    if upper.size != lower.size or np.any(np.abs(upper - lower) > 1e-9 * np.abs(upper)):
        raise ValueError(f"{name} must come in complex-conjugate pairs")
    return np.sort(real), upper


@dataclass(frozen=True, repr=False)
class Zpk(Summary):
    """A rational transfer function ``gain · Π(x − zᵢ) / Π(x − pᵢ)``.

    Parameters
    ----------
    zeros, poles
        Roots (rad/s for continuous, z-plane for discrete); complex ones in conjugate pairs.
    gain
        The leading factor (not the DC gain).
    dt
        Sampling period (s) for a discrete transfer function, ``None`` for continuous.
    """

    zeros: np.ndarray
    poles: np.ndarray
    gain: float
    dt: float | None = None
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "zeros", _as_roots(self.zeros, "zeros"))
        object.__setattr__(self, "poles", _as_roots(self.poles, "poles"))
        if not np.isfinite(self.gain):
            raise ValueError(f"gain must be finite (got {shown(self.gain)})")
        object.__setattr__(self, "gain", float(self.gain))
        if self.dt is not None and not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a positive sampling period in s (got {shown(self.dt)})")
        if self.zeros.size > self.poles.size:
            raise ValueError(
                f"improper transfer function: {self.zeros.size} zeros > {self.poles.size} poles"
            )
        _pair_conjugates(self.zeros, "zeros")
        _pair_conjugates(self.poles, "poles")

    @property
    def order(self) -> int:
        return int(self.poles.size)

    def _summary(self) -> tuple[str, Rows]:
        where = f"discrete, T = {self.dt:g} s" if self.dt is not None else "continuous"
        unit = "" if self.dt is not None else " rad/s"
        head = (
            f"Zpk: {count(self.order, 'pole')}, {count(self.zeros.size, 'zero')}, "
            f"gain {num(self.gain)}, {where}"
        )
        rows = [("poles" + unit, roots(self.poles)), ("zeros" + unit, roots(self.zeros))]
        return head, ([("name", self.name)] if self.name else []) + rows

    @property
    def is_discrete(self) -> bool:
        return self.dt is not None

    def evaluate(self, x) -> np.ndarray:
        """Value at complex points ``x`` (s for continuous, z for discrete)."""
        x = np.asarray(x, dtype=complex)
        out = np.full(x.shape, self.gain, dtype=complex)
        for zero in self.zeros:
            out *= x - zero
        for pole in self.poles:
            out /= x - pole
        return out

    def frequency_response(self, omega_rad_s) -> np.ndarray:
        """Value at s = jω (continuous) or z = e^{jωT} (discrete)."""
        omega = np.asarray(omega_rad_s, dtype=float)
        point = 1j * omega if self.dt is None else np.exp(1j * omega * self.dt)
        return self.evaluate(point)

    def __mul__(self, other: Zpk | float) -> Zpk:
        """Series connection (or scaling by a real number)."""
        if isinstance(other, Zpk):
            if other.dt != self.dt:
                raise ValueError(f"cannot connect dt={self.dt} with dt={other.dt}")
            return Zpk(
                np.concatenate([self.zeros, other.zeros]),
                np.concatenate([self.poles, other.poles]),
                self.gain * other.gain,
                self.dt,
                name=f"{self.name}·{other.name}".strip("·"),
            )
        return Zpk(self.zeros, self.poles, self.gain * float(other), self.dt, name=self.name)

    __rmul__ = __mul__

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A real minimal realization ``(A, B, C, D)`` as a cascade of low-order sections.

        Computed once per object (it is immutable); the arrays are read-only.

        Each pole is paired with the nearest remaining zero; a real section
        ``(x − z)/(x − p) = 1 + (p − z)/(x − p)`` is realized as ``A = p, B = 1,
        C = p − z, D = 1``; complex pairs as second-order sections in modal (real Jordan)
        form. The same formulas serve continuous and discrete systems.
        """
        return self._realization

    @cached_property
    def _realization(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        sections = _sections(self)
        n = sum(len(section[0]) for section in sections)
        a = np.zeros((n, n))
        b = np.zeros((n, 1))
        c = np.zeros((1, n))
        d = self.gain
        offset = 0
        for sa, sb, sc, sd in sections:
            # Series: the output so far, c·x + d·u, drives this section (B = sb, a column).
            k = len(sa)
            rows = slice(offset, offset + k)
            a[rows, :offset] = np.outer(sb, c[0, :offset])
            a[rows, rows] = sa
            b[rows, 0] = np.multiply(sb, d)
            c[0, :offset] *= sd
            c[0, rows] = sc
            d = sd * d
            offset += k
        return read_only(a, b, c, np.array([[d]]))


Section = tuple[list, list, list, float]
"""(A as nested lists, B column, C row, D) of one first- or second-order section."""


def _sections(tf: Zpk) -> list[Section]:
    real_poles, complex_poles = _pair_conjugates(tf.poles, "poles")
    real_zeros, complex_zeros = _pair_conjugates(tf.zeros, "zeros")
    # Zeros as a pool of factors: complex pairs first to complex poles, then reals.
    zero_pairs = [complex(z) for z in complex_zeros]
    real_zero_pool = [float(z) for z in real_zeros]
    sections: list[Section] = []
    for pole in complex_poles:
        if zero_pairs:
            zero = zero_pairs.pop(0)
            num = (1.0, -2 * zero.real, abs(zero) ** 2)
        elif len(real_zero_pool) >= 2:
            z1, z2 = real_zero_pool.pop(0), real_zero_pool.pop(0)
            num = (1.0, -(z1 + z2), z1 * z2)
        elif real_zero_pool:
            z1 = real_zero_pool.pop(0)
            num = (0.0, 1.0, -z1)
        else:
            num = (0.0, 0.0, 1.0)
        sigma, omega = float(pole.real), float(pole.imag)
        sections.append(
            _biproper([[sigma, omega], [-omega, sigma]], num, -2 * sigma, sigma**2 + omega**2)
        )
    # Leftover complex zero pairs must be absorbed by two real poles.
    leftover_pairs = [(1.0, -2 * z.real, abs(z) ** 2) for z in zero_pairs]
    poles = [float(p) for p in real_poles]
    while leftover_pairs:
        num = leftover_pairs.pop(0)
        p1, p2 = poles.pop(0), poles.pop(0)
        sections.append(_biproper([[p1, 0.0], [1.0, p2]], num, -(p1 + p2), p1 * p2))
    for pole in poles:
        if real_zero_pool:
            zero = min(real_zero_pool, key=lambda z, p=pole: abs(z - p))
            real_zero_pool.remove(zero)
            # (x − z)/(x − p) = 1 + (p − z)/(x − p)
            sections.append(([[pole]], [1.0], [pole - zero], 1.0))
        else:
            sections.append(([[pole]], [1.0], [1.0], 0.0))
    return sections


def _biproper(a: list, num: tuple[float, float, float], d1: float, d2: float) -> Section:
    """Realize (n0x² + n1x + n2)/(x² + d1 x + d2) with the 2×2 A (whose char. poly it is).

    D = n0 and B = e₁; the strictly proper remainder r1 x + r0 fixes C through
    C·B = r1 and C·(A + d1 I)·B = r0, i.e. c₀ = r1, c₀(a₀₀ + d1) + c₁a₁₀ = r0
    (a₁₀ ≠ 0 for both forms used: −ω for a complex pair, 1 for two real poles).
    """
    n0, n1, n2 = num
    r1 = n1 - n0 * d1
    r0 = n2 - n0 * d2
    c1 = (r0 - r1 * (a[0][0] + d1)) / a[1][0]
    return a, [1.0, 0.0], [r1, c1], n0
