"""Model modes for a calibration: natural frequencies, mode shapes at measured DOFs, and the
pairing of measured with model modes by the modal assurance criterion (MAC)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from waveabsorb.beam.description import Beam

MODELS = ("exact", "fe")
SPARE_MODES = 2
"""Model modes computed beyond the highest measured label when pairing by MAC, so that a
measured mode may pair with a model mode above its label (a mode missed in the test)."""


def shape_nodes(dofs: Sequence[str], beam: Beam) -> list[int]:
    """Beam nodes that the shape DOFs (``w:N``, ``theta:N``, ``tip``) read; checks the names."""
    nodes = []
    for name in dofs:
        if name == "tip":
            nodes.append(beam.n_elements)
            continue
        kind, sep, tail = name.partition(":")
        if kind not in ("w", "theta") or not sep or not tail.isdigit():
            raise ValueError(f"shape_dofs: {name!r} is not w:N, theta:N or tip")
        if int(tail) > beam.n_elements:
            raise ValueError(f"shape_dofs: node {tail} does not exist (0..{beam.n_elements})")
        nodes.append(int(tail))
    return nodes


def model_modes(
    beam: Beam,
    count: int,
    model: str = "exact",
    dofs: Sequence[str] = (),
    near_hz: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The first ``count`` elastic natural frequencies (Hz) of the undamped beam and, if
    ``dofs`` are named, the mode shapes there, ``(len(dofs), count)``.

    ``model``: ``"exact"`` or ``"fe"`` (the beam's own mesh; models a hub root too).
    ``near_hz``: frequencies of a nearby beam, refined directly by the exact model where
    the Wittrick–Williams count proves them isolated.
    """
    if model == "fe":
        from waveabsorb.beam.fe import assemble
        from waveabsorb.beam.modal import modal_analysis
        from waveabsorb.plant.modal import output_vector

        rigid = beam.rigid_body_modes
        fe = assemble(beam)
        modal = modal_analysis(fe, count=rigid + count)
        hz = modal.natural_frequencies_rad_s[rigid:] / (2.0 * np.pi)
        if not dofs:
            return hz, None
        rows = np.vstack([output_vector(fe, name)[0] for name in dofs])
        return hz, rows @ modal.mode_shapes[:, rigid:]
    from waveabsorb.beam.exact import exact_beam, natural_frequencies, rigid_body_modes
    from waveabsorb.beam.exact_modes import natural_frequencies_near, nodal_shapes

    exact = exact_beam(beam, damping="none", keep_nodes=shape_nodes(dofs, beam))
    rigid = rigid_body_modes(exact)
    omega = None
    if near_hz is not None:
        omega = natural_frequencies_near(exact, 2.0 * np.pi * np.asarray(near_hz))
    if omega is None:
        omega = natural_frequencies(exact, rigid + count)
    hz = omega[rigid:] / (2.0 * np.pi)
    if not dofs:
        return hz, None
    rows = np.vstack([exact.signal_vector(name)[0] for name in dofs])
    return hz, rows @ nodal_shapes(exact, omega)[:, rigid:]


def mac(measured: np.ndarray, model: np.ndarray) -> np.ndarray:
    """MAC = (mᵀφ)²/((mᵀm)(φᵀφ)) between measured shapes ``(k, p)`` and model shapes
    ``(k, q)`` at the same DOFs, ``(p, q)`` in [0, 1]."""
    cross = measured.T @ model
    norms = np.outer(np.sum(measured**2, axis=0), np.sum(model**2, axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.nan_to_num(cross**2 / norms)


def pair_by_mac(measured: np.ndarray, model: np.ndarray, labels: np.ndarray):
    """For each measured shape the 0-based model mode it pairs with (one-to-one, largest
    total MAC, MAC ≥ 0.5; otherwise its label's mode) and the pair's MAC."""
    from waveabsorb.beam.pairing import pair_modes

    matrix = mac(measured, model)
    pairs = pair_modes(matrix)
    pairs = np.where(pairs >= 0, pairs, np.asarray(labels) - 1)
    return pairs, matrix[np.arange(pairs.size), pairs]
