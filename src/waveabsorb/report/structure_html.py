"""The report of ``run`` on a structure as one self-contained HTML file.

The same page as the beam's report (:mod:`waveabsorb.report.html`: its style, its rounding,
inline SVG, no script, no link out): the structure, its modes with the mode-shape figure,
the joint controllers, the closed loop with the damping figure, and the whole ``run
--json`` document in a collapsed appendix. Everything shown is read from that document, so
the page and the JSON cannot disagree.
"""

from __future__ import annotations

from html import escape
from typing import Any

from waveabsorb.report.html import appendix, figure, page, rounded, table, verdict
from waveabsorb.report.serialize_structure import controller_keys
from waveabsorb.structure.closed_loop import MARGINAL

STRUCTURE_REPORT = "report.html"
"""The report's file name in ``run --out``, as the beam's."""

MODES_CAPTION = (
    "The undeformed structure (grey) and its first FE mode shapes (blue, scaled to be "
    "seen), each titled with its FE frequency: □ controlled joints, ▲ supports."
)
DAMPING_CAPTION = (
    "Damping ratio ζ per mode with every joint controller on: the closed loop of the exact "
    "(dynamic-stiffness) model and of the FE model; open loop the structure is undamped "
    "(ζ = 0)."
)


def _summary(modes: dict[str, Any]) -> str:
    s = modes["structure"]
    supports = ", ".join(f"{escape(node)} {escape(kind)}" for node, kind in s["supports"].items())
    rows = [
        ["model", "3-D (space frame)" if s.get("spatial") else "planar"],
        ["nodes", str(s["nodes"])],
        ["members", str(s["members"])],
        ["joint DOFs (exact model)", str(s["joint_dofs"])],
        ["FE DOFs", str(modes["fe_dofs"])],
        ["supports", supports or "—"],
        ["controlled joints", str(len(s["actuators"]))],
    ]
    return "<h2>1. The structure</h2>\n" + table(["quantity", "value"], rows, text_columns=2)


def _modes(modes: dict[str, Any], modes_svg: str) -> str:
    rows = [
        [str(m["mode"]), rounded(m["frequency_hz"], 4), rounded(m["fe_frequency_hz"], 4),
         rounded(m["relative_error"], 2)]
        for m in modes["modes"]
    ]  # fmt: skip
    return (
        "<h2>2. Natural frequencies and mode shapes</h2>\n"
        "<p>Exact frequencies by Wittrick–Williams counting on the members' dynamic "
        "stiffness; the FE model's error against them (its consistent mass bounds them from "
        "above).</p>\n"
        + table(["mode", "exact (Hz)", "FE (Hz)", "FE/exact − 1"], rows)
        + figure(modes_svg, MODES_CAPTION)
    )


def _controllers(loop: dict[str, Any]) -> str:
    keys = controller_keys([c["node"] for c in loop["controllers"]])
    rows = [
        [escape(key), escape(c["member"]), escape(c["kind"]), rounded(c["gain"], 4),
         escape(c["gain_unit"]), rounded(c.get("absorbed_fraction"))]
        for key, c in zip(keys, loop["controllers"], strict=True)
    ]  # fmt: skip
    low, high = loop["band_hz"]
    return (
        "<h2>3. The joint controllers</h2>\n"
        "<p>Each controller designed from its own joint's wave scattering alone: the gain that "
        "absorbs the largest mean fraction of incident wave power over "
        f"{rounded(low, 4)}–{rounded(high, 4)} Hz (moment: M = −κ√s·θ; force: F = −κs·u). A "
        "node's second controller is named NODE#2, as in <code>power_share</code>.</p>\n"
        + table(["node", "member", "kind", "gain κ", "unit", "absorbed fraction"], rows,
                text_columns=3)
    )  # fmt: skip


def _unstable_modes(rows: list[dict[str, Any]], key: str) -> list[str]:
    """The modes whose damping under ``key`` is negative beyond rounding (as
    :func:`~waveabsorb.structure.closed_loop.unstable` judges a pole)."""
    return [f"mode {r['mode']}" for r in rows if r.get(key) is not None and r[key] < -MARGINAL]


def _zeta(value: float | None) -> str:
    text = rounded(value)
    bad = value is not None and value < -MARGINAL
    return f'<span class="unstable">{text}</span>' if bad else text


def _share(share: dict[str, float] | None) -> str:
    if not share:
        return "—"
    return ", ".join(f"{escape(key)} {rounded(value, 2)}" for key, value in share.items())


def _loop(loop: dict[str, Any], damping_svg: str | None) -> str:
    rows = loop["closed_loop"]
    sampled = loop.get("ts_s") is not None
    shared = any("power_share" in r for r in rows)
    header = ["mode", "f open (Hz)", "f closed (Hz)", "ζ exact", "ζ FE"]
    header += ["ζ sampled"] * sampled + ["power share"] * shared
    body = []
    for r in rows:
        row = [str(r["mode"]), rounded(r["open_loop_frequency_hz"], 4),
               rounded(r["frequency_hz"], 4), _zeta(r["damping_exact"]),
               _zeta(r.get("damping_fe"))]  # fmt: skip
        if sampled:
            row.append(_zeta(r.get("damping_sampled")))
        if shared:
            row.append(_share(r.get("power_share")))
        body.append(row)
    exact = verdict(loop["exact_stable"], _unstable_modes(rows, "damping_exact"))
    text = f"exact model: {exact}"
    if loop.get("fe_stable") is not None:
        fe = verdict(loop["fe_stable"], _unstable_modes(rows, "damping_fe"))
        kept = loop.get("fe_modes")
        text += f"; FE model{f' ({kept} FE modes kept)' if kept is not None else ''}: {fe}"
    if sampled:
        state = verdict(loop["sampled_stable"], _unstable_modes(rows, "damping_sampled"))
        text += f"; sampled at T = {loop['ts_s']:g} s: {state}"
    shares = (" Power share: each controller's share of the mode's dissipated power (exact "
              "model; a row sums to 1).") if shared else ""  # fmt: skip
    return (
        "<h2>4. The closed loop</h2>\n"
        f"<p>Every joint controller on, the first {len(rows)} modes followed from their "
        f"open-loop frequencies: {text}.{shares}</p>\n"
        + table(header, body)
        + (figure(damping_svg, DAMPING_CAPTION) if damping_svg is not None else "")
    )


def structure_report_html(
    document: dict[str, Any], modes_svg: str, damping_svg: str | None = None
) -> str:
    """The report of ``run`` on a structure as HTML text (UTF-8, self-contained).

    Parameters
    ----------
    document
        ``run --json``'s document: ``modes``
        (:func:`~waveabsorb.report.serialize_structure.structure_modes_document`) and, for a
        structure with actuators, ``loop``
        (:func:`~waveabsorb.report.serialize_structure.structure_loop_document`); shown in
        full in the appendix.
    modes_svg
        The mode-shape figure as inline SVG
        (:func:`~waveabsorb.report.structure_figures.mode_shapes`).
    damping_svg
        The damping figure as inline SVG, with ``loop``
        (:func:`~waveabsorb.report.structure_figures.damping`).

    Returns
    -------
    str
        The page: no script, no link out.

    Raises
    ------
    ValueError
        ``document`` has no ``modes``.
    """
    if not isinstance(document, dict) or "modes" not in document:
        raise ValueError("document must be run's document, with 'modes' (and 'loop')")
    modes, loop = document["modes"], document.get("loop")
    body = (
        "<p>Decentralized wave-absorbing control: a controller at each controlled joint, "
        "designed from that joint alone (docs/structures.md). The tables are rounded; the "
        "appendix holds every number in full precision.</p>\n"
        + _summary(modes) + _modes(modes, modes_svg)
    )  # fmt: skip
    if loop is None:
        body += "<p>No [[structure.actuators]]: no controllers, no closed loop.</p>\n"
    else:
        body += _controllers(loop) + _loop(loop, damping_svg)
    body += appendix(document, "Appendix: every number (run --json)")
    return page(f"waveabsorb report: {modes['structure']['name']}", body)
