"""Extended-precision (mpmath) references for closed-loop tests, built independently of the
package's realizations: unscaled modal blocks [η, η̇], Van Loan ZOH or Tustin in mpmath,
the controller from its continuous roots by matched pole–zero in mpmath, realized in
controllable canonical form (harmless at 40 digits)."""

from __future__ import annotations

import mpmath as mp
import numpy as np

DPS = 30


def _plant_blocks(omega, zeta, b, c, dt, method):
    blocks = []
    for w, z, bi, ci in zip(omega, zeta, b, c, strict=True):
        w, z, bi, ci = mp.mpf(w), mp.mpf(z), mp.mpf(bi), mp.mpf(ci)
        a = mp.matrix([[0, 1], [-(w**2), -2 * z * w]])
        bb = mp.matrix([[0], [bi]])
        cc = mp.matrix([[ci, 0]])
        if method == "zoh":
            aug = mp.zeros(3, 3)
            for i in range(2):
                for j in range(2):
                    aug[i, j] = a[i, j] * dt
                aug[i, 2] = bb[i, 0] * dt
            e = mp.expm(aug)
            ad = mp.matrix([[e[0, 0], e[0, 1]], [e[1, 0], e[1, 1]]])
            bd = mp.matrix([[e[0, 2]], [e[1, 2]]])
            blocks.append((ad, bd, cc, mp.mpf(0)))
        else:
            h = dt / 2
            left = mp.inverse(mp.eye(2) - h * a)
            ad = left * (mp.eye(2) + h * a)
            bd = 2 * h * left * bb
            cd = cc * left
            dd = (h * cc * left * bb)[0, 0]
            blocks.append((ad, bd, cd, dd))
    return blocks


def matched_controller(zeros, poles, gain, dt):
    """Matched pole–zero in mpmath: roots e^{rT}, excess zeros at −1, DC gain matched."""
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


def _poly(roots):
    coeffs = [mp.mpc(1)]
    for r in roots:
        coeffs = [a - r * b for a, b in zip([*coeffs, 0], [0, *coeffs], strict=True)]
    return [mp.re(x) for x in coeffs]


def _companion(zeros, poles, gain):
    """Controllable canonical (A, B, C, D) of gain·Π(z − zᵢ)/Π(z − pᵢ), equal degrees or less."""
    n = len(poles)
    den = _poly(poles)  # monic, len n+1
    num = [mp.mpf(0)] * (n - len(zeros)) + [gain * c for c in _poly(zeros)]
    d = num[0]
    rem = [num[k] - d * den[k] for k in range(n + 1)][1:]  # degree n-1 .. 0
    a = mp.zeros(n, n)
    for j in range(n):
        a[0, j] = -den[j + 1]
    for i in range(1, n):
        a[i, i - 1] = 1
    b = mp.zeros(n, 1)
    b[0, 0] = 1
    c = mp.matrix([rem])
    return a, b, c, mp.re(d)


def closed_loop_poles(plant, controller_roots, dt, method="zoh") -> np.ndarray:
    """Closed-loop poles (z) of M = −Cθ: plant from a ModalPlant's modal data, controller
    as (zeros_z, poles_z, gain) in the z-plane."""
    mp.mp.dps = DPS
    dt = mp.mpf(dt)
    blocks = _plant_blocks(
        plant.natural_frequencies_rad_s,
        plant.damping_ratios,
        plant.modal_input[:, 0],
        plant.modal_output[0],
        dt,
        method,
    )
    n = 2 * len(blocks)
    ap, bp, cp = mp.zeros(n, n), mp.zeros(n, 1), mp.zeros(1, n)
    dp = mp.mpf(0)
    for k, (ad, bd, cd, dd) in enumerate(blocks):
        for i in range(2):
            for j in range(2):
                ap[2 * k + i, 2 * k + j] = ad[i, j]
            bp[2 * k + i, 0] = bd[i, 0]
            cp[0, 2 * k + i] = cd[0, i]
        dp += dd
    ac, bc, cc, dc = _companion(*controller_roots)
    m = ac.rows
    loop = 1 + dc * dp
    # u = −(dc (cp x + dp u) + cc xc)  →  u = −(dc cp x + cc xc)/loop
    kx = -(dc / loop) * cp
    kc = -(1 / loop) * cc
    a = mp.zeros(n + m, n + m)
    top_left = ap + bp * kx
    top_right = bp * kc
    y_x = cp + dp * kx
    y_c = dp * kc
    bottom_left = bc * y_x
    bottom_right = ac + bc * y_c
    for i in range(n):
        for j in range(n):
            a[i, j] = top_left[i, j]
        for j in range(m):
            a[i, n + j] = top_right[i, j]
    for i in range(m):
        for j in range(n):
            a[n + i, j] = bottom_left[i, j]
        for j in range(m):
            a[n + i, n + j] = bottom_right[i, j]
    eigenvalues = mp.eig(a, left=False, right=False)
    return np.array([complex(e) for e in eigenvalues])
