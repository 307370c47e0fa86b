"""Greedy actuator placement at size: 8 actuators among the 300 joints of truss3d-100.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_placement.py [--actuators N]
[--count N] [--modes N] [--kind force|moment] [--small-only]`` (one BLAS thread: on a
shared machine OpenBLAS's threads wait on each other, and each eigenproblem here is small).

**At size** (``preset:truss3d-100``: 900 members, 1,800 joint DOFs, one element a member):
every free joint is a candidate (300); the greedy (``placement_study(method="greedy",
model="fe")``) adds one joint at a time, 300 + 299 + … + 293 = 2,372 evaluations for 8.
Each evaluation is the FE-modal closed loop of :mod:`waveabsorb.structure.placement_fe`:
the lowest ``--modes`` FE modes (ARPACK, once), the set's controllers, the poles of the
first ``--count`` modes continued from jωₙ as the gains grow. The exact closed loop is
refused at this size (at most 300 joint DOFs), and an exhaustive search would be
C(300, 8) ≈ 2.3e15 sets, so the greedy is compared with the exhaustive on a small case.

Actuators: ``moment`` by default, about global x (a bending axis of the truss, the preset's
own actuator's), on each joint's first member, designed from the joint's own scattering.
Each bending pair of the symmetric section has a twin whose section rotation is orthogonal
to any one horizontal axis, so one twin of each pair stays lightly damped (by the joints'
local rotations only) and sets the score. ``--kind force`` (a rate-feedback force along
the joint's first member: a longeron at corner 0 of a bay, a batten at corners 1 and 2)
damps both twins, but at the designed gains 8 of them overdamp the first modes (ζ = 1:
real poles), where "the damping of mode n" loses its meaning and the continuation of the
poles takes ~120 eigenvalue solves a set instead of 1 (measured: 44 ms a set, 126 s in all,
load 5.5; the greedy with 40 modes 782 s).

**Convergence in the modes kept**: the greedy's set is scored again with 2× and 4× the
modes (only its 8 joints' designs redone), and the whole greedy is run again with 2× the
modes: does it choose the same set?

**The per-set baseline**: the fastest per-set evaluation NumPy offers is one batched
``numpy.linalg.eigvals`` over the stacked state matrices of all the sets of a greedy step
(the designed loops, one solve each) with the poles matched to jωₙ directly. It is
compared, on the sets of the greedy's last step, with the evaluator's continuation (one
solve for a lightly damped loop, tens where a pole swings past a neighbour): both times,
their ratio, and for how many sets the direct matching gives another score.

**Small cases** (``preset:minimast``, 22 bays): 3 and 4 actuators among two lists of 12
joints, moment and force, greedy and exhaustive (220 and 495 sets) with the same FE
evaluator: both scores, the gap, both times.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from _timing import best_of
from waveabsorb.structure.placement_fe import _assign, followed_poles, modal_placement
from waveabsorb.structure.presets import structure_preset
from waveabsorb.structure.study import placement_study


def _machine() -> str:
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    return (
        f"{platform.machine()} {platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, load {load}, OpenBLAS threads {threads}"
    )


def _score_with(structure, nodes, kind, axis, count, modes) -> np.ndarray:
    """The damping of one set with ``modes`` modes kept (its own joints' designs only)."""
    modal = modal_placement(structure, nodes, kind, count, modes, axis)
    return modal.damping(range(len(nodes)))


def _baseline(modal, chosen: tuple[str, ...]) -> None:
    """The greedy's last step (the first 7 chosen plus each other candidate): per-set
    continuation against one batched eigenvalue solve with direct matching."""
    index = {n: k for k, n in enumerate(modal.candidates)}
    base = [index[n] for n in chosen[:-1]]
    sets = [[*base, k] for k in range(len(modal.candidates)) if k not in base]
    parts = [modal.loop_parts(s) for s in sets]

    def continued():
        return [followed_poles(o, f, modal.omega_rad_s, modal.count) for o, f in parts]

    def batched():
        stack = np.stack([o + f for o, f in parts])
        eigenvalues = np.linalg.eigvals(stack)
        target = 1j * modal.omega_rad_s[: modal.count]
        out = []
        for e in eigenvalues:
            upper = e[e.imag >= 0.0]
            out.append(upper[_assign(upper, target)])
        return out

    t_ours, ours = best_of(continued, 1)
    t_batch, theirs = best_of(batched, 1)
    solves = np.array([s for _, s in ours])

    def score(poles):
        return float(np.min(-poles.real / np.abs(poles)))

    differ = sum(abs(score(p) - score(q)) > 1e-10 for (p, _), q in zip(ours, theirs, strict=True))
    size = parts[0][0].shape[0]
    print(f"  per-set baseline, the last step's {len(sets)} sets ({size}-state loops):")
    print("                           time    solves/set")
    print(f"    continuation      {t_ours:8.3f} s   {solves.mean():5.1f} (max {solves.max()})")
    print(f"    batched eigvals   {t_batch:8.3f} s     1.0")
    print(f"    ratio continuation/batched {t_ours / t_batch:5.1f}×; direct matching gives "
          f"another score for {differ} of {len(sets)} sets")  # fmt: skip


def at_size(args) -> None:
    structure = structure_preset("truss3d-100")
    axis = (1.0, 0.0, 0.0) if args.kind == "moment" else None
    candidates = [n.id for n in structure.nodes if n.support == "free"]
    evaluations = sum(len(candidates) - i for i in range(args.actuators))
    done = []
    start = time.perf_counter()
    result = placement_study(
        structure, candidates, args.actuators, args.count, kind=args.kind, axis=axis,
        method="greedy", model="fe", modes=args.modes,
        progress=lambda d, total, w: done.append((d, time.perf_counter())),
    )  # fmt: skip
    wall = time.perf_counter() - start
    prepared = done[0][1] - start  # modes + every candidate's design, before evaluation 0
    chosen = result[0]
    print(f"{structure.name}: {len(structure.members)} members, 1,800 joint DOFs; greedy "
          f"placement of {args.actuators} {args.kind} actuators among {len(candidates)} "
          f"joints, first {args.count} modes, {args.modes} FE modes kept")  # fmt: skip
    print(f"  machine: {_machine()}")
    print(f"  wall time {wall:.1f} s (goal ≤ 120 s): modes + {len(candidates)} designs "
          f"{prepared:.1f} s, {evaluations:,} evaluations {wall - prepared:.1f} s "
          f"({1e3 * (wall - prepared) / evaluations:.2f} ms each)")  # fmt: skip
    print(f"  chosen (in order): {', '.join(chosen.nodes)}")
    print(f"  min damping {chosen.score:.4g}; per mode "
          f"{', '.join(f'{z:.4g}' for z in chosen.damping)}")  # fmt: skip
    print("  min damping after each step: "
          + ", ".join(f"{p.score:.3g}" for p in reversed(result)))  # fmt: skip
    print("  convergence in the modes kept (the chosen set scored again):")
    for modes in (args.modes, 2 * args.modes, 4 * args.modes):
        damping = _score_with(structure, chosen.nodes, args.kind, axis, args.count, modes)
        change = np.max(np.abs(damping / chosen.damping - 1.0))
        print(f"    {modes:4d} modes: min damping {damping.min():.6g} "
              f"(largest change per mode {change:.1e})")  # fmt: skip
    start = time.perf_counter()
    again = placement_study(
        structure, candidates, args.actuators, args.count, kind=args.kind, axis=axis,
        method="greedy", model="fe", modes=2 * args.modes,
    )[0]  # fmt: skip
    same = "the same set" if set(again.nodes) == set(chosen.nodes) else "another set"
    print(f"    greedy with {2 * args.modes} modes: {same} ({', '.join(again.nodes)}), min "
          f"damping {again.score:.6g}, {time.perf_counter() - start:.1f} s")  # fmt: skip
    modal = modal_placement(
        structure, chosen.nodes + tuple(c for c in candidates if c not in chosen.nodes),
        args.kind, args.count, args.modes, axis,
    )  # fmt: skip
    _baseline(modal, chosen.nodes)


SMALL_CASES = {
    "A": [f"N{bay}_{corner}" for bay in (2, 6, 10, 14, 18, 22) for corner in (0, 1)],
    "B": [f"N{bay}_{corner}" for bay in (4, 11, 18, 22) for corner in (0, 1, 2)],
}
"""Two lists of 12 minimast joints: corners 0 and 1 of every fourth bay; all three corners
of four bays."""


def small(args) -> None:
    structure = structure_preset("minimast")
    axis = (1.0, 0.0, 0.0) if args.kind == "moment" else None
    common = dict(kind=args.kind, axis=axis, model="fe", modes=args.modes)
    print(
        f"{structure.name}: greedy against exhaustive, {args.kind} actuators among 12 "
        f"joints, first {args.count} modes, {args.modes} FE modes kept (same evaluator)"
    )
    print("  case  k   sets g/e     time g/e         min damping g/e     gap   rank  joints g | e")
    for name, candidates in SMALL_CASES.items():
        for k in (3, 4):
            t_greedy, greedy = best_of(
                lambda c=candidates, k=k: placement_study(
                    structure, c, k, args.count, method="greedy", **common
                ),
                1,
            )
            t_all, everything = best_of(
                lambda c=candidates, k=k: placement_study(structure, c, k, args.count, **common), 1
            )
            g, best = greedy[0], everything[0]
            rank = 1 + next(i for i, p in enumerate(everything) if set(p.nodes) == set(g.nodes))
            sets = sum(len(candidates) - i for i in range(k))
            gap = max(0.0, best.score - g.score) / best.score  # ≤ 0: the same set, reordered
            print(
                f"  {name:>4} {k:2d} {sets:6d}/{len(everything):<4d} "
                f"{t_greedy:6.2f}/{t_all:<6.2f} s "
                f"{g.score:9.4g}/{best.score:<9.4g} {gap:6.1%} {rank:5d}  "
                f"{','.join(g.nodes)} | {','.join(best.nodes)}"
            )
    print(
        "  (g: greedy, e: exhaustive; gap = (e − g)/e; rank: the greedy's set among the "
        "exhaustive's)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actuators", type=int, default=8)
    parser.add_argument("--count", type=int, default=5, help="modes scored")
    parser.add_argument("--modes", type=int, default=20, help="FE modes kept")
    parser.add_argument("--kind", choices=("force", "moment"), default="moment")
    parser.add_argument("--small-only", action="store_true")
    args = parser.parse_args()
    if not args.small_only:
        at_size(args)
    for kind in ("moment", "force"):
        small(argparse.Namespace(**{**vars(args), "kind": kind}))


if __name__ == "__main__":
    main()
