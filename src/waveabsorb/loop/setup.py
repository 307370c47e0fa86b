"""The BEAM.M pipeline as one function: beam → truncated plant → controller → sampled loop.

:class:`LoopSettings` holds every choice BEAM.M offers (and the ones it should have) and
checks itself when it is built: a settings object that exists is valid, and nothing below
checks it again. :func:`build_loop` turns a beam and settings into the plant and controller
that the analysis (:mod:`waveabsorb.loop.poles`, :mod:`waveabsorb.loop.frequency`) and the
simulation (:mod:`waveabsorb.simulate`) take.

Conventions:

* ``"waveabsorb"`` (default): gain 1 = κ√s; the √s approximation is scaled to √ω at its
  band centre; controller by matched pole–zero; plant by zero-order hold (exact for a
  sampled loop) unless asked otherwise.
* ``"thesis"``: BEAM.M literally — Tustin plant, eq. 2.67 unscaled × kh by matched
  pole–zero, derivative (z − 1)/(Tz) × Tustin filter; gains are BEAM.M gain factors.

The sampling period is ``dt`` (s) throughout the code (``--ts`` on the command line). It is
checked once, here; the Nyquist check of the filter cutoff is made once, here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb._checks import check_count, check_positive, shown
from waveabsorb._display import Rows, Summary, listing, num
from waveabsorb.controllers.designed import MAX_CONTROLLER_ROOTS, MAX_ROOT_RAD_S
from waveabsorb.controllers.discretize import _matched
from waveabsorb.controllers.fractional import check_band
from waveabsorb.controllers.laws import (
    APPROXIMATIONS,
    DEFAULT_BAND_RAD_S,
    DEFAULT_CUTOFF_RAD_S,
    DEFAULT_ORDER,
    LAWS,
    MAX_ORDER,
    ROOT_LAWS,
    THESIS_LAWS,
    ControlLaw,
    _beam_m_law,
    check_cutoff,
    check_gain,
    make_law,
)
from waveabsorb.controllers.zpk import Zpk
from waveabsorb.loop.model_plant import model_plant
from waveabsorb.plant.delay import check_delay
from waveabsorb.plant.modal import ModalPlant
from waveabsorb.plant.sampled import PLANT_DISCRETIZATIONS, DiscreteModalPlant, _discretize

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.beam.modal import ModalModel
    from waveabsorb.modal.description import ModalDescription

CONVENTIONS: tuple[str, ...] = ("waveabsorb", "thesis")
DEFAULT_DT_S = 0.01
"""The thesis' sampling period: 100 Hz on the AC-100."""


def _number(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a number (got {shown(value)})")
    return float(value)


MAX_ROOTS = MAX_CONTROLLER_ROOTS
"""A rational law's roots: at most 64, each of magnitude ≤ 1e10 rad/s (the band's limit),
as a controller file's (:mod:`waveabsorb.controllers.designed` holds the bounds)."""


def _roots(values, name: str) -> tuple[complex, ...]:
    roots = tuple(complex(v) for v in values)
    if len(roots) > MAX_ROOTS:
        raise ValueError(f"{name} must list at most {MAX_ROOTS} roots (got {len(roots)})")
    for r in roots:
        if not (np.isfinite(r) and abs(r) <= MAX_ROOT_RAD_S):
            raise ValueError(
                f"{name} must be finite roots of magnitude at most {MAX_ROOT_RAD_S:g} rad/s "
                f"(got {r})"
            )
    return roots


@dataclass(frozen=True)
class LoopSettings:
    """Every setting of a closed-loop study, validated when built.

    Attributes
    ----------
    law
        The control law, one of :data:`waveabsorb.controllers.laws.LAWS`.
    gain
        Gain factor in [0, 1e9]: 1 = κ√s (waveabsorb) or BEAM.M's factor (thesis).
    cutoff_rad_s
        Cutoff ω_c (rad/s) of the sensor filter of the ``*-filter`` laws; below Nyquist.
    modes
        Retained modes N (``None``: all the model has, at most 16; above 16, as many are
        computed, up to the model's DOFs).
    dt
        Sampling period T (s); ``None`` for a continuous-time loop.
    approximation, order, band_rad_s
        The rational √s approximation (see :func:`waveabsorb.controllers.laws.make_law`).
    plant_discretization
        ``"zoh"`` or ``"tustin"`` (the thesis convention forces Tustin).
    convention
        ``"waveabsorb"`` or ``"thesis"`` (module docstring).
    zeros_rad_s, poles_rad_s, rational_gain
        The user's rational controller for ``law="rational"``, or a controller file's for
        ``law="designed"`` (rad/s).
    outputs
        Plant outputs; the first must be the sensor the controller reads.
    delay_s
        Computation delay τ (s): the controller's output computed at sample k reaches the
        D/A at kT + τ. Exact at any fraction of a period (the ZOH interval split at τ, see
        :mod:`waveabsorb.plant.delay`), at most
        :data:`~waveabsorb.plant.delay.MAX_DELAY_SAMPLES` periods; a sampled ZOH loop only
        (a continuous or Tustin loop refuses a nonzero delay).
    controller_source, controller_sha256
        Provenance only, for ``law="designed"``: the controller file's path and the SHA-256
        (hex) of its bytes (``""``: none). They take no part in the loop, nor in equality
        and hashing: two settings of one controller are one loop wherever it was read from.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> wa.LoopSettings(law="sqrt", gain=2.0).gain
    2.0
    >>> wa.LoopSettings(dt=0.01, cutoff_rad_s=400.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: dt = 0.01 s puts the Nyquist frequency (314.159 rad/s) at or below the ...
    """

    law: str = "sqrt-filter"
    gain: float = 1.0
    cutoff_rad_s: float = DEFAULT_CUTOFF_RAD_S
    modes: int | None = None
    dt: float | None = DEFAULT_DT_S
    approximation: str = "oustaloup"
    order: int = DEFAULT_ORDER
    band_rad_s: tuple[float, float] = DEFAULT_BAND_RAD_S
    plant_discretization: str = "zoh"
    convention: str = "waveabsorb"
    zeros_rad_s: tuple[complex, ...] = ()
    poles_rad_s: tuple[complex, ...] = ()
    rational_gain: float = 1.0
    outputs: tuple[str, ...] = ("sensor",)
    delay_s: float = 0.0
    controller_source: str = field(default="", compare=False)
    controller_sha256: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        def choose(name: str, options: tuple[str, ...]) -> None:
            if getattr(self, name) not in options:
                raise ValueError(f"{name} must be one of {options} (got {getattr(self, name)!r})")

        choose("law", LAWS)
        choose("approximation", APPROXIMATIONS)
        choose("plant_discretization", PLANT_DISCRETIZATIONS)
        choose("convention", CONVENTIONS)
        object.__setattr__(self, "gain", check_gain(self.gain))
        cutoff = check_cutoff(self.cutoff_rad_s)
        object.__setattr__(self, "cutoff_rad_s", cutoff)
        if self.modes is not None:
            object.__setattr__(self, "modes", check_count(self.modes, "modes", 1))
        check_count(self.order, "order", 1, MAX_ORDER)
        object.__setattr__(self, "band_rad_s", check_band(tuple(self.band_rad_s)))
        object.__setattr__(self, "zeros_rad_s", _roots(self.zeros_rad_s, "zeros_rad_s"))
        object.__setattr__(self, "poles_rad_s", _roots(self.poles_rad_s, "poles_rad_s"))
        object.__setattr__(self, "rational_gain", _number(self.rational_gain, "rational_gain"))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        for name in ("controller_source", "controller_sha256"):
            if not isinstance(getattr(self, name), str):
                raise ValueError(f"{name} must be a string (got {shown(getattr(self, name))})")
        if self.dt is not None:
            dt = check_positive(self.dt, "dt (sampling period)", "s")
            object.__setattr__(self, "dt", dt)
            if self.law.endswith("-filter") and cutoff >= np.pi / dt:
                raise ValueError(
                    f"dt = {dt:g} s puts the Nyquist frequency ({np.pi / dt:g} rad/s) at or "
                    f"below the filter's cutoff_rad_s = {cutoff:g} rad/s: sample faster or "
                    "lower the cutoff"
                )
        self._check_delay()
        if self.law not in ROOT_LAWS and (self.zeros_rad_s or self.poles_rad_s):
            raise ValueError(
                f"zeros_rad_s and poles_rad_s belong to law 'rational' (the law is {self.law!r})"
            )
        if self.law == "designed" and not self.poles_rad_s:
            raise ValueError(
                "law 'designed' is read from a controller file: give --controller FILE.json "
                "(written by 'waveabsorb design --out DIR')"
            )
        if self.law == "rational" and not self.poles_rad_s:
            raise ValueError(
                "law 'rational' needs poles_rad_s (and its zeros_rad_s, if any): none given"
            )
        if self.convention == "thesis":
            self._check_thesis()

    def _check_delay(self) -> None:
        if self.dt is None:
            if isinstance(self.delay_s, int | float) and self.delay_s == 0:
                object.__setattr__(self, "delay_s", 0.0)
                return
            raise ValueError(
                f"delay_s = {shown(self.delay_s)} s: a computation delay belongs to a sampled "
                "loop; the continuous loop has none"
            )
        delay = check_delay(self.delay_s, self.dt)
        object.__setattr__(self, "delay_s", delay)
        if delay and (self.plant_discretization != "zoh" or self.convention == "thesis"):
            raise ValueError(
                f"delay_s = {delay:g} s needs the ZOH plant: a computation delay is exact for "
                "the zero-order hold only (not Tustin, nor the thesis convention)"
            )

    def _check_thesis(self) -> None:
        if self.dt is None:
            raise ValueError("the thesis convention is discrete: give a sampling period dt")
        if self.law not in THESIS_LAWS:
            raise ValueError(f"the thesis convention offers {THESIS_LAWS} (got {self.law!r})")
        defaults = {f.name: f.default for f in fields(LoopSettings)}
        ignored = [
            name
            for name in ("approximation", "order", "band_rad_s", "plant_discretization")
            if getattr(self, name) != defaults[name]
        ]
        if ignored:
            verb = "does" if len(ignored) == 1 else "do"
            raise ValueError(
                "the thesis convention is BEAM.M literally (eq. 2.67, Tustin plant); "
                f"{', '.join(ignored)} {verb} not apply to it"
            )

    def with_(self, **changes) -> LoopSettings:
        """A copy with some settings changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True, repr=False)
class LoopSetup(Summary):
    """What :func:`build_loop` produces.

    Attributes
    ----------
    plant
        Continuous or discrete modal plant (first output: sensor θ, rad).
    unit_controller
        The controller at gain factor 1 (N·m/rad), in the plant's domain.
    law
        The continuous law at gain 1 (waveabsorb convention), or ``None`` (thesis).
    modal
        The modal model the plant was truncated from (a beam's, or the modal model's).
    settings
        The settings used.
    """

    plant: ModalPlant | DiscreteModalPlant
    unit_controller: Zpk
    law: ControlLaw | None
    modal: ModalModel | ModalDescription
    settings: LoopSettings

    @property
    def controller(self) -> Zpk:
        """The loop's controller C = gain × :attr:`unit_controller`: the one place where a
        loop's gain is applied."""
        return self.unit_controller * self.settings.gain

    @property
    def continuous_plant(self) -> ModalPlant:
        """The continuous plant (the sampled plant's origin for a discrete loop)."""
        if isinstance(self.plant, DiscreteModalPlant):
            return self.plant.continuous
        return self.plant

    def _summary(self) -> tuple[str, Rows]:
        s, plant, c = self.settings, self.continuous_plant, self.controller
        if isinstance(self.plant, DiscreteModalPlant):
            where = f"T = {self.plant.dt:g} s ({self.plant.method} plant)"
            if self.plant.delay_s:
                where += f", delay {self.plant.delay_s:g} s"
        else:
            where = "continuous"
        rows = [
            (
                "plant",
                f"{plant.n_modes} of {self.modal.n_modes} modes, "
                + listing(plant.natural_frequencies_rad_s / (2 * np.pi), "Hz"),
            ),
            (
                "controller",
                f"order {c.order}, {'discrete' if c.is_discrete else 'continuous'}, "
                f"gain {num(c.gain)} (.controller)",
            ),
        ]
        if self.law is not None:
            rows.append(
                (
                    "law",
                    f"κ = {num(self.law.kappa_nm_s05_per_rad, 6)} N·m·s^½/rad"
                    + (
                        f", filter cutoff {s.cutoff_rad_s:g} rad/s"
                        if self.law.cutoff_rad_s is not None
                        else ""
                    )
                    + (
                        f", {self.law.approximation} √s of order {s.order}"
                        if self.law.approximation is not None
                        else ""
                    ),
                )
            )
        head = f"LoopSetup: {s.law} at gain {s.gain:g} ({s.convention}), {where}"
        return head, rows

    @property
    def modes_above_nyquist(self) -> int | None:
        """How many retained natural frequencies lie above π/T (``None``: continuous)."""
        if self.settings.dt is None:
            return None
        omega = self.continuous_plant.natural_frequencies_rad_s
        return int((omega > np.pi / self.settings.dt).sum())


def build_loop(
    beam: Beam | ModalDescription, settings: LoopSettings, modal: ModalModel | None = None
) -> LoopSetup:
    """Build plant and controller for ``settings``.

    Parameters
    ----------
    beam
        The beam (supplies κ and, unless ``modal`` is given, the modal model), or a modal
        model (:class:`~waveabsorb.modal.description.ModalDescription`: its first input is
        the actuator, its first output the sensor; κ from its wave medium, if it has one;
        every mode kept unless ``settings.modes`` says otherwise; the waveabsorb
        convention).
    settings
        A validated :class:`LoopSettings`.
    modal
        The beam's modal model, when the caller has it already.

    Returns
    -------
    LoopSetup

    Examples
    --------
    >>> import waveabsorb as wa
    >>> setup = wa.build_loop(wa.fss(), wa.LoopSettings(law="sqrt-filter", gain=1.0))
    >>> setup.plant.n_modes, setup.unit_controller.order, setup.modes_above_nyquist
    (16, 8, 13)
    """
    plant, modal, medium = model_plant(beam, settings, modal)
    dt = settings.dt
    if settings.convention == "thesis":
        _check_sampled_phase(plant, dt)
        controller = _beam_m_law(settings.law, dt, settings.cutoff_rad_s)
        return LoopSetup(_discretize(plant, dt, "tustin"), controller, None, modal, settings)
    kappa = medium if isinstance(medium, float) else None  # a junction's own κ
    law = make_law(
        None if kappa is not None else medium,
        settings.law,
        cutoff_rad_s=settings.cutoff_rad_s,
        approximation=settings.approximation,
        order=settings.order,
        band_rad_s=settings.band_rad_s,
        zeros_rad_s=settings.zeros_rad_s,
        poles_rad_s=settings.poles_rad_s,
        rational_gain=settings.rational_gain,
        reference_rad_s=modal.first_elastic_frequency_rad_s,
        kappa_nm_s05_per_rad=kappa,
    )
    if dt is None:
        return LoopSetup(plant, law.rational, law, modal, settings)
    _check_sampled_phase(plant, dt)
    _check_resolvable(law.rational, dt)
    # Settings are checked: the private cores take dt as it is.
    discrete_plant = _discretize(plant, dt, settings.plant_discretization,
                                 delay_s=settings.delay_s)  # fmt: skip
    return LoopSetup(discrete_plant, _matched(law.rational, dt), law, modal, settings)


MAX_OMEGA_DT = 1e6
"""Largest ω·T of a retained mode: a sampled pole e^{jωT} is known to ~1e-16·ωT rad, so at
1e6 it still has ten correct digits; far beyond, it has none."""


def _check_sampled_phase(plant: ModalPlant, dt: float) -> None:
    omega = plant.natural_frequencies_rad_s
    worst = int(np.argmax(omega))
    if omega[worst] * dt > MAX_OMEGA_DT:
        raise ValueError(
            f"dt = {dt:g} s with mode {worst + 1} at {omega[worst] / (2 * np.pi):.3g} Hz gives "
            f"ω·T = {omega[worst] * dt:.3g} > {MAX_OMEGA_DT:g}: the sampled pole has no correct "
            "digit; retain fewer modes or sample faster"
        )


RESOLVABLE_POLE_DT = 1e-9
"""Smallest |p|·T of a controller pole: closer to z = 1 than this, rounding decides stability."""


def _check_resolvable(law: Zpk, dt: float) -> None:
    radii = np.abs(law.poles[law.poles != 0]) * dt
    if radii.size and radii.min() < RESOLVABLE_POLE_DT:
        slowest = float(np.abs(law.poles[law.poles != 0]).min())
        raise ValueError(
            f"dt = {dt:g} s is too short for the controller's slowest pole ({slowest:g} rad/s): "
            f"it maps within {RESOLVABLE_POLE_DT:g} of z = 1, where double precision cannot "
            "tell stable from unstable; use a longer sampling period or a narrower band"
        )
