"""The robustness cards of several designs side by side: per axis, the stable interval of
each design around nominal (:mod:`waveabsorb.robust.card`), one bar per design."""

from __future__ import annotations

from waveabsorb.report.figures import _figure, _legend_below, _legend_room, render

AXIS_LABELS = {
    "youngs_modulus_factor": "Young's modulus (× nominal)",
    "tip_mass_factor": "tip mass (× nominal)",
    "sample_period_factor": "sampling period (× T)",
    "loop_gain_db": "loop gain (dB)",
    "delay_periods": "computation delay (× T)",
}
COLORS = ("#1565c0", "#2e7d32", "#ef6c00", "#6a1b9a", "#00838f")


def card_figure(cards: dict, fmt: str = "svg") -> bytes | str:
    """One panel per axis; in each, one horizontal bar per design from its low to its high
    limit, an open end where the search range ended without an instability.

    Parameters
    ----------
    cards
        Design label → :class:`~waveabsorb.robust.card.RobustnessCard` (the same axes).
    fmt
        ``"svg"`` or ``"png"``.
    """
    labels = list(cards)
    axes_names = [a.name for a in cards[labels[0]].limits]
    panel_in = 0.45 + 0.22 * len(labels)
    gap_in = 0.75  # the tick labels below a panel and the next panel's title
    bottom_in = _legend_room(len(labels))
    height = len(axes_names) * (panel_in + gap_in) + bottom_in
    fig, axes = _figure(len(axes_names), figsize=(7.0, height), bottom_in=bottom_in)
    fig.subplots_adjust(hspace=gap_in / panel_in)
    axes = [axes] if len(axes_names) == 1 else list(axes)
    for axis, name in zip(axes, axes_names, strict=True):
        for k, label in enumerate(labels):
            limit = cards[label].limit(name)
            color = COLORS[k % len(COLORS)]
            axis.barh(k, limit.high - limit.low, left=limit.low, height=0.6, color=color,
                      alpha=0.8, label=label if name == axes_names[0] else None)  # fmt: skip
            for end, open_ in ((limit.low, not limit.bounded_low),
                               (limit.high, not limit.bounded_high)):  # fmt: skip
                axis.plot([end], [k], marker=">" if end == limit.high else "<",
                          color=color, markersize=6 if open_ else 0)  # fmt: skip
        axis.axvline(cards[labels[0]].limit(name).nominal, color="k", lw=0.8, ls="--")
        axis.set_yticks([])
        axis.set_ylim(-0.6, len(labels) - 0.4)
        axis.set_xlim(*cards[labels[0]].limit(name).searched)
        axis.set_title(AXIS_LABELS.get(name, name), fontsize="small", loc="left")
        axis.grid(True, axis="x", alpha=0.3)
    fig.suptitle("Stable intervals over the design set (arrow: stable to the search edge)",
                 fontsize="medium", y=1 - 0.12 / height)  # fmt: skip
    _legend_below(fig)
    return render(fig, fmt)
