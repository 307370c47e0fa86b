"""Figures in the style of the thesis, rendered to PNG bytes (Agg backend).

Each function takes plain arrays and returns the PNG as ``bytes``, so the caller decides
where (and whether, atomically) to write it.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np


def _figure(rows: int = 1, *, figsize: tuple[float, float], sharex: bool = False):
    """A figure on matplotlib's Agg canvas and its axes, without pyplot: no global figure
    registry to clean up, no backend selection, and about 0.2 s less to import."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=sharex)
    return fig, axes


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    return buffer.getvalue()


def _finish(fig, axis, xlabel: str, ylabel: str, title: str) -> bytes:
    """Labels, grid and legend of a single-axis figure, rendered."""
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.set_title(title)
    axis.grid(True, alpha=0.3)
    axis.legend(loc="best", fontsize="small")
    return _png(fig)


def bode_figure(
    omega_rad_s: np.ndarray,
    responses: Sequence[tuple[str, np.ndarray]],
    *,
    title: str,
    nyquist_rad_s: float | None = None,
) -> bytes:
    """Magnitude (dB) and phase (deg) of several complex responses against ω (thesis Fig. 9)."""
    fig, (ax_mag, ax_phase) = _figure(2, sharex=True, figsize=(7.5, 6))
    for label, response in responses:
        ax_mag.semilogx(omega_rad_s, 20 * np.log10(np.abs(response)), label=label)
        ax_phase.semilogx(omega_rad_s, np.degrees(np.unwrap(np.angle(response))), label=label)
    if nyquist_rad_s is not None:
        for axis in (ax_mag, ax_phase):
            axis.axvline(nyquist_rad_s, color="grey", linestyle=":", label="Nyquist")
    ax_mag.set_ylabel("magnitude (dB)")
    ax_phase.set_ylabel("phase (deg)")
    ax_phase.set_xlabel("ω (rad/s)")
    ax_mag.set_title(title)
    ax_mag.legend(loc="best", fontsize="small")
    for axis in (ax_mag, ax_phase):
        axis.grid(True, which="both", alpha=0.3)
    return _png(fig)


def time_response_figure(
    time_s: np.ndarray,
    series: Sequence[tuple[str, np.ndarray]],
    *,
    title: str,
    ylabel: str,
) -> bytes:
    """Signals against time (thesis Fig. 10 style)."""
    fig, axis = _figure(figsize=(7.5, 4))
    for label, values in series:
        axis.plot(time_s, values, label=label, linewidth=0.9)
    return _finish(fig, axis, "time (s)", ylabel, title)


def approximation_figure(
    omega_rad_s: np.ndarray,
    approximations: Sequence[tuple[str, np.ndarray]],
    alpha: float,
    *,
    title: str,
) -> bytes:
    """Bode plot of rational approximations against the ideal s^α (thesis Fig. 4)."""
    ideal = (1j * omega_rad_s) ** alpha
    return bode_figure(omega_rad_s, [(f"s^{alpha:g} (ideal)", ideal), *approximations], title=title)


def sweep_figure(
    gains: np.ndarray,
    curves: Sequence[tuple[str, np.ndarray, np.ndarray]],
    *,
    title: str,
) -> bytes:
    """Mode-1 damping ratio against gain factor; unstable gains drawn hollow."""
    fig, axis = _figure(figsize=(7.5, 4))
    for label, damping, stable in curves:
        line = axis.plot(gains, damping, label=label)[0]
        axis.plot(gains[~stable], damping[~stable], "o", mfc="none", color=line.get_color())
    return _finish(
        fig, axis, "gain factor (1 = κ√s design)", "mode-1 damping ratio",
        title + " (hollow: unstable)",
    )  # fmt: skip


def frf_figure(
    frequency_hz: np.ndarray,
    measured: np.ndarray,
    fitted: np.ndarray,
    coherence: np.ndarray,
    *,
    title: str,
    modes_hz: Sequence[float] = (),
) -> bytes:
    """Measured H1 against the fitted modal model: magnitude (dB), phase (deg), coherence."""
    fig, (ax_mag, ax_phase, ax_coh) = _figure(3, sharex=True, figsize=(7.5, 8))
    keep = frequency_hz > 0.0
    f = frequency_hz[keep]
    ax_mag.semilogy(f, np.abs(measured[keep]), label="measured H1", color="0.4")
    ax_mag.semilogy(f, np.abs(fitted[keep]), label="modal fit", color="C3")
    ax_phase.plot(f, np.degrees(np.angle(measured[keep])), color="0.4")
    ax_phase.plot(f, np.degrees(np.angle(fitted[keep])), color="C3")
    ax_coh.plot(f, coherence[keep], color="C0")
    for value in modes_hz:
        for axis in (ax_mag, ax_phase, ax_coh):
            axis.axvline(value, color="grey", linestyle=":")
    ax_mag.set_ylabel("|H| (output/input)")
    ax_phase.set_ylabel("phase (deg)")
    ax_coh.set_ylabel("coherence γ²")
    ax_coh.set_ylim(0.0, 1.05)
    ax_coh.set_xlabel("frequency (Hz)")
    ax_mag.set_title(title)
    ax_mag.legend(loc="best", fontsize="small")
    for axis in (ax_mag, ax_phase, ax_coh):
        axis.grid(True, alpha=0.3)
    return _png(fig)


def stability_figure(
    frequency_hz: np.ndarray,
    measured: np.ndarray,
    orders: Sequence[tuple[int, Sequence[float], Sequence[bool]]],
    *,
    title: str,
) -> bytes:
    """Stability chart: the poles of each model order (stable: filled) over |H1|."""
    fig, axis = _figure(1, figsize=(7.5, 4.5))
    keep = frequency_hz > 0.0
    twin = axis.twinx()
    twin.semilogy(frequency_hz[keep], np.abs(measured[keep]), color="0.7", label="|H1|")
    twin.set_ylabel("|H1|")
    for order, frequencies, stable in orders:
        f = np.asarray(frequencies)
        s = np.asarray(stable, dtype=bool)
        axis.plot(f[s], np.full(s.sum(), order), "o", color="C3", markersize=5)
        axis.plot(f[~s], np.full((~s).sum(), order), "o", mfc="none", color="C0", markersize=5)
    axis.plot([], [], "o", color="C3", label="stable pole")
    axis.plot([], [], "o", mfc="none", color="C0", label="new or moving pole")
    axis.set_xlim(frequency_hz[keep][0], frequency_hz[keep][-1])
    return _finish(fig, axis, "frequency (Hz)", "model order (pole pairs)", title)
