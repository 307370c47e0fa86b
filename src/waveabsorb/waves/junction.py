"""Junctions as data, and their four-block form ``b = S a + B u``, ``y = T a + G u``.

A junction sits at ``x = 0`` of a beam occupying ``x > 0`` (a root end). It is described by

* two boundary rows ``E`` on ``Y = [ẇ, θ̇, (a/EI)M, (a/EI)Q]`` with right-hand side ``F u``:
  ``E Y = F u`` (one row per conjugate pair ẇ/Q and θ̇/M for an end);
* actuator inputs ``u``, normalized as in the thesis: a moment actuator prescribes
  ``(a/EI)M = u``, a force actuator ``(a/EI)Q = u`` (M, Q internal, ``M = EI w''``,
  ``Q = EI w'''``);
* sensor rows on ``Y``: rates (ẇ, θ̇) directly, displacement-type sensors (w, θ) divided by s.

With ``Y = P_a a + P_b b`` (:func:`~waveabsorb.waves.basis.wave_basis`) the boundary rows give
``S = −(E P_b)⁻¹ E P_a`` and ``B = (E P_b)⁻¹ F``; the sensors ``T = C(P_a + P_b S)``,
``G = C P_b B``. No case has a hand-typed formula.

A compliant end adds grounded springs k_θ (N·m/rad) and k_w (N/m) to the force-type rows: the
applied moment becomes ``−M = M_act − k_θ θ`` and the applied force ``Q = F_act − k_w w``, so
the moment row reads ``(a/EI)M − (a k_θ/EI)·θ̇/s`` and the shear row ``(a/EI)Q + (a k_w/EI)·ẇ/s``
(``E`` depends on s). A spring is a physical controller ``C = k`` in parallel with the actuator:
it reflects, absorbs nothing, and under a controller C(s) the junction absorbs what the rigid
one would under C(s) + k_θ. k → ∞ turns the row into θ̇ = 0 (ẇ = 0): the clamped end.

Physical sign at a root end: the moment applied by the actuator (work-conjugate to θ) is
``−M(0)`` and the applied force (work-conjugate to w) is ``+Q(0)``, because the power the
actuators put into the beam is ``−(Q ẇ − M θ̇)`` at x = 0. :attr:`Junction.applied_signs`
holds those signs; the physical controller convention is ``f_applied = −C(s) y``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from waveabsorb.waves.basis import WaveMedium, check_s, wave_basis

#: Components of Y, in order.
STATE_NAMES = ("velocity", "angular_velocity", "moment", "shear")
_ACTUATED_ROW = {"moment": "moment", "force": "shear"}
_APPLIED_SIGN = {"moment": -1.0, "force": 1.0}
# sensor name → (Y component, integrated once: reads w or θ instead of ẇ or θ̇)
_SENSORS = {
    "velocity": (0, False),
    "angular_velocity": (1, False),
    "displacement": (0, True),
    "angle": (1, True),
}
_UNITS = {"velocity": "m/s", "angular_velocity": "rad/s", "displacement": "m", "angle": "rad"}


@dataclass(frozen=True)
class Junction:
    """Boundary rows, actuators and sensors of a root junction (see the module docstring).

    Build one with :func:`end_junction` or give the rows directly.

    Attributes
    ----------
    name
        Label used in messages.
    boundary_rows
        ``E``, shape ``(2, 4)``, rows on Y.
    actuator_columns
        ``F``, shape ``(2, m)``: the normalized inputs on the right-hand side of ``E Y = F u``.
    actuators
        ``"moment"`` or ``"force"`` per input (sets the physical scaling and sign).
    sensor_rows
        Shape ``(r, 4)``, rows on Y (rates).
    integrated
        Per sensor: ``True`` when it reads w or θ (the row is divided by s).
    sensors
        Sensor names, for messages and documentation.
    rotational_stiffness_nm_per_rad, translational_stiffness_n_per_m
        Grounded springs on θ and w (module docstring); each needs its force-type row
        (``moment``, ``shear``) among the prescribed ones. 0: none.
    """

    name: str
    boundary_rows: np.ndarray
    actuator_columns: np.ndarray
    actuators: tuple[str, ...]
    sensor_rows: np.ndarray
    integrated: tuple[bool, ...]
    sensors: tuple[str, ...] = field(default=())
    rotational_stiffness_nm_per_rad: float = 0.0
    translational_stiffness_n_per_m: float = 0.0

    def __post_init__(self) -> None:
        e = np.asarray(self.boundary_rows, dtype=complex)
        f = np.asarray(self.actuator_columns, dtype=complex).reshape(2, -1)
        c = np.asarray(self.sensor_rows, dtype=complex).reshape(-1, 4)
        if e.shape != (2, 4):
            raise ValueError(f"boundary_rows must have shape (2, 4) (got {e.shape})")
        if f.shape[1] != len(self.actuators):
            raise ValueError(
                f"actuator_columns has {f.shape[1]} columns for {len(self.actuators)} actuators"
            )
        for kind in self.actuators:
            if kind not in _APPLIED_SIGN:
                raise ValueError(f"actuator {kind!r} is not 'moment' or 'force'")
        if c.shape[0] != len(self.integrated):
            raise ValueError(
                f"sensor_rows has {c.shape[0]} rows for {len(self.integrated)} sensor flags"
            )
        for column, name in ((2, "rotational_stiffness_nm_per_rad"),
                             (3, "translational_stiffness_n_per_m")):  # fmt: skip
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative and finite (got {value!r})")
            if value > 0.0 and not np.any(e[:, column] != 0.0):
                raise ValueError(
                    f"{name}: junction {self.name!r} does not prescribe the "
                    f"{STATE_NAMES[column]} its spring would act on"
                )
        object.__setattr__(self, "boundary_rows", e)
        object.__setattr__(self, "actuator_columns", f)
        object.__setattr__(self, "sensor_rows", c)
        if not self.sensors:
            object.__setattr__(self, "sensors", tuple(f"y{i}" for i in range(c.shape[0])))

    @property
    def n_inputs(self) -> int:
        return len(self.actuators)

    @property
    def n_outputs(self) -> int:
        return self.sensor_rows.shape[0]

    @property
    def applied_signs(self) -> np.ndarray:
        """Per input, the sign from ``(EI/a)u`` to the physical applied moment or force."""
        return np.array([_APPLIED_SIGN[kind] for kind in self.actuators])

    def boundary_rows_at(self, s: np.ndarray, medium: WaveMedium) -> tuple[np.ndarray, np.ndarray]:
        """``E(s)`` ``(n, 2, 4)`` and ``F(s)`` ``(n, 2, m)``: the rows with the springs' terms
        (module docstring), each row divided by its largest entry so that a stiff spring
        (k → ∞, the clamp) stays well conditioned."""
        e = np.broadcast_to(self.boundary_rows, (s.size, 2, 4)).copy()
        f = np.broadcast_to(self.actuator_columns, (s.size, 2, self.n_inputs)).copy()
        scale = 1.0 / (medium.moment_scale * s)  # (a/EI)/s: from k·(rate) to the row's units
        k_theta, k_w = self.rotational_stiffness_nm_per_rad, self.translational_stiffness_n_per_m
        for row in range(2):
            # (a/EI)M − (a k_θ/EI) θ̇/s and (a/EI)Q + (a k_w/EI) ẇ/s
            e[:, row, 1] -= self.boundary_rows[row, 2] * k_theta * scale
            e[:, row, 0] += self.boundary_rows[row, 3] * k_w * scale
        size = np.maximum(np.abs(e).max(axis=2, keepdims=True), 1.0)
        return e / size, f / size

    def sensor_units(self) -> tuple[str, ...]:
        return tuple(_UNITS.get(name, "") for name in self.sensors)


def end_junction(
    name: str,
    prescribed: Sequence[str],
    actuators: Sequence[str] = (),
    sensors: Sequence[str] = (),
) -> Junction:
    """A root end from the names of the two prescribed components of Y.

    Parameters
    ----------
    name
        Label.
    prescribed
        Two of ``velocity``, ``angular_velocity``, ``moment``, ``shear``: the components held
        at the end. Kinematic ones are held at zero; ``moment``/``shear`` are zero unless an
        actuator drives them.
    actuators
        ``moment`` (drives the moment row) or ``force`` (drives the shear row). An actuator whose
        row is not prescribed acts on nothing; :func:`four_block` then raises.
    sensors
        Any of ``velocity``, ``angular_velocity``, ``displacement``, ``angle``.

    Examples
    --------
    The thesis junction (pinned root, moment actuator, angular-velocity sensor):

    >>> j = end_junction("pinned", ["velocity", "moment"], ["moment"], ["angular_velocity"])
    """
    prescribed = tuple(prescribed)
    if len(prescribed) != 2 or len(set(prescribed)) != 2:
        raise ValueError(f"prescribed must name two different components of Y (got {prescribed})")
    for item in prescribed:
        if item not in STATE_NAMES:
            raise ValueError(f"prescribed component {item!r} is not one of {STATE_NAMES}")
    # An end holds one quantity of each work-conjugate pair; any other pair (e.g. w and Q)
    # leaves a power term free and is not an end condition.
    if sorted(STATE_NAMES.index(item) % 3 == 0 for item in prescribed) != [False, True]:
        raise ValueError(
            f"prescribed {prescribed} must hold one of each conjugate pair "
            "(velocity or shear, and angular_velocity or moment)"
        )
    e = np.zeros((2, 4))
    for row, item in enumerate(prescribed):
        e[row, STATE_NAMES.index(item)] = 1.0
    f = np.zeros((2, len(actuators)))
    for col, kind in enumerate(actuators):
        if kind not in _ACTUATED_ROW:
            raise ValueError(f"actuator {kind!r} is not 'moment' or 'force'")
        if _ACTUATED_ROW[kind] in prescribed:
            f[prescribed.index(_ACTUATED_ROW[kind]), col] = 1.0
    rows = np.zeros((len(sensors), 4))
    flags = []
    for k, sensor in enumerate(sensors):
        if sensor not in _SENSORS:
            raise ValueError(f"sensor {sensor!r} is not one of {tuple(_SENSORS)}")
        index, integrated = _SENSORS[sensor]
        rows[k, index] = 1.0
        flags.append(integrated)
    return Junction(name, e, f, tuple(actuators), rows, tuple(flags), tuple(sensors))


# The catalogue -------------------------------------------------------------------------------
def thesis_junction(sensor: str = "angular_velocity") -> Junction:
    """Pinned root driven by a moment actuator (thesis eqs. 2.37–2.55).

    The thesis' "clamped" root with the actuator is this junction: w = 0 is kept, the rotation
    is left to the actuator moment. ``sensor`` is ``angular_velocity`` (eq. 2.55) or ``angle``
    (the FSS piezo sensor).
    """
    return end_junction(
        "pinned root, moment actuator", ["velocity", "moment"], ["moment"], [sensor]
    )


def guided_force_junction(sensor: str = "velocity") -> Junction:
    """The dual: guided root (θ = 0), force actuator, velocity (or displacement) sensor."""
    return end_junction(
        "guided root, force actuator", ["angular_velocity", "shear"], ["force"], [sensor]
    )


def free_moment_junction(sensor: str = "angular_velocity") -> Junction:
    """Free root driven by a moment actuator only (shear held at zero)."""
    return end_junction("free root, moment actuator", ["moment", "shear"], ["moment"], [sensor])


def free_two_input_junction() -> Junction:
    """Free root with moment and force actuators and angular-velocity and velocity sensors."""
    return end_junction(
        "free root, moment and force actuators",
        ["moment", "shear"],
        ["moment", "force"],
        ["angular_velocity", "velocity"],
    )


def passive_end(kind: str) -> Junction:
    """An uncontrolled end: ``clamped``, ``pinned``, ``free`` or ``guided``."""
    prescribed = {
        "clamped": ["velocity", "angular_velocity"],
        "pinned": ["velocity", "moment"],
        "free": ["moment", "shear"],
        "guided": ["angular_velocity", "shear"],
    }
    if kind not in prescribed:
        raise ValueError(f"end kind {kind!r} is not one of {tuple(prescribed)}")
    return end_junction(f"{kind} end", prescribed[kind])


def with_springs(junction: Junction, translational_n_per_m: float, rotational_nm_per_rad: float):
    """The junction with grounded root springs (k_w N/m, k_θ N·m/rad; 0 for none). A
    translational spring frees ẇ: the velocity row becomes the shear row it acts on."""
    from dataclasses import replace

    e = np.array(junction.boundary_rows)
    f = np.array(junction.actuator_columns)
    if translational_n_per_m > 0.0:
        held = np.flatnonzero(e[:, 0] != 0.0)
        if held.size:
            e[held[0]] = [0.0, 0.0, 0.0, 1.0]
            f[held[0]] = 0.0
    return replace(
        junction,
        name=junction.name + " with root springs",
        boundary_rows=e,
        actuator_columns=f,
        translational_stiffness_n_per_m=float(translational_n_per_m),
        rotational_stiffness_nm_per_rad=float(rotational_nm_per_rad),
    )


def root_junction(root: str, springs: tuple[float, float] = (0.0, 0.0)) -> Junction:
    """The actuated junction the FSS patch makes at a beam root of the given kind.

    A clamped or pinned root with the moment actuator is the thesis junction (the actuator
    takes over the rotation); a free root is :func:`free_moment_junction`; a guided root holds
    the rotation, so its moment actuator is given no row and :func:`four_block` rejects it.
    A beam clamped to a rigid hub is designed as clamped: the hub's inertia makes its rim a
    clamp for the travelling waves above the hub's own rigid-body frequency (zero for a free
    hub), which is every frequency the design concerns.

    ``springs`` (k_w N/m, k_θ N·m/rad) makes the root compliant (:func:`with_springs`): the
    rotational spring acts in parallel with the moment actuator.
    """
    if any(k > 0.0 for k in springs):
        return with_springs(root_junction(root), *springs)
    if root in ("clamped", "pinned", "hub"):
        return thesis_junction()
    if root == "free":
        return free_moment_junction()
    if root == "guided":
        return end_junction(
            "guided root, moment actuator",
            ["angular_velocity", "shear"],
            ["moment"],
            ["angular_velocity"],
        )
    raise ValueError(f"root {root!r} is not one of clamped, pinned, hub, free, guided")


# Four-block form ------------------------------------------------------------------------------
@dataclass(frozen=True)
class FourBlock:
    """``b = S a + B u``, ``y = T a + G u`` at each ``s`` (eqs. 2.41–2.42).

    Shapes: ``S (n, 2, 2)``, ``B (n, 2, m)``, ``T (n, r, 2)``, ``G (n, r, m)``, ``s (n,)``.
    """

    s: np.ndarray
    S: np.ndarray
    B: np.ndarray
    T: np.ndarray
    G: np.ndarray


def four_block(junction: Junction, s: complex | np.ndarray, medium: WaveMedium) -> FourBlock:
    """The four-block matrices of ``junction`` at the Laplace variables ``s`` (rad/s).

    Raises
    ------
    ValueError
        If the boundary rows do not determine the outgoing waves, or an actuator cannot
        influence them (its column of B vanishes).
    """
    s = check_s(s)
    basis = wave_basis(s, medium)
    incoming, outgoing = basis[:, :, :2], basis[:, :, 2:]
    rows, columns = junction.boundary_rows_at(s, medium)
    e_out = rows @ outgoing
    e_in = rows @ incoming
    # Conditioning is judged on the column-scaled matrix: P's columns scale with powers of p.
    scaled = e_out / np.linalg.norm(outgoing, axis=1)[:, None, :]
    if np.any(np.linalg.cond(scaled) > 1e12):
        raise ValueError(
            f"the boundary rows of junction {junction.name!r} do not determine the outgoing "
            "waves (prescribe one of ẇ/Q and one of θ̇/M)"
        )
    scatter = -np.linalg.solve(e_out, e_in)
    inputs = np.linalg.solve(e_out, columns)
    for k, kind in enumerate(junction.actuators):
        if not np.all(np.linalg.norm(inputs[:, :, k], axis=1) > 0.0):
            raise ValueError(
                f"actuator {k} ({kind}) of junction {junction.name!r} cannot influence the "
                "outgoing waves: the junction does not let it drive its boundary row"
            )
    integrate = np.where(
        np.asarray(junction.integrated, dtype=bool)[None, :], 1.0 / s[:, None], 1.0
    )
    rows = integrate[:, :, None] * junction.sensor_rows[None, :, :]
    sensed = rows @ outgoing
    return FourBlock(
        s=s,
        S=scatter,
        B=inputs,
        T=rows @ incoming + sensed @ scatter,
        G=sensed @ inputs,
    )
