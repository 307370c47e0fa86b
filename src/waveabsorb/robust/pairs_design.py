"""Several pairs designed together (issue 22, part 4): each pair's gain factor on its wave
design (κₖ√s, or the loop's controller scaled by κₖ/κ₁), chosen jointly to maximize the
least damping in the band of modes 1 … k over a model set, every loop of the set stable —
against the baseline the issue names, each pair's factor chosen alone (the others open) and
the pairs then closed together.

The damping in the band is the least ζ of the closed-loop poles below the band's edge (the
geometric mean of the member's open-loop ωₖ and ωₖ₊₁; oscillatory poles only: a mode made
real is critically damped): not per mode, because pairing poles with modes is ambiguous
where strong control moves a pole farther than the spacing of a dense spectrum (a 4-bay
truss's 120 Hz mode "paired" with a 2.5 Hz controller pole), and the minimum over the band
needs no pairing. The set is the modal model's nominal and the corners of its ``vary`` box
(:mod:`~waveabsorb.robust.modal_parameters`; beyond 7 parameters the extreme corners and
their neighbours, :func:`~waveabsorb.robust.models._corners`). Every loop is the MIMO loop of
:mod:`waveabsorb.loop.pairs`. The joint search is SciPy's ``differential_evolution`` over
log₁₀ of the factors with a fixed seed and the independent choice in its population (a
minimum over poles and models has no gradient where the least pole changes), kept only
where it beats the independent choice. Both searches maximize the least ζ plus
:data:`MEAN_WEIGHT` times the mean ζ in the band: alone, a pair that does not see the
least-damped mode has a flat least ζ, and the mean breaks the tie.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GAIN_DECADES = 1.5
"""Each factor is searched within 10^±1.5 of the wave design's κ."""
MEAN_WEIGHT = 1e-3
"""Weight of the mean ζ in the band beside the least (a tie-breaker, module docstring)."""


@dataclass(frozen=True)
class PairsDesign:
    """Gain factors of the pairs' wave designs, chosen alone and together.

    Attributes
    ----------
    pairs
        (input, output) names.
    models
        Loops in the set (the nominal first).
    independent_factors, joint_factors
        Each pair's factor on its wave design, ``(pairs,)``.
    wave_damping, independent_damping, joint_damping
        The least damping ratio in the band over the set (module docstring): every pair at
        its wave design (factor 1), at its own best factor, at the joint best (NaN: a loop
        of the set unstable).
    """

    pairs: tuple[tuple[str, str], ...]
    models: int
    independent_factors: np.ndarray
    joint_factors: np.ndarray
    wave_damping: float
    independent_damping: float
    joint_damping: float


def band_damping(poles: np.ndarray, dt: float | None, edge_rad_s: float) -> np.ndarray | None:
    """The ζ of the oscillatory closed-loop poles below ``edge_rad_s`` (``None`` if the loop
    is unstable)."""
    if dt is None:
        if np.any(poles.real >= 0):
            return None
        s = poles
    else:
        if np.any(np.abs(poles) >= 1.0):
            return None
        with np.errstate(divide="ignore"):
            s = np.log(poles.astype(complex)) / dt
    natural = np.abs(s)
    inside = (s.imag > 1e-9 * natural) & (natural <= edge_rad_s)
    return -s.real[inside] / natural[inside]


def _members(model, vary: tuple[str, ...], dt: float | None):
    from waveabsorb.robust.modal_parameters import perturbed
    from waveabsorb.robust.models import _corners, _uncertain
    from waveabsorb.robust.uncertainty import nominal_value

    uncertain = _uncertain(model, vary, dt or 1.0)
    names = tuple(u.name for u in uncertain)
    nominal = [nominal_value(model, n, {}) for n in names]
    rows = [nominal, *_corners([u.support() for u in uncertain])]
    return [perturbed(model, names, row) for row in rows]


def design_pair_gains(
    model, settings, pairs: int, vary: tuple[str, ...], *, modes: int = 4, seed: int = 0,
    maxiter: int = 30,
) -> PairsDesign:  # fmt: skip
    """Choose the pairs' gain factors alone and together (module docstring).

    Parameters
    ----------
    model
        A :class:`~waveabsorb.modal.description.ModalDescription` with ``pairs`` pairs and
        more than ``modes`` elastic modes.
    settings
        The loop's :class:`~waveabsorb.loop.setup.LoopSettings` (its law at gain 1 is each
        pair's wave design).
    pairs
        How many pairs.
    vary
        ``NAME=SPEC`` texts of the set (modal parameters).
    modes
        The band: modes 1 … ``modes``.
    seed, maxiter
        Of the joint search.

    Returns
    -------
    PairsDesign
    """
    from scipy.optimize import differential_evolution, minimize_scalar

    from waveabsorb.loop.pairs import (
        check_pairs,
        closed_matrix,
        decentralized,
        pair_scales,
        pairs_plant,
    )
    from waveabsorb.loop.setup import build_loop

    check_pairs(model, pairs)
    controller = build_loop(model, settings).controller
    base = pair_scales(model, settings, pairs)
    loops = []
    for member in _members(model, vary, settings.dt):
        omega = member.natural_frequencies_rad_s
        elastic = omega[omega > 0]
        if elastic.size <= modes:
            raise ValueError(f"modes = {modes}: the model needs more elastic modes than that")
        plant = pairs_plant(member, settings, pairs)
        edge = float(np.sqrt(elastic[modes - 1] * elastic[modes]))
        loops.append((plant.state_space(), edge))

    def damping(factors: np.ndarray) -> tuple[float, float]:
        """The least ζ in the band over the set and the set's mean ζ there (NaN: unstable)."""
        values = []
        for ss, edge in loops:
            a = closed_matrix(ss, decentralized(controller, base * factors))
            found = band_damping(np.linalg.eigvals(a), settings.dt, edge)
            if found is None:
                return np.nan, np.nan
            values.append(found)
        every = np.concatenate(values)
        return (float(every.min()), float(every.mean())) if every.size else (1.0, 1.0)

    def score(factors: np.ndarray) -> float:
        # The least ζ, and a thousandth of the mean for a slope where the least cannot move
        # (a pair that does not see the least-damped mode): small enough that it never
        # trades the least away (heavily damped poles make the mean large).
        least, mean = damping(factors)
        return 1.0 if np.isnan(least) else -(least + MEAN_WEIGHT * mean)

    def cost(log_factors) -> float:
        return score(10.0 ** np.asarray(log_factors, dtype=float))

    independent = np.ones(pairs)
    for k in range(pairs):  # pair k alone, the others open

        def alone(x, k=k):
            factors = np.zeros(pairs)
            factors[k] = 10.0**x
            return score(factors)

        found = minimize_scalar(alone, bounds=(-GAIN_DECADES, GAIN_DECADES), method="bounded",
                                options={"xatol": 1e-3})  # fmt: skip
        independent[k] = 10.0 ** float(found.x) if found.fun < alone(0.0) else 1.0
    start = np.log10(independent)
    result = differential_evolution(cost, [(-GAIN_DECADES, GAIN_DECADES)] * pairs,
                                    x0=np.clip(start, -GAIN_DECADES, GAIN_DECADES), seed=seed,
                                    maxiter=maxiter, tol=1e-8, polish=False)  # fmt: skip
    joint = 10.0**result.x if result.fun < cost(start) else independent
    return PairsDesign(
        tuple(zip(model.inputs[:pairs], model.outputs[:pairs], strict=True)), len(loops),
        independent, np.asarray(joint, dtype=float), damping(np.ones(pairs))[0],
        damping(independent)[0], damping(np.asarray(joint, dtype=float))[0],
    )  # fmt: skip
