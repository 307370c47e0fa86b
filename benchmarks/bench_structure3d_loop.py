"""The exact and FE closed loops of a 100-bay space truss with 20 joint controllers.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_structure3d_loop.py [--elements E]``.

``truss3d(100)`` (900 members, 1,800 joint DOFs) with 20 controllers, each designed from its
own joint's scattering problem (:func:`~waveabsorb.structure.control.design_controllers`):
ten moment actuators about x on the longerons of every tenth bay and ten about y between
them (both bending twins of each pair damped). Not active struts: their joint design (rate
feedback of ~2e3 N·s/m each) drives the truss's first modes past critical damping, where
two poles meet on the real axis and a continuation from jωₙ cannot follow them (the FE
loop has them; measured with five struts). Printed side by side:

* one Newton step's d log det A at the 20 followed modes: the dense route (NumPy's LAPACK
  ``solve`` of A⁻¹A′, the strongest general baseline; what the loop does up to 300 DOFs)
  against the band LU with its derivative (:mod:`~waveabsorb.structure.band_loop`), with
  their agreement;
* the whole exact closed loop of the first 20 modes (continuation and Newton on the band);
* the FE closed loop (``--elements`` per member, the lowest 100, 200 and 400 FE modes kept,
  the rest as their static residual) and its damping against the exact model's, mode by
  mode. ``--exact FILE.npy`` saves the exact poles there, or reads them if it exists.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from _timing import best_of
from waveabsorb.structure import closed_loop as loop
from waveabsorb.structure import exact_loop as cl
from waveabsorb.structure.control import design_controllers
from waveabsorb.structure.description import Actuator
from waveabsorb.structure.exact import exact_frame
from waveabsorb.structure.exact_modes import natural_frequencies
from waveabsorb.structure.presets import truss3d

COUNT = 20


def twenty_controllers(structure):
    """The truss with 20 moment actuators spread along it (module docstring)."""
    x, y = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
    about_x = [Actuator(f"N{k}_0", f"N{k - 1}_0-N{k}_0", "moment", axis=x)
               for k in range(10, 101, 10)]  # fmt: skip
    about_y = [Actuator(f"N{k}_1", f"N{k - 1}_1-N{k}_1", "moment", axis=y)
               for k in range(5, 100, 10)]  # fmt: skip
    return replace(structure, actuators=tuple(about_x + about_y))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, default=4)
    parser.add_argument("--modes", default="100,200,400")
    parser.add_argument("--exact", default=None, help="the exact poles' .npy (saved or read)")
    args = parser.parse_args()
    structure = twenty_controllers(truss3d(100, elements=args.elements))
    start = time.perf_counter()
    omega = natural_frequencies(exact_frame(structure), COUNT)
    t_modes = time.perf_counter() - start
    band = (omega[0] / 3.0, omega[-1] * 3.0)
    controllers = design_controllers(structure, band, rational=True)
    frame, b, c, layout = cl.loop_layout(structure)
    print(f"truss3d-100 with {len(controllers)} controllers: {frame.n_dof} joint DOFs, loop "
          f"half-bandwidth {layout.bandwidth}; first {COUNT} exact modes {t_modes:.1f} s "
          f"({omega[0] / 2 / np.pi:.4f} … {omega[-1] / 2 / np.pi:.3f} Hz)")  # fmt: skip

    s = 1j * omega * (1 + 1e-6) - 1e-4 * omega  # a Newton step's points, off the roots
    h = cl._DIFFERENCE_STEP * np.abs(s)

    def dense():
        import waveabsorb.structure.exact as exact

        limit, exact.MAX_DOFS = exact.MAX_DOFS, 10**9  # the dense route, for the baseline
        try:
            return cl._dense_log_derivative(frame, controllers, b, c, s, h, 1.0)
        finally:
            exact.MAX_DOFS = limit

    cl._band_log_derivative(frame, controllers, layout, s[:1], h[:1], 1.0)  # compile (cached)
    t_band, d_band = best_of(lambda: cl._band_log_derivative(frame, controllers, layout, s, h,
                                                             1.0), 3)  # fmt: skip
    t_dense, d_dense = best_of(dense, 1)
    agree = np.max(np.abs(d_band - d_dense) / np.abs(d_dense))
    print(f"one Newton step, d log det A at {COUNT} modes: dense solve {t_dense:.2f} s, band LU "
          f"{t_band:.3f} s, ratio {t_dense / t_band:.0f}x, agreement {agree:.1e}")  # fmt: skip

    import pathlib

    start = time.perf_counter()
    if args.exact and pathlib.Path(args.exact).exists():
        poles = np.load(args.exact)
        print(f"exact poles read from {args.exact}")
    else:
        _, poles = cl.exact_closed_loop_poles(structure, controllers, COUNT)
        if args.exact:
            np.save(args.exact, poles)
    t_loop = time.perf_counter() - start
    exact_damping = -poles.real / np.abs(poles)
    print(f"exact closed loop, first {COUNT} modes: {t_loop:.1f} s; damping "
          f"{exact_damping.min():.3g} … {exact_damping.max():.3g}")  # fmt: skip
    for kept in (int(m) for m in args.modes.split(",")):
        start = time.perf_counter()
        eig, _ = loop.fe_closed_loop(structure, controllers, kept)
        t_fe = time.perf_counter() - start
        fe = loop.matched_poles(eig[eig.imag > 0], poles)
        fe_damping = -fe.real / np.abs(fe)
        error = np.abs(fe_damping / exact_damping - 1.0)
        print(f"FE loop, {args.elements} elements per member, {kept} modes kept: {t_fe:.1f} s; "
              f"damping vs exact: worst {error.max():.2%} (mode {int(error.argmax()) + 1}), "
              f"median {np.median(error):.2%}; frequency worst "
              f"{np.max(np.abs(np.abs(fe) / np.abs(poles) - 1)):.1e}")  # fmt: skip
    print("mode  f_exact_hz  zeta_exact  zeta_fe(last)")
    for k in range(COUNT):
        print(f"{k + 1:4d}  {abs(poles[k]) / 2 / np.pi:10.4f}  {exact_damping[k]:.4e}  "
              f"{fe_damping[k]:.4e}")  # fmt: skip


if __name__ == "__main__":
    main()
