"""Travelling-wave description of beams and the H∞ wave-absorbing design (thesis Chapter II)."""

from waveabsorb.waves.gain import kappa_hinf

__all__ = ["kappa_hinf"]
