"""A computation delay in the sampled loop: its bound, its split into whole periods and a
fraction, and the realization that carries it.

The controller's output computed at sample k reaches the D/A at kT + τ. With
τ = dT + τ′ (d whole periods, 0 ≤ τ′ < T) the zero-order hold switches inside each
interval, at τ′ past the sample, so the exact sampled plant is the modified z-transform

    x_{k+1} = Φ x_k + Γ₀ u_{k−d} + Γ₁ u_{k−d−1},
    Γ₀ = ∫₀^{T−τ′} e^{As} ds B,   Γ₁ = e^{A(T−τ′)} ∫₀^{τ′} e^{As} ds B,

(Γ₀ + Γ₁ is the undelayed Γ). Its state-space form keeps the past inputs u_{k−1} …
u_{k−q} as extra states, q = d + 1 when τ′ > 0 and q = d (exactly z^{−d}) when τ′ = 0.
"""

from __future__ import annotations

import math

import numpy as np

from waveabsorb._checks import shown

MAX_DELAY_SAMPLES = 100
"""The longest computation delay, in sampling periods. A real controller's latency
(conversion, computation, transport, the amplifier) is a few periods; 100 periods (1 s at
the thesis' 100 Hz) is far beyond any loop worth analysing, and keeps each loop at most 101
states larger than the undelayed one (about 3x the work of a design; a delay of 500 periods
made a design 50x slower)."""

DELAY_SNAP_PERIODS = 1e-9
"""A delay within this many periods of a whole number of them is that whole number: τ/T is
known to ~1e-16·τ/T, and a hold that switches 1e-9 T (10 ps at 100 Hz) after the sample
changes Γ₀ and Γ₁ by ~1e-9 relative — far below any loop's resolution — while it would
otherwise add a state and move the feedthrough to the delayed input."""


def check_delay(delay_s, dt: float, name: str = "delay_s") -> float:
    """A computation delay (s): a finite number in [0, :data:`MAX_DELAY_SAMPLES`·T].

    Parameters
    ----------
    delay_s
        The delay τ (s).
    dt
        The sampling period T (s), already checked.
    name
        The name messages give the delay.

    Returns
    -------
    float
    """
    if isinstance(delay_s, bool) or not isinstance(delay_s, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a number (s) (got {shown(delay_s)})")
    delay = float(delay_s)
    if not (math.isfinite(delay) and delay >= 0.0):
        raise ValueError(f"{name} must be a finite non-negative delay (s) (got {shown(delay_s)})")
    if delay / dt > MAX_DELAY_SAMPLES + DELAY_SNAP_PERIODS:
        raise ValueError(
            f"{name} = {delay:g} s is {delay / dt:g} sampling periods of {dt:g} s; a "
            f"computation delay is at most {MAX_DELAY_SAMPLES} periods (docs/limits.md)"
        )
    return delay


def split_delay(delay_s: float, dt: float) -> tuple[int, float]:
    """``(d, τ′)``: τ = d·T + τ′ with 0 ≤ τ′ < T (s), τ′ = 0 within
    :data:`DELAY_SNAP_PERIODS` of a whole period."""
    periods = delay_s / dt
    whole = round(periods)
    if abs(periods - whole) <= DELAY_SNAP_PERIODS:
        return int(whole), 0.0
    d = math.floor(periods)
    return d, delay_s - d * dt


def delayed_state_space(
    phi: np.ndarray,
    gamma: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    split: np.ndarray,
    samples: int,
    fraction: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The augmented realization of a plant whose input 0 is delayed.

    Parameters
    ----------
    phi, gamma, c, d
        The undelayed ``(A, B, C, D)``: ``(n, n)``, ``(n, m)``, ``(p, n)``, ``(p, m)``.
    split
        ``(n, 2)``: Γ₀ and Γ₁ of input 0 (Γ₁ unused without a fraction).
    samples
        d, the whole periods of the delay.
    fraction
        Whether τ′ > 0.

    Returns
    -------
    A, B, C, D
        States: the plant's, then u_{k−1} … u_{k−q} of input 0 (q = d + ``fraction``).
        Inputs 1 … m−1 are not delayed (disturbances act on the structure directly).
    """
    n, m = gamma.shape
    q = samples + int(fraction)
    a = np.zeros((n + q, n + q))
    b = np.zeros((n + q, m))
    a[:n, :n] = phi
    b[:n, 1:] = gamma[:, 1:]
    if q:
        b[n, 0] = 1.0  # w₁ ← u_k
        for i in range(1, q):
            a[n + i, n + i - 1] = 1.0  # w_{i+1} ← w_i
    now = split[:, 0] if fraction else gamma[:, 0]
    if samples == 0:
        b[:n, 0] = now
    else:
        a[:n, n + samples - 1] = now
    if fraction:
        a[:n, n + samples] = split[:, 1]
    c_out = np.zeros((c.shape[0], n + q))
    c_out[:, :n] = c
    d_out = d.copy()
    if q:  # the hold's value at the sample instant kT is u_{k−q}
        c_out[:, n + q - 1] = d[:, 0]
        d_out[:, 0] = 0.0
    return a, b, c_out, d_out
