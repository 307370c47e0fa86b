"""Power flow of travelling waves and the absorbed fraction of incident power at a junction.

On a lossless beam at real frequency ``ω > 0`` (``k = √(ω/a)``, 1/m) the four complex wave
modes are ``e^{ikx}`` (incoming, propagating), ``e^{kx}`` (incoming near field), ``e^{−kx}``
(outgoing near field) and ``e^{−ikx}`` (outgoing, propagating). Their amplitudes follow from
the thesis' real-Jordan amplitudes by ``K`` of eq. (2.23) and the ``p/√2`` of ``P``::

    z_in  = (a1 − i a2)/2,  n_in  = (a1 + i a2)/2,  n_out = (b1 − i b2)/2,  z_out = (b1 + i b2)/2

(each the ẇ-amplitude divided by ``p/√2``). The time-averaged power flowing in ``+x``,
``½ Re(Q ẇ̄ − M θ̇̄)``, of a propagating wave of velocity amplitude ``v`` is ``±(EI k/a)|v|²``;
a near-field wave alone carries none (an incoming and an outgoing near field together do).
The power waves ``α = √(EI k/a)·(p/√2)·z`` (W^½) therefore give incident and reflected powers
``|α_in|²`` and ``|α_out|²``. For a junction terminating a semi-infinite beam the incoming near
field is zero (it would grow without bound away from the junction), so the absorbed fraction of
the incident power is ``1 − |r|²`` with ``r = α_out/α_in``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from waveabsorb.waves.basis import WaveMedium, check_s, wavenumber_p
from waveabsorb.waves.design import (
    check_omega,
    closed_loop_scattering,
    loop_h_from_k,
    physical_to_normalized,
)
from waveabsorb.waves.junction import Junction, four_block

Controller = Callable[[np.ndarray], np.ndarray]
"""A physical controller: ``s (n,)`` → ``C(s)`` broadcastable to ``(n, m, r)`` (or ``(n,)``
for one input and one sensor), with ``f_applied = −C y_d`` (see
:func:`waveabsorb.waves.design.normalized_to_physical`). A python-control transfer function
evaluated at ``s`` works."""

# rows: z_in, n_in, n_out, z_out ; columns: a1, a2, b1, b2
_MODAL = 0.5 * np.array(
    [[1, -1j, 0, 0], [1, 1j, 0, 0], [0, 0, 1, -1j], [0, 0, 1, 1j]], dtype=complex
)


def power_flow_w(state: np.ndarray, medium: WaveMedium) -> np.ndarray:
    """Time-averaged power (W) flowing in ``+x`` for phasors ``Y`` of shape ``(..., 4)``.

    ``½ Re(Q ẇ̄ − M θ̇̄)`` with ``M = (EI/a) y3`` and ``Q = (EI/a) y4``; it follows from the
    energy balance of ``EI w'''' + ρA ẅ = 0`` (rate of ``½ρA ẇ² + ½EI w''²``).
    """
    y = np.asarray(state, dtype=complex)
    return (
        0.5
        * medium.moment_scale
        * np.real(y[..., 3] * np.conj(y[..., 0]) - y[..., 2] * np.conj(y[..., 1]))
    )


def power_waves(omega_rad_s: float | np.ndarray, medium: WaveMedium) -> np.ndarray:
    """Matrix ``W (n, 4, 4)`` with ``[α_in, ν_in, ν_out, α_out] = W [a1, a2, b1, b2]``.

    ``α`` are power-normalized propagating amplitudes (W^½, ``|α|²`` is the power carried);
    ``ν`` the near-field velocity amplitudes (m/s), which carry no power alone.
    """
    omega = check_omega(omega_rad_s)
    p, _ = wavenumber_p(1j * omega, medium)
    k = np.sqrt(omega / medium.a_m2_per_s)
    velocity = (p / np.sqrt(2.0))[:, None] * np.ones(4)[None, :]
    weight = np.ones((omega.size, 4))
    weight[:, [0, 3]] = np.sqrt(medium.flexural_rigidity_n_m2 * k / medium.a_m2_per_s)[:, None]
    return (weight * velocity)[:, :, None] * _MODAL[None]


def _controller_values(
    controller: Controller | None, s: np.ndarray, shape: tuple[int, int]
) -> np.ndarray:
    if controller is None:
        return np.zeros((s.size, *shape), dtype=complex)
    values = np.asarray(controller(s), dtype=complex)
    if values.ndim == 1 and shape == (1, 1):
        values = values[:, None, None]
    try:
        return np.broadcast_to(values, (s.size, *shape))
    except ValueError:
        raise ValueError(
            f"controller returned shape {values.shape}; expected ({s.size}, {shape[0]}, {shape[1]})"
        ) from None


def reflection_coefficient(
    junction: Junction,
    medium: WaveMedium,
    omega_rad_s: float | np.ndarray,
    controller: Controller | None = None,
    offset_m: float = 0.0,
) -> np.ndarray:
    """Power-wave reflection ``r = α_out/α_in`` of a propagating wave, ``(n,)`` complex.

    ``controller`` is the physical ``C(s)`` (see :data:`Controller`); ``None`` is the
    uncontrolled junction (actuator inputs zero). ``offset_m`` (m) puts the sensors that far
    outboard of the actuator (:func:`~waveabsorb.waves.noncollocated.offset_four_block`).
    """
    from waveabsorb.waves.noncollocated import offset_four_block

    omega = check_omega(omega_rad_s)
    s = check_s(1j * omega)
    blocks = offset_four_block(junction, s, medium, offset_m)
    c = _controller_values(controller, s, (junction.n_inputs, junction.n_outputs))
    h = loop_h_from_k(blocks, physical_to_normalized(junction, medium, s, c))
    scattering = closed_loop_scattering(blocks, h)
    # A unit incoming propagating wave with no incoming near field: z_in = 1, n_in = 0.
    incoming = np.array([1.0, 1j])
    outgoing = scattering @ incoming
    return (outgoing[:, 0] + 1j * outgoing[:, 1]) / 2.0


def absorbed_fraction(
    junction: Junction,
    medium: WaveMedium,
    omega_rad_s: float | np.ndarray,
    controller: Controller | None = None,
    offset_m: float = 0.0,
) -> np.ndarray:
    """Fraction ``1 − |r|²`` of the incident power that the junction absorbs, ``(n,)``."""
    r = reflection_coefficient(junction, medium, omega_rad_s, controller, offset_m)
    return 1.0 - np.abs(r) ** 2


def half_differentiator(kappa: float) -> Controller:
    """``C(s) = κ √s`` (principal branch); κ in N·m·s^½/rad for a moment from an angle."""
    return lambda s: kappa * np.sqrt(np.asarray(s, dtype=complex))


@dataclass(frozen=True)
class PowerOptimum:
    """The gain of a controller family ``κ·shape(s)`` that maximizes the worst absorbed fraction.

    Attributes
    ----------
    kappa
        Optimal gain (units of the family, e.g. N·m·s^½/rad for ``κ√s``).
    fraction
        Absorbed fraction at that gain on the grid, ``(n,)``.
    worst_fraction
        Its minimum over the grid (what was maximized).
    """

    kappa: float
    fraction: np.ndarray
    worst_fraction: float


def power_optimal_gain(
    junction: Junction,
    medium: WaveMedium,
    omega_rad_s: float | np.ndarray,
    shape: Controller,
) -> PowerOptimum:
    """Maximize ``min_ω`` absorbed fraction over the real gain κ of ``C = κ·shape(s)``.

    The search runs over twelve decades of κ around the scale at which the loop gain is one:
    a coarse scan (the fraction need not be unimodal for a general shape), then a bounded
    Brent refinement around the best point.
    """
    from scipy.optimize import minimize_scalar

    omega = check_omega(omega_rad_s)
    s = check_s(1j * omega)
    blocks = four_block(junction, s, medium)
    unit = physical_to_normalized(
        junction, medium, s, _controller_values(shape, s, (junction.n_inputs, junction.n_outputs))
    )
    loop = np.linalg.norm(blocks.G @ unit, ord=2, axis=(1, 2))
    if not np.any(loop > 0.0):
        raise ValueError("shape is zero on the whole frequency grid: no gain to optimize")
    center = -np.log10(np.median(loop[loop > 0.0]))

    def worst(log_kappa: float) -> float:
        kappa = 10.0**log_kappa
        return float(np.min(absorbed_fraction(junction, medium, omega, lambda z: kappa * shape(z))))

    grid = center + np.linspace(-6.0, 6.0, 121)
    values = np.array([worst(g) for g in grid])
    best = int(np.argmax(values))
    low, high = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
    result = minimize_scalar(
        lambda g: -worst(g), bounds=(low, high), method="bounded", options={"xatol": 1e-12}
    )
    log_kappa = result.x if -result.fun >= values[best] else grid[best]
    kappa = 10.0**log_kappa
    fraction = absorbed_fraction(junction, medium, omega, lambda z: kappa * shape(z))
    return PowerOptimum(kappa=kappa, fraction=fraction, worst_fraction=float(np.min(fraction)))
