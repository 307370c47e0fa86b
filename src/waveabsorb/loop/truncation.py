"""The truncation study: exact against truncated finite-element loops, mode by mode.

:func:`truncation_report` compares, mode by mode, the exact natural frequency with the
configured finite-element mesh and — for a control law — the closed-loop damping of
(a) the exact plant with the ideal law (κ√s, irrational), (b) the exact plant with the
law's rational approximation and (c) the truncated FE plant with the rational
approximation. The FE plant gets the Rayleigh damping of the exact model at its own
frequencies, so that (b) − (c) is the effect of truncation alone and (a) − (b) that of the
approximation alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from waveabsorb._display import Rows, Summary, listing, num
from waveabsorb.beam.description import Beam
from waveabsorb.beam.exact import ExactBeam, exact_beam, exact_modes
from waveabsorb.beam.exact_modes import rigid_body_modes
from waveabsorb.beam.fe import assemble
from waveabsorb.beam.modal import ModalModel, default_mode_count, modal_analysis
from waveabsorb.beam.pairing import modal_assurance, pair_modes
from waveabsorb.controllers.laws import ControlLaw, check_gain
from waveabsorb.loop.exact import exact_closed_loop_response, mode_poles

MAX_EXACT_MODES = 50
"""Modes a truncation study may ask for: 50 with a closed loop take a few seconds (each is a
root search and, for the pairing, a solve at every node of the mesh)."""


MAX_MODE_NODES = 500_000
"""count × mesh nodes of a truncation study: the pairing solves for every mode at every
node (half a million mode-nodes take about 5 s)."""


@dataclass(frozen=True, repr=False)
class TruncationReport(Summary):
    """Exact against truncated, mode by mode (see the module docstring).

    Attributes
    ----------
    frequencies_hz
        Exact undamped natural frequencies (Hz) of the first ``count`` modes.
    fe_frequencies_hz, relative_error
        FE frequency of the same mode number at the configured mesh (NaN beyond the mesh)
        and FE/exact − 1.
    fe_mode, mac
        The FE mode (1-based, 0 when none) with the same shape as each exact mode, and
        their MAC.
    fe_modes_retained
        Modes of the truncated FE plant.
    poles_exact, poles_rational, poles_truncated
        Closed-loop poles (rad/s) per mode for (a), (b), (c); NaN where absent. ``None``
        without a law.
    open_loop_damping
        ζ of each exact mode (Rayleigh).
    law, gain
        The law (at gain 1) and the gain factor the loops were closed with.
    residual_exact, residual_rational
        |1 + CG|/|CG| at the poles of (a) and (b).
    """

    beam_name: str
    frequencies_hz: np.ndarray
    fe_frequencies_hz: np.ndarray
    relative_error: np.ndarray
    fe_mode: np.ndarray
    mac: np.ndarray
    fe_modes_retained: int
    open_loop_damping: np.ndarray
    law: ControlLaw | None = None
    gain: float = 1.0
    poles_exact: np.ndarray | None = None
    poles_rational: np.ndarray | None = None
    poles_truncated: np.ndarray | None = None
    residual_exact: np.ndarray | None = None
    residual_rational: np.ndarray | None = None

    def _summary(self) -> tuple[str, Rows]:
        n = self.frequencies_hz.size
        head = (
            f"TruncationReport of {self.beam_name}: {n} exact modes against "
            f"{self.fe_modes_retained} FE modes"
        )
        rows = [("exact frequencies", listing(self.frequencies_hz, "Hz"))]
        error = np.abs(self.relative_error)
        if np.any(np.isfinite(error)):
            k = int(np.nanargmax(error))
            rows.append(("worst FE error", f"{num(self.relative_error[k])} (mode {k + 1})"))
        if self.law is not None and self.poles_exact is not None:
            rows.append(("law", f"{self.law.law} at gain {self.gain:g}"))

            def zeta(poles: np.ndarray | None) -> str:
                p = complex(poles[0]) if poles is not None and poles.size else complex("nan")
                return num(-p.real / abs(p)) if abs(p) > 0 else "—"

            rows.append(
                (
                    "mode 1 ζ closed",
                    f"exact {zeta(self.poles_exact)}, rational "
                    f"{zeta(self.poles_rational)}, truncated {zeta(self.poles_truncated)}",
                )
            )
        return head, rows


def truncated_plant(beam: Beam, model: ExactBeam, modal: ModalModel, modes: int):
    """The FE modal plant with the exact model's Rayleigh ζ at the FE frequencies.

    Rigid-body modes get ζ = 0: the modal block cannot hold the mass-proportional pole at
    −α of a rigid mode (and a patch moment pair neither drives nor senses rigid motion).
    """
    from waveabsorb.plant.modal import modal_plant

    omega = modal.natural_frequencies_rad_s[:modes]
    zeta = np.where(omega > 0.0, model.damping_ratios(omega), 0.0)
    return modal_plant(modal, modes, damping_ratios=zeta)


def truncation_report(
    beam: Beam,
    count: int = 8,
    law: ControlLaw | None = None,
    gain: float = 1.0,
    *,
    fe_modes: int | None = None,
) -> TruncationReport:
    """Exact vs truncated natural frequencies and, with a law, closed-loop damping per mode.

    Parameters
    ----------
    beam
        The beam (its configured mesh is the truncated model).
    count
        Number of elastic exact modes in the report.
    law
        A control law from :func:`waveabsorb.controllers.laws.make_law`; its ``ideal`` is
        case (a), its ``rational`` cases (b) and (c).
    gain
        Gain factor the loops are closed with (1 = the law as designed).
    fe_modes
        Modes retained in the truncated plant (default: all of the mesh, at most 16).

    Returns
    -------
    TruncationReport

    Examples
    --------
    >>> import waveabsorb as wa
    >>> report = wa.truncation_report(wa.fss(), 3)  # the 8-element mesh against exact
    >>> [f"{e:.1e}" for e in report.relative_error]
    ['1.2e-07', '1.5e-04', '6.3e-04']
    """
    from waveabsorb._checks import check_count
    from waveabsorb.loop.poles import continuous_loop

    check_count(count, "count", 1, MAX_EXACT_MODES)
    if count * (beam.n_elements + 1) > MAX_MODE_NODES:
        raise ValueError(
            f"count = {count} modes of a {beam.n_elements}-element mesh is too much work for "
            f"the mode pairing (count × nodes must be at most {MAX_MODE_NODES:.0e}); "
            f"ask for at most {MAX_MODE_NODES // (beam.n_elements + 1)} modes"
        )
    gain = check_gain(gain)
    model = exact_beam(beam)
    rigid = rigid_body_modes(model)
    modes = exact_modes(model.with_damping(0.0, 0.0), rigid + count)
    omega = modes.natural_frequencies_rad_s[rigid:]
    modal = modal_analysis(assemble(beam))
    fe_omega = np.full(count, np.nan)
    fe_elastic = modal.natural_frequencies_rad_s[rigid:]
    shown = min(count, fe_elastic.size)
    fe_omega[:shown] = fe_elastic[:shown]
    mac_all = modal_assurance(beam, modal, rigid + count)[rigid:]
    pairs = pair_modes(mac_all)
    mac = np.where(pairs >= 0, mac_all[np.arange(count), np.maximum(pairs, 0)], np.nan)
    report = dict(
        beam_name=beam.name,
        frequencies_hz=omega / (2 * np.pi),
        fe_frequencies_hz=fe_omega / (2 * np.pi),
        relative_error=fe_omega / omega - 1.0,
        fe_mode=np.where(pairs >= 0, pairs - rigid + 1, 0),
        mac=mac,
        open_loop_damping=model.damping_ratios(omega),
    )
    n_fe = default_mode_count(modal.n_modes) if fe_modes is None else fe_modes
    check_count(n_fe, "fe_modes", 1, modal.n_modes)
    report["fe_modes_retained"] = n_fe
    if law is None:
        return TruncationReport(**report)
    plant = truncated_plant(beam, model, modal, n_fe)
    rational = law.rational * gain
    analysis = continuous_loop(plant, rational)
    truncated = np.array([m.pole for m in analysis.modes])  # one per retained FE mode
    poles_truncated = np.full(count, np.nan + 0j)
    seeds = np.full(count, np.nan + 0j)
    for k, j in enumerate(pairs):
        if 0 <= j < n_fe:
            poles_truncated[k] = truncated[j]
            # Rescale by ω_exact/ω_FE: removes the FE frequency error from the seed.
            seeds[k] = truncated[j] * omega[k] / modal.natural_frequencies_rad_s[j]
    seeds = np.where(seeds.imag > 0, seeds, np.nan)
    exact_ideal, _ = mode_poles(model, _scaled(law.ideal, gain), omega, seeds)
    exact_rational, _ = mode_poles(model, rational.evaluate, omega, seeds)
    return TruncationReport(
        **report,
        law=law,
        gain=gain,
        poles_exact=exact_ideal.poles,
        poles_rational=exact_rational.poles,
        poles_truncated=poles_truncated,
        residual_exact=exact_ideal.residuals,
        residual_rational=exact_rational.residuals,
    )


def _scaled(controller, gain: float):
    """g·C(s) for a controller function C."""
    return lambda s: gain * np.asarray(controller(s), dtype=complex)


def comparison_responses(
    beam: Beam,
    omega_rad_s: np.ndarray,
    law: ControlLaw | None = None,
    gain: float = 1.0,
    *,
    fe_modes: int | None = None,
) -> list[tuple[str, np.ndarray]]:
    """Sensor responses θ/M (rad/(N·m)) of the exact and the truncated beam at ω (rad/s).

    Open loop for both; with a law also the closed loops θ/d: exact plant with the ideal
    law, truncated FE plant with the rational one. Each entry is ``(label, (nfreq,))``.
    """
    from waveabsorb._checks import check_count
    from waveabsorb.loop.frequency import closed_loop_response, plant_response

    omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if omega.ndim != 1 or omega.size == 0 or not np.all(np.isfinite(omega) & (omega > 0)):
        raise ValueError("omega_rad_s must be a non-empty 1-D array of positive finite values")
    model = exact_beam(beam)
    modal = modal_analysis(assemble(beam))
    n_fe = default_mode_count(modal.n_modes) if fe_modes is None else fe_modes
    check_count(n_fe, "fe_modes", 1, modal.n_modes)
    plant = truncated_plant(beam, model, modal, n_fe)
    s = 1j * omega
    curves = [
        ("exact, open loop", model.evaluate(s)[:, 0, 0]),
        (f"FE {n_fe} modes, open loop", plant_response(plant, omega)),
    ]
    if law is not None:
        curves += [
            (
                f"exact + ideal {law.law}",
                exact_closed_loop_response(model, _scaled(law.ideal, gain), s),
            ),
            (
                f"FE {n_fe} modes + rational",
                closed_loop_response(plant, law.rational * gain, omega),
            ),
        ]
    return curves
