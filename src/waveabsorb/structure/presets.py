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


def _tube(outer_m: float, wall_m: float) -> dict[str, float]:
    """An aluminium circular tube (E 70 GPa, G 26.3 GPa: ν = 0.33; ρ 2700 kg/m³): A, I, J = 2I."""
    r, q = outer_m / 2.0, outer_m / 2.0 - wall_m
    second = np.pi / 4.0 * (r**4 - q**4)
    area = float(np.pi * (r * r - q * q))
    second = float(second)
    return dict(youngs_modulus_pa=70e9, second_moment_m4=None, area_m2=area,
                density_kg_m3=2700.0, shear_modulus_pa=26.3e9, second_moment_y_m4=second,
                second_moment_z_m4=second, torsion_constant_m4=2 * second)  # fmt: skip


def truss3d(bays: int = 22, elements: int = 1, name: str | None = None) -> Structure:
    """A 3-longeron space truss after NASA's Mini-MAST: ``bays`` bays of 1 m along z, an
    equilateral cross-section of 1.4 m sides, rigid joints, clamped at its three base
    nodes, 5 kg at each tip node. Per bay: three longerons (25 × 1.5 mm aluminium tubes),
    three battens closing the bay's top triangle and one diagonal per face (20 × 1 mm):
    9 members a bay. Controlled joints: one moment actuator at a tip node about the
    truss's x axis, on its longeron, and an active strut (force) on the first diagonal."""
    radius = 1.4 / np.sqrt(3.0)
    angles = np.pi / 2.0 + 2.0 * np.pi * np.arange(3) / 3.0
    corner = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    longeron, light = _tube(0.025, 0.0015), _tube(0.020, 0.001)
    nodes = [Node(f"N{k}_{c}", float(corner[c, 0]), float(corner[c, 1]),
                  "clamped" if k == 0 else "free", z_m=float(k))
             for k in range(bays + 1) for c in range(3)]  # fmt: skip
    members = []
    for k in range(bays):
        for c in range(3):
            below, above, beside = f"N{k}_{c}", f"N{k + 1}_{c}", f"N{k + 1}_{(c + 1) % 3}"
            members.append(Member(below, above, elements=elements, **longeron))
            members.append(Member(above, beside, elements=elements, **light))
            members.append(Member(below, beside, elements=elements, **light))
    tip = tuple(NodeMass(f"N{bays}_{c}", 5.0, 0.0) for c in range(3))
    actuators = (
        Actuator(f"N{bays}_0", f"N{bays - 1}_0-N{bays}_0", "moment", axis=(1.0, 0.0, 0.0)),
        Actuator("N1_1", "N0_0-N1_1", "force"),
    )
    label = name or f"truss3d-{bays}"
    return Structure(label, tuple(nodes), tuple(members), tip, actuators)


def structure_preset(name: str) -> Structure:
    """A built-in structure by name: ``lframe``, ``truss10``, ``minimast`` (a 22-bay space
    truss, 198 members) or ``truss3d-100`` (the same, 100 bays); ``fss`` is the beam preset
    made a structure by the config layer, :func:`waveabsorb.config.load_structure`."""
    if name == "lframe":
        return lframe()
    if name == "truss10":
        return truss10()
    if name == "minimast":
        return truss3d(22, name="minimast")
    if name == "truss3d-100":
        return truss3d(100)
    raise ValueError(f"unknown structure preset {name!r} (available: {', '.join(PRESETS)})")


PRESETS = ("lframe", "truss10", "minimast", "truss3d-100")


def node_positions(structure: Structure) -> np.ndarray:
    """(n_nodes, 2) coordinates (m); a 3-D structure's ``(n_nodes, 3)``."""
    if structure.is_spatial:
        return np.array([[n.x_m, n.y_m, n.z_m] for n in structure.nodes])
    return np.array([[n.x_m, n.y_m] for n in structure.nodes])
