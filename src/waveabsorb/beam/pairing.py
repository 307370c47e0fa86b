"""Mode pairing between the exact beam and its finite-element mesh by the mass-weighted modal
assurance criterion (MAC)."""

from __future__ import annotations

import numpy as np

from waveabsorb.beam.description import Beam
from waveabsorb.beam.exact import exact_beam
from waveabsorb.beam.exact_modes import natural_frequencies, nodal_shapes
from waveabsorb.beam.fe import banded_matvec
from waveabsorb.beam.modal import ModalModel

MAC_THRESHOLD = 0.5
"""An exact and an FE mode are the same mode when their modal assurance criterion exceeds this."""


def modal_assurance(beam: Beam, modal: ModalModel, count: int) -> np.ndarray:
    """Mass-weighted MAC between the first ``count`` exact modes and every FE mode.

    The exact mode shapes are taken at the FE nodes (an unmerged exact model) and weighted
    by the FE consistent mass matrix: MAC = (φₑᵀMφ_f)² / ((φₑᵀMφₑ)(φ_fᵀMφ_f)).

    Returns
    -------
    numpy.ndarray
        ``(count, modal.n_modes)`` in [0, 1].
    """
    # Frequencies from the merged model (a few segments: fast), shapes at every FE node from
    # the unmerged one (one solve per mode, not a root search over thousands of segments).
    omega = natural_frequencies(exact_beam(beam, damping="none"), count)
    exact = nodal_shapes(exact_beam(beam, merge=False, damping="none"), omega)
    fe = modal.fe
    phi_e = exact[fe.free_dofs]
    phi_f = modal.mode_shapes
    m_e = banded_matvec(fe.mass_banded, phi_e)
    cross = phi_e.T @ (banded_matvec(fe.mass_banded, phi_f))
    norm_e = np.einsum("dk,dk->k", phi_e, m_e)
    norm_f = np.einsum("dk,dk->k", phi_f, banded_matvec(fe.mass_banded, phi_f))
    with np.errstate(invalid="ignore", divide="ignore"):
        mac = cross**2 / (norm_e[:, None] * norm_f[None, :])
    return np.nan_to_num(mac)


def pair_modes(mac: np.ndarray) -> np.ndarray:
    """For each exact mode, the 0-based FE mode with the same shape, or −1.

    A one-to-one assignment maximizing the total MAC (SciPy's Hungarian solver); a pair
    with MAC below :data:`MAC_THRESHOLD` is no pair.
    """
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(-mac)
    pairs = np.full(mac.shape[0], -1)
    keep = mac[rows, cols] >= MAC_THRESHOLD
    pairs[rows[keep]] = cols[keep]
    return pairs
