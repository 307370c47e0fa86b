"""The root-junction design of a beam in one call: H∞ gain, optimum, power fractions.

This is what ``waveabsorb design`` prints and ``waveabsorb run`` summarizes. At a clamped,
pinned or hub root (the thesis junction) the design has a closed form, eq. (2.66): κ√s with
κ = (√2/3)(EI)^¾(ρA)^¼, and the power optimum is 3κ (``docs/waves.md`` §4). There the
closed-form controller is evaluated through the wave machinery on the frequency grid
(X, σ̄ and the absorbed fractions are computed, not asserted) and no optimizer runs. At
other roots, or on request, the numerical design minimizes σ̄ at every grid frequency
(SciPy's optimizers, imported only then).

A compliant root (``root_rotational_stiffness_nm_per_rad``) puts its spring k_θ in parallel
with the actuator (:func:`~waveabsorb.waves.junction.with_springs`). The wave impedance the
H∞ optimum asks of the root is unchanged, so the optimal controller is κ√s − k_θ: κ keeps its
value (2.66) but the law κ√s alone absorbs less, by a spring-dominated margin below
ω ≈ (k_θ/κ)² — the absorbed fractions reported are those of κ√s on the compliant root.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from waveabsorb._display import Summary, num
from waveabsorb.waves.gain import KH_BEAM_M, kappa_hinf

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

MAX_POINTS = 1000
"""Design frequencies accepted (each is one small optimization in the numerical design)."""
DEFAULT_FMIN_HZ = 0.1
DEFAULT_FMAX_HZ = 1000.0
DEFAULT_POINTS = 21
GRID_LIMITS_HZ = (1e-9, 1e9)
"""Design frequencies lie within these (Hz): the wave numbers √(ω/a) stay far from
underflow and overflow for every beam in the validated ranges."""
CLOSED_FORM_ROOTS = ("clamped", "pinned", "hub")
"""Roots whose junction is the thesis junction: the design has the closed form (2.66)."""
POWER_OPTIMUM_FACTOR = 3.0
"""κ_power / κ_hinf at the thesis junction (h = 2 against ½; ``docs/waves.md`` §4)."""
DesignMethod = Literal["auto", "closed-form", "numerical"]
METHODS: tuple[str, ...] = ("auto", "closed-form", "numerical")


@dataclass(frozen=True, repr=False)
class RootDesign(Summary):
    """The wave-absorbing design at a beam's root junction.

    Attributes
    ----------
    beam, junction
        Names of the beam and of the junction designed.
    frequency_min_hz, frequency_max_hz, points
        The log-spaced design grid (Hz).
    method
        ``"closed-form"`` (eq. 2.66, evaluated on the grid) or ``"numerical"``.
    kappa_hinf
        H∞ gain κ of ``M = −κ s^α θ`` (N·m·s^½/rad for α = ½).
    kappa_hinf_closed_form
        Eq. (2.66) (N·m·s^½/rad); ``None`` where the junction is not the thesis'.
    controller_exponent
        α of the controller family (½ for a moment actuator).
    x_opt
        Loop gain X at the design (eq. 2.57; ½ at the thesis junction), median over the grid.
    sigma_min
        ``sup_ω σ̄(S_cl)`` at the design (1/√2 at the thesis junction).
    absorbed_fraction_hinf
        Worst fraction of incident power absorbed with ``kappa_hinf`` over the grid.
    kappa_power, absorbed_fraction_power
        The gain maximizing the worst absorbed fraction (N·m·s^½/rad) and that fraction.
    kappa_power_over_kappa_hinf
        Their ratio (3 at the thesis junction).
    kh_beam_m, kh_relative_difference
        BEAM.M's hard-coded ``kh`` (N·m·s^½/rad) and ``(kappa_hinf − kh)/kh`` (positive:
        κ above kh); ``None`` unless the beam is the FSS beam BEAM.M was written for
        (:func:`~waveabsorb.beam.reference.is_fss_beam`), since kh belongs to that beam.
    """

    beam: str
    junction: str
    frequency_min_hz: float
    frequency_max_hz: float
    points: int
    method: str
    kappa_hinf: float
    kappa_hinf_closed_form: float | None
    controller_exponent: float
    x_opt: float
    sigma_min: float
    absorbed_fraction_hinf: float
    kappa_power: float
    absorbed_fraction_power: float
    kappa_power_over_kappa_hinf: float
    kh_beam_m: float | None
    kh_relative_difference: float | None

    @property
    def kh_comparison(self) -> str | None:
        """κ against BEAM.M's kh in words; ``None`` but for the FSS beam.

        Examples
        --------
        >>> import waveabsorb as wa
        >>> wa.design(wa.fss(), points=3).kh_comparison
        "κ is 1.79 % above BEAM.M's kh = 0.182926"
        """
        if self.kh_beam_m is None or self.kh_relative_difference is None:
            return None
        side = "above" if self.kh_relative_difference >= 0 else "below"
        return (
            f"κ is {100 * abs(self.kh_relative_difference):.2f} % {side} "
            f"BEAM.M's kh = {self.kh_beam_m:g}"
        )

    def _summary(self) -> tuple[str, list[tuple[str, str]]]:
        alpha = self.controller_exponent
        unit = "N·m·s^½/rad" if alpha == 0.5 else f"N·m·s^α/rad, α = {num(alpha)}"
        rows = [
            ("junction", self.junction),
            (
                "grid",
                f"{num(self.frequency_min_hz)}–{num(self.frequency_max_hz)} Hz, "
                f"{self.points} points",
            ),
            ("X, σ̄", f"{num(self.x_opt)}, {num(self.sigma_min)}"),
            (
                "absorbed power",
                f"{num(self.absorbed_fraction_hinf)} at κ, "
                f"{num(self.absorbed_fraction_power)} at the power optimum "
                f"{num(self.kappa_power)} ({num(self.kappa_power_over_kappa_hinf)} κ)",
            ),
        ]
        if self.kh_comparison is not None:
            rows.append(("BEAM.M", self.kh_comparison))
        return (
            f"RootDesign of {self.beam}: κ = {num(self.kappa_hinf, 6)} {unit} ({self.method})",
            rows,
        )


def check_grid(fmin_hz: float, fmax_hz: float, points: int) -> np.ndarray:
    """The design grid ω (rad/s), ``(points,)``, after checking its bounds."""
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or points < 1:
        raise ValueError(f"points must be at least 1 (got {points!r}): the frequency grid is empty")
    if points > MAX_POINTS:
        raise ValueError(f"points must be at most {MAX_POINTS} (got {points})")
    low, high = GRID_LIMITS_HZ
    for name, value in (("fmin_hz", fmin_hz), ("fmax_hz", fmax_hz)):
        if isinstance(value, bool) or not (np.isfinite(value) and low <= value <= high):
            raise ValueError(
                f"{name} must be a frequency in [{low:g}, {high:g}] Hz (got {value!r})"
            )
    if fmin_hz > fmax_hz:
        raise ValueError(f"fmin_hz must not exceed fmax_hz (got {fmin_hz:g} > {fmax_hz:g})")
    return 2.0 * np.pi * np.geomspace(fmin_hz, fmax_hz, int(points))


def _evaluate(junction, medium, omega: np.ndarray, kappa: float) -> tuple[float, float]:
    """X (median) and sup σ̄ of the loop closed by ``κ√s`` on the grid."""
    from waveabsorb.waves.design import (
        controllable_basis,
        largest_singular_value,
        loop_h_from_k,
        physical_to_normalized,
    )
    from waveabsorb.waves.junction import four_block

    s = 1j * omega
    blocks = four_block(junction, s, medium)
    controller = (kappa * np.sqrt(s))[:, None, None]
    h = loop_h_from_k(blocks, physical_to_normalized(junction, medium, s, controller))
    q = controllable_basis(blocks)
    qh = np.conj(np.swapaxes(q, 1, 2))
    sigma = largest_singular_value(qh @ (blocks.S + blocks.B @ h @ blocks.T))
    x = -h @ blocks.T @ blocks.B
    return float(np.median(x[:, 0, 0].real)), float(np.max(sigma))


def root_design(
    beam: Beam,
    *,
    fmin_hz: float = DEFAULT_FMIN_HZ,
    fmax_hz: float = DEFAULT_FMAX_HZ,
    points: int = DEFAULT_POINTS,
    method: DesignMethod = "auto",
) -> RootDesign:
    """Design the controller at the beam's root junction over a log grid of frequencies.

    Parameters
    ----------
    beam
        The beam; its ``root`` selects the junction.
    fmin_hz, fmax_hz, points
        The design grid: ``points`` log-spaced frequencies in [fmin_hz, fmax_hz] (Hz).
    method
        ``"auto"``: the closed form where the junction has one, else numerical;
        ``"closed-form"`` (an error where there is none) or ``"numerical"``.

    Returns
    -------
    RootDesign

    Examples
    --------
    >>> import waveabsorb as wa
    >>> design = wa.design(wa.fss())
    >>> round(design.kappa_hinf, 6), design.method
    (0.186209, 'closed-form')
    >>> design  # doctest: +ELLIPSIS
    RootDesign of fss: κ = 0.186209 N·m·s^½/rad (closed-form)
      junction: pinned root, moment actuator
      ...
      BEAM.M: κ is 1.79 % above BEAM.M's kh = 0.182926
    """
    from waveabsorb.waves.basis import WaveMedium
    from waveabsorb.waves.junction import root_junction
    from waveabsorb.waves.power import absorbed_fraction, half_differentiator

    omega = check_grid(fmin_hz, fmax_hz, points)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS} (got {method!r})")
    has_closed_form = beam.root in CLOSED_FORM_ROOTS
    if method == "closed-form" and not has_closed_form:
        raise ValueError(
            f"method 'closed-form' needs a {', '.join(CLOSED_FORM_ROOTS)} root "
            f"(the root is {beam.root!r})"
        )
    medium = WaveMedium.from_beam(beam)
    junction = root_junction(beam.root, beam.root_springs)
    closed_form = kappa_hinf(beam) if has_closed_form else None
    if method == "numerical" or not has_closed_form:
        used = "numerical"
        kappa, exponent, x_opt, sigma, power = _numerical(junction, medium, omega)
    else:
        used = "closed-form"
        kappa, exponent = closed_form, 0.5
        x_opt, sigma = _evaluate(junction, medium, omega, kappa)
        if any(k > 0.0 for k in beam.root_springs):  # 3κ holds only for the rigid junction
            from waveabsorb.waves.power import power_optimal_gain

            found = power_optimal_gain(junction, medium, omega, _power_family(0.5))
            power = (float(found.kappa), float(found.worst_fraction))
        else:
            power_kappa = POWER_OPTIMUM_FACTOR * kappa
            power_fraction = absorbed_fraction(
                junction, medium, omega, half_differentiator(power_kappa)
            )
            power = (power_kappa, float(np.min(power_fraction)))

    family = _power_family(exponent)
    from waveabsorb.beam.reference import is_fss_beam  # reads the preset: only when asked

    fss = is_fss_beam(beam)
    fraction_hinf = absorbed_fraction(junction, medium, omega, lambda z: kappa * family(z))
    return RootDesign(
        beam=beam.name,
        junction=junction.name,
        frequency_min_hz=float(fmin_hz),
        frequency_max_hz=float(fmax_hz),
        points=int(points),
        method=used,
        kappa_hinf=kappa,
        kappa_hinf_closed_form=closed_form,
        controller_exponent=exponent,
        x_opt=x_opt,
        sigma_min=sigma,
        absorbed_fraction_hinf=float(np.min(fraction_hinf)),
        kappa_power=power[0],
        absorbed_fraction_power=power[1],
        kappa_power_over_kappa_hinf=power[0] / kappa,
        kh_beam_m=KH_BEAM_M if fss else None,
        kh_relative_difference=(kappa - KH_BEAM_M) / KH_BEAM_M if fss else None,
    )


def _power_family(exponent: float):
    """The controller shape s ↦ s^α of the family κ s^α."""
    return lambda z: np.asarray(z, dtype=complex) ** exponent


def _numerical(junction, medium, omega: np.ndarray):
    """The numerical H∞ design and power optimum: κ, α, X, σ̄, (κ_power, fraction)."""
    from waveabsorb.waves.design import hinf_design
    from waveabsorb.waves.power import power_optimal_gain

    result = hinf_design(junction, medium, omega)
    if omega.size < 2:
        exponent = 0.5
        kappa = float((result.controller[0, 0, 0] / np.sqrt(1j * omega[0])).real)
    else:
        exponent = float(result.exponent[0, 0])
        kappa = float(result.coefficient[0, 0])

    power = power_optimal_gain(junction, medium, omega, _power_family(exponent))
    x_opt = float(np.median(result.loop_gain[:, 0, 0].real))
    return kappa, exponent, x_opt, result.sigma_max, (power.kappa, power.worst_fraction)
