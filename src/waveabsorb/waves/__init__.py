"""Travelling-wave description of beams and the H∞ wave-absorbing design (thesis Chapter II).

* :mod:`~waveabsorb.waves.basis`: spatial state space, wave basis, propagation.
* :mod:`~waveabsorb.waves.junction`: junctions as data and their four-block form.
* :mod:`~waveabsorb.waves.design`: closed loop and the numerical H∞ design.
* :mod:`~waveabsorb.waves.power`: power waves and the absorbed fraction of incident power.
* :mod:`~waveabsorb.waves.gain`: the closed-form gain of eq. (2.66).
* :mod:`~waveabsorb.waves.weighted`: the weighted design with a fixed part (filter, hold).
* :mod:`~waveabsorb.waves.noncollocated`: the sensor offset from the actuator.
"""

from __future__ import annotations

import importlib

_HOME = {
    "FixedPart": "weighted",
    "FourBlock": "junction",
    "HinfDesign": "design",
    "Junction": "junction",
    "PowerOptimum": "power",
    "WaveMedium": "basis",
    "Weight": "weighted",
    "WeightedDesign": "weighted",
    "absorbed_fraction": "power",
    "closed_loop_scattering": "design",
    "eigen_decomposition": "basis",
    "end_junction": "junction",
    "four_block": "junction",
    "free_moment_junction": "junction",
    "free_two_input_junction": "junction",
    "guided_force_junction": "junction",
    "half_differentiator": "power",
    "hinf_design": "design",
    "kappa_hinf": "gain",
    "offset_analysis": "noncollocated",
    "offset_four_block": "noncollocated",
    "passive_end": "junction",
    "power_optimal_gain": "power",
    "power_waves": "power",
    "propagation_matrix": "basis",
    "reflection_coefficient": "power",
    "root_junction": "junction",
    "segment_scattering": "basis",
    "state_matrix": "basis",
    "thesis_junction": "junction",
    "wave_basis": "basis",
    "wave_generator": "basis",
    "weighted_design": "weighted",
}
__all__ = sorted(_HOME)


def __getattr__(name: str):
    # Lazy: importing one module of the layer (e.g. waves.gain) does not load the others.
    if name in _HOME:
        return getattr(importlib.import_module(f"waveabsorb.waves.{_HOME[name]}"), name)
    raise AttributeError(f"module 'waveabsorb.waves' has no attribute {name!r}")
