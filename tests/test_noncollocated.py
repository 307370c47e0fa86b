"""The noncollocated junction against a direct boundary-value solution of the beam.

Reference (derived independently of :mod:`waveabsorb.waves`): the Euler–Bernoulli equation
``EI w'''' + ρA s² w = 0`` in the state ``Y = [ẇ, θ̇, (a/EI)M, (a/EI)Q]`` reads
``Y' = A Y`` with ``ẇ' = θ̇``, ``θ̇' = p y₃``, ``y₃' = y₄``, ``y₄' = −p y₁`` (``p = s/a``),
written out below by hand; the sensor station is reached by ``scipy.linalg.expm(A d)``.
At the root the boundary rows ``ẇ = 0`` and ``(a/EI)M = u`` and the prescribed incoming
amplitudes ``a`` (the first two coordinates of ``Y(0)`` in the wave basis of thesis eq.
2.25, typed in from the printed matrix) are four linear equations for ``Y(0)``: solved,
they give the outgoing amplitudes (``S``, ``B``) and the reading ``θ(d) = θ̇(d)/s``
(``T``, ``G``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from waveabsorb.config import default_beam
from waveabsorb.waves import WaveMedium, four_block, kappa_hinf, thesis_junction
from waveabsorb.waves.noncollocated import (
    FSS_SENSOR_OFFSET_M,
    check_offset,
    offset_analysis,
    offset_four_block,
)

BEAM = default_beam()
EI, RHO_A = BEAM.flexural_rigidity_n_m2, BEAM.linear_density_kg_m
A = math.sqrt(EI / RHO_A)
MEDIUM = WaveMedium(EI, RHO_A)
JUNCTION = thesis_junction("angle")
rng = np.random.default_rng(7)
S_POINTS = np.concatenate(
    [
        1j * np.geomspace(0.5, 3000.0, 12),
        rng.uniform(-50, 50, 12) + 1j * rng.uniform(1, 2000, 12),
        rng.uniform(0.1, 300, 6) - 1j * rng.uniform(1, 500, 6),
    ]
)


def direct(s: complex, d: float) -> tuple[np.ndarray, ...]:
    """S (2×2), B (2×1), T (1×2), G (1×1) of the root junction with the sensor at x = d."""
    p = s / A
    a_matrix = np.array([[0, 1, 0, 0], [0, 0, p, 0], [0, 0, 0, 1], [-p, 0, 0, 0]], dtype=complex)
    c = np.sqrt(p / 2)  # principal branch, as the wave basis' convention
    basis = (p / math.sqrt(2)) * np.array(
        [[1, 0, 1, 0], [c, c, -c, c], [0, 1, 0, -1], [-c, c, c, c]], dtype=complex
    )
    to_waves = np.linalg.inv(basis)
    rows = np.vstack([[1, 0, 0, 0], [0, 0, 1, 0], to_waves[:2]])  # ẇ, (a/EI)M, a1, a2
    carry = expm(a_matrix * d)
    out = []
    for rhs in ([0, 0, 1, 0], [0, 0, 0, 1], [0, 1, 0, 0]):  # a = e1, a = e2, u = 1
        y0 = np.linalg.solve(rows, np.array(rhs, dtype=complex))
        out.append((to_waves[2:] @ y0, (carry @ y0)[1] / s))
    s_mat = np.column_stack([out[0][0], out[1][0]])
    b_mat = out[2][0][:, None]
    t_mat = np.array([[out[0][1], out[1][1]]])
    return s_mat, b_mat, t_mat, np.array([[out[2][1]]])


@pytest.mark.parametrize("offset", [FSS_SENSOR_OFFSET_M, 0.02, 0.0635])
def test_four_blocks_match_a_direct_boundary_value_solution(offset):
    blocks = offset_four_block(JUNCTION, S_POINTS, MEDIUM, offset)
    for i, s in enumerate(S_POINTS):
        ref = direct(complex(s), offset)
        for got, want in zip((blocks.S, blocks.B, blocks.T, blocks.G), ref, strict=True):
            scale = np.max(np.abs(want))
            np.testing.assert_allclose(got[i], want, rtol=0, atol=1e-9 * scale)


def test_offset_to_zero_is_the_collocated_junction():
    collocated = four_block(JUNCTION, S_POINTS, MEDIUM)
    for offset in (0.0, 1e-13):
        blocks = offset_four_block(JUNCTION, S_POINTS, MEDIUM, offset)
        for name in ("S", "B", "T", "G"):
            got, want = getattr(blocks, name), getattr(collocated, name)
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)


def test_collocated_design_turns_active_where_the_offset_phase_is_large():
    omega = 2 * np.pi * np.geomspace(1.0, 2000.0, 300)
    kappa = kappa_hinf(BEAM)
    result = offset_analysis(JUNCTION, MEDIUM, kappa, FSS_SENSOR_OFFSET_M, omega)
    # collocated, κ√s absorbs the same fraction at every frequency (the junction has no
    # length scale: r depends on ω only through p, which κ√s matches), and less than all
    r0 = np.abs(result.reflection_collocated)
    np.testing.assert_allclose(r0, r0[0], rtol=1e-9)
    assert 0.0 < r0[0] < 1.0
    f = result.active_frequency_hz
    assert f is not None and 50.0 < f < 2000.0  # above the 100 Hz loop's Nyquist
    below = omega / (2 * np.pi) < 0.99 * f
    assert np.all(np.abs(result.reflection_offset[below]) < 1.0)
    assert np.abs(result.reflection_offset[-1]) > 1.0
    # at the crossing the junction neither absorbs nor adds: |r| = 1 by construction
    from waveabsorb.waves.power import half_differentiator, reflection_coefficient

    r = reflection_coefficient(JUNCTION, MEDIUM, 2 * np.pi * f, half_differentiator(kappa),
                               offset_m=FSS_SENSOR_OFFSET_M)  # fmt: skip
    assert abs(abs(r[0]) - 1.0) < 1e-8
    # the sensor's phase lag grows with k·d = √(ω/a)·d from zero
    assert abs(result.sensor_phase_deg[0]) < 5.0
    assert result.phase_at_active_deg < -45.0


@pytest.mark.parametrize("offset", [-0.01, math.nan, "0.01", 0.07])
def test_bad_offsets(offset):
    with pytest.raises(ValueError, match="sensor_offset_m"):
        check_offset(offset, 0.0635)
