"""The closed-form gain of the H∞ wave-absorbing controller ``C(s) = κ√s`` (thesis eq. 2.66)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

KH_BEAM_M = 0.182926
"""BEAM.M's hard-coded "H infinity gain (due to beam properties)", N·m·s^½/rad (Appendix A)."""


def kappa_hinf(beam: Beam) -> float:
    """κ = (√2/3)(EI)^¾(ρA)^¼ (N·m·s^½/rad) of the half-differentiator ``M = −κ√s θ``.

    Parameters
    ----------
    beam
        The beam: its EI (N·m²) and ρA (kg/m).

    Returns
    -------
    float
        κ in N·m·s^½/rad.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> round(wa.kappa_hinf(wa.fss()), 6)
    0.186209


    This is the analytic optimum of the junction design (X = ½, σ̄ = 1/√2); the numerical
    design in :mod:`waveabsorb.waves` reproduces it. For the FSS beam κ = 0.186209, 1.79 % above
    BEAM.M's hard-coded ``kh = 0.182926``.
    """
    return math.sqrt(2.0) / 3.0 * beam.flexural_rigidity_n_m2**0.75 * beam.linear_density_kg_m**0.25
