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


def _figure(rows: int = 1, *, figsize: tuple[float, float], sharex: bool = False,
            bottom_in: float = 0.6, right_in: float = 0.2):  # fmt: skip
    """A figure on matplotlib's Agg canvas and its axes, without pyplot: no global figure
    registry to clean up, no backend selection, and about 0.2 s less to import.

    The margins are fixed, in inches (``bottom_in``: room for a legend below the axes;
    ``right_in``: beside them), so that the layout costs nothing at rendering time.
    """
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    width, height = figsize
    fig.subplots_adjust(left=0.85 / width, right=1 - right_in / width,
                        bottom=bottom_in / height, top=1 - 0.45 / height,
                        hspace=0.3 / (height - bottom_in))  # fmt: skip
    # Titles at a fixed height: matplotlib's automatic placement (clear of the top axis's
    # tick labels, which these figures do not have) measures every artist of the axes at
    # each rendering, a fifth of a figure's time.
    with rc_context({"axes.titley": 1.0}):
        axes = fig.subplots(rows, 1, sharex=sharex)
    return fig, axes


def load_matplotlib() -> None:
    """Import what the figures draw with (before :func:`~.parallel.render_all` forks, so
    that the child inherits it rather than importing it again)."""
    import matplotlib.backends.backend_agg
    import matplotlib.figure  # noqa: F401


LEGEND_ROW_IN = 0.2
"""Height of one row of a legend below the axes (inches, small font)."""


def _legend_below(fig, columns: int = 2) -> None:
    """The figure's legend under its axes, off the data (its rows were reserved by
    ``bottom_in``; see :func:`_legend_room`)."""
    fig.legend(loc="lower center", ncol=columns, fontsize="small", frameon=False)


def _legend_room(entries: int, columns: int = 2) -> float:
    """``bottom_in`` for the axis labels and a legend of ``entries`` below them."""
    return 0.75 + LEGEND_ROW_IN * -(-entries // columns)


UNSTABLE_COLOR = "#c62828"
_NO_METADATA = {"Creator": None, "Date": None, "Format": None, "Type": None}
_NAMESPACES = (
    ' xmlns:xlink="http://www.w3.org/1999/xlink"',
    ' xmlns="http://www.w3.org/2000/svg"',
)


def _plain_log_ticks(fig) -> None:
    """Log axes labelled 1, 10, 100 in plain text, with minor ticks at 2 and 5 of each
    decade: matplotlib's default 10^k labels go through mathtext (a seventh of the main
    job's rendering time), and its eight minor ticks a decade, each an object with two
    markers, a grid line and two labels, were a quarter of a Bode plot's."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    def label(value: float, _position) -> str:
        return f"{value:g}"

    for axis in fig.axes:
        for which, scale in ((axis.xaxis, axis.get_xscale()), (axis.yaxis, axis.get_yscale())):
            if scale == "log":
                which.set_major_formatter(FuncFormatter(label))
                which.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
                which.set_minor_formatter(NullFormatter())


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    return buffer.getvalue()


def _svg(fig) -> str:
    from matplotlib import rc_context

    buffer = io.StringIO()
    with rc_context({"svg.fonttype": "none", "svg.hashsalt": "waveabsorb"}):
        fig.savefig(buffer, format="svg", metadata=_NO_METADATA)
    text = buffer.getvalue()
    # Inline in HTML: no XML prolog or doctype, and no namespace declarations (HTML's parser
    # knows SVG's), so that the report names no URL at all.
    text = text[text.index("<svg") :]
    for declaration in _NAMESPACES:
        text = text.replace(declaration, "")
    return text


def render(fig, fmt: str = "png") -> bytes | str:
    """The figure as PNG bytes or SVG text (inline form: see :func:`standalone_svg`).

    The layout is the figure's own (:func:`_figure` sets its margins): a tight bounding box
    would lay every figure out twice, which cost a fifth of its rendering time.
    """
    if fmt not in ("png", "svg"):
        raise ValueError(f"fmt must be 'png' or 'svg' (got {fmt!r})")
    _plain_log_ticks(fig)
    return _png(fig) if fmt == "png" else _svg(fig)


def standalone_svg(inline: str) -> str:
    """An SVG file's text from the inline SVG :func:`render` returns (the namespace
    declarations that HTML's parser supplies, and an XML prolog)."""
    head = "<svg" + "".join(_NAMESPACES[::-1])
    return '<?xml version="1.0" encoding="utf-8"?>\n' + head + inline.removeprefix("<svg")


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
    """Magnitude (dB) and phase (deg) of several complex responses against ω (thesis Fig. 9).

    The first response is the reference (the open loop): drawn wide and grey, so that each
    closed loop drawn over it shows what control changed. A loop in ``unstable`` has no
    steady-state frequency response: it is listed in the legend, in red, and not drawn. The
    legend stands under the axes, off the data.
    """
    entries = len(responses) + (nyquist_rad_s is not None)
    fig, (ax_mag, ax_phase) = _figure(2, sharex=True, figsize=(7.5, 6.4),
                                      bottom_in=_legend_room(entries))  # fmt: skip
    for index, (label, response) in enumerate(responses):
        if label in unstable:
            ax_mag.plot([], [], color=UNSTABLE_COLOR, linestyle="--",
                        label=f"{label}: not drawn (no steady state)")  # fmt: skip
            continue
        style = {"color": "0.6", "linewidth": 2.6} if index == 0 else {"linewidth": 1.1}
        ax_mag.semilogx(omega_rad_s, 20 * np.log10(np.abs(response)), label=label, **style)
        ax_phase.semilogx(omega_rad_s, np.degrees(np.unwrap(np.angle(response))), **style)
    if nyquist_rad_s is not None:
        ax_mag.axvline(nyquist_rad_s, color="grey", linestyle=":", label="Nyquist")
        ax_phase.axvline(nyquist_rad_s, color="grey", linestyle=":")
    ax_mag.set_ylabel("magnitude (dB)")
    ax_phase.set_ylabel("phase (deg)")
    ax_phase.set_xlabel("ω (rad/s)")
    ax_mag.set_title(title)
    _legend_below(fig)
    for axis in (ax_mag, ax_phase):
        axis.grid(True, which="both", alpha=0.3)
    return render(fig, fmt)


def bode_grid(low_rad_s: float, high_rad_s: float, modes_rad_s: np.ndarray,
              damping: np.ndarray, points: int = 400) -> np.ndarray:  # fmt: skip
    """A logarithmic grid with points packed around each resonance ω_k (±4 half-power
    bandwidths ζ_k·ω_k), so that a lightly damped peak is drawn at its height: a plain
    400-point grid over 2.5 decades steps 1.5 % per point, four times the half-power width
    of a mode with ζ = 0.0036, and misses the peaks whose change control makes."""
    grid = [np.logspace(np.log10(low_rad_s), np.log10(high_rad_s), points)]
    for omega, zeta in zip(np.atleast_1d(modes_rad_s), np.atleast_1d(damping), strict=True):
        if low_rad_s < omega < high_rad_s and zeta > 0:
            grid.append(omega * (1 + max(zeta, 1e-4) * np.linspace(-4.0, 4.0, 33)))
    return np.unique(np.clip(np.concatenate(grid), low_rad_s, high_rad_s))


MAX_DRAWN_SAMPLES = 3000
"""Samples drawn per time series; a longer record is drawn as the minimum and maximum of
each of ``MAX_DRAWN_SAMPLES // 2`` equal slices (what a line through every sample looks
like at this width), so a settling record of 20,000 samples stays a small SVG."""


def _envelope(time_s: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(time, values)`` as drawn: every sample, or each slice's extremes in time order."""
    if values.size <= MAX_DRAWN_SAMPLES:
        return time_s, values
    slices = MAX_DRAWN_SAMPLES // 2
    usable = values.size - values.size % slices
    v = values[:usable].reshape(slices, -1)
    t = time_s[:usable].reshape(slices, -1)
    rows = np.arange(slices)
    lo, hi = v.argmin(axis=1), v.argmax(axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    times = np.column_stack([t[rows, first], t[rows, second]]).ravel()
    drawn = np.column_stack([v[rows, first], v[rows, second]]).ravel()
    return times, drawn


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
    fig, axis = _figure(figsize=(7.5, 4.4), bottom_in=_legend_room(len(series)))
    steady = [np.max(np.abs(v)) for label, v in series if label not in unstable]
    top = 1.5 * max(steady) if unstable and steady and max(steady) > 0 else None
    for index, (label, values) in enumerate(series):
        if label in unstable:
            # Drawn until it leaves the axis (then it would only hide the stable loops),
            # beneath them.
            out = np.flatnonzero(np.abs(values) > top) if top is not None else []
            end = out[0] + 1 if len(out) else values.size
            t, v = _envelope(time_s[:end], values[:end])
            axis.plot(t, v, label=f"{label}: grows", linewidth=0.8, color=UNSTABLE_COLOR,
                      zorder=1)  # fmt: skip
        else:
            t, v = _envelope(time_s, values)
            style = {"color": "0.6", "linewidth": 1.6} if index == 0 else {"linewidth": 0.8}
            axis.plot(t, v, label=label, zorder=2, **style)
    if top is not None:
        axis.set_ylim(-top, top)
    axis.set_xlim(time_s[0], time_s[-1])
    axis.set_xlabel("time (s)")
    axis.set_ylabel(ylabel)
    axis.set_title(title)
    axis.grid(True, alpha=0.3)
    _legend_below(fig)
    return render(fig, fmt)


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
    max_stable_gains: Sequence[float] | None = None,
    fmt: str = "png",
):
    """Mode-1 damping ratio against gain factor (a signed, linear axis: a negative ζ is a
    growing mode); unstable gains drawn hollow; the loop's own gain (``current_gain``) and
    each curve's largest stable gain (``max_stable_gains``) as vertical lines."""
    entries = len(curves) * (1 + (max_stable_gains is not None)) + (current_gain is not None)
    fig, axis = _figure(figsize=(7.5, 4.4), bottom_in=_legend_room(entries))
    if current_gain is not None:
        axis.axvline(current_gain, color="0.3", linestyle="--", label=f"gain {current_gain:g}")
    for index, (label, damping, stable) in enumerate(curves):
        line = axis.plot(gains, damping, label=label)[0]
        axis.plot(gains[~stable], damping[~stable], "o", mfc="none", color=line.get_color())
        if max_stable_gains is not None:
            limit = max_stable_gains[index]
            axis.axvline(limit, color=line.get_color(), linestyle=":",
                         label=f"{label}: largest stable gain {limit:.4g}")  # fmt: skip
    axis.axhline(0.0, color="0.2", linewidth=0.8)
    axis.set_xlabel("gain factor (1 = κ√s design)")
    axis.set_ylabel("mode-1 damping ratio ζ")
    axis.set_title(title + " (hollow: unstable)")
    axis.grid(True, alpha=0.3)
    _legend_below(fig)
    return render(fig, fmt)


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
