"""Modal analysis of the finite-element beam: natural frequencies and mass-normalized modes.

Small models are solved densely: the eigenvalues of (K, M) are the squared singular values
of G·L⁻ᵀ, with K = GᵀG the element-level stiffness factor and M = LLᵀ (NumPy only, so the
command line stays light).

Large models use ARPACK in shift-invert mode (negative shift, banded Cholesky of K − σM)
for a subspace of a few more modes than asked, then a Rayleigh–Ritz step on that subspace
with K in factored form. The step matters: on a fine mesh the *assembled* K has entries
~EI/h³, and their rounding alone moves the lowest eigenvalue by O(1) at 10,000 elements,
whatever solver is used; the factored energy keeps the rigid-body null space exact and
gives the lowest modes to ~1e-9.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from waveabsorb._display import Rows, Summary, count, listing
from waveabsorb.beam.fe import (
    FEModel,
    assemble,
    banded_matvec,
    full_dof_vectors,
    stiffness_factor,
)

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

DENSE_LIMIT = 400
"""Models with at most this many DOFs are solved densely."""

DEFAULT_MODE_COUNT = 16
"""Modes shown and retained when none is asked for: BEAM.M's 16 (all of the FSS model)."""


MAX_MODE_COUNT = 100
"""Most modes one analysis computes (of a model larger than that; 100 modes of a 20,000-
element beam take about 3 s and 300 MB): the higher modes of a
fine mesh take time and memory (ARPACK keeps 2·count vectors) and say little."""


MAX_MODE_WORK = 1_000_000
"""count × DOFs of a shift-invert analysis beyond the dense range: the Lanczos basis holds
2·count vectors of n_dof, and its orthogonalization costs count² · n_dof."""


def default_mode_count(available: int) -> int:
    """min(:data:`DEFAULT_MODE_COUNT`, available)."""
    return min(DEFAULT_MODE_COUNT, int(available))


def modes_to_compute(fe: FEModel, requested: int | None) -> int | None:
    """The ``count`` of :func:`modal_analysis` for a loop that retains ``requested`` modes
    (``None``: the default's, at most :data:`DEFAULT_MODE_COUNT`): more than that when more
    are asked for (all 17 of the FSS beam on its hub), up to the model's DOFs and
    :data:`MAX_MODE_COUNT` (beyond, the caller's check of ``requested`` refuses it)."""
    if requested is None or requested <= DEFAULT_MODE_COUNT:
        return None
    return min(int(requested), fe.n_dof, MAX_MODE_COUNT)


def rigid_modes(natural_frequencies_rad_s: np.ndarray) -> np.ndarray:
    """Boolean mask of the rigid-body modes among ω (rad/s).

    :func:`modal_analysis` sets the rigid-body modes' ω to exactly 0 (their number is known
    from the end conditions, :attr:`~waveabsorb.beam.description.Beam.rigid_body_modes`),
    so no threshold is needed and none can misjudge a soft elastic mode.
    """
    return np.asarray(natural_frequencies_rad_s, dtype=float) == 0.0


RITZ_GUARD_MODES = 20
"""Extra modes computed by shift-invert to form the Rayleigh–Ritz refinement subspace."""


@dataclass(frozen=True, repr=False)
class ModalModel(Summary):
    """Natural frequencies and mass-normalized mode shapes of a finite-element model.

    Attributes
    ----------
    fe
        The finite-element model.
    natural_frequencies_rad_s
        ω_i (rad/s), ascending, shape ``(n_modes,)``.
    mode_shapes
        Φ with ΦᵀMΦ = I, shape ``(n_dof, n_modes)`` (m/√kg for translations, rad/√kg for
        rotations). Each column's largest-magnitude entry is positive.
    """

    fe: FEModel
    natural_frequencies_rad_s: np.ndarray
    mode_shapes: np.ndarray

    @property
    def n_modes(self) -> int:
        """Number of modes computed."""
        return int(self.natural_frequencies_rad_s.size)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies (Hz)."""
        return self.natural_frequencies_rad_s / (2.0 * np.pi)

    @property
    def first_elastic_frequency_rad_s(self) -> float:
        """ω of the first mode that is not a rigid-body mode (:func:`rigid_modes`), rad/s."""
        omega = self.natural_frequencies_rad_s
        elastic = omega[~rigid_modes(omega)]
        if elastic.size == 0:
            raise ValueError("the model has no elastic mode among the computed ones")
        return float(elastic[0])

    def _summary(self) -> tuple[str, Rows]:
        beam = self.fe.beam
        rows = [("frequencies", listing(self.frequencies_hz, "Hz"))]
        rigid = int(np.sum(rigid_modes(self.natural_frequencies_rad_s)))
        if rigid:
            rows.append(("rigid-body modes", str(rigid)))
        rows.append(
            (
                "mode shapes",
                f"{self.mode_shapes.shape[0]} × {self.n_modes}, "
                "mass-normalized (.mode_shapes, .node_shapes())",
            )
        )
        head = (
            f"ModalModel of {beam.name}: {count(self.n_modes, 'mode')} of "
            f"{self.fe.n_dof} DOFs ({count(beam.n_elements, 'element')})"
        )
        return head, rows

    def participation(self, load: np.ndarray) -> np.ndarray:
        """Modal participation Φᵀf of a nodal load vector, shape ``(n_modes, ...)``."""
        return self.mode_shapes.T @ load

    def node_shapes(self) -> tuple[np.ndarray, np.ndarray]:
        """Displacement and rotation of every node in every mode.

        Returns
        -------
        displacement, rotation
            Arrays ``(n_nodes, n_modes)``; constrained DOFs are zero.
        """
        full = full_dof_vectors(self.fe, self.mode_shapes)
        return full[0::2], full[1::2]


def _check_count(fe: FEModel, count: int | None) -> int:
    if count is None:
        return default_mode_count(fe.n_dof)
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
        raise ValueError(f"count must be a positive integer (got {count!r})")
    if count > fe.n_dof:
        raise ValueError(
            f"count = {count} modes requested but the model has only {fe.n_dof} degrees of freedom"
        )
    if count > max(MAX_MODE_COUNT, min(fe.n_dof, DENSE_LIMIT)):
        raise ValueError(f"count = {count} modes is more than {MAX_MODE_COUNT} (a limit of time)")
    if count > DENSE_LIMIT and count * fe.n_dof > MAX_MODE_WORK:
        raise ValueError(
            f"count = {count} modes of {fe.n_dof} degrees of freedom is too much work "
            f"(count × DOFs at most {MAX_MODE_WORK:.0e}): ask for at most "
            f"{MAX_MODE_WORK // fe.n_dof}"
        )
    return int(count)


def _dense_modes(fe: FEModel, count: int) -> tuple[np.ndarray, np.ndarray]:
    # K = GᵀG and M = LLᵀ, so the eigenvalues of (K, M) are the squared singular values of
    # G L⁻ᵀ. The SVD of the factor loses only sqrt of the digits that forming K would.
    n = fe.n_dof
    factor = stiffness_factor(fe, np.eye(n))
    lower = np.linalg.cholesky(fe.mass_dense())
    scaled = np.linalg.solve(lower, factor.T).T
    _, singular, vt = np.linalg.svd(scaled, full_matrices=True)
    eigenvalues = np.zeros(n)
    eigenvalues[: singular.size] = singular**2
    order = np.argsort(eigenvalues)[:count]
    shapes = np.linalg.solve(lower.T, vt.T[:, order])
    return eigenvalues[order], shapes


def _shift_invert_modes(fe: FEModel, count: int) -> tuple[np.ndarray, np.ndarray]:
    from scipy.linalg import cho_solve_banded, cholesky_banded
    from scipy.sparse.linalg import LinearOperator, eigsh

    beam = fe.beam
    # A negative shift keeps K − σM positive definite even with rigid-body modes (free
    # ends), and every eigenvalue (≥ 0) lies above it, so "nearest σ" means "lowest".
    sigma = -beam.flexural_rigidity_n_m2 / (beam.linear_density_kg_m * beam.total_length_m**4)
    shifted = fe.stiffness_banded - sigma * fe.mass_banded
    factor = cholesky_banded(shifted, lower=True)
    n = fe.n_dof
    op_inv = LinearOperator(
        (n, n), matvec=lambda x: cho_solve_banded((factor, True), x), dtype=float
    )
    mass_op = LinearOperator((n, n), matvec=lambda x: banded_matvec(fe.mass_banded, x))
    # ARPACK works on OPinv·M; A is only consulted when OPinv is not given.
    subspace = min(count + RITZ_GUARD_MODES, n - 1)
    # A fixed start vector makes the run (iterations, timing, signs) reproducible.
    start = np.random.default_rng(0).standard_normal(n)
    eigenvalues, vectors = eigsh(
        _stiffness_operator(fe),
        k=subspace,
        M=mass_op,
        sigma=sigma,
        which="LM",
        OPinv=op_inv,
        tol=0.0,
        v0=start,
    )
    # Rayleigh–Ritz on that subspace with K in factored form (exact rigid-body null
    # space): removes the O(eps·|K|) error of the assembled matrix from the low modes.
    g = stiffness_factor(fe, vectors)
    reduced_k = g.T @ g
    reduced_m = vectors.T @ banded_matvec(fe.mass_banded, vectors)
    from scipy.linalg import eigh

    eigenvalues, ritz = eigh(reduced_k, reduced_m)
    return eigenvalues[:count], vectors @ ritz[:, :count]


def _stiffness_operator(fe: FEModel):
    from scipy.sparse.linalg import LinearOperator

    n = fe.n_dof
    return LinearOperator((n, n), matvec=lambda x: banded_matvec(fe.stiffness_banded, x))


def modal_analysis(
    fe: FEModel | Beam,
    count: int | None = None,
    *,
    method: Literal["auto", "dense", "shift-invert"] = "auto",
) -> ModalModel:
    """Lowest natural frequencies and mass-normalized mode shapes.

    Parameters
    ----------
    fe
        Assembled model (:func:`waveabsorb.beam.fe.assemble`), or a beam to assemble.
    count
        Number of modes, 1 ≤ count ≤ ``fe.n_dof``; ``None``: all of them, at most
        :data:`DEFAULT_MODE_COUNT`.
    method
        ``"dense"`` (SVD of the stiffness factor against chol(M)), ``"shift-invert"`` (ARPACK,
        banded factorization), or ``"auto"``: dense up to :data:`DENSE_LIMIT` DOFs or when
        most modes are wanted, shift-invert otherwise.

    Returns
    -------
    ModalModel

    Examples
    --------
    >>> import waveabsorb as wa
    >>> modal = wa.modal_analysis(wa.fss())
    >>> modal.n_modes, round(float(modal.frequencies_hz[0]), 4)  # BEAM.M, thesis Appendix B
    (16, 1.0132)
    """
    if not isinstance(fe, FEModel):
        fe = assemble(fe)
    count = _check_count(fe, count)
    if method not in ("auto", "dense", "shift-invert"):
        raise ValueError(f"method must be 'auto', 'dense' or 'shift-invert' (got {method!r})")
    use_dense = method == "dense" or (
        method == "auto" and (fe.n_dof <= DENSE_LIMIT or 2 * count >= fe.n_dof)
    )
    if method == "shift-invert" and count >= fe.n_dof:
        raise ValueError(f"count = {count}: shift-invert needs fewer modes than DOFs ({fe.n_dof})")
    eigenvalues, shapes = (_dense_modes if use_dense else _shift_invert_modes)(fe, count)

    # Mass-normalize explicitly (whatever the solver returned) and fix the sign.
    modal_mass = np.einsum("ij,ij->j", shapes, banded_matvec(fe.mass_banded, shapes))
    shapes = shapes / np.sqrt(modal_mass)
    largest = shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
    shapes = shapes * np.sign(largest)
    omega = np.sqrt(np.clip(eigenvalues, 0.0, None))
    # The lowest modes that the end conditions leave rigid are exactly rigid; rounding
    # leaves them at ~1e-8·ω_max, which is set to the 0 it stands for.
    rigid = min(fe.beam.rigid_body_modes, omega.size)
    omega[:rigid] = 0.0
    if not np.all(np.isfinite(omega)) or (omega.size > rigid and not omega[rigid] > 0.0):
        raise ValueError(
            "the modal analysis lost its accuracy: an elastic mode came out at zero "
            "frequency (check the beam's property scales; docs/limits.md)"
        )
    return ModalModel(fe=fe, natural_frequencies_rad_s=omega, mode_shapes=shapes)
