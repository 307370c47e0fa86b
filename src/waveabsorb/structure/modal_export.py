"""A structure's modal model (:class:`~waveabsorb.modal.description.ModalDescription`): its
FE modes at its controlled joints, each joint with the κ of its own scattering design — the
plant any modal-model command takes, and a check of that route: the model's loop, its pairs
closed at their own κ (``loop --pairs``), is the structure's FE closed loop.

Inputs are the actuators (``NODE/MEMBER``: the moment on that member's end, N·m), outputs
their sensors in the same order (the rotation there, rad; an offset sensor's where it is).
The FE model keeps every mode and is undamped, as the structure's loop is; moment actuators
only (a force actuator's law is rate feedback, not κ√s).
"""

from __future__ import annotations

import numpy as np

from waveabsorb.modal.description import ModalDescription, Mode
from waveabsorb.structure.description import Structure

MAX_EXPORT_DOF = 1500
"""The FE models exported whole: beyond, a loop keeps its lowest modes and their static
residual (:func:`~waveabsorb.structure.closed_loop.fe_closed_loop`), which a modal model
has no term for yet."""


def structure_modal_model(structure: Structure, count: int = 10) -> ModalDescription:
    """The modal model of ``structure`` at its actuators (module docstring).

    Parameters
    ----------
    structure
        A supported structure with moment actuators.
    count
        The modes the controllers' band follows (as ``loop``'s ``--count``): the joints'
        κ are designed over it.

    Returns
    -------
    ModalDescription
        Every FE mode (ζ = 0), the κ of each joint.

    Raises
    ------
    ValueError
        No actuators, a force actuator, or an FE model too large to keep whole.
    """
    from waveabsorb.structure.control import design_controllers
    from waveabsorb.structure.exact import exact_frame
    from waveabsorb.structure.exact_loop import signal_vectors
    from waveabsorb.structure.exact_modes import natural_frequencies
    from waveabsorb.structure.fe import all_modes, assemble_frame
    from waveabsorb.structure.placement_fe import band_of
    from waveabsorb.structure.sensors import with_sensor_nodes

    if not structure.actuators:
        raise ValueError(f"structure {structure.name!r} has no actuators: a modal model needs "
                         "its inputs ([[structure.actuators]])")  # fmt: skip
    force = [a for a in structure.actuators if a.kind != "moment"]
    if force:
        raise ValueError(f"actuator at {force[0].node!r} is a {force[0].kind} actuator: a modal "
                         "model's pairs take κ√s, moment actuators only")  # fmt: skip
    structure.require_supported()
    split, _ = with_sensor_nodes(structure)
    fe = assemble_frame(split)
    if fe.n_dof > MAX_EXPORT_DOF:
        raise ValueError(
            f"structure {structure.name!r} has {fe.n_dof} FE DOFs: a modal model keeps every "
            f"mode up to {MAX_EXPORT_DOF} (no residual term yet)"
        )
    band = band_of(natural_frequencies(exact_frame(structure), count))
    controllers = design_controllers(structure, band, rational=True)
    modal = all_modes(fe)
    b, c = signal_vectors(structure, fe.joints)
    bq = modal.shapes.T @ fe.joint_vector(b)  # (n_modes, n_act)
    cq = fe.joint_vector(c).T @ modal.shapes  # (n_act, n_modes)
    omega = modal.natural_frequencies_rad_s
    names = tuple(f"{a.node}/{a.member}" for a in structure.actuators)
    return ModalDescription(
        name=structure.name,
        inputs=names,
        outputs=names,
        modes=tuple(
            Mode(
                float(w) / (2 * np.pi),
                0.0,
                tuple(map(float, bq[i])),
                tuple(map(float, cq[:, i])),
                float(w),
            )
            for i, w in enumerate(omega)
        ),
        input_unit="N·m",
        output_unit="rad",
        kappa_nm_s05_per_rad=tuple(float(k.gain) for k in controllers),
        source=f"FE of structure {structure.name} ({fe.n_dof} DOFs), κ from each joint's "
        f"design over {band[0]:.4g}–{band[1]:.4g} rad/s",
    )
