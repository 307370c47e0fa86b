"""The explorer's JSON: one :class:`~waveabsorb.simulate.explore.ExploreUpdate` per update.

Same conventions as :mod:`waveabsorb.report.serialize` (units in the keys, ``null`` for an
undefined number); complex values are split into ``_real``/``_imag`` lists, magnitudes are
given in dB and phases in degrees, as the page plots them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.report.serialize import Document, forced_document, jsonable, mode_document

if TYPE_CHECKING:
    from waveabsorb.simulate.explore import ExploreUpdate


def _bode(response: np.ndarray) -> Document:
    return {
        "magnitude_db": 20 * np.log10(np.abs(response)),
        "phase_deg": np.degrees(np.unwrap(np.angle(response))),
    }


def _points(values: np.ndarray) -> Document:
    return {"real": values.real, "imag": values.imag}


def explore_document(update: ExploreUpdate) -> Document:
    """The explorer's document for one update (every number the page shows)."""
    settings, analysis, margin = update.settings, update.analysis, update.margins
    forced, sweep = update.forced, update.sweep
    first = analysis.first_elastic_mode
    return jsonable(
        {
            "settings": {
                "law": settings.law,
                "gain": settings.gain,
                "cutoff_rad_s": settings.cutoff_rad_s,
                "modes": len(analysis.modes),
                "ts_s": settings.dt,
                "delay_s": settings.delay_s,
                "approximation": settings.approximation,
                "order": settings.order,
                "band_rad_s": list(settings.band_rad_s),
                "plant_discretization": settings.plant_discretization,
                "disturbance_hz": update.disturbance_hz,
            },
            "stable": analysis.stable,
            "unstable": list(analysis.unstable),
            "spectral_radius": analysis.spectral_radius,
            "first_elastic_mode": first,
            "modes": [mode_document(m) for m in analysis.modes],
            "folded_modes": list(update.folded_modes),
            "poles_z": _points(analysis.poles),
            "open_poles_z": _points(update.open_poles),
            "gain_margin_db": margin.gain_margin_db,
            "phase_margin_deg": margin.phase_margin_deg,
            "phase_crossover_rad_s": margin.phase_crossover_rad_s,
            "gain_crossover_rad_s": margin.gain_crossover_rad_s,
            "bode": {
                "omega_rad_s": update.omega_rad_s,
                "nyquist_rad_s": np.pi / settings.dt,
                "open": _bode(update.open_loop),
                "closed": _bode(update.closed_loop),
            },
            "forced": forced_document(forced)
            | {
                "time_s": forced.time_s,
                "theta_open_rad": forced.theta_open_rad,
                "theta_closed_rad": forced.theta_closed_rad,
            },
            "trade_off": {
                "gains": sweep.gains,
                "mode1_damping": sweep.damping_ratios[:, sweep.first_elastic_mode - 1],
                "stable": sweep.stable,
                "max_stable_gain": sweep.max_stable_gain,
                "all_stable": sweep.all_stable,
            },
            "requirements": {
                "min_mode1_damping": update.requirements.min_mode1_damping,
                "min_gain_margin_db": update.requirements.min_gain_margin_db,
                "mode1_damping": update.mode1_damping,
                "damping_met": update.damping_met,
                "margin_met": update.margin_met,
            },
        }
    )
