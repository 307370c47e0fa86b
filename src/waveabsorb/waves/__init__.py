"""Travelling-wave description of beams and the H∞ wave-absorbing design (thesis Chapter II).

* :mod:`~waveabsorb.waves.basis`: spatial state space, wave basis, propagation.
* :mod:`~waveabsorb.waves.junction`: junctions as data and their four-block form.
* :mod:`~waveabsorb.waves.design`: closed loop and the numerical H∞ design.
* :mod:`~waveabsorb.waves.power`: power waves and the absorbed fraction of incident power.
* :mod:`~waveabsorb.waves.gain`: the closed-form gain of eq. (2.66).
"""

from waveabsorb.waves.basis import (
    WaveMedium,
    eigen_decomposition,
    propagation_matrix,
    segment_scattering,
    state_matrix,
    wave_basis,
    wave_generator,
)
from waveabsorb.waves.design import HinfDesign, closed_loop_scattering, hinf_design
from waveabsorb.waves.gain import kappa_hinf
from waveabsorb.waves.junction import (
    FourBlock,
    Junction,
    end_junction,
    four_block,
    free_moment_junction,
    free_two_input_junction,
    guided_force_junction,
    passive_end,
    root_junction,
    thesis_junction,
)
from waveabsorb.waves.power import (
    PowerOptimum,
    absorbed_fraction,
    half_differentiator,
    power_optimal_gain,
    power_waves,
    reflection_coefficient,
)

__all__ = [
    "FourBlock",
    "HinfDesign",
    "Junction",
    "PowerOptimum",
    "WaveMedium",
    "absorbed_fraction",
    "closed_loop_scattering",
    "eigen_decomposition",
    "end_junction",
    "four_block",
    "free_moment_junction",
    "free_two_input_junction",
    "guided_force_junction",
    "half_differentiator",
    "hinf_design",
    "kappa_hinf",
    "passive_end",
    "power_optimal_gain",
    "power_waves",
    "propagation_matrix",
    "reflection_coefficient",
    "root_junction",
    "segment_scattering",
    "state_matrix",
    "thesis_junction",
    "wave_basis",
    "wave_generator",
]
