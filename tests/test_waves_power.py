"""Power flow and absorbed power against a direct boundary-value solution (no wave basis).

The reference: a semi-infinite beam ``x > 0`` carrying ``w = A e^{ikx} + R e^{−ikx} + N e^{−kx}``
(time factor ``e^{iωt}``, ``k = (ω²ρA/EI)^¼``; the first term travels towards the junction at
x = 0), with the two boundary conditions of the junction and the controller written directly
on ``w(0), w'(0), w''(0), w'''(0)``. The power flowing in +x is ``½Re(Q ẇ̄ − M θ̇̄)`` with
``M = EI w''``, ``Q = EI w'''`` (the energy balance of ``EI w'''' + ρA ẅ = 0``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from waveabsorb.waves import (
    WaveMedium,
    absorbed_fraction,
    half_differentiator,
    hinf_design,
    power_optimal_gain,
    power_waves,
    reflection_coefficient,
    wave_basis,
)
from waveabsorb.waves.junction import guided_force_junction, passive_end, thesis_junction
from waveabsorb.waves.power import power_flow_w

EI = 71e9 * 8.46825e-12  # FSS beam, BEAM.M's E and I (N·m²)
RHO_A = 0.112014  # kg/m
MEDIUM = WaveMedium(EI, RHO_A)
OMEGA = np.array([0.3, 2.0, 40.0, 700.0, 9000.0])
SCALE = EI**0.75 * RHO_A**0.25  # N·m·s^½ (the natural unit of a moment-from-angle √s gain)


def derivatives(omega: float) -> tuple[float, np.ndarray]:
    """k and the matrix of [w, w', w'', w'''](0) for the waves [e^{ikx}, e^{−ikx}, e^{−kx}]."""
    k = (omega**2 * RHO_A / EI) ** 0.25
    exponents = np.array([1j * k, -1j * k, -k])
    return k, np.stack([exponents**n for n in range(4)])


def power_plus_x(omega: float, jet: np.ndarray) -> float:
    """½Re(Q ẇ̄ − M θ̇̄) for a field with derivatives ``jet = [w, w', w'', w''']`` at a point."""
    velocity, angular = 1j * omega * jet[0], 1j * omega * jet[1]
    moment, shear = EI * jet[2], EI * jet[3]
    return 0.5 * float(np.real(shear * np.conj(velocity) - moment * np.conj(angular)))


def direct_solution(omega: float, conditions) -> tuple[complex, float]:
    """Solve for (R, N) with A = 1; return R and the absorbed fraction of incident power.

    ``conditions(omega, d)`` returns two rows (on the 3 amplitudes) that must vanish, where
    ``d`` is the derivative matrix of :func:`derivatives`.
    """
    _, d = derivatives(omega)
    rows = np.asarray(conditions(omega, d), dtype=complex)
    r, n = np.linalg.solve(rows[:, 1:], -rows[:, 0])
    field = d @ np.array([1.0, r, n])
    incident = power_plus_x(omega, d[:, 0])
    assert incident < 0.0  # the incident wave flows towards the junction (−x)
    absorbed = -power_plus_x(omega, field)
    return r, absorbed / -incident


def pinned_moment(controller):
    """w(0) = 0; applied moment −EI w''(0) = −C(iω) θ(0)."""

    def conditions(omega, d):
        c = controller(np.array([1j * omega]))[0]
        return [d[0], EI * d[2] - c * d[1]]

    return conditions


def guided_force(controller):
    """w'(0) = 0; applied force EI w'''(0) = −C(iω) w(0)."""

    def conditions(omega, d):
        c = controller(np.array([1j * omega]))[0]
        return [d[1], EI * d[3] + c * d[0]]

    return conditions


@pytest.mark.parametrize("gain", [math.sqrt(2) / 9, math.sqrt(2) / 3, 1.0, math.sqrt(2), 5.0])
def test_half_differentiator_fraction_matches_direct_solution(gain):
    controller = half_differentiator(gain * SCALE)
    expected = [direct_solution(w, pinned_moment(controller))[1] for w in OMEGA]
    actual = absorbed_fraction(thesis_junction("angle"), MEDIUM, OMEGA, controller)
    np.testing.assert_allclose(actual, expected, rtol=1e-10, atol=1e-12)
    # ideal κ√s absorbs the same fraction at every frequency (MacMartin & Hall)
    np.testing.assert_allclose(actual, actual[0], rtol=1e-10)


def test_rational_controller_fraction_matches_direct_solution():
    """Eq. (2.67), scaled to κ_hinf√s at 1 rad/s; its fraction varies with frequency."""
    zeros = 10.0 ** np.array([-4.0, -2.0, 0.0, 2.0])
    poles = 10.0 ** np.array([-3.0, -1.0, 1.0, 3.0])

    def rational(s):
        s = np.asarray(s, dtype=complex)
        shape = np.prod(s[:, None] + zeros, axis=1) / np.prod(s[:, None] + poles, axis=1)
        return shape

    gain = math.sqrt(2) / 3 * SCALE / abs(rational(np.array([1j]))[0])

    def controller(s):
        return gain * rational(s)

    omega = np.geomspace(1e-3, 1e4, 15)
    expected = [direct_solution(w, pinned_moment(controller))[1] for w in omega]
    actual = absorbed_fraction(thesis_junction("angle"), MEDIUM, omega, controller)
    np.testing.assert_allclose(actual, expected, rtol=1e-9, atol=1e-12)
    assert np.ptp(actual) > 0.05


def test_thesis_and_power_optima():
    """H∞ gain absorbs 3/8; the power-optimal κ√s gain is 3× larger and absorbs 1/2."""
    design = hinf_design(thesis_junction("angle"), MEDIUM, OMEGA)
    kappa = design.coefficient[0, 0]
    fraction = absorbed_fraction(
        thesis_junction("angle"), MEDIUM, OMEGA, half_differentiator(kappa)
    )
    np.testing.assert_allclose(fraction, 3.0 / 8.0, atol=1e-7)
    optimum = power_optimal_gain(
        thesis_junction("angle"), MEDIUM, OMEGA, lambda s: np.sqrt(np.asarray(s, dtype=complex))
    )
    # brute force over the gain with the direct solution
    gains = np.geomspace(0.1, 10.0, 801) * SCALE
    direct = [direct_solution(50.0, pinned_moment(half_differentiator(g)))[1] for g in gains]
    best = gains[int(np.argmax(direct))]
    assert abs(optimum.kappa / best - 1.0) < 0.006  # grid spacing 0.58 %
    assert max(direct) - 1e-12 <= optimum.worst_fraction <= max(direct) + 1e-5
    at_optimum = direct_solution(50.0, pinned_moment(half_differentiator(optimum.kappa)))[1]
    assert optimum.worst_fraction == pytest.approx(at_optimum, abs=1e-12)
    assert optimum.worst_fraction == pytest.approx(0.5, abs=1e-12)
    assert optimum.kappa / kappa == pytest.approx(3.0, rel=1e-6)
    assert optimum.kappa == pytest.approx(math.sqrt(2) * SCALE, rel=1e-6)


def test_guided_dual_absorbs_three_eighths():
    design = hinf_design(guided_force_junction("displacement"), MEDIUM, OMEGA)
    kappa, alpha = design.coefficient[0, 0], design.exponent[0, 0]
    assert alpha == pytest.approx(1.5, abs=1e-6)

    def controller(s):
        return kappa * np.asarray(s, dtype=complex) ** 1.5

    expected = [direct_solution(w, guided_force(controller))[1] for w in OMEGA]
    np.testing.assert_allclose(expected, 3.0 / 8.0, atol=1e-7)
    actual = absorbed_fraction(guided_force_junction("displacement"), MEDIUM, OMEGA, controller)
    np.testing.assert_allclose(actual, expected, atol=1e-10)


PASSIVE = {
    "clamped": lambda omega, d: [d[0], d[1]],
    "pinned": lambda omega, d: [d[0], d[2]],
    "free": lambda omega, d: [d[2], d[3]],
    "guided": lambda omega, d: [d[1], d[3]],
}


@pytest.mark.parametrize("kind", list(PASSIVE))
def test_passive_ends_reflect_all_power(kind):
    r = reflection_coefficient(passive_end(kind), MEDIUM, OMEGA)
    np.testing.assert_allclose(np.abs(r), 1.0, rtol=1e-12)
    direct = [direct_solution(w, PASSIVE[kind])[0] for w in OMEGA]
    np.testing.assert_allclose(r, direct, rtol=1e-10)  # the phase too
    np.testing.assert_allclose(absorbed_fraction(passive_end(kind), MEDIUM, OMEGA), 0.0, atol=1e-12)


def test_power_waves_carry_the_power_of_the_field():
    rng = np.random.default_rng(7)
    for omega in OMEGA:
        k, d = derivatives(omega)
        amplitudes = rng.normal(size=3) + 1j * rng.normal(size=3)  # incident, reflected, near
        jet = d @ amplitudes
        y = np.array([1j * omega * jet[0], 1j * omega * jet[1], 0, 0], dtype=complex)
        y[2:] = MEDIUM.a_m2_per_s * jet[2:]  # (a/EI)M = a w'', (a/EI)Q = a w'''
        v = np.linalg.solve(wave_basis(1j * omega, MEDIUM)[0], y)
        alpha_in, nu_in, _, alpha_out = power_waves(omega, MEDIUM)[0] @ v
        assert abs(nu_in) < 1e-12 * np.max(np.abs(y[:2]))
        incident = power_plus_x(omega, d[:, 0] * amplitudes[0])
        reflected = power_plus_x(omega, d[:, 1] * amplitudes[1])
        assert abs(alpha_in) ** 2 == pytest.approx(-incident, rel=1e-10)
        assert abs(alpha_out) ** 2 == pytest.approx(reflected, rel=1e-10)
        assert power_flow_w(y, MEDIUM) == pytest.approx(power_plus_x(omega, jet), rel=1e-10)
        # the near field alone carries nothing
        assert abs(power_plus_x(omega, d[:, 2])) < 1e-12 * EI * k**3 * omega


def test_bad_frequency_grids():
    for bad in ([], [0.0, 1.0], [-1.0], [np.nan]):
        with pytest.raises(ValueError, match="omega_rad_s"):
            absorbed_fraction(thesis_junction(), MEDIUM, bad)
