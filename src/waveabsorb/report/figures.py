"""Figures in the style of the thesis, rendered to PNG bytes (Agg backend) or SVG text.

Each function takes plain arrays and returns the PNG as ``bytes`` (``fmt="png"``) or the SVG
as ``str`` (``fmt="svg"``, text kept as text: small, searchable, sharp in print), so the
caller decides where (and whether, atomically) to write it. A closed loop that is unstable
is drawn in red with the offending modes in its label, never like a stable one.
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


UNSTABLE_COLOR = "#c62828"
_NO_METADATA = {"Creator": None, "Date": None, "Format": None, "Type": None}
_NAMESPACES = (
    ' xmlns:xlink="http://www.w3.org/1999/xlink"',
    ' xmlns="http://www.w3.org/2000/svg"',
)


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    return buffer.getvalue()


def _svg(fig) -> str:
    from matplotlib import rc_context

    buffer = io.StringIO()
    with rc_context({"svg.fonttype": "none", "svg.hashsalt": "waveabsorb"}):
        fig.savefig(buffer, format="svg", bbox_inches="tight", metadata=_NO_METADATA)
    text = buffer.getvalue()
    # Inline in HTML: no XML prolog or doctype, and no namespace declarations (HTML's parser
    # knows SVG's), so that the report names no URL at all.
    text = text[text.index("<svg") :]
    for declaration in _NAMESPACES:
        text = text.replace(declaration, "")
    return text


def render(fig, fmt: str = "png") -> bytes | str | tuple[bytes, str]:
    """The figure as PNG bytes, SVG text, or both (``fmt="both"``: one figure built, two
    files rendered from it)."""
    if fmt not in ("png", "svg", "both"):
        raise ValueError(f"fmt must be 'png', 'svg' or 'both' (got {fmt!r})")
    if fmt == "both":
        return _png(fig), _svg(fig)
    return _png(fig) if fmt == "png" else _svg(fig)


def unstable_label(label: str, unstable: Sequence[str]) -> str:
    """A series label that says the loop is unstable, naming the offending poles."""
    return f"{label} — UNSTABLE ({', '.join(unstable)})"


def _finish(fig, axis, xlabel: str, ylabel: str, title: str, fmt: str = "png"):
    """Labels, grid and legend of a single-axis figure, rendered."""
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.set_title(title)
    axis.grid(True, alpha=0.3)
    axis.legend(loc="best", fontsize="small")
    return render(fig, fmt)


def bode_figure(
    omega_rad_s: np.ndarray,
    responses: Sequence[tuple[str, np.ndarray]],
    *,
    title: str,
    nyquist_rad_s: float | None = None,
    unstable: Sequence[str] = (),
    fmt: str = "png",
):
    """Magnitude (dB) and phase (deg) of several complex responses against ω (thesis Fig. 9);
    the labels in ``unstable`` are drawn red and dashed (no steady state exists)."""
    fig, (ax_mag, ax_phase) = _figure(2, sharex=True, figsize=(7.5, 6))
    for label, response in responses:
        style = {"color": UNSTABLE_COLOR, "linestyle": "--"} if label in unstable else {}
        ax_mag.semilogx(omega_rad_s, 20 * np.log10(np.abs(response)), label=label, **style)
        ax_phase.semilogx(
            omega_rad_s, np.degrees(np.unwrap(np.angle(response))), label=label, **style
        )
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
    return render(fig, fmt)


def time_response_figure(
    time_s: np.ndarray,
    series: Sequence[tuple[str, np.ndarray]],
    *,
    title: str,
    ylabel: str,
    unstable: Sequence[str] = (),
    fmt: str = "png",
):
    """Signals against time (thesis Fig. 10 style). The labels in ``unstable`` are responses
    of unstable loops: drawn red, and the axis is scaled to the other series (so that the
    growth shows as leaving the plot, not as a squashed picture of the stable ones)."""
    fig, axis = _figure(figsize=(7.5, 4))
    steady = []
    for label, values in series:
        if label in unstable:
            axis.plot(time_s, values, label=label, linewidth=0.9, color=UNSTABLE_COLOR)
        else:
            axis.plot(time_s, values, label=label, linewidth=0.9)
            steady.append(np.max(np.abs(values)))
    if unstable and steady and max(steady) > 0:
        axis.set_ylim(-1.5 * max(steady), 1.5 * max(steady))
    return _finish(fig, axis, "time (s)", ylabel, title, fmt)


def approximation_figure(
    omega_rad_s: np.ndarray,
    approximations: Sequence[tuple[str, np.ndarray]],
    alpha: float,
    *,
    title: str,
    fmt: str = "png",
):
    """Bode plot of rational approximations against the ideal s^α (thesis Fig. 4)."""
    ideal = (1j * omega_rad_s) ** alpha
    return bode_figure(
        omega_rad_s, [(f"s^{alpha:g} (ideal)", ideal), *approximations], title=title, fmt=fmt
    )


def sweep_figure(
    gains: np.ndarray,
    curves: Sequence[tuple[str, np.ndarray, np.ndarray]],
    *,
    title: str,
    current_gain: float | None = None,
    fmt: str = "png",
):
    """Mode-1 damping ratio against gain factor; unstable gains drawn hollow; the design's
    own gain (``current_gain``) as a vertical line."""
    fig, axis = _figure(figsize=(7.5, 4))
    if current_gain is not None:
        axis.axvline(current_gain, color="0.3", linestyle="--", label=f"gain {current_gain:g}")
    for label, damping, stable in curves:
        line = axis.plot(gains, damping, label=label)[0]
        axis.plot(gains[~stable], damping[~stable], "o", mfc="none", color=line.get_color())
    return _finish(
        fig, axis, "gain factor (1 = κ√s design)", "mode-1 damping ratio",
        title + " (hollow: unstable)", fmt,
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
