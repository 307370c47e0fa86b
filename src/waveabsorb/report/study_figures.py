"""The figures of each study, as PNG bytes: loop Bode (thesis Fig. 9), approximations
(Fig. 4), exact against truncated, and the experiment's records (Figs. 15–20)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.report import figures

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam
    from waveabsorb.controllers.fractional import ApproximationComparison
    from waveabsorb.experiment.runs import ExperimentResult
    from waveabsorb.loop.setup import LoopSetup
    from waveabsorb.loop.truncation import TruncationReport

LOOP_BODE = "bode.png"
APPROXIMATION = "approximation.png"
EXACT_BODE = "exact_bode.png"
EXPERIMENT_FIGURES = (
    "fig15_free_decay_mode1.png",
    "fig16_free_decay_mode2.png",
    "fig17_initial_condition_sqrt.png",
    "fig18_initial_condition_derivative.png",
    "fig19_forced_sqrt.png",
    "fig20_forced_derivative.png",
)


def loop_bode_png(setup: LoopSetup) -> bytes:
    """Open- and closed-loop θ/M up to Nyquist (thesis Fig. 9)."""
    from waveabsorb.loop.frequency import closed_loop_response, plant_response

    settings = setup.settings
    dt = settings.dt
    top = np.pi / dt if dt else 10 * setup.modal.natural_frequencies_rad_s[-1]
    omega = np.logspace(np.log10(top) - 3.5, np.log10(top), 600)
    responses = [
        ("open loop", plant_response(setup.plant, omega)),
        (f"closed, {settings.law} gain {settings.gain:g}",
         closed_loop_response(setup.plant, setup.controller, omega)),
    ]  # fmt: skip
    title = f"θ/M, T = {dt:g} s" if dt else "θ/M, continuous"
    return figures.bode_figure(
        omega, responses, title=title, nyquist_rad_s=np.pi / dt if dt else None
    )


def approximation_png(
    alpha: float, band_rad_s: tuple[float, float], rows: tuple[ApproximationComparison, ...]
) -> bytes:
    """Bode plot of the compared approximations against s^α (thesis Fig. 4)."""
    low, high = band_rad_s
    omega = np.logspace(np.log10(low) - 2, np.log10(high) + 2, 600)
    return figures.approximation_figure(
        omega,
        [(row.name, row.approximation.frequency_response(omega)) for row in rows],
        alpha,
        title=f"Rational approximations of s^{alpha:g} (band {low:g}–{high:g} rad/s)",
    )


def exact_bode_png(beam: Beam, report: TruncationReport) -> bytes:
    """The exact against the truncated beam, open and (with a law) closed loop."""
    from waveabsorb.loop.truncation import comparison_responses

    omega_n = 2 * np.pi * report.frequencies_hz
    omega = np.logspace(np.log10(omega_n[0] / 5), np.log10(omega_n[-1] * 2), 4000)
    curves = comparison_responses(
        beam, omega, report.law, report.gain, fe_modes=report.fe_modes_retained
    )
    title = f"{beam.name}: exact vs truncated (θ per N·m)"
    if report.law is not None:
        title += f", {report.law.law} gain {report.gain:g}"
    return figures.bode_figure(omega, curves, title=title)


def experiment_pngs(result: ExperimentResult) -> dict[str, bytes]:
    """Sensor volts against time in the style of thesis Figs. 15–20."""
    from waveabsorb.experiment.filters import isolate
    from waveabsorb.experiment.runs import MODE2_HIGHPASS_HZ

    free = result.free_decay.records
    ic = result.initial_condition.records
    forced = result.forced.records
    t2, v2 = isolate(free["mode2"].time_s, free["mode2"].sensor_v, highpass_hz=MODE2_HIGHPASS_HZ)
    on = result.forced.switch_on_s
    f_hz = result.forced.frequency_hz
    series = figures.time_response_figure
    pngs = (
        series(free["mode1"].time_s, [("sensor", free["mode1"].sensor_v)],
               title="Free response, mode 1 (thesis Fig. 15)", ylabel="sensor (V)"),
        series(t2, [(f"sensor, {MODE2_HIGHPASS_HZ:g} Hz high-pass FIR", v2)],
               title="Free response, mode 2, 500 Hz (thesis Fig. 16)", ylabel="sensor (V)"),
        series(ic["sqrt-filter"].time_s, [("√s + filter", ic["sqrt-filter"].sensor_v)],
               title="Initial-condition response, H∞ (√s) control (thesis Fig. 17)",
               ylabel="sensor (V)"),
        series(ic["derivative-filter"].time_s,
               [("derivative + filter, √s gain", ic["derivative-filter"].sensor_v),
                ("derivative + filter, own gain",
                 ic["derivative-filter (own gain)"].sensor_v)],
               title="Initial-condition response, derivative control (thesis Fig. 18)",
               ylabel="sensor (V)"),
        series(forced["sqrt-filter"].time_s, [("√s + filter", forced["sqrt-filter"].sensor_v)],
               title=f"Forced response {f_hz:.3g} Hz, H∞ control on at {on:g} s "
               "(thesis Fig. 19)", ylabel="sensor (V)"),
        series(forced["derivative-filter"].time_s,
               [("derivative + filter", forced["derivative-filter"].sensor_v)],
               title=f"Forced response {f_hz:.3g} Hz, derivative on at {on:g} s "
               "(thesis Fig. 20)", ylabel="sensor (V)"),
    )  # fmt: skip
    return dict(zip(EXPERIMENT_FIGURES, pngs, strict=True))


def robust_pngs(summary, uncertain, grid) -> dict[str, bytes]:
    """Damping histograms per mode, P(unstable) against gain, and the 2-D design map."""
    from waveabsorb.robust.store import read_samples

    table = read_samples(Path(summary.results_path).parent)
    column = {n: table.column(n).to_numpy(zero_copy_only=False) for n in table.column_names}
    valid = column["valid"]
    pngs = {}
    modes = [k for k in range(1, 5) if f"damping_ratio_mode_{k}" in column]
    fig, axes = figures._figure(len(modes), figsize=(7.5, 2.2 * len(modes)))
    for axis, k in zip(np.atleast_1d(axes), modes, strict=True):
        axis.hist(column[f"damping_ratio_mode_{k}"][valid], bins=40)
        axis.set_ylabel(f"mode {k}")
        axis.grid(True, alpha=0.3)
    np.atleast_1d(axes)[-1].set_xlabel("closed-loop damping ratio")
    np.atleast_1d(axes)[0].set_title(f"Damping per mode, {summary.valid} designs")
    pngs["damping_histograms.png"] = figures._png(fig)
    if "gain" in column and grid is None:
        gains, unstable = column["gain"][valid], ~column["stable"][valid]
        edges = np.linspace(gains.min(), gains.max(), 21)
        index = np.clip(np.digitize(gains, edges) - 1, 0, 19)
        fraction = np.array([unstable[index == i].mean() if np.any(index == i) else np.nan
                             for i in range(20)])  # fmt: skip
        fig, axis = figures._figure(figsize=(7.5, 4))
        axis.step(0.5 * (edges[:-1] + edges[1:]), fraction, where="mid")
        pngs["p_unstable_vs_gain.png"] = _plain(
            fig, axis, "gain factor (1 = κ√s)", "P(unstable)", "P(unstable) against gain"
        )
    if grid is not None and len(grid) == 2:
        (xn, xv), (yn, yv) = grid
        damping = column["damping_ratio_mode_1"].reshape(xv.size, yv.size)
        stable = column["stable"].reshape(xv.size, yv.size)
        fig, axis = figures._figure(figsize=(7.5, 5))
        mesh = axis.pcolormesh(yv, xv, np.where(stable, damping, np.nan), shading="nearest")
        fig.colorbar(mesh, ax=axis, label="mode-1 damping ratio (stable designs)")
        axis.contour(yv, xv, stable.astype(float), levels=[0.5], colors="k")
        pngs["design_map.png"] = _plain(fig, axis, yn, xn, "Design map: mode-1 damping; "
                                        "black: stability boundary")  # fmt: skip
    return pngs


def _plain(fig, axis, xlabel: str, ylabel: str, title: str) -> bytes:
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.set_title(title)
    axis.grid(True, alpha=0.3)
    return figures._png(fig)
