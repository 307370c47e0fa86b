"""The digital controller as an exportable cascade of second-order sections.

An exported controller is what runs on the target between the A/D and the D/A: its input
is the sensor reading and its output is the actuator command, **with the loop's negative
sign included** (output = −C(z)·input), so the target writes the output straight to its
D/A. With transducer scaling the input is sensor volts and the output actuator volts:
θ = v·(sensor_gain_rad_per_v) and M = V·(actuator_gain_nm_per_v).

Sections follow SciPy's convention (``scipy.signal.sosfilt``): each row is
``[b0, b1, b2, 1, a1, a2]`` for (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²), evaluated in
transposed direct form II. Poles are paired with the nearest zeros (SciPy's ``zpk2sos``,
``pairing="nearest"``) and the sections ordered as it orders them, the poles nearest the
unit circle last; the overall gain is spread evenly over the sections (in magnitude), so no
section's coefficients are far larger than the others'.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._checks import shown
from waveabsorb.controllers.zpk import Zpk

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.loop.setup import LoopSetup


EXPORT_SCALE = (1e-12, 1e12)
"""Accepted output limit (``saturation``) and q31 input full scale (``input_range``), in the
exported units (V, rad or N·m). Wider than any real D/A or sensor range, and the span the
transducer constants (1e-12 … 1e6 per volt) give volts of 1e-6 … 1e6 V, the hardware's
range; beyond it a value is a typo, and q31's scales (input range × the controller's gain
sums) would leave double precision's comfortable range."""


def check_scale(value, name: str, what: str) -> float:
    """A positive finite number within :data:`EXPORT_SCALE` (``what``: e.g. "output limit")."""
    low, high = EXPORT_SCALE
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a number (got {shown(value)})")
    if not (np.isfinite(value) and low <= value <= high):
        raise ValueError(
            f"{name} must be a positive {what} in [{low:g}, {high:g}] (got {shown(value)})"
        )
    return float(value)


@dataclass(frozen=True)
class Provenance:
    """Where an exported controller comes from (printed into every exported file)."""

    beam: str
    law: str
    gain: float
    dt_s: float
    approximation: str
    convention: str
    cutoff_rad_s: float
    input_unit: str
    output_unit: str
    design_file: str = ""
    design_sha256: str = ""
    delay_s: float = 0.0
    """The computation delay the loop verdict assumed (s): the code itself has none."""


@dataclass(frozen=True)
class ControllerSections:
    """The exported controller: output = Σ-cascade of ``sos`` applied to the input.

    Attributes
    ----------
    sos
        ``(n_sections, 6)`` float64, SciPy's layout ``[b0, b1, b2, 1, a1, a2]``; the product
        of the sections is −C(z) times the transducer scaling.
    dt_s
        Sampling period (s).
    scale
        The factor from the loop's controller C to the sections: −1 (rad in, N·m out),
        or −sensor_gain/actuator_gain with transducer scaling.
    saturation
        Output limit ±``saturation`` (output units), or ``None``.
    provenance
        The design it implements.
    """

    sos: np.ndarray
    dt_s: float
    saturation: float | None
    provenance: Provenance
    scale: float = -1.0

    @property
    def n_sections(self) -> int:
        """Number of second-order sections."""
        return int(self.sos.shape[0])

    def zpk(self) -> Zpk:
        """The sections' transfer function (output/input), from their own coefficients."""
        return sections_zpk(self.sos, self.dt_s)


def sections_zpk(sos: np.ndarray, dt_s: float) -> Zpk:
    """Zeros, poles and gain of a cascade of sections, from their own coefficients.

    Each section is (b0 z² + b1 z + b2)/(z² + a1 z + a2): two quadratics, never a
    high-order polynomial. A leading b0 = 0 leaves a zero at infinity (a delay); pole-zero
    pairs exactly at the origin (first-order sections stored as second-order) cancel.
    """
    zeros, poles, gain = [], [], 1.0
    for b0, b1, b2, _, a1, a2 in np.asarray(sos, dtype=float):
        numerator = np.trim_zeros(np.array([b0, b1, b2]), "f")
        if numerator.size == 0:
            return Zpk([], [], 0.0, dt_s)
        gain *= numerator[0]
        zeros.extend(np.roots(numerator))
        poles.extend(np.roots([1.0, a1, a2]))
    zeros, poles = _cancel_origin(np.asarray(zeros, complex), np.asarray(poles, complex))
    return Zpk(_real_pairs(zeros), _real_pairs(poles), float(gain), dt_s)


def _real_pairs(roots: np.ndarray) -> np.ndarray:
    """Roots of real quadratics: conjugates exactly conjugate, reals exactly real."""
    roots = roots.copy()
    roots[np.abs(roots.imag) <= 1e-14 * np.maximum(1.0, np.abs(roots))] = roots.real[
        np.abs(roots.imag) <= 1e-14 * np.maximum(1.0, np.abs(roots))
    ]
    return roots


def _cancel_origin(zeros: np.ndarray, poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    z0 = np.flatnonzero(zeros == 0)
    p0 = np.flatnonzero(poles == 0)
    n = min(z0.size, p0.size)
    return np.delete(zeros, z0[:n]), np.delete(poles, p0[:n])


def to_sections(controller: Zpk, scale: float = 1.0) -> np.ndarray:
    """Sections ``(n, 6)`` of ``scale · controller`` (a discrete Zpk), gain spread evenly.

    Parameters
    ----------
    controller
        A discrete zero-pole-gain controller.
    scale
        A real factor (sign and transducer scaling).

    Returns
    -------
    numpy.ndarray
        ``(n_sections, 6)`` in SciPy's layout.
    """
    from scipy.signal import zpk2sos

    if not controller.is_discrete:
        raise ValueError("controller must be discrete to be exported (it has no dt)")
    gain = controller.gain * scale
    if controller.poles.size == 0:
        return np.array([[gain, 0.0, 0.0, 1.0, 0.0, 0.0]])
    sos = zpk2sos(controller.zeros, controller.poles, 1.0, pairing="nearest")
    # zpk2sos puts the whole gain in the first section; spread it: |g|^(1/n) each.
    n = sos.shape[0]
    share = abs(gain) ** (1.0 / n)
    sos[:, :3] *= share
    if gain < 0:
        sos[0, :3] = -sos[0, :3]
    return sos


def export_sections(
    setup: LoopSetup,
    beam: Beam,
    *,
    transducers: bool = False,
    saturation: float | None = None,
) -> ControllerSections:
    """The complete discrete controller of a loop as exportable sections.

    Parameters
    ----------
    setup
        A sampled loop (:func:`waveabsorb.loop.setup.build_loop` with ``dt``).
    beam
        The beam (its name, and its patch's transducer constants for ``transducers``).
    transducers
        Input sensor volts and output actuator volts instead of rad and N·m.
    saturation
        Output limit (output units) in :data:`EXPORT_SCALE`; ``None`` for none.

    Returns
    -------
    ControllerSections

    Examples
    --------
    >>> import waveabsorb as wa
    >>> from waveabsorb.export.sections import export_sections
    >>> beam = wa.fss()
    >>> exported = export_sections(wa.build_loop(beam, wa.LoopSettings()), beam)
    >>> exported.n_sections, exported.provenance.output_unit
    (4, 'N·m')
    """
    settings = setup.settings
    if settings.dt is None:
        raise ValueError("only a sampled loop can be exported: give a sampling period dt")
    if saturation is not None:
        saturation = check_scale(saturation, "saturation", "output limit")
    scale, units = -1.0, ("rad", "N·m")
    if transducers:
        if beam.patch is None:
            raise ValueError("transducer scaling needs the beam's patch (its gains)")
        scale = -beam.patch.sensor_gain_rad_per_v / beam.patch.actuator_gain_nm_per_v
        units = ("V", "V")
    provenance = Provenance(
        beam=beam.name,
        law=settings.law,
        gain=settings.gain,
        dt_s=settings.dt,
        approximation=settings.approximation,
        convention=settings.convention,
        cutoff_rad_s=settings.cutoff_rad_s,
        input_unit=units[0],
        output_unit=units[1],
        design_file=settings.controller_source,
        design_sha256=settings.controller_sha256,
        delay_s=settings.delay_s,
    )
    sos = to_sections(setup.controller, scale)
    return ControllerSections(sos, settings.dt, saturation, provenance, scale)
