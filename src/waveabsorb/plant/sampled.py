"""Sampled-data models of the modal plant: zero-order hold (exact) and Tustin.

Both keep the modal structure: each mode's 2×2 block is discretized in closed form, so a
16-mode plant is 16 small blocks, not a 32×32 matrix exponential. The zero-order-hold
(ZOH) model is exact for a digital loop whose D/A holds its output between samples, and is
the default for loop analysis; Tustin is BEAM.M's choice for the plant and stays
available. A computation delay τ (the controller's output reaches the D/A τ after its
sample) is exact for the ZOH plant at any τ in [0, 100 T] (:mod:`waveabsorb.plant.delay`:
the hold interval split at the fraction of a period).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import Literal

import numpy as np

from waveabsorb._checks import bilinear_constant, check_dt, read_only
from waveabsorb._display import Rows, Summary, count
from waveabsorb.plant.delay import check_delay, delayed_state_space, split_delay
from waveabsorb.plant.modal import ModalPlant, plant_rows

PlantDiscretization = Literal["zoh", "tustin"]
PLANT_DISCRETIZATIONS: tuple[str, ...] = ("zoh", "tustin")


@dataclass(frozen=True, repr=False)
class DiscreteModalPlant(Summary):
    """A discrete plant with block-diagonal state matrix.

    Attributes
    ----------
    continuous
        The plant it was made from.
    dt
        Sampling period (s).
    method
        ``"zoh"`` or ``"tustin"``.
    blocks, input_blocks
        Per-mode Φᵢ ``(n_modes, 2, 2)`` and Γᵢ ``(n_modes, 2, n_in)``.
        Γᵢ is the hold over a whole period: the undelayed inputs' (and, without a delay,
        the actuator's).
    output, feedthrough
        C ``(n_out, 2 n_modes)`` (states ordered as in :class:`ModalPlant`) and D.
    delay_s
        Computation delay τ (s) of input 0, the actuator (ZOH only): the controller's
        output at sample k reaches the D/A at kT + τ. Other inputs are not delayed.
    split_input_blocks
        With a delay: Γ₀ᵢ, Γ₁ᵢ of input 0 ``(n_modes, 2, 2)`` (the hold's parts after and
        before its switch at τ′ into the period; module :mod:`waveabsorb.plant.delay`);
        ``None`` without one.
    """

    continuous: ModalPlant
    dt: float
    method: str
    blocks: np.ndarray
    input_blocks: np.ndarray
    output: np.ndarray
    feedthrough: np.ndarray
    delay_s: float = 0.0
    split_input_blocks: np.ndarray | None = None

    @property
    def n_modes(self) -> int:
        return self.continuous.n_modes

    @property
    def delay_samples(self) -> int:
        """d: the whole sampling periods of the delay."""
        return split_delay(self.delay_s, self.dt)[0] if self.delay_s else 0

    @property
    def delay_fraction_s(self) -> float:
        """τ′ = τ − dT (s), in [0, T)."""
        return split_delay(self.delay_s, self.dt)[1] if self.delay_s else 0.0

    @property
    def delay_states(self) -> int:
        """States the delay adds to :meth:`state_space`: d, plus one if τ′ > 0."""
        return self.delay_samples + int(self.delay_fraction_s > 0.0)

    def _summary(self) -> tuple[str, Rows]:
        nyquist_hz = 0.5 / self.dt
        above = int(np.sum(self.continuous.natural_frequencies_rad_s / (2 * np.pi) > nyquist_hz))
        head = (
            f"DiscreteModalPlant: {count(self.n_modes, 'mode')}, {self.method} at "
            f"T = {self.dt:g} s, {above} above the Nyquist {nyquist_hz:g} Hz"
            + (f", delay {self.delay_s:g} s" if self.delay_s else "")
        )
        return head, plant_rows(self.continuous)

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` (read-only, cached): A block diagonal without a delay; with one,
        the plant's states followed by the :attr:`delay_states` past actuator inputs
        u_{k−1} … u_{k−q} (:func:`waveabsorb.plant.delay.delayed_state_space`)."""
        return self._state_space

    def without_delay(self) -> DiscreteModalPlant:
        """This plant with no computation delay (itself if it has none)."""
        if self.split_input_blocks is None:
            return self
        return replace(self, delay_s=0.0, split_input_blocks=None)

    def undelayed_state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of the plant without its delay (block-diagonal A): every input
        held from the sample, as a disturbance acting on the structure is."""
        return self._undelayed

    @cached_property
    def _state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if self.split_input_blocks is None:
            return self._undelayed
        a, b, c, d = self._undelayed
        split = self.split_input_blocks.reshape(2 * self.n_modes, 2)
        fraction = self.delay_fraction_s > 0.0
        return read_only(*delayed_state_space(a, b, c, d, split, self.delay_samples, fraction))

    @cached_property
    def _undelayed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = self.n_modes
        a = np.zeros((2 * n, 2 * n))
        for i in range(2):
            for j in range(2):
                a[2 * np.arange(n) + i, 2 * np.arange(n) + j] = self.blocks[:, i, j]
        b = self.input_blocks.reshape(2 * n, -1).copy()
        return read_only(a, b, self.output.copy(), self.feedthrough.copy())

    @cached_property
    def siso_sections(self) -> tuple[np.ndarray, ...] | None:
        """Each mode's SISO response as (slope·z + offset) / ((z − φ₁₁)(z − φ₂₂) − φ₁₂φ₂₁).

        Returns ``(p11, p12, p21, p22, slope, offset)``, each ``(n_modes,)``, for a plant with
        one input and one output and no delay (``None`` otherwise): c·adj(zI − Φᵢ)·γᵢ is
        linear in z, so the response is a sum of scalars, read by :meth:`evaluate` and by
        compiled kernels (which take ``None`` to mean: use :meth:`frequency_response`).
        """
        if self.output.shape[0] != 1 or self.input_blocks.shape[2] != 1:
            return None
        if self.split_input_blocks is not None:
            return None
        c = self.output[0].reshape(self.n_modes, 2)
        return read_only(*modal_sections(self.blocks, c, self.input_blocks[:, :, 0]))

    def evaluate(self, z) -> np.ndarray:
        """Transfer matrix at complex ``z``, shape ``(len(z), n_out, n_in)``, via 2×2 inverses.

        With a delay, input 0's column is [C(zI − Φ)⁻¹(Γ₀ + Γ₁ z⁻¹) + D₀ z^{−[τ′>0]}]·z^{−d}:
        the hold's value at the sample instant is the input before the switch.
        """
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        phi = self.blocks
        # (zI − Φ)⁻¹ = adj / det for each mode and each z.
        p11, p12, p21, p22 = phi[:, 0, 0], phi[:, 0, 1], phi[:, 1, 0], phi[:, 1, 1]
        zz = z[:, None]
        det = (zz - p11) * (zz - p22) - p12 * p21
        if (sections := self.siso_sections) is not None:
            slope, offset = sections[4], sections[5]
            siso = ((slope * zz + offset) / det).sum(axis=1) + self.feedthrough[0, 0]
            return siso[:, None, None]
        inv = np.empty((z.size, self.n_modes, 2, 2), dtype=complex)
        inv[..., 0, 0] = (zz - p22) / det
        inv[..., 0, 1] = p12 / det
        inv[..., 1, 0] = p21 / det
        inv[..., 1, 1] = (zz - p11) / det
        c = self.output.reshape(self.output.shape[0], self.n_modes, 2)
        response = np.einsum("omi,fmij,mjn->fon", c, inv, self.input_blocks)
        response = response + self.feedthrough[None]
        if self.split_input_blocks is None:
            return response
        split = np.einsum("omi,fmij,mjn->fon", c, inv, self.split_input_blocks)
        d, fraction = self.delay_samples, self.delay_fraction_s > 0.0
        zinv = 1.0 / z[:, None]
        if fraction:
            now = split[..., 0] + (split[..., 1] + self.feedthrough[None, :, 0]) * zinv
        else:  # a whole-period delay: the undelayed column (feedthrough included) · z^{−d}
            now = response[..., 0]
        response[..., 0] = now * zinv**d
        return response

    def frequency_response(self, omega_rad_s) -> np.ndarray:
        """Response at z = e^{jωT}, shape ``(nfreq, n_out, n_in)``."""
        omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        if omega.size == 0:
            raise ValueError("omega_rad_s must not be empty")
        return self.evaluate(np.exp(1j * omega * self.dt))


def modal_sections(blocks: np.ndarray, c: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per-mode ``(p11, p12, p21, p22, slope, offset)`` of SISO 2×2 blocks: c·adj(zI − Φ)·γ =
    slope·z + offset.

    Parameters
    ----------
    blocks
        Φᵢ ``(n_modes, 2, 2)`` (or the continuous Aᵢ, with s for z).
    c, g
        Each mode's output row and input column, ``(n_modes, 2)``.

    Returns
    -------
    tuple of numpy.ndarray
        Six arrays ``(n_modes,)``.
    """
    p11, p12 = blocks[:, 0, 0].copy(), blocks[:, 0, 1].copy()
    p21, p22 = blocks[:, 1, 0].copy(), blocks[:, 1, 1].copy()
    slope = c[:, 0] * g[:, 0] + c[:, 1] * g[:, 1]
    offset = (
        -c[:, 0] * p22 * g[:, 0] + c[:, 0] * p12 * g[:, 1]
        + c[:, 1] * p21 * g[:, 0] - c[:, 1] * p11 * g[:, 1]
    )  # fmt: skip
    return p11, p12, p21, p22, slope, offset


def _continuous_blocks(plant: ModalPlant) -> tuple[np.ndarray, np.ndarray]:
    """Per-mode 2×2 blocks of A and 2×n_in blocks of B, read off the modal realization."""
    a, b, _, _ = plant.state_space()
    n = plant.n_modes
    blocks = a.reshape(n, 2, n, 2)[np.arange(n), :, np.arange(n), :]
    return blocks, b.reshape(n, 2, -1)


def _inverse_2x2(m: np.ndarray) -> np.ndarray:
    """Inverse of a stack of 2×2 matrices in closed form."""
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    inverse = np.empty_like(m)
    inverse[:, 0, 0], inverse[:, 1, 1] = m[:, 1, 1] / det, m[:, 0, 0] / det
    inverse[:, 0, 1], inverse[:, 1, 0] = -m[:, 0, 1] / det, -m[:, 1, 0] / det
    return inverse


def _zoh(plant: ModalPlant, dt: float, delay_s: float = 0.0) -> DiscreteModalPlant:
    """Exact ZOH discretization, mode by mode in closed form (:func:`_zoh_blocks`).

    With a delay τ = dT + τ′ (τ′ > 0) the actuator's hold interval is split at τ′:
    Γ₀ = ∫₀^{T−τ′} e^{As} ds B and Γ₁ = e^{A(T−τ′)} ∫₀^{τ′} e^{As} ds B, each by the same
    closed forms over T − τ′ and τ′ (:mod:`waveabsorb.plant.delay`).
    """
    blocks_c, inputs_c = _continuous_blocks(plant)
    phi, integral = _zoh_blocks(plant, blocks_c, dt)
    gamma = integral @ inputs_c
    _, _, c, d = plant.state_space()
    if delay_s == 0.0:
        return DiscreteModalPlant(plant, dt, "zoh", phi, gamma, c, d)
    _, fraction = split_delay(delay_s, dt)
    split = np.zeros((plant.n_modes, 2, 2))
    if fraction == 0.0:
        split[:, :, 0] = gamma[:, :, 0]
    else:
        phi_after, integral_after = _zoh_blocks(plant, blocks_c, dt - fraction)
        _, integral_before = _zoh_blocks(plant, blocks_c, fraction)
        actuator = inputs_c[:, :, :1]
        split[:, :, 0] = (integral_after @ actuator)[:, :, 0]
        split[:, :, 1] = (phi_after @ (integral_before @ actuator))[:, :, 0]
    return DiscreteModalPlant(plant, dt, "zoh", phi, gamma, c, d, delay_s, split)


def _zoh_blocks(plant: ModalPlant, blocks_c: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Per mode e^{Ah} and ∫₀ʰ e^{As} ds ``(n_modes, 2, 2)``, in closed form.

    For a block A with eigenvalues λ = −ζω ± jω_d:
    e^{Ah} = Re(e^{λh}) I + Im(e^{λh})/ω_d (A + ζω I) and
    ∫₀ʰ e^{As} ds = Re(J) I + Im(J)/ω_d (A + ζω I) with J = (e^{λh} − 1)/λ evaluated with
    ``expm1`` (no cancellation at small ωh). Rigid-body modes (ω = 0) use the double
    integrator's exact formulas.
    """
    omega = plant.natural_frequencies_rad_s
    zeta = plant.damping_ratios
    eye = np.eye(2)
    phi = np.empty_like(blocks_c)
    integral = np.empty_like(blocks_c)
    for i, (w, z) in enumerate(zip(omega, zeta, strict=True)):
        if w == 0.0:
            phi[i] = [[1.0, h], [0.0, 1.0]]
            integral[i] = [[h, h**2 / 2], [0.0, h]]
            continue
        wd = w * np.sqrt(1.0 - z * z)
        lam = complex(-z * w, wd)
        shifted = blocks_c[i] + z * w * eye
        e = np.exp(lam * h)
        j = np.expm1(lam * h) / lam
        phi[i] = e.real * eye + (e.imag / wd) * shifted
        integral[i] = j.real * eye + (j.imag / wd) * shifted
    return phi, integral


def _tustin(
    plant: ModalPlant, dt: float, *, prewarp_rad_s: float | None = None
) -> DiscreteModalPlant:
    """Tustin (bilinear) discretization per mode, optionally prewarped.

    With c = T/2 (or tan(ω₀T/2)/ω₀): Φ = (I − cA)⁻¹(I + cA), Γ = 2c (I − cA)⁻¹ B,
    C_d = C (I − cA)⁻¹, D_d = D + c C (I − cA)⁻¹ B — the same map as SciPy's bilinear
    ``cont2discrete``, applied to each 2×2 block.
    """
    c_factor = bilinear_constant(dt, prewarp_rad_s)
    blocks_c, inputs_c = _continuous_blocks(plant)
    eye = np.eye(2)
    left = eye - c_factor * blocks_c
    left_inv = _inverse_2x2(left)
    phi = left_inv @ (eye + c_factor * blocks_c)
    gamma = 2.0 * c_factor * (left_inv @ inputs_c)
    _, _, c, d = plant.state_space()
    n = plant.n_modes
    c_blocks = c.reshape(c.shape[0], n, 2)
    c_d = np.einsum("omi,mij->omj", c_blocks, left_inv).reshape(c.shape[0], 2 * n)
    d_d = d + c_factor * np.einsum("omi,mij,mjn->on", c_blocks, left_inv, inputs_c)
    return DiscreteModalPlant(plant, dt, "tustin", phi, gamma, c_d, d_d)


def discretize_plant(
    plant: ModalPlant,
    dt: float,
    method: PlantDiscretization = "zoh",
    *,
    prewarp_rad_s: float | None = None,
    delay_s: float = 0.0,
) -> DiscreteModalPlant:
    """Discretize the plant by ``"zoh"`` (default, exact for a sampled loop) or ``"tustin"``.

    Parameters
    ----------
    plant
        The continuous modal plant.
    dt
        Sampling period T (s).
    method
        ``"zoh"`` (:func:`_zoh`) or ``"tustin"`` (:func:`_tustin`).
    prewarp_rad_s
        Tustin only: match the continuous response at this frequency (rad/s).
    delay_s
        ZOH only: computation delay τ (s) of input 0, in [0, 100 T]
        (:data:`waveabsorb.plant.delay.MAX_DELAY_SAMPLES`), exact at any fraction of a
        period. Tustin refuses a delay: its bilinear map has no exact counterpart of a hold
        that switches inside the period.

    Returns
    -------
    DiscreteModalPlant
    """
    dt = check_dt(dt)
    if method not in PLANT_DISCRETIZATIONS:
        raise ValueError(f"method must be one of {PLANT_DISCRETIZATIONS} (got {method!r})")
    if method == "zoh" and prewarp_rad_s is not None:
        raise ValueError("prewarp_rad_s applies to Tustin only")
    delay_s = check_delay(delay_s, dt)
    if method == "tustin" and delay_s:
        raise ValueError(
            "delay_s needs the ZOH plant: a computation delay is exact for the zero-order "
            "hold only (use method 'zoh')"
        )
    return _discretize(plant, dt, method, prewarp_rad_s, delay_s)


def _discretize(
    plant: ModalPlant,
    dt: float,
    method: str,
    prewarp_rad_s: float | None = None,
    delay_s: float = 0.0,
) -> DiscreteModalPlant:
    """:func:`discretize_plant` on checked arguments."""
    if method == "zoh":
        return _zoh(plant, dt, delay_s)
    return _tustin(plant, dt, prewarp_rad_s=prewarp_rad_s)
