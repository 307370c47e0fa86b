"""The FE model of a 3-D waveabsorb structure rebuilt in OpenSees (OpenSeesPy), element for
element, for the peer test (``tests/test_opensees_peer.py``) and the size benchmark
(``benchmarks/bench_structure3d.py``).

What OpenSees' ``elasticBeamColumn`` (``ElasticBeam3d``, ``-cMass``) holds, read in its
source (SRC/element/elasticBeamColumn/ElasticBeam3d.cpp, ``getMass``; unchanged since the
consistent mass was added in 2014, and in the 3.7.1 wheel): Euler–Bernoulli stiffness (no
shear deformation unless shear areas are given, and none are here), with ``-mass`` the mass
per length ρA, a consistent mass of

* axial: ρAh/6·[[2, 1], [1, 2]] — as waveabsorb's;
* bending in both planes: the Hermite-cubic ρAh/420 matrix, no rotary inertia of the
  cross-section — as waveabsorb's (signs of the x–z plane flipped, θy = −w′, in both);
* torsion: ρA·(J/A)·h/6·[[2, 1], [1, 2]] = ρJ·h/6·[[2, 1], [1, 2]], i.e. the torsional
  inertia taken as ρJ with J the torsion constant, where waveabsorb takes ρI_p with the
  polar moment I_p = I_y + I_z. The two are one for a round tube (J = I_p) and differ
  otherwise (a thin strip: J ≪ I_p).

So that both hold ρI_p whatever the section, OpenSees is given J′ = I_p and G′ = GJ/I_p:
the same GJ, and the torsional inertia ρJ′ = ρI_p (:func:`build`, ``match_torsion``).

Axes: OpenSees' ``geomTransf('Linear', tag, *vecxz)`` takes a vector in the local x–z plane
and sets local y = unit(vecxz × x), z = x × y. waveabsorb's (NASTRAN CBAR) orientation v
lies in the local x–y plane, z = unit(x × v), y = z × x. With vecxz = unit(x × v) OpenSees'
y is unit((x × v) × x) — v's component across the member, waveabsorb's y — and its z is
x × y = waveabsorb's z: the same axes, so I_y and I_z go to OpenSees unchanged.
"""

from __future__ import annotations

import numpy as np

from waveabsorb.structure.description import Structure
from waveabsorb.structure.parts import STEEP


def vecxz(structure: Structure, member) -> np.ndarray:
    """OpenSees' ``vecxz`` of a 3-D ``member``: x × v (module docstring), with v its
    orientation or the default of :data:`~waveabsorb.structure.parts.STEEP`."""
    a, b = structure.node(member.start), structure.node(member.end)
    x = np.array([b.x_m - a.x_m, b.y_m - a.y_m, b.z_m - a.z_m])
    x /= np.linalg.norm(x)
    if member.orientation is not None:
        v = np.asarray(member.orientation, dtype=float)
    else:
        v = np.array([1.0, 0.0, 0.0] if abs(x[2]) > STEEP else [0.0, 0.0, 1.0])
    z = np.cross(x, v)
    return z / np.linalg.norm(z)


def build(ops, structure: Structure, *, match_torsion: bool = True) -> int:
    """Build ``structure``'s FE model in OpenSees (module ``ops``, after a ``wipe``).

    Every waveabsorb finite element is one ``elasticBeamColumn`` with ``-cMass`` between
    nodes created at the same positions (a member of n elements: n − 1 interior nodes,
    equally spaced); clamped supports fix all six DOFs, pinned ones the translations; a
    lumped mass adds m to the three translations and its rotary inertia to the three
    rotations of its node. Rigid joints only (OpenSees' nodes share all six DOFs).

    Parameters
    ----------
    ops
        ``openseespy.opensees``.
    structure
        A 3-D structure whose joints are all rigid.
    match_torsion
        Give OpenSees J′ = I_y + I_z and G′ = GJ/J′, so that its torsional inertia ρJ′ is
        waveabsorb's ρI_p (module docstring); ``False``: the section's own G and J.

    Returns
    -------
    int
        The number of OpenSees nodes.
    """
    if any(n.joint != "rigid" for n in structure.nodes):
        raise ValueError("only rigid joints are rebuilt in OpenSees")
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    tags = {}
    for tag, node in enumerate(structure.nodes, start=1):
        tags[node.id] = tag
        ops.node(tag, node.x_m, node.y_m, node.z_m)
        if node.support == "clamped":
            ops.fix(tag, 1, 1, 1, 1, 1, 1)
        elif node.support == "pinned":
            ops.fix(tag, 1, 1, 1, 0, 0, 0)
    next_node = len(structure.nodes) + 1
    element = 1
    for transform, member in enumerate(structure.members, start=1):
        ops.geomTransf("Linear", transform, *vecxz(structure, member))
        a, b = structure.node(member.start), structure.node(member.end)
        start = np.array([a.x_m, a.y_m, a.z_m])
        step = (np.array([b.x_m, b.y_m, b.z_m]) - start) / member.elements
        chain = [tags[member.start]]
        for i in range(1, member.elements):
            ops.node(next_node, *(start + i * step))
            chain.append(next_node)
            next_node += 1
        chain.append(tags[member.end])
        polar = member.second_moment_y_m4 + member.second_moment_z_m4
        if match_torsion:
            shear, torsion = member.torsional_rigidity_n_m2 / polar, polar
        else:
            shear, torsion = member.shear_modulus_pa, member.torsion_constant_m4
        for i in range(member.elements):
            ops.element("elasticBeamColumn", element, chain[i], chain[i + 1], member.area_m2,
                        member.youngs_modulus_pa, shear, torsion, member.second_moment_y_m4,
                        member.second_moment_z_m4, transform,
                        "-mass", member.linear_density_kg_m, "-cMass")  # fmt: skip
            element += 1
    # OpenSees' mass command sets a node's mass; waveabsorb adds every lumped mass there
    lumped = {}
    for item in structure.lumped_masses:
        m, j = lumped.get(item.node, (0.0, 0.0))
        lumped[item.node] = (m + item.mass_kg, j + item.rotary_inertia_kg_m2)
    for node, (m, j) in lumped.items():
        ops.mass(tags[node], m, m, m, j, j, j)
    return next_node - 1
