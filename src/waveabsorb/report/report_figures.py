"""The HTML report's own figures (SVG text): z-plane pole map, damping per mode, absorbed
power, approximation error and FE against exact frequencies."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.report.figures import UNSTABLE_COLOR, _figure, render

if TYPE_CHECKING:
    from waveabsorb.controllers.fractional import ApproximationComparison
    from waveabsorb.loop.poles import LoopAnalysis
    from waveabsorb.loop.truncation import TruncationReport


def pole_map(analysis: LoopAnalysis, open_poles_z: np.ndarray, folded: Sequence[int], *,
             title: str) -> str:  # fmt: skip
    """Closed-loop poles in the z-plane with the unit circle; open-loop poles as crosses,
    the modes above Nyquist (whose sampled poles fold back) circled, unstable poles red."""
    fig, axis = _figure(figsize=(8.5, 5.5), right_in=3.3)  # the legend stands beside
    t = np.linspace(0, 2 * np.pi, 400)
    axis.plot(np.cos(t), np.sin(t), color="0.4", linewidth=0.8, label="unit circle")
    axis.plot(open_poles_z.real, open_poles_z.imag, "x", color="0.5", label="open-loop poles")
    if folded:
        index = np.asarray(folded) - 1
        label = f"modes above Nyquist (folded): {len(folded)}"
        axis.plot(open_poles_z[index].real, open_poles_z[index].imag, "o", mfc="none", ms=11,
                  color="#ef6c00", label=label)  # fmt: skip
    poles = analysis.poles
    bad = np.abs(poles) >= 1.0
    axis.plot(poles[~bad].real, poles[~bad].imag, ".", color="#1565c0", ms=7,
              label="closed-loop poles")  # fmt: skip
    if bad.any():
        axis.plot(poles[bad].real, poles[bad].imag, "o", color=UNSTABLE_COLOR, ms=8,
                  label="UNSTABLE: " + ", ".join(analysis.unstable))  # fmt: skip
    axis.set_aspect("equal")
    axis.set_xlabel("Re z")
    axis.set_ylabel("Im z")
    axis.set_title(title)
    axis.grid(True, alpha=0.3)
    axis.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    return render(fig, "svg")


def damping_bars(analysis: LoopAnalysis, *, title: str) -> str:
    """Open- and closed-loop damping ratio per mode, signed on a linear axis (a negative ζ
    is a growing mode: its bar points down, in red)."""
    fig, axis = _figure(figsize=(7.5, 4))
    modes = np.array([m.mode for m in analysis.modes])
    open_z = np.array([m.open_loop_damping_ratio for m in analysis.modes])
    closed = np.array([m.damping_ratio for m in analysis.modes], dtype=float)
    known = np.isfinite(closed)
    axis.bar(modes - 0.2, open_z, width=0.4, color="0.6", label="open loop")
    colors = [UNSTABLE_COLOR if z <= 0 else "#1565c0" for z in closed[known]]
    axis.bar(modes[known] + 0.2, closed[known], width=0.4, color=colors,
             label="closed loop (red: not damped)")  # fmt: skip
    axis.axhline(0.0, color="0.2", linewidth=0.8)
    axis.set_xticks(modes)
    axis.set_xlabel("mode")
    axis.set_ylabel("damping ratio ζ")
    axis.set_title(title)
    axis.grid(True, axis="y", alpha=0.3)
    axis.legend(loc="best", fontsize="small")
    return render(fig, "svg")


def absorbed_power(frequency_hz: np.ndarray, curves: Sequence[tuple[str, np.ndarray]]) -> str:
    """Fraction of incident wave power absorbed at the root against frequency."""
    fig, axis = _figure(figsize=(7.5, 4))
    for label, values in curves:
        axis.semilogx(frequency_hz, values, label=label)
    axis.set_ylim(0, 1.02)
    axis.set_xlabel("frequency (Hz)")
    axis.set_ylabel("absorbed fraction of incident power")
    axis.set_title("Wave absorption at the root, ideal κ s^α controller")
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(loc="best", fontsize="small")
    return render(fig, "svg")


def approximation_errors(rows: Sequence[ApproximationComparison]) -> str:
    """Magnitude (dB) and phase (deg) error of each approximation of √s across its band."""
    fig, (ax_mag, ax_phase) = _figure(2, sharex=True, figsize=(7.5, 5))
    for row in rows:
        e = row.error
        ax_mag.semilogx(e.omega_rad_s, e.magnitude_error_db, label=row.name)
        ax_phase.semilogx(e.omega_rad_s, e.phase_error_deg, label=row.name)
    ax_mag.set_ylabel("magnitude error (dB)")
    ax_phase.set_ylabel("phase error (deg)")
    ax_phase.set_xlabel("ω (rad/s)")
    ax_mag.set_title("Error of the rational √s against √(jω) over the band")
    ax_mag.legend(loc="best", fontsize="small")
    for axis in (ax_mag, ax_phase):
        axis.grid(True, which="both", alpha=0.3)
    return render(fig, "svg")


def fe_against_exact(report: TruncationReport) -> str:
    """Relative error of the FE natural frequencies against the exact ones, per mode."""
    fig, axis = _figure(figsize=(7.5, 3.5))
    modes = np.arange(1, report.frequencies_hz.size + 1)
    axis.semilogy(modes, np.abs(report.relative_error), "o-")
    axis.set_xticks(modes)
    axis.set_xlabel("mode")
    axis.set_ylabel("|f_FE / f_exact − 1|")
    axis.set_title(f"FE mesh against the exact beam ({report.beam_name})")
    axis.grid(True, which="both", alpha=0.3)
    return render(fig, "svg")
