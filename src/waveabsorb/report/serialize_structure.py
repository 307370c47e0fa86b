"""JSON documents of the structure commands (keys carry units, as in :mod:`serialize`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from waveabsorb.structure.closed_loop import unstable
from waveabsorb.structure.description import Structure
from waveabsorb.structure.dofs import joint_dofs
from waveabsorb.structure.study import Placement, StructureModes, StructureStudy

Document = dict[str, Any]
_TWO_PI = 2.0 * np.pi


def structure_summary(structure: Structure) -> Document:
    """Name, planar or 3-D (``spatial``), counts (nodes, members, free joint DOFs of the
    exact model) and the controlled joints of a structure."""
    return {
        "name": structure.name,
        "spatial": structure.is_spatial,
        "nodes": len(structure.nodes),
        "members": len(structure.members),
        "joint_dofs": joint_dofs(structure).n_dof,
        "supports": {n.id: n.support for n in structure.nodes if n.support != "free"},
        "actuators": [
            {
                "node": a.node,
                "member": a.member,
                "kind": a.kind,
                "sensor_offset_m": a.sensor_offset_m,
            }
            for a in structure.actuators
        ],
    }


def controller_keys(nodes: list[str]) -> list[str]:
    """Each controller's key in ``power_share``: its node id, and from a node's second
    controller on ``NODE#2``, ``NODE#3``, … in the order of the document's ``controllers``
    (a 3-D joint may carry a force and moments about several axes; a suffix that would make
    another node's id counts on)."""
    taken = set(nodes)
    count: dict[str, int] = {}
    keys = []
    for node in nodes:
        count[node] = count.get(node, 0) + 1
        key = node
        if count[node] > 1:
            while (key := f"{node}#{count[node]}") in taken:
                count[node] += 1
        taken.add(key)
        keys.append(key)
    return keys


def structure_modes_document(modes: StructureModes) -> Document:
    """Exact (Wittrick–Williams) and FE frequencies of each mode."""
    return {
        "structure": structure_summary(modes.structure),
        "fe_dofs": modes.fe_dofs,
        "modes": [
            {
                "mode": k + 1,
                "frequency_hz": float(exact / _TWO_PI),
                "fe_frequency_hz": float(fe / _TWO_PI),
                "relative_error": float(err),
            }
            for k, (exact, fe, err) in enumerate(
                zip(modes.exact_rad_s, modes.fe_rad_s, modes.relative_error, strict=True)
            )
        ],
    }


def structure_loop_document(study: StructureStudy) -> Document:
    """Controllers (κ from each joint's scattering) and closed-loop damping per mode."""
    loop = study.loop
    fe_damping = loop.fe_damping
    keys = controller_keys([c.node for c in loop.controllers])
    rows = []
    for k, (omega, pole) in enumerate(zip(loop.open_loop_rad_s, loop.exact_poles, strict=True)):
        row = {
            "mode": k + 1,
            "open_loop_frequency_hz": float(omega / _TWO_PI),
            "frequency_hz": float(abs(pole) / _TWO_PI),
            "damping_exact": float(loop.exact_damping[k]),
        }
        if fe_damping is not None:
            row["damping_fe"] = float(fe_damping[k])
        if study.sampled_damping is not None:
            row["damping_sampled"] = float(study.sampled_damping[k])
        if loop.power_share is not None:
            row["power_share"] = {key: float(loop.power_share[k, i]) for i, key in enumerate(keys)}
        rows.append(row)
    return {
        "structure": structure_summary(loop.structure),
        "band_hz": [b / _TWO_PI for b in study.band_rad_s],
        "controllers": _controllers(loop.controllers),
        "fe_stable": loop.fe_stable,
        "fe_modes": loop.fe_modes,
        "ts_s": None if study.sampled is None else study.sampled.dt,
        "sampled_stable": None if study.sampled is None else study.sampled.stable,
        "exact_stable": not bool(np.any(unstable(loop.exact_poles))),
        "closed_loop": rows,
    }


def _controllers(controllers) -> list[Document]:
    return [
        {
            "node": c.node,
            "member": c.member,
            "kind": c.kind,
            "gain": c.gain,
            "gain_unit": "N·m·s^0.5/rad" if c.kind == "moment" else "N·s/m",
            "absorbed_fraction": c.absorbed_fraction,
            "approximation": c.rational.name if c.rational is not None else None,
        }
        for c in controllers
    ]


def structure_design_document(structure: Structure, band_rad_s, controllers) -> Document:
    """Each controlled joint's local wave-absorbing design."""
    return {
        "structure": structure_summary(structure),
        "band_hz": [b / _TWO_PI for b in band_rad_s],
        "controllers": _controllers(controllers),
    }


def placement_document(
    results: tuple[Placement, ...],
    count: int,
    *,
    search: str = "exhaustive",
    model: str = "exact",
    modes_kept: int | None = None,
) -> Document:
    """The sets of controlled joints a placement study returns, best first (exhaustive:
    every set; greedy: the chosen set, then the set after each earlier step), with the
    ``search`` (the study's ``method``), the closed-loop ``model`` and the FE modes it kept
    (``None``: the exact model, no truncation)."""
    return {
        "modes": count,
        "search": search,
        "model": model,
        "modes_kept": modes_kept,
        "placements": [
            {
                "nodes": list(p.nodes),
                "min_damping": p.score,
                "damping": [float(z) for z in p.damping],
            }
            for p in results
        ],
    }
