"""The numerical H∞ design, the other junctions, propagation at high |s|, and bad input."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy.linalg import expm

from tests.test_waves_symbolic import CASES, evaluate, symbolic_four_block
from waveabsorb.config import default_beam
from waveabsorb.waves import (
    WaveMedium,
    four_block,
    hinf_design,
    kappa_hinf,
    propagation_matrix,
    segment_scattering,
    state_matrix,
    wave_basis,
)
from waveabsorb.waves.basis import check_s
from waveabsorb.waves.junction import (
    Junction,
    end_junction,
    free_moment_junction,
    free_two_input_junction,
    guided_force_junction,
    root_junction,
    thesis_junction,
)

BEAM = default_beam()
EI = 71e9 * 8.46825e-12  # BEAM.M: E = 71e9 Pa, I = 8.46825e-12 m⁴
RHO_A = 0.112014  # BEAM.M: m = .112014 kg/m
MEDIUM = WaveMedium(EI, RHO_A)
A = math.sqrt(EI / RHO_A)
OMEGA = np.array([0.2, 3.0, 50.0, 800.0, 2.0e4])


def test_thesis_design_lands_on_x_half():
    start = 2.0 - 1.5j  # in the rescaled units of the search; the optimum is 1/2·(…)
    design = hinf_design(thesis_junction(), MEDIUM, OMEGA, start=start, continuation=False)
    assert np.all(design.sigma_open > 0.99)  # the start (and open loop) is far from optimal
    np.testing.assert_allclose(design.loop_gain[:, 0, 0], 0.5, atol=1e-6)
    np.testing.assert_allclose(design.sigma, 1.0 / math.sqrt(2.0), atol=1e-6)
    s = 1j * OMEGA
    # eq. (2.63) H = (1/2√2)(a/s)^½ and (2.64) K = (2/3√2)(a/s)^½
    np.testing.assert_allclose(design.h[:, 0, 0], np.sqrt(A / s) / (2 * math.sqrt(2)), rtol=2e-6)
    np.testing.assert_allclose(
        design.k[:, 0, 0], 2 * np.sqrt(A / s) / (3 * math.sqrt(2)), rtol=2e-6
    )
    # eq. (2.66) C(s) = κ√s, κ = (√2/3)(EI)^¾(ρA)^¼ (= 0.186209 N·m·s^½/rad for the FSS beam)
    kappa = math.sqrt(2.0) / 3.0 * EI**0.75 * RHO_A**0.25
    np.testing.assert_allclose(design.controller[:, 0, 0], kappa * np.sqrt(s), rtol=2e-6)
    assert design.exponent[0, 0] == pytest.approx(0.5, abs=1e-6)
    assert design.coefficient[0, 0] == pytest.approx(kappa, rel=1e-6)
    assert kappa_hinf(BEAM) == pytest.approx(kappa, rel=1e-14)


def test_angle_sensor_gives_the_same_physical_controller():
    rate = hinf_design(thesis_junction(), MEDIUM, OMEGA)
    angle = hinf_design(thesis_junction("angle"), MEDIUM, OMEGA)
    np.testing.assert_allclose(angle.controller, rate.controller, rtol=1e-6)
    np.testing.assert_allclose(angle.k, rate.k * (1j * OMEGA)[:, None, None], rtol=1e-6)


@pytest.mark.parametrize("name", ["thesis", "guided", "free-moment"])
def test_single_input_optimum_against_brute_force(name):
    """Dense scan of H over the symbolic four-block form (this file's own projection rule)."""
    junction, rows, actuated, sensors, integrated = CASES[name]
    omega = 7.0
    design = hinf_design(junction, MEDIUM, [omega])
    s_mat, b_mat, t_mat, _ = (
        evaluate(m, np.array([1j * omega]))[0]
        for m in symbolic_four_block(rows, actuated, sensors, integrated)
    )
    q = b_mat / np.linalg.norm(b_mat)  # unit vector spanning range(B)
    a0, bq = q.conj().T @ s_mat, (q.conj().T @ b_mat)[0, 0]
    scale = abs(bq) * np.linalg.norm(t_mat)
    grid = np.linspace(-3.0, 3.0, 1201)
    h = (grid[:, None] + 1j * grid[None, :]).ravel() / scale
    values = np.linalg.norm(a0[None, 0, :] + bq * h[:, None] * t_mat[None, 0, :], axis=1)
    best = int(np.argmin(values))
    assert design.sigma[0] <= values[best] + 1e-12
    assert design.sigma[0] == pytest.approx(values[best], abs=1e-5)
    assert abs(design.h[0, 0, 0] - h[best]) * scale < 2 * (grid[1] - grid[0])


def test_dual_and_free_end_designs():
    guided = hinf_design(guided_force_junction(), MEDIUM, OMEGA)
    np.testing.assert_allclose(guided.sigma, 1 / math.sqrt(2), atol=1e-6)
    np.testing.assert_allclose(guided.loop_gain[:, 0, 0], 0.5, atol=1e-6)
    # F = −κ_F s^(3/2) w with κ_F = (√2/3)(EI)^¼(ρA)^¾ (the dual of eq. 2.66)
    assert guided.exponent[0, 0] == pytest.approx(1.5, abs=1e-6)
    assert guided.coefficient[0, 0] == pytest.approx(
        math.sqrt(2) / 3 * EI**0.25 * RHO_A**0.75, rel=1e-6
    )
    free = hinf_design(free_moment_junction(), MEDIUM, OMEGA)
    np.testing.assert_allclose(free.sigma, 1 / math.sqrt(2), atol=1e-6)
    np.testing.assert_allclose(free.loop_gain[:, 0, 0], 1.5, atol=1e-6)
    assert free.coefficient[0, 0] == pytest.approx(
        3 / math.sqrt(2) * EI**0.75 * RHO_A**0.25, rel=1e-6
    )


def test_two_input_free_end_is_the_semi_infinite_beam_impedance():
    """σ̄ → 0, and C is the end impedance of a beam continuing to −∞ (direct calculation).

    With nothing reflected the field on x > 0 is the incoming waves alone, ``e^{ikx}`` and
    ``e^{kx}``; the controller must relate the end forces to the end motion of exactly that
    field, which is what a continuation of the beam into x < 0 would do.
    """
    design = hinf_design(free_two_input_junction(), MEDIUM, OMEGA)
    assert np.all(design.sigma < 1e-9)
    assert np.all(design.sigma_open > 2.0)  # 1 + √2 in the thesis' (non-power) basis
    for i, omega in enumerate(OMEGA):
        k = (omega**2 * RHO_A / EI) ** 0.25
        # incoming waves only: w = A e^{ikx} + N e^{kx}; columns (A, N)
        exponents = np.array([1j * k, k])
        jet = np.stack([exponents**n for n in range(4)])
        applied = np.stack([-EI * jet[2], EI * jet[3]])  # moment −M(0), force +Q(0)
        sensed = np.stack([jet[1], jet[0]])  # θ(0), w(0)
        impedance = -applied @ np.linalg.inv(sensed)  # f_applied = −C [θ, w]
        np.testing.assert_allclose(design.controller[i], impedance, rtol=1e-6)


def test_segment_scattering_is_finite_and_exact_at_high_frequency():
    omega = np.geomspace(1.0, 1.0e6, 13)
    s = np.concatenate([1j * omega, omega * np.exp(0.4j), omega * np.exp(-1.5j)])
    phi = segment_scattering(s, 100.0, MEDIUM)
    assert np.all(np.isfinite(phi))
    assert np.max(np.abs(phi)) <= 1.0 + 1e-12
    mpmath.mp.dps = 40
    for index in (0, 6, 12, 20, 38):
        c = mpmath.sqrt(mpmath.mpc(s[index]) / A / 2)
        decay = mpmath.exp(-c * 100)
        cos, sin = decay * mpmath.cos(c * 100), decay * mpmath.sin(c * 100)
        assert phi[index, 2, 2] == pytest.approx(complex(cos), rel=1e-9, abs=1e-300)
        assert phi[index, 2, 3] == pytest.approx(complex(sin), rel=1e-9, abs=1e-300)
        assert phi[index, 0, 1] == pytest.approx(complex(-sin), rel=1e-9, abs=1e-300)
    with pytest.raises(ValueError, match="segment_scattering"):
        propagation_matrix(1j * 1e6, 100.0, MEDIUM)


def test_segment_scattering_agrees_with_the_matrix_exponential():
    s = np.array([3.0j, 20.0 + 40.0j, 15.0 * np.exp(2.2j)])
    length = 0.4
    for i, value in enumerate(s):
        basis = wave_basis(value, MEDIUM)[0]
        transfer = np.linalg.solve(basis, expm(state_matrix(value, MEDIUM)[0] * length) @ basis)
        np.testing.assert_allclose(
            propagation_matrix(value, length, MEDIUM)[0], transfer, rtol=1e-9, atol=1e-12
        )
        # scattering form: a(0) = T_aa⁻¹ a(L), b(L) = T_bb b(0)
        phi = segment_scattering(s, length, MEDIUM)[i]
        np.testing.assert_allclose(phi[:2, :2], np.linalg.inv(transfer[:2, :2]), rtol=1e-9)
        np.testing.assert_allclose(phi[2:, 2:], transfer[2:, 2:], rtol=1e-9)
        np.testing.assert_allclose(phi[:2, 2:], 0.0)


def test_bad_input_is_rejected_with_names():
    with pytest.raises(ValueError, match="flexural_rigidity_n_m2"):
        WaveMedium(0.0, 1.0)
    with pytest.raises(ValueError, match="linear_density_kg_m"):
        WaveMedium(1.0, -2.0)
    with pytest.raises(ValueError, match="s = 0"):
        check_s([1j, 0.0])
    with pytest.raises(ValueError, match="branch cut"):
        wave_basis(-3.0, MEDIUM)
    with pytest.raises(ValueError, match="empty"):
        four_block(thesis_junction(), [], MEDIUM)
    with pytest.raises(ValueError, match="omega_rad_s is empty"):
        hinf_design(thesis_junction(), MEDIUM, [])
    with pytest.raises(ValueError, match="length_m"):
        segment_scattering(1j, -1.0, MEDIUM)
    clamped_moment = end_junction(
        "clamped", ["velocity", "angular_velocity"], ["moment"], ["angle"]
    )
    with pytest.raises(ValueError, match="cannot influence the outgoing waves"):
        four_block(clamped_moment, 1j, MEDIUM)
    with pytest.raises(ValueError, match="cannot influence"):
        four_block(root_junction("guided"), 1j, MEDIUM)
    with pytest.raises(ValueError, match="one of each conjugate pair"):
        end_junction("bad", ["velocity", "shear"])
    repeated = Junction(
        "repeated", [[1, 0, 0, 0], [2, 0, 0, 0]], np.zeros((2, 0)), (), np.zeros((0, 4)), ()
    )
    with pytest.raises(ValueError, match="do not determine the outgoing"):
        four_block(repeated, 1j, MEDIUM)


@pytest.mark.parametrize("method", ["auto", "numerical"])
def test_design_command(run_json, run_cli, tmp_path, method):
    # The closed form evaluated through the wave machinery (auto) and the optimizer
    # (numerical) against eq. 2.66 typed here with BEAM.M's E, I and ρA (Appendix A).
    payload = run_json("design", "--points", "7", "--method", method)
    assert payload["method"] == ("closed-form" if method == "auto" else "numerical")
    kappa = math.sqrt(2) / 3 * (71e9 * 8.46825e-12) ** 0.75 * 0.112014**0.25
    assert payload["kappa_hinf"] == pytest.approx(kappa, rel=1e-6)
    assert payload["kappa_hinf_closed_form"] == pytest.approx(kappa, rel=1e-12)
    assert payload["x_opt"] == pytest.approx(0.5, abs=1e-6)
    assert payload["sigma_min"] == pytest.approx(1 / math.sqrt(2), abs=1e-6)
    assert payload["absorbed_fraction_hinf"] == pytest.approx(3 / 8, abs=1e-6)
    assert payload["kappa_power"] == pytest.approx(3 * kappa, rel=1e-6)
    assert payload["absorbed_fraction_power"] == pytest.approx(0.5, abs=1e-9)
    assert payload["kh_relative_difference"] == pytest.approx(
        payload["kappa_hinf"] / payload["kh_beam_m"] - 1, rel=1e-12
    )
    status, out, _ = run_cli("design", "--points", "3")
    assert status == 0 and "kappa_hinf" in out and "0.186209" in out
    (tmp_path / "fss.toml").write_text(_guided_config(), "utf-8")
    status, _, err = run_cli("design", str(tmp_path / "fss.toml"))
    assert status == 2 and err.count("\n") == 1 and "cannot influence" in err, err
    status, _, err = run_cli("design", "--points", "0")
    assert status == 2 and "frequency grid is empty" in err


def _guided_config() -> str:
    from waveabsorb.config import preset_text

    text = preset_text("fss")
    assert 'root = "clamped"' in text
    return text.replace('root = "clamped"', 'root = "guided"')
