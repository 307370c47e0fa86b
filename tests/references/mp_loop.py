"""Extended-precision (mpmath) reference for the closed-loop poles of the sampled loop
M = −C(z)·θ around a modal plant, derived from the characteristic equation rather than
from a closed-loop state matrix.

The package assembles the closed-loop state matrix (``loop.assembly.feedback``) and takes
its eigenvalues. This reference shares none of that: it never forms a closed-loop matrix.
Each mode's discrete transfer function ``nᵢ(z)/dᵢ(z)`` comes straight from the modal data
(ω, ζ, b·c), the plant is their sum ``P = num_P/den_P`` with ``den_P = Π dᵢ`` and
``num_P = Σ nᵢ Π_{j≠i} dⱼ``, the controller is ``C = gain·Π(z − zᵢ)/Π(z − pᵢ)``, and the
closed-loop poles are the roots of

    den_C(z)·den_P(z) + num_C(z)·num_P(z) = 0,          i.e. 1 + C(z)·P(z) = 0.

* ZOH: Φ, Γ of each mode from one Van Loan matrix exponential in mpmath; then
  ``nᵢ(z) = c·adj(zI − Φ)·Γ`` (degree 1) and ``dᵢ(z) = z² − tr Φ·z + det Φ``.
* Tustin: ``s = (2/T)(z − 1)/(z + 1)`` substituted into ``b·c/(s² + 2ζωs + ω²)``, giving
  ``nᵢ = b·c·(z + 1)²`` and ``dᵢ = (2/T)²(z − 1)² + 2ζω(2/T)(z² − 1) + ω²(z + 1)²`` — no
  state space at all.

Polynomials are the textbook trap in double precision (BEAM.M's ``parallel``/``feedback``
route loses these very poles; see ``test_polynomial_route_fails_where_state_space_does_not``):
a degree-40 polynomial whose roots include the clustered √s-approximation roots near z = 1
and 16 lightly damped modes near |z| = 1 has roots far more sensitive than its coefficients.
They are acceptable here only because everything — products, sums, and the roots — is done
in mpmath at :data:`DPS` = 60 digits, with :func:`mpmath.polyroots` given extra working
precision (:data:`EXTRAPREC` bits). The sensitivity is real: on the 16-mode loops of the
tests, the same polynomial formed and solved at 30 digits is off by 1.5e-14 (ZOH, 400 Hz)
and by 3e-2 (Tustin, 100 Hz, where the frequency-warped high modes and the (z + 1)² numerator
factors crowd z = −1) relative to a 120-digit solve; at 60 digits the roots agree with a
90-digit solve to 4e-45 (ZOH) and 4e-29 (Tustin) relative. ``python -m
tests.references.mp_loop`` repeats that check.

Count: the characteristic polynomial has degree exactly 2·n_modes + controller order.
Nothing is ever cancelled: common factors of numerator and denominator (a mode with
b·c = 0, a controller zero on a plant pole) are kept as factors of the polynomial, so they
stay among the roots, exactly as uncontrollable or unobservable modes stay eigenvalues of a
closed-loop state matrix. Its leading coefficient is ``Π lead(dᵢ)`` for ZOH (strictly proper
plant) and ``Π lead(dᵢ)·(1 + D_c·D_p)`` for Tustin, nonzero whenever the loop is well posed;
:func:`closed_loop_poles` checks both the degree and that coefficient.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np

DPS = 60
"""Working precision (decimal digits) of the whole reference."""
EXTRAPREC = 200
"""Extra bits :func:`mpmath.polyroots` works with beyond :data:`DPS`."""
MAXSTEPS = 400
"""Durand–Kerner iterations allowed before :func:`mpmath.polyroots` gives up (it raises)."""


# Polynomials are lists of mpmath numbers, highest degree first (mpmath.polyroots' order).


def _poly_mul(p, q):
    out = [mp.mpf(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def _poly_add(p, q):
    n = max(len(p), len(q))
    p = [mp.mpf(0)] * (n - len(p)) + list(p)
    q = [mp.mpf(0)] * (n - len(q)) + list(q)
    return [a + b for a, b in zip(p, q, strict=True)]


def _poly_from_roots(roots):
    """Monic Π(z − rᵢ), real coefficients (the roots come in conjugate pairs)."""
    coeffs = [mp.mpc(1)]
    for r in roots:
        coeffs = _poly_mul(coeffs, [mp.mpc(1), -mp.mpc(r)])
    return [mp.re(c) for c in coeffs]


def _mode_zoh(w, z, bi, ci, dt):
    """Van Loan: expm([[A T, B T], [0, 0]]) = [[Φ, Γ], [0, 1]]; then c·adj(zI − Φ)·Γ / det."""
    aug = mp.matrix([[0, dt, 0], [-(w**2) * dt, -2 * z * w * dt, bi * dt], [0, 0, 0]])
    e = mp.expm(aug)
    p11, p12, p21, p22 = e[0, 0], e[0, 1], e[1, 0], e[1, 1]
    g1, g2 = e[0, 2], e[1, 2]
    # Output c·η: c·[z − p22, p12]·Γ.
    num = [ci * g1, ci * (p12 * g2 - p22 * g1)]
    den = [mp.mpf(1), -(p11 + p22), p11 * p22 - p12 * p21]
    return num, den


def _mode_tustin(w, z, bi, ci, dt):
    """b·c/(s² + 2ζωs + ω²) at s = (2/T)(z − 1)/(z + 1), multiplied through by (z + 1)²."""
    k = 2 / dt
    zm1_sq, zp1_sq, zsq_m1 = [1, -2, 1], [1, 2, 1], [1, 0, -1]
    den = [
        k**2 * a + 2 * z * w * k * b + w**2 * c
        for a, b, c in zip(zm1_sq, zsq_m1, zp1_sq, strict=True)
    ]
    num = [bi * ci * c for c in zp1_sq]
    return [mp.mpf(c) for c in num], [mp.mpf(c) for c in den]


def plant_polynomials(plant, dt, method="zoh"):
    """``(num_P, den_P)`` of the sensor transfer function θ/M of a ModalPlant, sampled.

    ``den_P = Π dᵢ`` (degree 2·n_modes) and ``num_P = Σ nᵢ Π_{j≠i} dⱼ``, no cancellation.
    Call inside ``mp.workdps(DPS)``.
    """
    mode = {"zoh": _mode_zoh, "tustin": _mode_tustin}[method]
    dt = mp.mpf(dt)
    modes = [
        mode(mp.mpf(w), mp.mpf(z), mp.mpf(bi), mp.mpf(ci), dt)
        for w, z, bi, ci in zip(
            plant.natural_frequencies_rad_s,
            plant.damping_ratios,
            plant.modal_input[:, 0],
            plant.modal_output[0],
            strict=True,
        )
    ]
    num, den = [mp.mpf(0)], [mp.mpf(1)]
    for n_i, d_i in modes:
        # num/den + n_i/d_i = (num·d_i + n_i·den)/(den·d_i)
        num = _poly_add(_poly_mul(num, d_i), _poly_mul(n_i, den))
        den = _poly_mul(den, d_i)
    return num, den


def matched_controller(zeros, poles, gain, dt):
    """Matched pole–zero in mpmath: roots e^{rT}, excess zeros at −1, DC gain matched."""
    with mp.workdps(DPS):
        return _matched(zeros, poles, gain, dt)


def _matched(zeros, poles, gain, dt):
    dt = mp.mpf(dt)
    zd = [mp.exp(mp.mpc(complex(r)) * dt) for r in zeros]
    pd = [mp.exp(mp.mpc(complex(r)) * dt) for r in poles]
    zd += [mp.mpf(-1)] * (len(poles) - len(zeros))
    dc_c = mp.mpf(gain)
    for r in zeros:
        dc_c *= -mp.mpc(complex(r))
    for r in poles:
        dc_c /= -mp.mpc(complex(r))
    dc_d = mp.mpf(1)
    for r in zd:
        dc_d *= 1 - r
    for r in pd:
        dc_d /= 1 - r
    return zd, pd, dc_c / dc_d


def characteristic_polynomial(plant, controller_roots, dt, method="zoh"):
    """``den_C·den_P + num_C·num_P`` (highest degree first); call inside ``mp.workdps``."""
    zeros, poles, gain = controller_roots
    if len(zeros) > len(poles):
        raise ValueError("improper controller: more zeros than poles")
    num_p, den_p = plant_polynomials(plant, dt, method)
    den_c = _poly_from_roots(poles)
    num_c = [mp.re(mp.mpc(gain)) * c for c in _poly_from_roots(zeros)]
    return _poly_add(_poly_mul(den_c, den_p), _poly_mul(num_c, num_p))


def _roots(plant, controller_roots, dt, method, extraprec):
    """The closed-loop poles as mpmath numbers at the current working precision."""
    coeffs = characteristic_polynomial(plant, controller_roots, dt, method)
    expected = 2 * len(plant.natural_frequencies_rad_s) + len(controller_roots[1])
    if len(coeffs) - 1 != expected:
        raise AssertionError(f"degree {len(coeffs) - 1}, expected {expected}")
    scale = max(abs(c) for c in coeffs)
    if abs(coeffs[0]) < mp.mpf(10) ** (-mp.mp.dps // 2) * scale:
        raise ValueError("ill-posed loop: the leading coefficient (1 + D_c·D_p) vanishes")
    # Raises mpmath.NoConvergence rather than return unconverged roots.
    return mp.polyroots(coeffs, maxsteps=MAXSTEPS, extraprec=extraprec)


def closed_loop_poles(plant, controller_roots, dt, method="zoh") -> np.ndarray:
    """Closed-loop poles (z) of M = −Cθ: roots of 1 + C(z)·P(z) = 0 in mpmath.

    ``plant``: a ModalPlant (its modal data only); ``controller_roots``: (zeros_z, poles_z,
    gain) in the z-plane, e.g. from :func:`matched_controller`. Returns all
    2·n_modes + controller order poles.
    """
    with mp.workdps(DPS):
        roots = _roots(plant, controller_roots, dt, method, EXTRAPREC)
        return np.array([complex(r) for r in roots])


def _precision_check(fine_dps: int = 90, fine_extraprec: int = 400) -> None:
    """Roots at DPS against roots at ``fine_dps`` digits, compared in mpmath, on the
    16-mode loops the tests use (ZOH at 400 Hz, Tustin at 100 Hz)."""
    from waveabsorb.config import default_beam
    from waveabsorb.loop.setup import LoopSettings, build_loop

    beam = default_beam()
    for dt, method in ((1 / 400, "zoh"), (0.01, "tustin")):
        setup = build_loop(beam, LoopSettings(dt=dt, modes=16, plant_discretization=method))
        law = setup.law.rational
        plant = setup.plant.continuous
        runs = []
        for dps, extra in ((DPS, EXTRAPREC), (fine_dps, fine_extraprec)):
            with mp.workdps(dps):
                controller = _matched(law.zeros, law.poles, law.gain, dt)
                runs.append(_roots(plant, controller, dt, method, extra))
        base, fine = runs
        with mp.workdps(fine_dps):
            worst = max(min(abs(q - p) for q in fine) / abs(p) for p in base)
            gap = min(abs(p - q) / abs(p) for i, p in enumerate(fine) for q in fine[:i])
        print(
            f"{method} dt={dt}: {len(base)} poles, max relative change "
            f"{mp.nstr(worst, 3)}, closest pair {mp.nstr(gap, 3)} apart"
        )


if __name__ == "__main__":
    _precision_check()
