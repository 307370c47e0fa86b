"""The truncated modal plant: state space in scaled modal (block-diagonal) form.

Each retained mode i contributes the second-order block

    η̈ᵢ + 2ζᵢωᵢ η̇ᵢ + ωᵢ² ηᵢ = bᵢ·u,      y = Σᵢ (cᵢ ηᵢ + c̃ᵢ η̇ᵢ)

with state ``[ωᵢ ηᵢ, η̇ᵢ]`` (rigid-body modes, ωᵢ = 0, use ``[ηᵢ, η̇ᵢ]``). Scaling the
displacement state by ωᵢ makes each block ``[[0, ω], [−ω, −2ζω]]`` balanced, which keeps
matrix exponentials and eigenvalues accurate up to the highest modes.

Inputs and outputs are named by strings:

* inputs: ``"actuator"`` (the patch moment pair), ``"moment:N"``, ``"force:N"``,
  ``"hub_torque"`` (a torque on a rigid hub root);
* outputs: ``"sensor"`` (rotation difference across the patch), ``"hub"`` (the hub angle ψ),
  ``"theta:N"``, ``"w:N"``,
  ``"tip"`` (w at the last node); append ``"_rate"`` to the kind for its time derivative
  (``"sensor_rate"``, ``"theta_rate:N"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from waveabsorb._checks import read_only
from waveabsorb._display import Rows, Summary, count, listing
from waveabsorb.beam.fe import FEModel
from waveabsorb.beam.modal import ModalModel


@dataclass(frozen=True, repr=False)
class ModalPlant(Summary):
    """A linear plant in modal form.

    Attributes
    ----------
    natural_frequencies_rad_s, damping_ratios
        ωᵢ (rad/s) and ζᵢ of the retained modes, shape ``(n_modes,)``.
    modal_input
        bᵢ for each input, shape ``(n_modes, n_in)``.
    modal_output, modal_output_rate
        cᵢ (displacement-type) and c̃ᵢ (rate-type) for each output, ``(n_out, n_modes)``.
    input_names, output_names
        Labels of the inputs and outputs.
    """

    natural_frequencies_rad_s: np.ndarray
    damping_ratios: np.ndarray
    modal_input: np.ndarray
    modal_output: np.ndarray
    modal_output_rate: np.ndarray
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]

    @property
    def n_modes(self) -> int:
        return int(self.natural_frequencies_rad_s.size)

    @property
    def n_states(self) -> int:
        return 2 * self.n_modes

    def _summary(self) -> tuple[str, Rows]:
        return f"ModalPlant: {count(self.n_modes, 'mode')}, continuous", plant_rows(self)

    @property
    def _scale(self) -> np.ndarray:
        omega = self.natural_frequencies_rad_s
        return np.where(omega > 0.0, omega, 1.0)

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Matrices ``(A, B, C, D)`` of the scaled modal realization (read-only, cached).

        State ordering is ``[ω₁η₁, η̇₁, ω₂η₂, η̇₂, …]``; A is block diagonal.
        """
        return self._state_space

    @cached_property
    def _state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        omega = self.natural_frequencies_rad_s
        zeta = self.damping_ratios
        scale = self._scale
        n = self.n_modes
        a = np.zeros((2 * n, 2 * n))
        idx = 2 * np.arange(n)
        a[idx, idx + 1] = scale
        a[idx + 1, idx] = -(omega**2) / scale
        a[idx + 1, idx + 1] = -2.0 * zeta * omega
        b = np.zeros((2 * n, self.modal_input.shape[1]))
        b[idx + 1] = self.modal_input
        c = np.zeros((self.modal_output.shape[0], 2 * n))
        c[:, idx] = self.modal_output / scale
        c[:, idx + 1] = self.modal_output_rate
        d = np.zeros((c.shape[0], b.shape[1]))
        return read_only(a, b, c, d)

    def evaluate(self, s: np.ndarray) -> np.ndarray:
        """Transfer matrix at complex frequencies ``s`` (rad/s), shape ``(len(s), n_out, n_in)``.

        Evaluated as the modal sum, so it is exact for the truncated model at any ``s``
        away from its poles, with no polynomial or matrix inversion.
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        if not np.all(np.isfinite(s)):
            raise ValueError("s must be finite")
        omega = self.natural_frequencies_rad_s
        denominator = s[:, None] ** 2 + 2.0 * (self.damping_ratios * omega) * s[:, None] + omega**2
        numerator_out = self.modal_output[None] + s[:, None, None] * self.modal_output_rate[None]
        return np.einsum("fok,fk,ki->foi", numerator_out, 1.0 / denominator, self.modal_input)

    def frequency_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """Frequency response at angular frequencies ω (rad/s), shape ``(nfreq, n_out, n_in)``."""
        omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        if omega.size == 0:
            raise ValueError("omega_rad_s must not be empty")
        return self.evaluate(1j * omega)

    def to_control(self, kind: str = "ss"):
        """The plant as a python-control ``StateSpace`` (``kind="ss"``) or ``TransferFunction``
        (``kind="tf"``). python-control is imported here, not at package import."""
        if kind not in ("ss", "tf"):
            raise ValueError(f"kind must be 'ss' or 'tf' (got {kind!r})")
        import control

        sys = control.ss(
            *self.state_space(), inputs=list(self.input_names), outputs=list(self.output_names)
        )
        return sys if kind == "ss" else control.ss2tf(sys)


def _parse(name: str, kinds: Sequence[str]) -> tuple[str, int | None]:
    kind, _, node = name.partition(":")
    if kind not in kinds:
        raise ValueError(f"unknown signal {name!r}: kind must be one of {list(kinds)}")
    if node == "":
        return kind, None
    try:
        return kind, int(node)
    except ValueError:
        raise ValueError(f"signal {name!r}: node must be an integer") from None


def _patch(fe: FEModel):
    if fe.beam.patch is None:
        raise ValueError("the beam has no patch: add a [beam.patch] table")
    return fe.beam.patch


def input_vector(fe: FEModel, name: str) -> np.ndarray:
    """Nodal load vector of a named input (unit moment N·m or force N)."""
    if name == "hub_torque":
        # A torque on the rigid hub (e.g. the momentum wheel's reaction) acts on ψ alone.
        if fe.beam.root != "hub":
            raise ValueError(f"input 'hub_torque' needs root = 'hub' (root is {fe.beam.root!r})")
        vec = np.zeros(fe.n_dof)
        vec[0] = 1.0  # ψ is reduced DOF 0 (θ₀ too, unless a compliant clamp frees it)
        return vec
    kind, node = _parse(name, ("actuator", "moment", "force"))
    if kind == "actuator":
        patch = _patch(fe)
        return fe.load_vector({(patch.end_node, "theta"): 1.0, (patch.start_node, "theta"): -1.0})
    if node is None:
        raise ValueError(f"input {name!r} needs a node, e.g. '{kind}:3'")
    fe.dof(node, "w")  # validates the node index
    return fe.load_vector({(node, "theta" if kind == "moment" else "w"): 1.0})


def output_vector(fe: FEModel, name: str) -> tuple[np.ndarray, bool]:
    """Selection vector of a named output over the free DOFs, and whether it is a rate."""
    head, sep, tail = name.partition(":")
    rate = head.endswith("_rate")
    base = head.removesuffix("_rate") + sep + tail
    kind, node = _parse(base, ("sensor", "theta", "w", "tip", "hub"))
    if kind == "hub":  # the hub angle ψ, reduced DOF 0
        if fe.beam.root != "hub" or node is not None:
            raise ValueError(f"output {name!r} needs root = 'hub' and no node")
        vec = np.zeros(fe.n_dof)
        vec[0] = 1.0
    elif kind == "sensor":
        patch = _patch(fe)
        vec = fe.load_vector({(patch.end_node, "theta"): 1.0, (patch.start_node, "theta"): -1.0})
    elif kind == "tip":
        vec = fe.load_vector({(fe.beam.n_elements, "w"): 1.0})
    else:
        if node is None:
            raise ValueError(f"output {name!r} needs a node, e.g. '{kind}:3'")
        fe.dof(node, "w")
        vec = fe.load_vector({(node, kind): 1.0})
    return vec, rate


def modal_plant(
    modal: ModalModel,
    modes: int | None = None,
    *,
    inputs: Sequence[str] = ("actuator",),
    outputs: Sequence[str] = ("sensor",),
    damping_ratios: Sequence[float] | None = None,
) -> ModalPlant:
    """Truncate a modal model to its first ``modes`` modes and form the plant.

    Parameters
    ----------
    modal
        Output of :func:`waveabsorb.beam.modal.modal_analysis`.
    modes
        Number of retained modes (default: all that ``modal`` has).
    inputs, outputs
        Signal names (see the module docstring).
    damping_ratios
        ζ per retained mode; defaults to the beam's ``damping_ratio``.
    """
    n = modal.n_modes if modes is None else modes
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= modal.n_modes:
        raise ValueError(f"modes must be an integer in 1..{modal.n_modes} (got {modes!r})")
    if not inputs or not outputs:
        raise ValueError("inputs and outputs must each name at least one signal")
    fe = modal.fe
    zeta = (
        modal.fe.beam.damping_ratios(n)
        if damping_ratios is None
        else np.asarray(damping_ratios, dtype=float)
    )
    if zeta.shape != (n,) or np.any(~np.isfinite(zeta)) or np.any(zeta < 0) or np.any(zeta >= 1):
        raise ValueError(f"damping_ratios must be {n} values in [0, 1) (got {damping_ratios})")
    shapes = modal.mode_shapes[:, :n]
    b = np.column_stack([shapes.T @ input_vector(fe, name) for name in inputs])
    c = np.zeros((len(outputs), n))
    c_rate = np.zeros((len(outputs), n))
    for row, name in enumerate(outputs):
        vec, rate = output_vector(fe, name)
        (c_rate if rate else c)[row] = shapes.T @ vec
    return ModalPlant(
        natural_frequencies_rad_s=modal.natural_frequencies_rad_s[:n].copy(),
        damping_ratios=zeta,
        modal_input=b,
        modal_output=c,
        modal_output_rate=c_rate,
        input_names=tuple(inputs),
        output_names=tuple(outputs),
    )


def plant_rows(plant: ModalPlant) -> Rows:
    """The printed rows of a modal plant: frequencies, damping, inputs and outputs."""
    zeta = np.asarray(plant.damping_ratios, dtype=float)
    same = zeta.size > 0 and np.all(zeta == zeta[0])
    return [
        ("frequencies", listing(plant.natural_frequencies_rad_s / (2 * np.pi), "Hz")),
        ("damping ratios", f"{zeta[0]:.4g} for every mode" if same else listing(zeta)),
        ("inputs", ", ".join(plant.input_names)),
        ("outputs", ", ".join(plant.output_names)),
    ]
