"""A 100-bay 3-D truss: the first 50 FE modes, waveabsorb against OpenSees on the same mesh.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_structure3d.py [--bays N]
[--elements N] [--runs N]`` (needs openseespy, and on Linux Debian's libblas3 and
liblapack3). One BLAS thread, because OpenSees' wheel runs on Debian's single-threaded
reference BLAS, and because on a shared machine OpenBLAS's threads wait on each other:
``frame_modes`` of the 100-bay truss took 19 s with its default threads and 3 s with one,
on 2 busy cores.

The truss (:func:`truss3d`): three longerons on a 1 m equilateral triangle, 1 m bays, a
triangle of battens at each bay's top, one diagonal per face per bay, rigid joints,
aluminium tubes 10 mm × 1 mm, clamped at its base, 1 kg shared by the three tip nodes.
Both sides build the same FE model (one OpenSees ``elasticBeamColumn -cMass`` per waveabsorb
element, :mod:`tests.references.opensees`; for a round tube J = I_y + I_z, so the two hold
the same torsional inertia as they are) and find its lowest 50 eigenvalues:

* waveabsorb: ``assemble_frame`` (sparse K, M) and ``frame_modes(fe, 50)`` (ARPACK
  ``eigsh`` in shift-invert mode, a sparse LU of K − σM);
* OpenSees: the model built node by node and element by element from Python, then
  ``eigen(50)`` (its default: ARPACK on a banded K, RCM numbering).

Each side is timed build and solve apart (best of ``--runs``, default 1: OpenSees' eigen
takes minutes); the ratio is OpenSees' time over waveabsorb's; the agreement is the largest
relative difference of the 50 natural frequencies. Modes 37–50 lie in the band of the
diagonals' local modes (20.1–20.5 Hz, in pairs), where ARPACK needs many restarts on both
sides. The agreement is that of two roundings, not of two models: the lowest modes (a
global bending pair at 0.06 Hz) have xᵀKx summed from terms 2e9 times larger, so their
eigenvalues carry about 1e-8 of rounding in either code (1.8e-12 on 10 bays).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from _timing import best_of
from waveabsorb.structure.description import Member, Node, NodeMass, Structure
from waveabsorb.structure.fe import assemble_frame, frame_modes

MODES = 50


def _tube(outer_m: float, wall_m: float) -> dict:
    """The 3-D section keys of a round aluminium tube (E = 70 GPa, G = 26 GPa, ρ = 2700)."""
    inner = outer_m - 2.0 * wall_m
    second = np.pi / 64.0 * (outer_m**4 - inner**4)
    return dict(youngs_modulus_pa=70e9, second_moment_m4=None,
                area_m2=np.pi / 4.0 * (outer_m**2 - inner**2), density_kg_m3=2700.0,
                shear_modulus_pa=26e9, second_moment_y_m4=second, second_moment_z_m4=second,
                torsion_constant_m4=2.0 * second)  # fmt: skip


def truss3d(bays: int = 100, elements: int = 4) -> Structure:
    """A 3-longeron space truss of ``bays`` 1 m bays along global z, ``elements`` finite
    elements per member.

    Nodes ``L{i}_{k}`` (longeron i = 0, 1, 2 at bay station k = 0 … ``bays``) on an
    equilateral triangle of 1 m sides about the z axis; the base (k = 0) is clamped. Per
    bay: three longerons ``L{i}_{k}``–``L{i}_{k+1}``, three battens round the top triangle
    and one diagonal per face, ``L{i}_{k}``–``L{i+1}_{k+1}``; rigid joints; every member a
    round aluminium tube (outer diameter 10 mm, wall 1 mm); 1 kg shared by the three tip
    nodes. Orientations are the defaults (a round tube bends alike in every plane).
    """
    radius = 1.0 / np.sqrt(3.0)  # of the triangle with 1 m sides
    angles = 2.0 * np.pi * np.arange(3) / 3.0
    corners = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    nodes = [
        Node(f"L{i}_{k}", *corners[i], "clamped" if k == 0 else "free", z_m=float(k))
        for k in range(bays + 1)
        for i in range(3)
    ]
    section = _tube(0.010, 0.001)
    members = []
    for k in range(bays):
        for i in range(3):
            j = (i + 1) % 3
            members += [
                Member(f"L{i}_{k}", f"L{i}_{k + 1}", elements=elements, **section),
                Member(f"L{i}_{k + 1}", f"L{j}_{k + 1}", elements=elements, **section),
                Member(f"L{i}_{k}", f"L{j}_{k + 1}", elements=elements, **section),
            ]
    tip = tuple(NodeMass(f"L{i}_{bays}", 1.0 / 3.0) for i in range(3))
    return Structure(f"truss3d-{bays}", tuple(nodes), tuple(members), tip)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bays", type=int, default=100)
    parser.add_argument("--elements", type=int, default=4, help="finite elements per member")
    parser.add_argument("--runs", type=int, default=1)
    args = parser.parse_args()
    import openseespy.opensees as ops
    from tests.references.opensees import build  # on the path once _timing is imported

    # warm-up: scipy.sparse, SuperLU and ARPACK load on first use (1,800 DOFs: ARPACK)
    frame_modes(assemble_frame(truss3d(10, 4)), MODES)
    structure = truss3d(args.bays, args.elements)
    t_assemble, fe = best_of(lambda: assemble_frame(structure), args.runs)
    t_modes, modes = best_of(lambda: frame_modes(fe, MODES), args.runs)
    ours = modes.natural_frequencies_rad_s

    def opensees():
        # build and solve timed apart in each run, on a fresh model (build starts by a wipe)
        start = time.perf_counter()
        n_nodes = build(ops, structure)
        built = time.perf_counter()
        values = np.sqrt(np.array(ops.eigen(MODES)))
        return built - start, time.perf_counter() - built, n_nodes, values

    runs = [opensees() for _ in range(args.runs)]
    ops.wipe()
    t_build = min(r[0] for r in runs)
    t_eigen = min(r[1] for r in runs)
    t_total = min(r[0] + r[1] for r in runs)
    n_nodes, theirs = runs[-1][2:]
    clamped = sum(n.support == "clamped" for n in structure.nodes)
    t_ours = t_assemble + t_modes
    agree = np.max(np.abs(theirs / ours - 1.0))
    elements = sum(m.elements for m in structure.members)
    print(f"{structure.name}: {len(structure.members)} members, {elements} elements, "
          f"{fe.n_dof} DOFs ({6 * (n_nodes - clamped)} in OpenSees), first {MODES} modes, "
          f"best of {args.runs}")  # fmt: skip
    print("                         build      eigen      total")
    print(f"  waveabsorb         {t_assemble:8.3f} s {t_modes:8.3f} s {t_ours:8.3f} s")
    print(f"  OpenSees           {t_build:8.3f} s {t_eigen:8.3f} s {t_total:8.3f} s")
    print(f"  ratio OpenSees/waveabsorb {t_build / t_assemble:5.2f}×  {t_eigen / t_modes:8.1f}×"
          f"  {t_total / t_ours:8.1f}×")  # fmt: skip
    print(f"  frequencies {ours[0] / (2 * np.pi):.4g} … {ours[-1] / (2 * np.pi):.4g} Hz; "
          f"max relative difference {agree:.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
