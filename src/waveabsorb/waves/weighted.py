"""Weighted H∞ design of the closed-loop scattering matrix, with a fixed part of the loop.

The thesis' closing recommendation (Ch. V): put the sensor filter and the sampling inside
the minimization instead of adding them after it. At each frequency the controller the
junction sees is ``C_tot = C_d · P_f``: the designed part ``C_d`` times a fixed part
``P_f(jω)`` known in advance (:class:`FixedPart`: the sensor low-pass, the zero-order hold's
exact response ``(1 − e^{−jωT})/(jωT)``, a computation delay ``e^{−jωτ}``, a first-order
actuator/amplifier). The weighted problem is

    minimize over H:  σ̄( [ W_r(jω)·Qᴴ S_cl ;  W_u(jω)·H T ] ),   S_cl = S + B H T,

the reflected waves (``Qᴴ S_cl``, the part of ``S_cl`` the actuators reach; see
:mod:`~waveabsorb.waves.design`) weighted by ``W_r``, the normalized control effort
``u = H T a`` by ``W_u``. It is convex in ``H`` at each frequency and solved there (the
per-frequency, irrational optimum); ``K = H(I + GH)⁻¹`` gives ``C_tot`` and
``C_d = C_tot / P_f``. Because each frequency's value is free, the fixed part cannot change
the optimal ``σ̄``: it changes what ``C_d`` must be (``P_f``'s lag must be bought back by
lead), and so how well a causal, stable, low-order ``C_d`` can follow it; that is the
fitting step (:mod:`waveabsorb.controllers.fit`), whose achieved weighted ``σ̄`` is reported
against this per-frequency bound.

With ``W_r = 1``, no effort weight and no fixed part this is exactly the thesis' problem:
``X = ½``, ``σ̄ = 1/√2``, ``C_tot = κ√s`` (eq. 2.66).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from waveabsorb.waves.basis import WaveMedium
from waveabsorb.waves.design import (
    _minimize_one,
    check_omega,
    controllable_basis,
    largest_singular_value,
    loop_k_from_h,
    normalized_to_physical,
    physical_to_normalized,
)
from waveabsorb.waves.junction import FourBlock, Junction
from waveabsorb.waves.noncollocated import offset_four_block

SENSOR_FILTER_DAMPING = 0.707
"""Damping ratio of the second-order sensor filter (the same as
:data:`waveabsorb.controllers.laws.FILTER_DAMPING`, which this layer may not import)."""


def _positive(value: float | None, name: str, unit: str, allow_none: bool = True) -> float | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
        raise ValueError(f"{name} must be a number (got {value!r})")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite positive number ({unit}) (got {value!r})")
    return float(value)


@dataclass(frozen=True)
class Weight:
    """A frequency weight ``W(s) = gain · (1 + s/zero)/(1 + s/pole)`` (either factor optional).

    Attributes
    ----------
    gain
        Positive gain (dimensionless).
    zero_rad_s, pole_rad_s
        Corner frequencies (rad/s) of the optional first-order shaping, ``None`` for none.
    """

    gain: float = 1.0
    zero_rad_s: float | None = None
    pole_rad_s: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _positive(self.gain, "weight gain", "", False))
        object.__setattr__(self, "zero_rad_s", _positive(self.zero_rad_s, "weight zero", "rad/s"))
        object.__setattr__(self, "pole_rad_s", _positive(self.pole_rad_s, "weight pole", "rad/s"))

    def evaluate(self, s: np.ndarray) -> np.ndarray:
        """``W(s)``, ``s``'s shape."""
        s = np.asarray(s, dtype=complex)
        value = self.gain * np.ones_like(s)
        if self.zero_rad_s is not None:
            value = value * (1.0 + s / self.zero_rad_s)
        if self.pole_rad_s is not None:
            value = value / (1.0 + s / self.pole_rad_s)
        return value


@dataclass(frozen=True)
class FixedPart:
    """The part of the loop known in advance, in series with the designed controller.

    Attributes
    ----------
    filter_cutoff_rad_s
        Second-order sensor low-pass ``ω_c²/(s² + 2ζω_c s + ω_c²)`` (rad/s), or ``None``.
    filter_damping
        Its ζ.
    ts_s
        Sampling period T (s) of a sampled loop: the zero-order hold's exact frequency response
        ``(1 − e^{−sT})/(sT)`` (magnitude sinc(ωT/2), phase −ωT/2), or ``None``.
    delay_s
        Computation delay τ (s): ``e^{−sτ}``.
    actuator_pole_rad_s
        First-order actuator/amplifier ``1/(1 + s/p)`` (rad/s), or ``None``.
    digital_filter
        The filter runs in the controller at T, discretized by matched pole–zero (poles
        ``e^{pT}``, its two zeros at infinity to ``z = −1``, DC gain 1), as the loop's laws
        are; its response is then that at ``z = e^{jωT}``. Needs ``ts_s``.
    """

    filter_cutoff_rad_s: float | None = None
    filter_damping: float = SENSOR_FILTER_DAMPING
    ts_s: float | None = None
    delay_s: float = 0.0
    actuator_pole_rad_s: float | None = None
    digital_filter: bool = False

    def __post_init__(self) -> None:
        wc = _positive(self.filter_cutoff_rad_s, "filter_cutoff_rad_s", "rad/s")
        object.__setattr__(self, "filter_cutoff_rad_s", wc)
        if not 0.0 < self.filter_damping < 1.0:
            raise ValueError(f"filter_damping must be in (0, 1) (got {self.filter_damping!r})")
        ts = _positive(self.ts_s, "ts_s", "s")
        object.__setattr__(self, "ts_s", ts)
        if not (math.isfinite(self.delay_s) and self.delay_s >= 0.0):
            raise ValueError(f"delay_s must be finite and non-negative (got {self.delay_s!r})")
        pole = _positive(self.actuator_pole_rad_s, "actuator_pole_rad_s", "rad/s")
        object.__setattr__(self, "actuator_pole_rad_s", pole)
        if self.digital_filter and ts is None:
            raise ValueError("digital_filter needs the sampling period ts_s")
        if wc is not None and ts is not None and wc >= math.pi / ts:
            raise ValueError(
                f"filter_cutoff_rad_s = {wc:g} rad/s is not below the Nyquist frequency "
                f"{math.pi / ts:g} rad/s of ts_s = {ts:g} s"
            )

    @property
    def is_empty(self) -> bool:
        return (
            self.filter_cutoff_rad_s is None
            and self.ts_s is None
            and self.delay_s == 0.0
            and self.actuator_pole_rad_s is None
        )

    def filter_response(self, s: np.ndarray) -> np.ndarray:
        """The sensor filter alone (1 without one), ``s``'s shape."""
        s = np.asarray(s, dtype=complex)
        if self.filter_cutoff_rad_s is None:
            return np.ones_like(s)
        wc, zeta = self.filter_cutoff_rad_s, self.filter_damping
        if self.digital_filter:
            z = np.exp(s * self.ts_s)
            pole = np.exp(wc * complex(-zeta, math.sqrt(1 - zeta**2)) * self.ts_s)
            at_one = 4.0 / abs(1.0 - pole) ** 2  # F_d(1) = 1 fixes the gain
            return (z + 1.0) ** 2 / ((z - pole) * (z - np.conj(pole))) / at_one
        return wc**2 / (s**2 + 2 * zeta * wc * s + wc**2)

    def response(self, s: np.ndarray) -> np.ndarray:
        """``P_f(s)``, ``s``'s shape (evaluated at ``s = jω`` for the ZOH's exact response)."""
        s = np.asarray(s, dtype=complex)
        value = self.filter_response(s)
        if self.ts_s is not None:
            x = s * self.ts_s
            small = np.abs(x) < 1e-6  # (1 − e^{−x})/x = 1 − x/2 + …, no cancellation
            value = value * np.where(small, 1.0 - x / 2.0, -np.expm1(-x) / np.where(small, 1, x))
        if self.delay_s:
            value = value * np.exp(-s * self.delay_s)
        if self.actuator_pole_rad_s is not None:
            value = value / (1.0 + s / self.actuator_pole_rad_s)
        return value


@dataclass(frozen=True)
class WeightedDesign:
    """Result of :func:`weighted_design`; arrays have the frequency grid first.

    Attributes
    ----------
    omega_rad_s
        Design grid (rad/s), ``(n,)``.
    blocks
        Four-block form on the grid (noncollocated if ``offset_m > 0``).
    h
        Optimal ``H``, ``(n, m, r)``.
    loop_gain
        ``X = −H T B``, ``(n, m, m)``.
    sigma
        The weighted σ̄ at the optimum (the per-frequency bound), ``(n,)``.
    sigma_reflected
        ``σ̄(Qᴴ S_cl)`` at the optimum, unweighted, ``(n,)``.
    total
        Physical ``C_tot(jω)`` the junction must see (``f_applied = −C_tot y_d``), ``(n, m, r)``.
    fixed
        ``P_f(jω)``, ``(n,)``.
    designed
        ``C_d = C_tot / P_f``: what the controller must add to the fixed part, ``(n, m, r)``.
    """

    junction: Junction
    medium: WaveMedium
    omega_rad_s: np.ndarray
    blocks: FourBlock
    reflected_weight: Weight
    effort_weight: Weight | None
    fixed_part: FixedPart
    offset_m: float
    h: np.ndarray
    loop_gain: np.ndarray
    sigma: np.ndarray
    sigma_reflected: np.ndarray
    total: np.ndarray
    fixed: np.ndarray
    designed: np.ndarray = field(repr=False)

    @property
    def sigma_max(self) -> float:
        """``sup_ω`` of the weighted σ̄ (the bound no causal controller can beat)."""
        return float(np.max(self.sigma))


def _stacked(blocks: FourBlock, wr: np.ndarray, wu: np.ndarray | None):
    """``a0`` and ``bq`` of ``σ̄(a0 + bq H t)`` for the weighted problem, per frequency."""
    q = controllable_basis(blocks)
    qh = np.conj(np.swapaxes(q, 1, 2))
    a0 = wr[:, None, None] * (qh @ blocks.S)
    bq = wr[:, None, None] * (qh @ blocks.B)
    if wu is not None:
        m = blocks.B.shape[2]
        a0 = np.concatenate([a0, np.zeros((a0.shape[0], m, a0.shape[2]), dtype=complex)], axis=1)
        bq = np.concatenate([bq, wu[:, None, None] * np.eye(m)[None]], axis=1)
    return a0, bq


def weighted_sigma(
    design: WeightedDesign, total: np.ndarray, omega_rad_s: np.ndarray | None = None
) -> np.ndarray:
    """The weighted σ̄ achieved by a physical controller value ``C_tot(jω)`` on the grid.

    ``total`` broadcasts to ``(n, m, r)``; used to judge a rational fit against the bound.
    """
    from waveabsorb.waves.design import loop_h_from_k

    blocks = design.blocks
    s = blocks.s
    wr = design.reflected_weight.evaluate(s)
    wu = None if design.effort_weight is None else design.effort_weight.evaluate(s)
    a0, bq = _stacked(blocks, wr, wu)
    shape = (s.size, design.junction.n_inputs, design.junction.n_outputs)
    c = np.broadcast_to(np.asarray(total, dtype=complex).reshape(s.size, -1)[:, :, None]
                        if np.ndim(total) == 1 else total, shape)  # fmt: skip
    h = loop_h_from_k(blocks, physical_to_normalized(design.junction, design.medium, s, c))
    return largest_singular_value(a0 + bq @ h @ blocks.T)


def _minimize(a0: np.ndarray, bq: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``argmin_H σ̄(a0 + bq H t)`` at one frequency.

    Started at the Frobenius-norm optimum, a linear least squares in ``vec H`` (``vec(bq H t)
    = (tᵀ ⊗ bq) vec H``), which is already the σ̄ optimum when the stacked matrix has one row
    (the thesis junction without an effort weight); then refined by the Nelder–Mead search of
    :func:`waveabsorb.waves.design._minimize_one` (σ̄ is convex in H but not smooth where
    singular values meet). The better of the two is kept.
    """
    m, r = bq.shape[1], t.shape[0]
    lhs = np.kron(t.T, bq)  # column-major vec
    vec = np.linalg.lstsq(lhs, -a0.reshape(-1, order="F"), rcond=None)[0]
    start = vec.reshape((m, r), order="F")

    def value(h: np.ndarray) -> float:
        return float(np.linalg.norm(a0 + bq @ h @ t, 2))

    if a0.shape[0] == 1:  # a row: σ̄ is the Euclidean norm, least squares is exact
        return start
    scale = np.linalg.norm(bq, axis=0)[:, None] * np.linalg.norm(t, axis=1)[None, :]
    refined, _ = _minimize_one(a0, bq, t, start * scale)
    return refined if value(refined) <= value(start) else start


def weighted_design(
    junction: Junction,
    medium: WaveMedium,
    omega_rad_s: float | np.ndarray,
    *,
    reflected: Weight | None = None,
    effort: Weight | None = None,
    fixed: FixedPart | None = None,
    offset_m: float = 0.0,
) -> WeightedDesign:
    """Per-frequency optimum of the weighted scattering problem (module docstring).

    Parameters
    ----------
    junction
        A junction with at least one actuator and one sensor.
    medium
        EI and ρA.
    omega_rad_s
        Positive design frequencies (rad/s), ``(n,)``.
    reflected
        ``W_r`` (default: unit).
    effort
        ``W_u`` on the normalized effort, or ``None`` for no effort term.
    fixed
        The fixed part (default: none).
    offset_m
        Sensor offset (m) outboard of the actuator (0: collocated).

    Returns
    -------
    WeightedDesign

    Examples
    --------
    >>> import math, numpy as np, waveabsorb as wa
    >>> from waveabsorb.waves.weighted import weighted_design
    >>> medium = wa.waves.WaveMedium.from_beam(wa.fss())
    >>> d = weighted_design(wa.waves.thesis_junction("angle"), medium, [10.0, 100.0])
    >>> np.round(d.loop_gain[:, 0, 0].real, 6).tolist(), round(d.sigma_max * math.sqrt(2), 6)
    ([0.5, 0.5], 1.0)
    """
    omega = check_omega(omega_rad_s)
    reflected = Weight() if reflected is None else reflected
    fixed = FixedPart() if fixed is None else fixed
    if junction.n_inputs == 0 or junction.n_outputs == 0:
        raise ValueError(
            f"junction {junction.name!r} needs at least one actuator and one sensor for a design"
        )
    blocks = offset_four_block(junction, 1j * omega, medium, offset_m)
    if np.any(np.linalg.norm(blocks.T, axis=2) == 0.0):
        raise ValueError(f"a sensor of junction {junction.name!r} sees no incoming wave")
    s = blocks.s
    wu = None if effort is None else effort.evaluate(s)
    a0, bq = _stacked(blocks, reflected.evaluate(s), wu)
    m, r = junction.n_inputs, junction.n_outputs
    h = np.empty((omega.size, m, r), dtype=complex)
    for i in range(omega.size):
        h[i] = _minimize(a0[i], bq[i], blocks.T[i])
    q = controllable_basis(blocks)
    qh = np.conj(np.swapaxes(q, 1, 2))
    total = normalized_to_physical(junction, medium, s, loop_k_from_h(blocks, h))
    p_f = fixed.response(s)
    return WeightedDesign(
        junction=junction,
        medium=medium,
        omega_rad_s=omega,
        blocks=blocks,
        reflected_weight=reflected,
        effort_weight=effort,
        fixed_part=fixed,
        offset_m=float(offset_m),
        h=h,
        loop_gain=-h @ blocks.T @ blocks.B,
        sigma=largest_singular_value(a0 + bq @ h @ blocks.T),
        sigma_reflected=largest_singular_value(qh @ (blocks.S + blocks.B @ h @ blocks.T)),
        total=total,
        fixed=p_f,
        designed=total / p_f[:, None, None],
    )
