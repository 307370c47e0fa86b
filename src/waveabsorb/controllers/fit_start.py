"""Starting points of the rational fit (:mod:`waveabsorb.controllers.fit`): vector fitting,
and the section parameters of a set of roots."""

from __future__ import annotations

import numpy as np

DAMPING_BOUNDS = (0.05, 20.0)
"""ζ of a fitted zero section (:data:`waveabsorb.controllers.fit.DAMPING_BOUNDS`, defined here
so both modules read one value)."""


def vector_fit(s: np.ndarray, f: np.ndarray, order: int, iterations: int = 12):
    """Poles and zeros of a biproper fit by vector fitting (Gustavsen & Semlyen 1999).

    Pole–residue form ``f ≈ d + Σ rₙ/(s − aₙ)``; the poles are relocated by the weighted
    linear least squares of ``σ f ≈ (d + Σ rₙ/(s − aₙ))`` with ``σ = 1 + Σ r̃ₙ/(s − aₙ)``,
    the new poles the zeros of σ (eigenvalues of ``A − b r̃ᵀ``), unstable ones reflected.
    Real basis for conjugate pairs; no polynomial is formed. Only a start for the
    factored least squares (which enforces the bounds); ``None`` if it breaks down.
    """
    imag = np.geomspace(abs(s[0]), abs(s[-1]), max(order // 2, 1))
    poles = list(np.concatenate([-imag / 100 + 1j * imag, -imag / 100 - 1j * imag]))[
        : 2 * (order // 2)
    ]
    if order % 2:
        poles.append(-float(np.sqrt(abs(s[0]) * abs(s[-1]))))
    poles = np.array(poles, dtype=complex)

    def basis(a: np.ndarray):
        columns, blocks = [], []
        done = np.zeros(a.size, bool)
        for i, p in enumerate(a):
            if done[i]:
                continue
            if abs(p.imag) > 0:
                j = int(
                    np.argmin(
                        np.abs(a - np.conj(p)) + done * 1e300 + (np.arange(a.size) == i) * 1e300
                    )
                )
                done[[i, j]] = True
                p = complex(p.real, abs(p.imag))
                columns += [
                    1 / (s - p) + 1 / (s - np.conj(p)),
                    1j / (s - p) - 1j / (s - np.conj(p)),
                ]
                blocks.append(p)
            else:
                done[i] = True
                columns.append(1 / (s - p.real))
                blocks.append(p.real)
        return np.stack(columns, axis=1), blocks

    def state(blocks):
        n = sum(2 if isinstance(p, complex) else 1 for p in blocks)
        a, b, k = np.zeros((n, n)), np.zeros(n), 0
        for p in blocks:
            if isinstance(p, complex):
                a[k : k + 2, k : k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
                b[k : k + 2] = [2.0, 0.0]
                k += 2
            else:
                a[k, k], b[k] = p, 1.0
                k += 1
        return a, b

    try:
        for _ in range(iterations):
            phi, blocks = basis(poles)
            n = phi.shape[1]
            lhs = np.concatenate([phi, np.ones((s.size, 1)), -f[:, None] * phi], axis=1)
            lhs = lhs / np.abs(f)[:, None]  # relative error
            rhs = f / np.abs(f)
            sol = np.linalg.lstsq(
                np.concatenate([lhs.real, lhs.imag]),
                np.concatenate([rhs.real, rhs.imag]),
                rcond=None,
            )[0]
            a, b = state(blocks)
            new = np.linalg.eigvals(a - np.outer(b, sol[n + 1 :]))
            poles = np.where(new.real > 0, -np.conj(new), new)
        phi, blocks = basis(poles)
        n = phi.shape[1]
        lhs = np.concatenate([phi, np.ones((s.size, 1))], axis=1) / np.abs(f)[:, None]
        rhs = f / np.abs(f)
        sol = np.linalg.lstsq(
            np.concatenate([lhs.real, lhs.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None
        )[0]
        a, b = state(blocks)
        d = sol[n]
        if d == 0 or not np.isfinite(d):
            return None
        zeros = np.linalg.eigvals(a - np.outer(b, sol[:n]) / d)
    except np.linalg.LinAlgError:
        return None
    return np.linalg.eigvals(a), zeros


def section_start(roots: np.ndarray, degrees: list[int], low: float, high: float) -> np.ndarray:
    """Section parameters of given roots (reflected into the LHP, clipped to the bounds)."""
    r = np.where(roots.real > 0, -np.conj(roots), roots)
    r = np.where(r.real == 0, r - 1e-3 * np.abs(r) - 1e-9, r)
    pairs = sorted([x for x in r if x.imag > 0], key=abs)
    reals = sorted([x.real for x in r if x.imag == 0 or abs(x.imag) < 1e-12 * abs(x)], key=abs)
    x = []
    for degree in degrees:
        if degree == 2 and pairs:
            p = pairs.pop(0)
            w, zeta = abs(p), -p.real / abs(p)
        elif degree == 2 and len(reals) >= 2:
            a, b = -reals.pop(0), -reals.pop(0)
            w, zeta = np.sqrt(a * b), (a + b) / (2 * np.sqrt(a * b))
        elif degree == 2:
            w, zeta = (abs(pairs.pop(0)) if pairs else -reals.pop(0)), 1.0
        else:
            w = -reals.pop(0) if reals else abs(pairs.pop(0))
            zeta = None
        w = float(np.clip(w, low * 1.01, high / 1.01))
        x.append(np.log(w))
        if zeta is not None:
            x.append(
                np.log(float(np.clip(zeta, DAMPING_BOUNDS[0] * 1.01, DAMPING_BOUNDS[1] / 1.01)))
            )
    return np.array(x)
