"""The gain-independent core of a gain sweep: the loop's realizations, its open-loop poles
and rigid modes, the closed-loop matrices of many gains (bit-equal to ``close_loop``'s), and
their poles by root tracking for a long sweep."""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.poles import _keep_modes, _open_loop_poles, _uncoupled_rigid_modes
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import DiscreteModalPlant, modal_sections

TRACK_MIN_GAINS = 200
"""Shortest sweep that tracks its poles (:mod:`waveabsorb.loop.tracking`), once the compiled
tracker is loaded in the process; below it the stacked eigenvalues are as quick."""

TRACK_LOAD_GAINS = 2500
"""Shortest sweep that loads the tracker itself: loading Numba and the cached kernels takes
about 0.45 s, what ``eigvals`` spends on some 2,500 gains of the 40-state FSS loop."""


@dataclass(frozen=True)
class _Core:
    """The gain-independent part of a loop: realizations (sensor row only), the open-loop
    poles the modes are matched to, and the rigid modes set aside (outermost first)."""

    a_plant: np.ndarray
    b_plant: np.ndarray
    c_sensor: np.ndarray
    d_sensor: float
    a_ctrl: np.ndarray
    b_ctrl: np.ndarray
    c_ctrl: np.ndarray
    d_ctrl: float
    open_poles: np.ndarray
    scale: np.ndarray
    reference_imag: np.ndarray | None
    dt: float | None
    set_aside: tuple[np.ndarray, ...]
    rigid_modes: tuple[int, ...]
    first_elastic_mode: int
    controller: Zpk


def _core(plant: ModalPlant | DiscreteModalPlant, controller: Zpk) -> _Core:
    """Everything of the loop that the gain does not change, computed once."""
    discrete = isinstance(plant, DiscreteModalPlant)
    if discrete != controller.is_discrete:
        raise ValueError("plant and controller must both be continuous or both discrete")
    if discrete and abs(plant.dt - controller.dt) > 1e-12 * plant.dt:
        raise ValueError(f"plant dt = {plant.dt} differs from controller dt = {controller.dt}")
    n_modes = plant.n_modes
    set_aside = []  # as analyse recurses: the rigid modes it sets aside, level by level
    rigid = _uncoupled_rigid_modes(plant)
    while rigid.any() and not rigid.all():
        set_aside.append(rigid)
        plant = _keep_modes(plant, ~rigid)
        rigid = _uncoupled_rigid_modes(plant)
    ap, bp, cp, dp = plant.state_space()
    if bp.shape[1] != 1:
        raise ValueError("feedback expects a single-input plant (the actuator)")
    ac, bc, cc, dc = controller.state_space()
    open_poles, s_reference = _open_loop_poles(plant)
    zoh = discrete and plant.method == "zoh"
    rigid_modes = tuple(int(k) + 1 for k in np.flatnonzero(set_aside[0])) if set_aside else ()
    first = next(k for k in range(1, n_modes + 1) if k not in rigid_modes)
    return _Core(
        ap,
        bp[:, 0],
        cp[0],
        float(dp[0, 0]),
        ac,
        bc[:, 0],
        cc[0],
        float(dc[0, 0]),
        open_poles,
        np.maximum(np.abs(open_poles), 1e-12),
        s_reference.imag if zoh else None,
        plant.dt if discrete else None,
        tuple(set_aside),
        rigid_modes,
        first,
        controller,
    )


def _outer(column: np.ndarray, rows: np.ndarray, out: np.ndarray, plus=None) -> None:
    """``out = plus + column @ row`` for each row of ``rows`` ``(k, m)`` (``out``: ``(k, n,
    m)``). A product with an inner dimension of one is one rounded multiplication; ``+ 0.0``
    turns −0 into +0 as the matrix product's accumulation does, so the bits equal
    ``feedback``'s."""
    np.multiply(column[None, :, None], rows[:, None, :], out=out)
    out += 0.0
    if plus is not None:
        out += plus


def _assemble(core: _Core, gains: np.ndarray) -> np.ndarray:
    """The closed-loop state matrices ``(k, n + m, n + m)``, each equal bit for bit to
    ``close_loop(plant, controller, g).a`` (the same operations as ``feedback``)."""
    gain_c = gains[:, None] * core.c_ctrl  # close_loop: C_c and D_c scaled by g
    gain_d = gains * core.d_ctrl
    loop = 1.0 + gain_d * core.d_sensor
    if np.any(np.abs(loop) < 1e-12):
        raise ValueError("the loop is ill-posed: 1 + D_c·D_p = 0")
    kx = -(gain_d[:, None] * core.c_sensor + 0.0) / loop[:, None]
    kc = -gain_c / loop[:, None]
    n, m = core.a_plant.shape[0], core.a_ctrl.shape[0]
    a = np.empty((gains.size, n + m, n + m))
    _outer(core.b_plant, kx, a[:, :n, :n], core.a_plant)
    _outer(core.b_plant, kc, a[:, :n, n:])
    y_x = core.c_sensor + (core.d_sensor * kx + 0.0)
    y_c = core.d_sensor * kc + 0.0
    _outer(core.b_ctrl, y_x, a[:, n:, :n])
    _outer(core.b_ctrl, y_c, a[:, n:, n:], core.a_ctrl)
    return a


def _modal_sections(core: _Core) -> tuple[np.ndarray, ...] | None:
    """The plant's per-mode (p11, p12, p21, p22, slope, offset) read off its block-diagonal
    realization (as :attr:`DiscreteModalPlant.siso_sections`), or ``None`` if it is not."""
    a = core.a_plant
    n = a.shape[0] // 2
    if a.shape[0] != 2 * n:
        return None
    k = np.arange(n)
    blocks = a.reshape(n, 2, n, 2)[k, :, k, :]
    off = a.copy()
    off.reshape(n, 2, n, 2)[k, :, k, :] = 0.0
    if np.any(off):
        return None
    return modal_sections(blocks, core.c_sensor.reshape(n, 2), core.b_plant.reshape(n, 2))


def _tracked(core: _Core, gains: np.ndarray) -> np.ndarray | None:
    """All poles at the sorted ``gains`` by root tracking (:mod:`waveabsorb.loop.tracking`),
    or ``None`` when the sweep is too short to repay it (:data:`TRACK_MIN_GAINS`,
    :data:`TRACK_LOAD_GAINS`) or the plant has no modal sections."""
    loaded = "waveabsorb.loop.tracking" in sys.modules
    if gains.size < (TRACK_MIN_GAINS if loaded else TRACK_LOAD_GAINS):
        return None
    sections = _modal_sections(core)
    if sections is None or np.any(np.diff(gains) < 0):
        return None
    from waveabsorb.loop.tracking import track_poles

    # A(g) = M₀ + α(g)·u·wᵀ: the power sums that check the tracked roots.
    n = core.a_plant.shape[0]
    m0 = np.block([[core.a_plant, np.zeros((n, core.a_ctrl.shape[0]))],
                   [np.outer(core.b_ctrl, core.c_sensor), core.a_ctrl]])  # fmt: skip
    u = np.concatenate([core.b_plant, core.d_sensor * core.b_ctrl])
    w = np.concatenate([core.d_ctrl * core.c_sensor, core.c_ctrl])
    alpha = -gains / (1.0 + gains * core.d_ctrl * core.d_sensor)
    wu, wmu = float(w @ u), float(w @ m0 @ u)
    trace = np.trace(m0) + alpha * wu
    trace_sq = np.sum(m0 * m0.T) + 2 * alpha * wmu + alpha**2 * wu**2

    def solve(i: int) -> np.ndarray:
        return np.linalg.eigvals(_assemble(core, gains[i : i + 1]))[0]

    ctrl = core.controller
    poles, _ = track_poles(sections, ctrl.zeros, ctrl.poles, ctrl.gain, core.d_sensor,
                           gains, solve(0), trace, trace_sq, solve)  # fmt: skip
    return poles
