"""Decentralized wave-absorbing control of a structure: one local design per controlled joint.

Each actuator's gain κ comes from its own joint's scattering problem alone
(:mod:`waveabsorb.structure.waves`: the members at the joint taken semi-infinite, no modal
model of the structure): κ maximizes the mean fraction of incident wave power the joint
absorbs over the frequency band, for equal power in every propagating incident wave.

Laws: a moment actuator applies M = −κ√s·θ (the half-differentiator that matches a
bending wave's moment impedance, which grows as √ω), a force actuator F = −κ s·u along its
member's axis (a dashpot, the matching law for axial waves). For the FE closed loop, √s is
replaced by an Oustaloup rational approximation over the band
(:func:`waveabsorb.controllers.fractional.oustaloup`), realized in state space.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.fractional import oustaloup
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.structure.description import Structure
from waveabsorb.structure.waves import force_impedance, joint_scattering, moment_impedance

DESIGN_POINTS = 40
"""Log-spaced frequencies of the local design's band average."""
APPROXIMATION_ORDER = 8
"""Oustaloup pairs for √s in the FE loop (the exact loop can use √s itself)."""


@dataclass(frozen=True)
class JointController:
    """The controller at one actuator: M = −κ R(s) θ (moment) or F = −κ s u (force).

    Attributes
    ----------
    node, member, kind
        Where it acts (see :class:`~waveabsorb.structure.description.Actuator`).
    gain
        κ (N·m·s^½/rad for a moment, N·s/m for a force).
    rational
        R(s) ≈ √s (a :class:`~waveabsorb.controllers.zpk.Zpk`), or ``None``: the ideal √s
        (moment) or s (force).
    absorbed_fraction
        Band-mean absorbed fraction of the joint's local design at κ (0..1).
    """

    node: str
    member: str
    kind: str
    gain: float
    rational: Zpk | None
    absorbed_fraction: float

    def evaluate(self, s: np.ndarray) -> np.ndarray:
        """C(s) = κ R(s) at complex s (rad/s)."""
        s = np.asarray(s, dtype=complex)
        if self.kind == "force":
            return self.gain * s
        if self.rational is None:
            return self.gain * np.sqrt(s)
        return self.gain * self.rational.evaluate(s)


def reference_gain(structure: Structure, node_id: str, kind: str) -> float:
    """The natural scale of κ at a joint: EI^¾(ρA)^¼ (moment) or √(EA·ρA) (force), largest
    over the joint's members."""
    members = [m for m in structure.members if node_id in (m.start, m.end)]
    if kind == "moment":
        return max(m.flexural_rigidity_n_m2**0.75 * m.linear_density_kg_m**0.25 for m in members)
    return max(np.sqrt(m.axial_rigidity_n * m.linear_density_kg_m) for m in members)


def _local_fraction(structure, actuator, omega, gain) -> float:
    if actuator.kind == "moment":
        impedance = moment_impedance(lambda s: gain * np.sqrt(s), actuator.axis)
    else:
        member = structure.member(actuator.member)
        if structure.is_spatial:
            axis = tuple(structure.local_axes(member)[0])
        else:
            axis = structure.direction(member)
        impedance = force_impedance(lambda s: gain * s, axis)
    scattering = joint_scattering(structure, actuator.node, omega, impedance)
    return float(np.mean(scattering.absorbed_fraction()))


def design_controllers(
    structure: Structure,
    band_rad_s: tuple[float, float],
    *,
    rational: bool = False,
    order: int = APPROXIMATION_ORDER,
) -> tuple[JointController, ...]:
    """One wave-absorbing controller per actuator, each from its joint's scattering alone.

    Parameters
    ----------
    structure
        With ``actuators``; a given ``gain`` is kept, otherwise κ is designed.
    band_rad_s
        (low, high) angular frequencies (rad/s) of the design average and of the √s
        approximation.
    rational
        Use the Oustaloup approximation of √s (``order`` pairs, over a band a decade wider
        on each side) instead of √s itself.

    Raises
    ------
    ValueError
        No actuators, or a bad band.
    """
    from scipy.optimize import minimize_scalar

    low, high = band_rad_s
    if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low < high):
        raise ValueError(f"band_rad_s must be 0 < low < high (got {band_rad_s!r})")
    if not structure.actuators:
        raise ValueError(f"structure {structure.name!r} has no actuators")
    omega = np.geomspace(low, high, DESIGN_POINTS)
    approximation = oustaloup(0.5, (low / 10.0, high * 10.0), order) if rational else None
    out = []
    for actuator in structure.actuators:
        reference = reference_gain(structure, actuator.node, actuator.kind)
        if actuator.gain is not None:
            gain = actuator.gain
        else:
            best = minimize_scalar(
                lambda x, a=actuator, r=reference: -_local_fraction(structure, a, omega, r * 10**x),
                bounds=(-3.0, 3.0),
                method="bounded",
                options={"xatol": 1e-4},
            )
            gain = reference * 10 ** float(best.x)
        fraction = _local_fraction(structure, actuator, omega, gain)
        out.append(
            JointController(
                actuator.node,
                actuator.member,
                actuator.kind,
                float(gain),
                approximation if actuator.kind == "moment" else None,
                fraction,
            )
        )
    return tuple(out)
