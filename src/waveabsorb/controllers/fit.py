"""A stable, minimum-phase rational fit of a frequency response, in factored form.

Method: nonlinear least squares (SciPy's trust-region-reflective ``least_squares``) on the
complex logarithm of the ratio fit/target, ``log(F(jω)/C(jω))`` (its real part the relative
magnitude error in nepers, its imaginary part the phase error in rad), over the grid. The fit
is biproper of order N, ``F(s) = g · Π N_i(s) / Π D_i(s)``, each factor a quadratic
``s² + 2ζω s + ω²`` (one linear ``s + ω`` when N is odd) with ``ω = e^γ`` and ``ζ = e^β``.
A real quadratic is Hurwitz exactly when its two coefficients are positive, so every pole and
every zero lies in the open left half-plane by construction (a complex pair for ζ < 1, two
real roots for ζ > 1): no constraint can be violated, nothing is reflected afterwards. Box
bounds keep each ω inside a root band (default: a decade beyond the grid each side; for a
sampled loop the caller keeps it below Nyquist, where matched pole–zero mapping is faithful)
and ζ in [0.05, 20] for zeros, [0.3, 20] for poles (see :data:`POLE_DAMPING_MIN`). Nothing is
ever multiplied out into a high-order polynomial. Several starts are refined and the best
kept: vector fitting (:func:`~waveabsorb.controllers.fit_start.vector_fit`, a linear
least-squares pole relocation) and root frequencies log-spaced over the band (zeros leading
or lagging the poles), each with either sign of g; the result reports its own error and
checks the root locations it claims.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import check_count
from waveabsorb.controllers.fit_start import DAMPING_BOUNDS, section_start, vector_fit
from waveabsorb.controllers.zpk import Zpk

MAX_FIT_ORDER = 32
"""Largest fitted order (poles): beyond it the grid rarely determines the roots."""
_LOG_BOUND = 60.0
"""Bound on log|g| (e^60 ≈ 1e26): keeps a diverging start finite."""
POLE_DAMPING_MIN = 0.3
"""Least ζ of a fitted pole pair. Lower, a least-squares fit buys the phase lead a filter and
a hold take away with a resonance of its own near the top of the root band, which the loop
around a lightly damped beam then destabilizes (seen on the FSS at ζ = 0.05, 40 Hz)."""


@dataclass(frozen=True)
class RationalFit:
    """A fitted ``Zpk`` and how well it fits.

    Attributes
    ----------
    zpk
        The fit (continuous, rad/s); ``order`` poles and as many zeros.
    max_relative_error, rms_relative_error
        Largest and RMS ``|F − C|/|C|`` over the grid.
    poles_in_lhp, zeros_in_lhp
        Every pole (zero) has a negative real part: checked on the roots, not assumed.
    parameters
        The fitted parameters ``[log|g|, zero sections…, pole sections…]`` (see
        :func:`sections_zpk`), for a search that starts from the fit.
    sign
        Sign of g.
    method
        A one-line statement of the method.
    """

    zpk: Zpk
    max_relative_error: float
    rms_relative_error: float
    poles_in_lhp: bool
    zeros_in_lhp: bool
    parameters: np.ndarray
    sign: float
    method: str = "log-ratio least squares, Hurwitz quadratic sections (ω, ζ > 0), bounded"


def _sections(order: int) -> list[int]:
    """Degrees of the factors of one side: quadratics, one linear factor when odd."""
    return [2] * (order // 2) + [1] * (order % 2)


def _factor_logs(x: np.ndarray, s: np.ndarray, degrees: list[int]) -> np.ndarray:
    """Σ log(factor(s)) of one side from its parameters (continuous in ω for Im s > 0)."""
    out = np.zeros(s.shape, dtype=complex)
    i = 0
    for degree in degrees:
        if degree == 2:
            w, zeta = np.exp(x[i]), np.exp(x[i + 1])
            out += np.log(s * s + 2 * zeta * w * s + w * w)
            i += 2
        else:
            out += np.log(s + np.exp(x[i]))
            i += 1
    return out


def _factor_derivatives(x: np.ndarray, s: np.ndarray, degrees: list[int]) -> np.ndarray:
    """∂ Σ log(factor) / ∂ parameters, ``(n, n_parameters)``."""
    columns = []
    i = 0
    for degree in degrees:
        if degree == 2:
            w, zeta = np.exp(x[i]), np.exp(x[i + 1])
            q = s * s + 2 * zeta * w * s + w * w
            columns += [(2 * zeta * w * s + 2 * w * w) / q, 2 * zeta * w * s / q]
            i += 2
        else:
            c = np.exp(x[i])
            columns.append(c / (s + c))
            i += 1
    return np.stack(columns, axis=1)


def _cosh_sqrt(u: np.ndarray | float) -> tuple[float, float]:
    """``cosh(√u)`` and its derivative ``sinh(√u)/(2√u)``, for either sign of u (entire)."""
    if abs(u) < 1e-8:
        return 1.0 + u / 2.0, 0.5 + u / 24.0
    if u > 0:
        r = np.sqrt(u)
        return float(np.cosh(r)), float(np.sinh(r) / (2 * r))
    r = np.sqrt(-u)
    return float(np.cos(r)), float(np.sin(r) / (2 * r))


def _z_sections(x: np.ndarray, dt: float, degrees: list[int]):
    """Per section: the matched z-polynomial's coefficients and their parameter derivatives.

    A quadratic ``s² + 2ζωs + ω²`` (roots r±) maps to ``z² − σz + π`` with
    ``σ = e^{r₊T} + e^{r₋T} = 2e^{−a}cosh(√u)``, ``π = e^{−2a}``, ``a = ζωT``,
    ``u = (ωT)²(ζ² − 1)``: smooth through ζ = 1, where the roots coincide. A linear
    ``s + ω`` maps to ``z − e^{−ωT}``.
    """
    out, i = [], 0
    for degree in degrees:
        if degree == 2:
            wt, zeta = np.exp(x[i]) * dt, np.exp(x[i + 1])
            a, u = zeta * wt, wt * wt * (zeta * zeta - 1.0)
            c, dc = _cosh_sqrt(u)
            sigma, pi_ = 2 * np.exp(-a) * c, np.exp(-2 * a)
            d_sigma = (2 * np.exp(-a) * (-a * c + dc * 2 * u),
                       2 * np.exp(-a) * (-a * c + dc * 2 * wt * wt * zeta * zeta))  # fmt: skip
            out.append((2, sigma, pi_, d_sigma, (-2 * a * pi_, -2 * a * pi_)))
            i += 2
        else:
            wt = np.exp(x[i]) * dt
            out.append((1, np.exp(-wt), None, (-wt * np.exp(-wt),), None))
            i += 1
    return out


def _z_logs(x: np.ndarray, z: np.ndarray, dt: float, degrees: list[int]) -> np.ndarray:
    """Σ log of one side's matched factors at ``z``, each phase unwrapped along the grid."""
    out = np.zeros(z.shape, dtype=complex)
    for degree, sigma, pi_, _, _ in _z_sections(x, dt, degrees):
        factor = z * z - sigma * z + pi_ if degree == 2 else z - sigma
        out += np.log(np.abs(factor)) + 1j * np.unwrap(np.angle(factor))
    return out


def _z_derivatives(x: np.ndarray, z: np.ndarray, dt: float, degrees: list[int]) -> np.ndarray:
    """∂ :func:`_z_logs` / ∂ parameters, ``(n, n_parameters)``."""
    columns = []
    for degree, sigma, pi_, d_sigma, d_pi in _z_sections(x, dt, degrees):
        if degree == 2:
            q = z * z - sigma * z + pi_
            columns += [(-z * ds + dp) / q for ds, dp in zip(d_sigma, d_pi, strict=True)]
        else:
            columns.append(-d_sigma[0] / (z - sigma))
    return np.stack(columns, axis=1)


def _bounds(
    degrees: list[int], low: float, high: float, zeta_low: float = DAMPING_BOUNDS[0]
) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds of one side's parameters: log ω in the root band, log ζ in
    [zeta_low, DAMPING_BOUNDS[1]]."""
    lo, hi = [], []
    for degree in degrees:
        lo.append(np.log(low))
        hi.append(np.log(high))
        if degree == 2:
            lo.append(np.log(zeta_low))
            hi.append(np.log(DAMPING_BOUNDS[1]))
    return np.array(lo), np.array(hi)


def _roots(x: np.ndarray, degrees: list[int]) -> np.ndarray:
    roots = []
    i = 0
    for degree in degrees:
        if degree == 2:
            w, zeta = np.exp(x[i]), np.exp(x[i + 1])
            disc = w * np.sqrt(complex(zeta * zeta - 1.0))
            roots += [-zeta * w + disc, -zeta * w - disc]
            i += 2
        else:
            roots.append(-np.exp(x[i]))
            i += 1
    out = np.array(roots, dtype=complex)
    out.imag[np.abs(out.imag) <= 1e-12 * np.abs(out)] = 0.0
    return out


def _initial(frequencies: np.ndarray, degrees: list[int]) -> np.ndarray:
    """Parameters of factors with real roots at the given frequencies (rad/s)."""
    x, i = [], 0
    for degree in degrees:
        if degree == 2:
            w1, w2 = frequencies[i], frequencies[i + 1]
            w = np.sqrt(w1 * w2)
            x += [np.log(w), np.log((w1 + w2) / (2 * w))]
        else:
            x.append(np.log(frequencies[i]))
        i += degree
    return np.array(x)


def fit_rational(
    omega_rad_s: np.ndarray,
    values: np.ndarray,
    order: int,
    *,
    weights: np.ndarray | None = None,
    root_band_rad_s: tuple[float, float] | None = None,
    dt: float | None = None,
) -> RationalFit:
    """Fit ``values`` (complex, at ``s = jω``) by a stable, minimum-phase biproper ``Zpk``.

    With ``dt`` the fit is of the controller as a sampled loop runs it: the continuous
    ``Zpk`` returned is the one whose matched pole–zero discretization at ``dt``
    (:func:`~waveabsorb.controllers.discretize.matched`, each root ``r`` to ``e^{rT}``, DC
    gain kept) has the response ``values`` at ``z = e^{jωT}``; the errors reported are of
    that discretization.

    Parameters
    ----------
    omega_rad_s
        Increasing positive frequencies (rad/s), ``(n,)``, ``n ≥ 2·order + 1``.
    values
        Target response ``C(jω)``, ``(n,)``, finite and nonzero.
    order
        Poles (= zeros) of the fit, 1 … :data:`MAX_FIT_ORDER`.
    weights
        Positive per-frequency weights of the residual, ``(n,)`` (default 1).
    root_band_rad_s
        ``(low, high)``: each section's ω within it (default: a decade beyond the grid; a
        section with ζ > 1 has one real root beyond ω).
    dt
        Sampling period (s) of a matched-pole–zero implementation, or ``None``.

    Returns
    -------
    RationalFit

    Examples
    --------
    >>> import numpy as np
    >>> w = np.geomspace(1.0, 100.0, 60)
    >>> fit = fit_rational(w, (1j * w + 3.0) / (1j * w + 30.0), 1)
    >>> np.round(fit.zpk.zeros.real, 6).tolist(), np.round(fit.zpk.poles.real, 6).tolist()
    ([-3.0], [-30.0])
    """
    from scipy.optimize import least_squares

    order = check_count(order, "order", 1, MAX_FIT_ORDER)
    omega = np.asarray(omega_rad_s, dtype=float).ravel()
    target = np.asarray(values, dtype=complex).ravel()
    if omega.size != target.size:
        raise ValueError(f"values has {target.size} entries for {omega.size} frequencies")
    if omega.size < 2 * order + 1:
        raise ValueError(
            f"a fit of order {order} needs at least {2 * order + 1} frequencies (got {omega.size})"
        )
    if not (np.all(np.isfinite(omega)) and np.all(omega > 0) and np.all(np.diff(omega) > 0)):
        raise ValueError("omega_rad_s must be increasing, positive and finite")
    if not (np.all(np.isfinite(target)) and np.all(target != 0)):
        raise ValueError("values must be finite and nonzero (a log-ratio fit)")
    w = np.ones(omega.size) if weights is None else np.asarray(weights, dtype=float).ravel()
    if w.shape != omega.shape or not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError("weights must be positive and finite, one per frequency")
    s = 1j * omega
    log_target = np.log(np.abs(target)) + 1j * np.unwrap(np.angle(target))
    degrees = _sections(order)
    n_side = sum(2 if d == 2 else 1 for d in degrees)

    if dt is not None:
        from waveabsorb._checks import check_dt

        dt = check_dt(dt)
        if omega[-1] >= np.pi / dt:
            raise ValueError(f"omega_rad_s must stay below the Nyquist frequency {np.pi / dt:g}")
    z = None if dt is None else np.exp(s * dt)

    def model(x: np.ndarray, sign: float) -> np.ndarray:
        if z is None:
            core = _factor_logs(x[1 : 1 + n_side], s, degrees)
            core -= _factor_logs(x[1 + n_side :], s, degrees)
        else:
            core = _z_logs(x[1 : 1 + n_side], z, dt, degrees)
            core -= _z_logs(x[1 + n_side :], z, dt, degrees)
        return x[0] + core + (0.0 if sign > 0 else 1j * np.pi)

    def residual(x: np.ndarray, sign: float, turns: float) -> np.ndarray:
        # Both phases are continuous in ω (each factor's is, Im q > 0): the branch is one
        # whole number of turns, fixed per start, never a jump inside the grid.
        diff = model(x, sign) - log_target - 2j * np.pi * turns
        return np.concatenate([w * diff.real, w * diff.imag])

    def jacobian(x: np.ndarray, sign: float, turns: float) -> np.ndarray:
        if z is None:
            top = _factor_derivatives(x[1 : 1 + n_side], s, degrees)
            bottom = _factor_derivatives(x[1 + n_side :], s, degrees)
        else:
            top = _z_derivatives(x[1 : 1 + n_side], z, dt, degrees)
            bottom = _z_derivatives(x[1 + n_side :], z, dt, degrees)
        columns = np.concatenate([np.ones((s.size, 1)), top, -bottom], axis=1)
        return np.concatenate([w[:, None] * columns.real, w[:, None] * columns.imag])

    low, high = (omega[0] / 10.0, omega[-1] * 10.0) if root_band_rad_s is None else root_band_rad_s
    if not (np.isfinite(low) and np.isfinite(high) and 0 < low < high):
        raise ValueError(f"root_band_rad_s must be 0 < low < high (got {root_band_rad_s!r})")
    lower, upper = parameter_bounds(order, low, high)
    best = None
    starts = []
    for reach in (1.0, 3.0):  # root frequencies over the band, and wider
        lo = max(omega[0] / reach, low * 1.01)
        hi = min(omega[-1] * reach, high / 1.01)
        spread = np.geomspace(max(lo, low * 1.01), min(hi, high / 1.01), 2 * order)
        for zeros_first in (True, False):
            starts.append((spread[0::2], spread[1::2]) if zeros_first else
                          (spread[1::2], spread[0::2]))  # fmt: skip
    fitted = vector_fit(s, target, order)  # a start only (for dt: the shape in s)
    seeds = [np.concatenate([[0.0], _initial(zf, degrees), _initial(pf, degrees)])
             for zf, pf in starts]  # fmt: skip
    if fitted is not None:
        vp, vz = fitted
        if vz.size == order:
            seeds.insert(0, np.concatenate([[0.0], section_start(vz, degrees, low, high),
                                            section_start(vp, degrees, low, high)]))  # fmt: skip
    for seed in seeds:
        for sign in (1.0, -1.0):
            x0 = seed.copy()
            x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)
            gap = log_target - model(x0, sign)
            x0[0] = float(np.median(gap.real))
            turns = -float(np.round(np.median(gap.imag) / (2 * np.pi)))
            result = least_squares(
                residual, x0, jac=jacobian, args=(sign, turns),
                method="trf", x_scale=1.0,
                bounds=(lower, upper), xtol=1e-14, ftol=1e-14, gtol=1e-14,
                max_nfev=50 * x0.size,
            )  # fmt: skip
            if best is None or result.cost < best[0].cost:
                best = (result, sign)
    result, sign = best
    zpk = sections_zpk(result.x, order, sign)
    if z is None:
        error = np.abs(zpk.evaluate(s) - target) / np.abs(target)
    else:
        from waveabsorb.controllers.discretize import matched

        # x[0] is the discrete leading gain: the continuous one follows from the DC match.
        dc = np.prod(1 - np.exp(zpk.zeros * dt)) / np.prod(1 - np.exp(zpk.poles * dt))
        scale = float(np.real(dc * np.prod(-zpk.poles) / np.prod(-zpk.zeros)))
        zpk = Zpk(zpk.zeros, zpk.poles, zpk.gain * scale, name=zpk.name)
        result.x[0] = float(np.log(abs(zpk.gain)))
        error = np.abs(matched(zpk, dt).frequency_response(omega) - target) / np.abs(target)
    return RationalFit(
        zpk=zpk,
        max_relative_error=float(np.max(error)),
        rms_relative_error=float(np.sqrt(np.mean(error**2))),
        poles_in_lhp=bool(np.all(zpk.poles.real < 0)),
        zeros_in_lhp=bool(np.all(zpk.zeros.real < 0)),
        parameters=result.x.copy(),
        sign=sign,
    )


def parameter_bounds(
    order: int, low: float, high: float, pole_damping_min: float = POLE_DAMPING_MIN
) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds of a parameter vector of :func:`sections_zpk`: each section's ω in
    [low, high], zero ζ in :data:`DAMPING_BOUNDS`, pole ζ from ``pole_damping_min``."""
    zl, zu = _bounds(_sections(order), low, high)
    pl, pu = _bounds(_sections(order), low, high, pole_damping_min)
    return np.concatenate([[-_LOG_BOUND], zl, pl]), np.concatenate([[_LOG_BOUND], zu, pu])


def sections_zpk(parameters: np.ndarray, order: int, sign: float = 1.0) -> Zpk:
    """The biproper ``Zpk`` of a parameter vector ``[log|g|, zero sections, pole sections]``.

    Each side has ``order // 2`` quadratics ``s² + 2ζω s + ω²`` (parameters log ω, log ζ)
    and, for odd ``order``, one ``s + ω`` (log ω); every root is in the open left half-plane.
    """
    degrees = _sections(order)
    n_side = sum(2 if d == 2 else 1 for d in degrees)
    x = np.asarray(parameters, dtype=float)
    if x.size != 1 + 2 * n_side:
        raise ValueError(f"parameters must have {1 + 2 * n_side} entries (got {x.size})")
    zeros = _roots(x[1 : 1 + n_side], degrees)
    poles = _roots(x[1 + n_side :], degrees)
    return Zpk(zeros, poles, sign * float(np.exp(x[0])), name=f"order {order}")
