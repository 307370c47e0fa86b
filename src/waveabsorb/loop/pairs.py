"""Several collocated pairs closed at once: decentralized control of a modal model.

Pair k reads output k and drives input k of a modal model
(:class:`~waveabsorb.modal.description.ModalDescription`) through its own copy of the
loop's controller, uₖ = −C yₖ (the law of :func:`~waveabsorb.loop.setup.build_loop`: each
pair at its own κ where the model gives one per input — a structure's joints, each from its
own scattering design — else at the κ of the model's one wave medium; or the same rational
or designed controller). The plant keeps every input and output of the pairs, so each pair
also feels the others through the structure: the loop is one MIMO state space,

    A_cl = [[A − B D_c C, −B C_c], [B_c C, A_c]]

(a zero-order-hold or continuous modal plant has D = 0; a Tustin plant's D is solved
exactly, :func:`closed_matrix`), with A_c, B_c, C_c,
D_c the block-diagonal controllers. Its poles are described mode by mode as a single loop's
are (:func:`~waveabsorb.loop.poles.described_poles`: each mode's pole found, a sampled one
put back on its branch). Gain margins of a MIMO loop are no single number, and are not
reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.poles import LoopAnalysis, described_poles
from waveabsorb.modal.description import ModalDescription


@dataclass(frozen=True)
class PairedLoop:
    """The closed loop of several decentralized pairs.

    Attributes
    ----------
    pairs
        The pairs closed: (input, output) names.
    analysis
        Its poles mode by mode and the verdict, as for one pair
        (:class:`~waveabsorb.loop.poles.LoopAnalysis`).
    """

    pairs: tuple[tuple[str, str], ...]
    analysis: LoopAnalysis


def decentralized(controller: Zpk, scales) -> tuple[np.ndarray, ...]:
    """Copies of a SISO controller, copy k scaled by ``scales[k]``, as one block-diagonal
    ``(A, B, C, D)``."""
    a, b, c, d = controller.state_space()
    n, count = a.shape[0], len(scales)
    big = np.zeros((count * n, count * n))
    bb, cc = np.zeros((count * n, count)), np.zeros((count, count * n))
    for k, scale in enumerate(scales):
        block = slice(k * n, (k + 1) * n)
        big[block, block], bb[block, k], cc[k, block] = a, b[:, 0], scale * c[0]
    return big, bb, cc, float(d[0, 0]) * np.diag(np.asarray(scales, dtype=float))


def closed_matrix(plant_ss, controller_ss) -> np.ndarray:
    """A_cl of u = −K y around a plant, its feedthrough (a Tustin plant's) solved exactly:
    u = −(I + D_c D_p)⁻¹(D_c C_p x + C_c x_c)."""
    ap, bp, cp, dp = plant_ss
    ac, bc, cc, dc = controller_ss
    loop = np.eye(dc.shape[0]) + dc @ dp
    if np.linalg.cond(loop) > 1e12:
        raise ValueError("the loop is ill-posed: I + D_c·D_p is singular")
    kx = -np.linalg.solve(loop, dc @ cp)  # u per plant state
    kc = -np.linalg.solve(loop, cc)  # u per controller state
    n, m = ap.shape[0], ac.shape[0]
    a = np.zeros((n + m, n + m))
    a[:n, :n] = ap + bp @ kx
    a[:n, n:] = bp @ kc
    a[n:, :n] = bc @ (cp + dp @ kx)  # the controllers read y = C_p x + D_p u
    a[n:, n:] = ac + bc @ dp @ kc
    return a


def check_pairs(model: ModalDescription, pairs: int) -> None:
    """Refuse a pair count outside 1 … min(inputs, outputs) of ``model``."""
    most = min(len(model.inputs), len(model.outputs))
    if isinstance(pairs, bool) or not isinstance(pairs, int) or not 1 <= pairs <= most:
        raise ValueError(
            f"pairs must be an integer in 1..{most}: modal model {model.name!r} has "
            f"{len(model.inputs)} inputs and {len(model.outputs)} outputs"
        )


def pair_scales(model: ModalDescription, settings, pairs: int) -> np.ndarray:
    """Each pair's factor on the loop's controller (the first pair's): κₖ/κ₁ where the
    model gives a κ per input and the law is one of κ (not a rational or designed one),
    else 1."""
    from waveabsorb.controllers.laws import ROOT_LAWS

    kappas = model.kappa_nm_s05_per_rad
    if kappas is None or settings.law in ROOT_LAWS:
        return np.ones(pairs)
    return np.asarray(kappas[:pairs]) / kappas[0]


def pairs_plant(model: ModalDescription, settings, pairs: int, modes: int | None = None):
    """The plant of ``model``'s first ``pairs`` inputs and outputs (``modes`` kept: all by
    default), sampled as the loop's settings say (continuous for ``settings.dt = None``)."""
    from waveabsorb.plant.described import described_plant
    from waveabsorb.plant.sampled import _discretize

    plant = described_plant(model, modes, inputs=model.inputs[:pairs],
                            outputs=model.outputs[:pairs])  # fmt: skip
    if settings.dt is None:
        return plant
    return _discretize(plant, settings.dt, settings.plant_discretization,
                       delay_s=settings.delay_s)  # fmt: skip


def pair_loop(model: ModalDescription, settings, pairs: int) -> PairedLoop:
    """Close the first ``pairs`` (input k, output k) of ``model`` with the loop's controller.

    Parameters
    ----------
    model
        A modal model with at least ``pairs`` inputs and outputs.
    settings
        The :class:`~waveabsorb.loop.setup.LoopSettings` (law, gain, T, delay, modes).
    pairs
        How many pairs, 1 … min(inputs, outputs).

    Returns
    -------
    PairedLoop

    Raises
    ------
    ValueError
        Too many pairs, or a setting the single loop refuses.
    """
    from waveabsorb.loop.setup import build_loop

    check_pairs(model, pairs)
    setup = build_loop(model, settings)  # the law, checked as for one pair
    plant = pairs_plant(model, settings, pairs, setup.plant.n_modes)
    scales = pair_scales(model, settings, pairs)
    a = closed_matrix(plant.state_space(), decentralized(setup.controller, scales))
    analysis = described_poles(np.linalg.eigvals(a), plant, settings.dt)
    return PairedLoop(tuple(zip(model.inputs[:pairs], model.outputs[:pairs], strict=True)),
                      analysis)  # fmt: skip
