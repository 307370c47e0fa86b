"""Figures of a structure: mode shapes of the deformed frame, damping per mode.

Each figure is drawn once and rendered once per format asked for (PNG bytes for a file,
inline SVG text for the HTML report: :func:`~waveabsorb.report.figures.render`): drawing a
3-D mode-shape figure costs about as much as rendering it, so ``run`` does not draw it twice.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from waveabsorb.report.figures import _figure, render
from waveabsorb.structure.fe import assemble_frame
from waveabsorb.structure.study import StructureModes, StructureStudy

STRUCTURE_MODES = "structure_modes.png"
STRUCTURE_DAMPING = "structure_damping.png"
MODES_SHOWN = 4


def _literal(text: str) -> str:
    """A name as matplotlib should show it: a ``$`` in it is a dollar sign, not the start
    of mathtext (``"$\\frac{a$"`` would otherwise fail the figure, and the command)."""
    return text.replace("$", r"\$")


def _node_xy(structure) -> dict[str, tuple[float, float]]:
    return {n.id: (n.x_m, n.y_m) for n in structure.nodes}


def _rendered(fig, formats: Sequence[str]) -> dict[str, bytes | str]:
    if isinstance(formats, str) or not formats:
        raise ValueError(f"formats must be a non-empty sequence of 'png', 'svg' (got {formats!r})")
    return {fmt: render(fig, fmt) for fmt in dict.fromkeys(formats)}


def mode_shapes(modes: StructureModes, formats: Sequence[str] = ("png",)) -> dict[str, bytes | str]:
    """The undeformed frame (grey), the first modes' deformed FE shapes, supports (▲) and
    controlled joints (red squares), drawn once.

    Parameters
    ----------
    modes
        The structure's modes (:func:`~waveabsorb.structure.study.structure_modes`).
    formats
        ``"png"`` and/or ``"svg"``.

    Returns
    -------
    dict
        Format → the figure: PNG ``bytes``, inline SVG ``str``.
    """
    return _rendered(_mode_shapes_figure(modes), formats)


def mode_shapes_png(modes: StructureModes) -> bytes:
    """:func:`mode_shapes` as PNG bytes."""
    return mode_shapes(modes)["png"]


def _mode_shapes_figure(modes: StructureModes):
    structure = modes.structure
    fe = assemble_frame(structure)
    if structure.is_spatial:
        return _space_mode_shapes_figure(modes, fe)
    xy = _node_xy(structure)
    width = np.ptp([p[0] for p in xy.values()])
    height = np.ptp([p[1] for p in xy.values()])
    span = max(width, height, 1e-9)
    shown = min(MODES_SHOWN, modes.fe_shapes.shape[1])
    wide = width > 2.5 * height  # a long truss: one mode per row
    layout = (shown, 1) if wide else (1, shown)
    size = (8.0, 1.2 + 8.0 * height / span * shown) if wide else (3.2 * shown, 3.4)
    fig, axes = _figure(1, figsize=size)
    fig.delaxes(axes)
    for k in range(shown):
        axis = fig.add_subplot(*layout, k + 1)
        shape = modes.fe_shapes[:, k]
        scale = 0.12 * span / max(np.abs(shape).max(), 1e-300)
        for member, nodes in zip(structure.members, fe.member_nodes, strict=True):
            (x0, y0), (x1, y1) = xy[member.start], xy[member.end]
            t = np.linspace(0.0, 1.0, nodes.shape[0])
            x, y = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
            axis.plot(x, y, color="0.75", lw=1)
            u = np.where(nodes[:, 0] >= 0, shape[nodes[:, 0]], 0.0)
            v = np.where(nodes[:, 1] >= 0, shape[nodes[:, 1]], 0.0)
            axis.plot(x + scale * u, y + scale * v, color="tab:blue", lw=1.4)
        for node in structure.nodes:
            if node.support != "free":
                axis.plot(node.x_m, node.y_m, "k^", ms=7)
        for actuator in structure.actuators:
            px, py = xy[actuator.node]
            axis.plot(px, py, "s", color="tab:red", ms=8, mfc="none", mew=2)
        axis.set_aspect("equal")
        axis.set_title(f"mode {k + 1}: {modes.fe_rad_s[k] / (2 * np.pi):.4g} Hz", fontsize="small")
        axis.set_xticks([])
        axis.set_yticks([])
    fig.suptitle(f"{_literal(structure.name)}: FE mode shapes (□ controlled joints, ▲ supports)")
    return fig


def _space_translations(structure, fe, shape: np.ndarray) -> list[np.ndarray]:
    """Per member, the global translations ``(elements + 1, 3)`` of its FE nodes in one
    mode: the joints' from their global DOFs, the interior nodes' turned from local axes."""
    joints = fe.joints

    def joint(node_id: str) -> np.ndarray:
        dofs = joints.node_dofs[structure.node_number(node_id)]
        return np.where(dofs >= 0, shape[dofs], 0.0)

    out = []
    for m, (member, nodes) in enumerate(zip(structure.members, fe.member_nodes, strict=True)):
        local = np.where(nodes[:, :3] >= 0, shape[nodes[:, :3]], 0.0)
        moved = local @ joints.axes[m]  # rows: local → global
        moved[0], moved[-1] = joint(member.start), joint(member.end)
        out.append(moved)
    return out


def _space_mode_shapes_figure(modes: StructureModes, fe):
    """3-D mode shapes: the undeformed frame (grey), each mode's deformed FE shape
    (straight between FE nodes), supports (▲) and controlled joints (red squares)."""
    structure = modes.structure
    where = {n.id: np.array([n.x_m, n.y_m, n.z_m]) for n in structure.nodes}
    points = np.array(list(where.values()))
    span = max(float(np.ptp(points, axis=0).max()), 1e-9)
    shown = min(MODES_SHOWN, modes.fe_shapes.shape[1])
    fig, axes = _figure(1, figsize=(3.4 * shown, 3.8))
    fig.delaxes(axes)
    for k in range(shown):
        axis = fig.add_subplot(1, shown, k + 1, projection="3d")
        shape = modes.fe_shapes[:, k]
        moved = _space_translations(structure, fe, shape)
        largest = max(float(np.abs(d).max()) for d in moved)
        scale = 0.1 * span / max(largest, 1e-300)
        for member, d in zip(structure.members, moved, strict=True):
            a, b = where[member.start], where[member.end]
            t = np.linspace(0.0, 1.0, d.shape[0])[:, None]
            line = a + t * (b - a)
            axis.plot(*line.T, color="0.75", lw=0.8)
            axis.plot(*(line + scale * d).T, color="tab:blue", lw=1.2)
        fixed = np.array([where[n.id] for n in structure.nodes if n.support != "free"])
        if fixed.size:
            axis.scatter(*fixed.T, marker="^", color="k", s=20)
        for actuator in structure.actuators:
            axis.scatter(*where[actuator.node], marker="s", s=50, facecolors="none",
                         edgecolors="tab:red", linewidths=2)  # fmt: skip
        axis.set_box_aspect(np.maximum(np.ptp(points, axis=0), 0.05 * span))
        axis.set_title(f"mode {k + 1}: {modes.fe_rad_s[k] / (2 * np.pi):.4g} Hz", fontsize="small")
        axis.set_xticks([])
        axis.set_yticks([])
        axis.set_zticks([])
    fig.suptitle(f"{_literal(structure.name)}: FE mode shapes (□ controlled joints, ▲ supports)")
    return fig


def damping(study: StructureStudy, formats: Sequence[str] = ("png",)) -> dict[str, bytes | str]:
    """Damping ratio per mode: open loop (structure undamped: 0), closed loop exact and FE;
    drawn once, rendered in each of ``formats`` (as :func:`mode_shapes`)."""
    return _rendered(_damping_figure(study), formats)


def damping_png(study: StructureStudy) -> bytes:
    """:func:`damping` as PNG bytes."""
    return damping(study)["png"]


def _damping_figure(study: StructureStudy):
    loop = study.loop
    modes = np.arange(1, loop.exact_poles.size + 1)
    fig, axis = _figure(1, figsize=(6.4, 3.8))
    axis.bar(modes - 0.2, loop.exact_damping, width=0.4, label="closed loop, exact")
    if loop.fe_damping is not None:
        axis.bar(modes + 0.2, loop.fe_damping, width=0.4, label="closed loop, FE")
    axis.plot(modes, np.zeros(modes.size), "k_", ms=14, label="open loop (undamped)")
    axis.set_xticks(modes)
    axis.set_xlabel("mode")
    axis.set_ylabel("damping ratio ζ")
    nodes = _literal(", ".join(dict.fromkeys(c.node for c in loop.controllers)))  # once each
    axis.set_title(f"{_literal(loop.structure.name)}: wave-absorbing control at {nodes}")
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize="small")
    return fig
