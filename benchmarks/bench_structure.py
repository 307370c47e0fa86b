"""The 10-bay truss: exact response at 10,000 frequencies and its first 20 natural
frequencies, waveabsorb against the baselines a user would pick.

Run: ``python benchmarks/bench_structure.py``.

* Response. Baseline A: a Python loop over frequencies, each assembling the exact global
  dynamic stiffness (the same member matrices, one frequency at a time) and solving it
  with ``scipy.linalg.solve``. Baseline B: the FE model (4 elements per member, 420 DOFs),
  a sparse LU of K − ω²M per frequency (``scipy.sparse.linalg.splu``) — a different,
  approximate model, but what a user with an FE code would run. waveabsorb: all
  frequencies batched (member matrices of the distinct members only, one gather-reduce
  assembly, batched LAPACK solves).
* Natural frequencies. Baseline: ARPACK ``eigsh`` in shift-invert mode on FE meshes of 4
  and 16 elements per member (its error against the exact values is printed too).
  waveabsorb: Wittrick–Williams counting with vectorized bisection (none missed).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from _timing import best_of
from waveabsorb.structure.dofs import actuator_vectors
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.fe import assemble_frame
from waveabsorb.structure.presets import truss10

N_FREQ = 10_000
N_BASELINE = 500  # the loops are timed on a subset and scaled


def main() -> None:
    structure = truss10()
    frame = exact_frame(structure)
    b, c = actuator_vectors(structure, frame.joints, [a.node for a in structure.actuators])
    omega = np.linspace(5.0, 5000.0, N_FREQ)
    frame.frequency_response(omega[:10], b, c)  # warm-up (builds the assembly maps)
    t_ours, ours = best_of(lambda: frame.frequency_response(omega, b, c), 3)

    sub = omega[:: N_FREQ // N_BASELINE]

    def loop_exact():
        out = np.empty((sub.size, c.shape[1], b.shape[1]), dtype=complex)
        for i, w in enumerate(sub):
            d = frame.dynamic_stiffness(np.array([1j * w]))[0]
            out[i] = c.T @ scipy.linalg.solve(d, b)
        return out

    t_loop, loop = best_of(loop_exact, 1)
    t_loop *= N_FREQ / sub.size
    agree = np.max(np.abs(loop - ours[:: N_FREQ // N_BASELINE]) / np.abs(loop).max())

    fe = assemble_frame(structure)
    bf, cf = fe.joint_vector(b), fe.joint_vector(c)
    k, m = fe.stiffness, fe.mass

    def loop_fe():
        out = np.empty((sub.size, c.shape[1], b.shape[1]))
        for i, w in enumerate(sub):
            out[i] = cf.T @ scipy.sparse.linalg.splu((k - w * w * m).tocsc()).solve(bf)
        return out

    t_fe, _ = best_of(loop_fe, 1)
    t_fe *= N_FREQ / sub.size
    print(f"exact response, 10-bay truss, {N_FREQ} frequencies, 2 inputs × 2 outputs")
    print(f"  waveabsorb (batched)             {t_ours:8.3f} s")
    print(f"  loop + scipy.linalg.solve        {t_loop:8.3f} s   ratio {t_loop / t_ours:6.1f}×")
    print(f"  FE sparse LU per frequency       {t_fe:8.3f} s   ratio {t_fe / t_ours:6.1f}×")
    print(f"  loop vs batched: max relative difference {agree:.1e}")

    t_wwm, exact = best_of(lambda: natural_frequencies(frame, 20), 3)
    print("first 20 natural frequencies")
    print(f"  waveabsorb (Wittrick–Williams)   {t_wwm:8.3f} s")
    for elements in (4, 16):
        fe = assemble_frame(truss10(elements=elements))
        sigma = -1e-3 * exact[0] ** 2

        def arpack(fe=fe, sigma=sigma):
            values = scipy.sparse.linalg.eigsh(fe.stiffness, 20, fe.mass, sigma=sigma)[0]
            return np.sqrt(np.sort(values))

        t_eig, values = best_of(arpack, 3)
        error = np.max(np.abs(values / exact - 1.0))
        print(
            f"  FE eigsh, {elements:2d} el/member ({fe.n_dof:4d} DOFs)  {t_eig:8.3f} s   "
            f"ratio {t_eig / t_wwm:6.2f}×   max error {error:.1e}"
        )


if __name__ == "__main__":
    main()
