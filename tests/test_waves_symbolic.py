"""The wave basis and four-block forms against an independent SymPy derivation (thesis Ch. II).

Everything symbolic here is derived in this file from the beam equation
``EI W'''' + ρA s² W = 0`` and the definition ``Y = [sW, sW', (a/EI)EI W'', (a/EI)EI W''']``;
only eq. (2.23)'s K matrix (a choice of basis, not a result) is taken from the thesis. The
expressions are evaluated with NumPy's principal branch at complex ``s`` in both half-planes,
``|s|`` from 1e-3 to 1e4, and compared with the implementation entry by entry, signs included.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

from waveabsorb.waves.basis import (
    WaveMedium,
    eigen_decomposition,
    state_matrix,
    wave_basis,
    wave_generator,
)
from waveabsorb.waves.junction import (
    four_block,
    free_moment_junction,
    free_two_input_junction,
    guided_force_junction,
    thesis_junction,
)

MEDIUM = WaveMedium(0.601245750, 0.112014)  # the FSS beam: a = 2.3168 m²/s
P, S_SYM = sp.symbols("p s")
C_SYM = sp.sqrt(P / 2)


def sample_s() -> np.ndarray:
    rng = np.random.default_rng(20240603)
    modulus = 10.0 ** rng.uniform(-3.0, 4.0, 60)
    angle = rng.uniform(-np.pi + 0.05, np.pi - 0.05, 60)
    angle[:4] = [np.pi / 2, -np.pi / 2, 0.0, 3.0]  # imaginary axis, positive real, left half
    return modulus * np.exp(1j * angle)


S_VALUES = sample_s()


@functools.cache
def symbolic_state_matrix() -> sp.Matrix:
    """A with dY/dx = A Y, from the jet [W, W', W'', W'''] and the beam equation, in p = s/a."""
    a_sym = sp.symbols("a", positive=True)
    s_sym = sp.symbols("s")
    jet_derivative = sp.Matrix(
        [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [-(s_sym**2) / a_sym**2, 0, 0, 0]]
    )
    to_y = sp.diag(s_sym, s_sym, a_sym, a_sym)  # Y = to_y · jet (the EI cancels in (a/EI)M)
    a_matrix = sp.simplify(to_y * jet_derivative * to_y.inv())
    return a_matrix.subs(s_sym, P * a_sym)


@functools.cache
def symbolic_basis() -> tuple[sp.Matrix, list[sp.Expr]]:
    """P = (p/√2)·U·K with U's columns solved from (A − μ)v = 0, v1 = 1."""
    a_matrix = symbolic_state_matrix()
    columns, mus = [], []
    for lam in (1 + sp.I, 1 - sp.I, -1 + sp.I, -1 - sp.I):
        mu = C_SYM * lam
        v = sp.Matrix([1, *sp.symbols("v2 v3 v4")])
        residual = (a_matrix - mu * sp.eye(4)) * v
        solution = sp.solve(list(residual[:3]), list(v[1:]), dict=True)[0]
        vector = v.subs(solution)
        assert sp.simplify(sp.expand(((a_matrix - mu * sp.eye(4)) * vector)[3])) == 0
        columns.append(vector)
        mus.append(mu)
    u = sp.Matrix.hstack(*columns)
    k = sp.Matrix(
        [
            [sp.Rational(1, 2), -sp.I / 2, 0, 0],
            [sp.Rational(1, 2), sp.I / 2, 0, 0],
            [0, 0, sp.Rational(1, 2), -sp.I / 2],
            [0, 0, sp.Rational(1, 2), sp.I / 2],
        ]
    )
    return sp.simplify(P / sp.sqrt(2) * u * k), mus


def evaluate(expr: sp.Matrix | sp.Expr, s: np.ndarray) -> np.ndarray:
    """Evaluate an expression in p at p = s/a, principal branch, shape (n, rows, cols)."""
    matrix = sp.Matrix(expr) if isinstance(expr, sp.MatrixBase) else sp.Matrix([[expr]])
    function = sp.lambdify(P, matrix, modules="numpy")
    p = s / MEDIUM.a_m2_per_s
    return np.stack([np.asarray(function(value), dtype=complex) for value in p])


def assert_close(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-10) -> None:
    assert actual.shape == expected.shape
    scale = np.max(np.abs(expected), axis=(-2, -1), keepdims=True)
    error = np.abs(actual - expected) / scale
    assert np.max(error) < rtol, np.max(error)


def test_state_matrix_matches_the_beam_equation():
    expected = evaluate(symbolic_state_matrix(), S_VALUES)
    assert_close(state_matrix(S_VALUES, MEDIUM), expected)
    # and the thesis' printed (2.17) is right
    printed = sp.Matrix([[0, 1, 0, 0], [0, 0, P, 0], [0, 0, 0, 1], [-P, 0, 0, 0]])
    assert sp.simplify(symbolic_state_matrix() - printed) == sp.zeros(4, 4)


def test_eigenvectors_and_eigenvalues():
    _, mus = symbolic_basis()
    mu, u = eigen_decomposition(S_VALUES, MEDIUM)
    assert_close(mu[:, None, :], evaluate(sp.Matrix([mus]), S_VALUES))
    a = state_matrix(S_VALUES, MEDIUM)
    assert_close(a @ u, u * mu[:, None, :])
    np.testing.assert_allclose(u[:, 0, :], 1.0)


def test_wave_basis_is_the_corrected_eq_2_25():
    basis, _ = symbolic_basis()
    assert_close(wave_basis(S_VALUES, MEDIUM), evaluate(basis, S_VALUES))
    # printed form with p^(3/2) in place of the OCR's p^(2/3)
    q = P ** sp.Rational(3, 2)
    printed = (
        sp.Matrix(
            [
                [sp.sqrt(2) * P, 0, sp.sqrt(2) * P, 0],
                [q, q, -q, q],
                [0, sp.sqrt(2) * P, 0, -sp.sqrt(2) * P],
                [-q, q, q, q],
            ]
        )
        / 2
    )
    assert_close(wave_basis(S_VALUES, MEDIUM), evaluate(printed, S_VALUES))


def test_wave_generator_is_real_jordan():
    basis, _ = symbolic_basis()
    generator = sp.simplify(basis.inv() * symbolic_state_matrix() * basis)
    assert_close(wave_generator(S_VALUES, MEDIUM), evaluate(generator, S_VALUES))
    c = C_SYM
    expected = sp.Matrix([[c, c, 0, 0], [-c, c, 0, 0], [0, 0, -c, c], [0, 0, -c, -c]])
    assert sp.simplify(generator - expected) == sp.zeros(4, 4)


def symbolic_four_block(rows, actuated, sensors, integrated):
    """Solve E P [a; b] = F u for b and read the sensors, all symbolically."""
    basis, _ = symbolic_basis()
    a1, a2, b1, b2 = sp.symbols("a1 a2 b1 b2")
    inputs = sp.symbols(f"u0:{len(actuated)}")
    y = basis * sp.Matrix([a1, a2, b1, b2])
    equations = []
    for k, row in enumerate(rows):
        rhs = sum((inputs[j] for j, r in enumerate(actuated) if r == k), sp.Integer(0))
        equations.append(sp.expand((sp.Matrix([row]) * y)[0] - rhs))
    solution = sp.solve(equations, [b1, b2], dict=True)[0]
    b = sp.Matrix([solution[b1], solution[b2]])
    s_mat = b.jacobian([a1, a2])
    b_mat = b.jacobian(list(inputs))
    outputs = []
    for index, integrate in zip(sensors, integrated, strict=True):
        value = y[index].subs(solution)
        outputs.append(value / (P * MEDIUM_A) if integrate else value)
    outputs = sp.Matrix(outputs)
    return [
        sp.simplify(m)
        for m in (s_mat, b_mat, outputs.jacobian([a1, a2]), outputs.jacobian(list(inputs)))
    ]


MEDIUM_A = sp.Float(MEDIUM.a_m2_per_s, 30)  # s = a·p, for the integrating sensors

CASES = {
    # name: (junction, boundary rows on Y, row each actuator drives, sensor Y index, integrates)
    "thesis": (thesis_junction(), [[1, 0, 0, 0], [0, 0, 1, 0]], [1], [1], [False]),
    "thesis-angle": (thesis_junction("angle"), [[1, 0, 0, 0], [0, 0, 1, 0]], [1], [1], [True]),
    "guided": (guided_force_junction(), [[0, 1, 0, 0], [0, 0, 0, 1]], [1], [0], [False]),
    "free-moment": (free_moment_junction(), [[0, 0, 1, 0], [0, 0, 0, 1]], [0], [1], [False]),
    "free-two": (
        free_two_input_junction(),
        [[0, 0, 1, 0], [0, 0, 0, 1]],
        [0, 1],
        [1, 0],
        [False, False],
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_four_block_matches_symbolic(name):
    junction, rows, actuated, sensors, integrated = CASES[name]
    expected = symbolic_four_block(rows, actuated, sensors, integrated)
    blocks = four_block(junction, S_VALUES, MEDIUM)
    for actual, sym in zip((blocks.S, blocks.B, blocks.T, blocks.G), expected, strict=True):
        assert_close(actual, evaluate(sym, S_VALUES))


def test_thesis_four_block_is_eq_2_55_corrected():
    """b1 = −a1, b2 = a2 − (√2/p)u, θ̇ = p^(3/2)(a1 + a2) − (p/2)^(1/2) u, u = (a/EI)M_c."""
    s_mat, b_mat, t_mat, g_mat = symbolic_four_block(
        [[1, 0, 0, 0], [0, 0, 1, 0]], [1], [1], [False]
    )
    assert sp.simplify(s_mat - sp.diag(-1, 1)) == sp.zeros(2, 2)
    assert sp.simplify(b_mat - sp.Matrix([0, -sp.sqrt(2) / P])) == sp.zeros(2, 1)
    assert sp.simplify(t_mat - P ** sp.Rational(3, 2) * sp.Matrix([[1, 1]])) == sp.zeros(1, 2)
    assert sp.simplify(g_mat[0] + sp.sqrt(P / 2)) == 0
