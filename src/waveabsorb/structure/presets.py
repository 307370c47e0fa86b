"""Built-in structures: the FSS beam as a chain of members, an L-frame, a 10-bay truss."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from waveabsorb.structure.description import Actuator, Member, Node, NodeMass, Structure

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

ALUMINIUM_DENSITY_KG_M3 = 2700.0
"""Used to give a beam described only by ρA an area (its axial waves); bending is unaffected."""


def structure_from_beam(beam: Beam, density_kg_m3: float = ALUMINIUM_DENSITY_KG_M3) -> Structure:
    """A single-beam description as a structure along the x axis: one member per beam element.

    Each FE element of the beam becomes a one-element member, so the FE model's bending
    matrices are the beam's own; the axial DOFs decouple from bending on a straight line.
    Supports: the beam's root and tip (``guided`` and ``hub`` ends are refused). Lumped
    masses stay at their nodes. The piezo patch (a moment pair across elements, read as a
    rotation difference) has no joint-actuator equivalent and is not carried over; add
    ``actuators`` to the result for a controlled joint.
    """
    for end, value in (("root", beam.root), ("tip", beam.tip)):
        if value not in ("clamped", "pinned", "free"):
            raise ValueError(f"beam {end} = {value!r} has no structure equivalent")
    if beam.density_kg_m3 is not None:
        density, area = beam.density_kg_m3, beam.area_m2
    else:
        density, area = density_kg_m3, beam.linear_density_kg_m / density_kg_m3
    x = beam.node_positions_m
    n = beam.n_elements
    nodes = tuple(
        Node(
            f"N{k}",
            float(x[k]),
            0.0,
            support=beam.root if k == 0 else (beam.tip if k == n else "free"),
        )
        for k in range(n + 1)
    )
    members = tuple(
        Member(
            f"N{k}",
            f"N{k + 1}",
            beam.youngs_modulus_pa,
            beam.second_moment_m4,
            float(area),
            float(density),
            elements=1,
            id=f"E{k + 1}",
        )
        for k in range(n)
    )
    masses = tuple(
        NodeMass(f"N{m.node}", m.mass_kg, m.rotary_inertia_kg_m2) for m in beam.lumped_masses
    )
    return Structure(beam.name, nodes, members, masses)


def lframe(elements: int = 16) -> Structure:
    """An aluminium L-frame: a 1 m column clamped at its foot, a 0.8 m free arm at its top."""
    section = dict(youngs_modulus_pa=71e9, second_moment_m4=6.6e-11, area_m2=8.1e-5)
    section["density_kg_m3"] = 2700.0
    nodes = (Node("A", 0.0, 0.0, "clamped"), Node("B", 0.0, 1.0), Node("C", 0.8, 1.0))
    members = (
        Member("A", "B", elements=elements, **section),
        Member("B", "C", elements=elements, **section),
    )
    return Structure("lframe", nodes, members, actuators=(Actuator("B", "B-C", "moment"),))


def truss10(elements: int = 4, bays: int = 10) -> Structure:
    """A planar truss of ``bays`` square 1 m bays, rigid joints, cantilevered from two
    clamped nodes at x = 0: chords, verticals and one diagonal per bay, aluminium tubes
    (E = 71 GPa, A = 1.2e-4 m², I = 2e-8 m⁴). Controlled joints: moment actuators at the
    tip's top node and the mid-span top node, each on its top chord."""
    section = dict(youngs_modulus_pa=71e9, second_moment_m4=2e-8, area_m2=1.2e-4)
    section["density_kg_m3"] = 2700.0
    nodes = []
    for k in range(bays + 1):
        support = "clamped" if k == 0 else "free"
        nodes += [Node(f"B{k}", float(k), 0.0, support), Node(f"T{k}", float(k), 1.0, support)]
    members = []
    for k in range(bays):
        members += [
            Member(f"B{k}", f"B{k + 1}", elements=elements, **section),
            Member(f"T{k}", f"T{k + 1}", elements=elements, **section),
            Member(f"B{k + 1}", f"T{k + 1}", elements=elements, **section),
            Member(f"B{k}", f"T{k + 1}", elements=elements, **section),
        ]
    half = bays // 2
    actuators = (
        Actuator(f"T{bays}", f"T{bays - 1}-T{bays}", "moment"),
        Actuator(f"T{half}", f"T{half - 1}-T{half}", "moment"),
    )
    tip = (NodeMass(f"T{bays}", 0.5, 0.0), NodeMass(f"B{bays}", 0.5, 0.0))
    return Structure(f"truss{bays}", tuple(nodes), tuple(members), tip, actuators)


def structure_preset(name: str) -> Structure:
    """A built-in structure by name: ``lframe`` or ``truss10`` (``fss`` is the beam preset
    made a structure by the config layer, :func:`waveabsorb.config.load_structure`)."""
    if name == "lframe":
        return lframe()
    if name == "truss10":
        return truss10()
    raise ValueError(f"unknown structure preset {name!r} (available: {', '.join(PRESETS)})")


PRESETS = ("lframe", "truss10")


def node_positions(structure: Structure) -> np.ndarray:
    """(n_nodes, 2) coordinates (m)."""
    return np.array([[n.x_m, n.y_m] for n in structure.nodes])
