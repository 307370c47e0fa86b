"""The sampled-data loop of the lab, compiled: plant, sensor, A/D, controller, D/A, amplifier.

Per sample k (period T):

1. plant outputs y_k = C x_k (the first is the sensor angle θ, rad);
2. sensor volts v = θ / sensor_gain + n_k (seeded band-limited noise);
3. A/D: clipped to ±range, rounded to the LSB (mid-tread) when quantization is on;
4. controller on the angle estimate e = v_q · sensor_gain: u = C_c x_c + D_c e, then
   x_c ← A_c x_c + B_c e; the commanded moment is M_cmd = −u (N·m);
5. D/A volts M_cmd / (actuator_gain · amplifier_gain), clipped ±D/A range; × amplifier gain,
   clipped ±amplifier limit; applied moment M = V · actuator_gain;
6. the plant advances exactly over the sample with M (+ disturbance) held (zero-order hold):
   x_{k+1} = Φ x_k + Γ (M e₀ + d_k). With a computation delay τ = dT + τ′ (the plant's
   ``delay_s``) the held moment switches at τ′ into the sample, d samples late: the
   interval is integrated in its two parts, x_{k+1} = Φ x_k + Γ₀ M_{k−d} + Γ₁ M_{k−d−1}
   + Γ d_k (:mod:`waveabsorb.plant.delay`); the disturbances are not delayed.

The loop is a Numba kernel (:func:`~waveabsorb.experiment.kernels.run_loop`) because it
is a per-sample recursion with branches (saturation, rounding) that no vectorized NumPy or
SciPy routine expresses. Only the sample-to-sample chain θ → A/D code → amplifier volts →
next θ is on its critical path, with the gains folded into constants:

* the plant's block-diagonal state matrix is kept as flat per-field rows (one 2×2 block
  per mode; 16 modes cost one vectorized pass, not a 32×32 matvec), and the next θ is
  C·(the free motion, known a sample ahead) plus a constant times the moment, so its sum
  is formed while the rest of the sample runs;
* the controller, a cascade of first- and second-order sections, is stepped section by
  section (O(n) per sample, not O(n²)); its output is known before the reading but for
  D·e. A controller that is not such a cascade is stepped densely.

The records equal those of the plain per-sample recursion up to the rounding of the
reordered sums (~1e-16 relative); an A/D code can only differ where a reading falls on an
exact half-LSB tie, which noise makes a measure-zero event.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import check_count
from waveabsorb._display import Rows, Summary, num
from waveabsorb.controllers.realtime import DiscreteController
from waveabsorb.experiment.hardware import Hardware
from waveabsorb.experiment.kernels import cascade_layout, plant_layout, run_loop
from waveabsorb.plant.sampled import DiscreteModalPlant


@dataclass(frozen=True, repr=False)
class EmulatorResult(Summary):
    """One emulated run.

    Attributes
    ----------
    time_s
        Sample times (s), shape ``(n,)``.
    outputs
        Plant outputs at the samples ``(n, n_out)`` (first: the true sensor angle θ, rad).
    output_names
        Their names.
    sensor_v
        The A/D reading (V): sensor volts plus noise, clipped and quantized.
    actuator_v
        The amplifier output held over each sample (V).
    moment_nm
        The applied actuator moment (N·m).
    disturbance
        The disturbance samples per plant input ``(n, n_in)``.
    adc_clips, dac_saturations, amplifier_saturations
        Samples at which the A/D range, the D/A range or the amplifier limit clipped.
    max_voltage_step_v
        Largest |ΔV| of the amplifier output between consecutive samples (V).
    final_state, final_controller_state
        Plant and controller states after the last sample.
    """

    time_s: np.ndarray
    outputs: np.ndarray
    output_names: tuple[str, ...]
    sensor_v: np.ndarray
    actuator_v: np.ndarray
    moment_nm: np.ndarray
    disturbance: np.ndarray
    adc_clips: int
    dac_saturations: int
    amplifier_saturations: int
    max_voltage_step_v: float
    final_state: np.ndarray
    final_controller_state: np.ndarray

    @property
    def theta_rad(self) -> np.ndarray:
        """The true sensor angle θ (rad)."""
        return self.outputs[:, 0]

    @property
    def saturation_events(self) -> int:
        """Samples at which the D/A or the amplifier saturated."""
        return self.dac_saturations + self.amplifier_saturations

    def _summary(self) -> tuple[str, Rows]:
        t = self.time_s
        span = float(t[-1] - t[0]) if t.size else 0.0

        def peak(x: np.ndarray) -> str:
            return num(float(np.max(np.abs(x)))) if x.size else "—"

        return f"EmulatorResult: {t.size} samples over {span:g} s", [
            (
                "peak",
                f"|θ| {peak(self.theta_rad)} rad, |M| {peak(self.moment_nm)} N·m, "
                f"|V| {peak(self.actuator_v)} V to the amplifier",
            ),
            (
                "clipping",
                f"A/D {self.adc_clips}, D/A {self.dac_saturations}, amplifier "
                f"{self.amplifier_saturations} samples",
            ),
            ("largest voltage step", f"{num(self.max_voltage_step_v)} V"),
            (
                "records",
                ".time_s, .outputs (" + ", ".join(self.output_names) + "), .sensor_v, "
                ".actuator_v, .moment_nm",
            ),
        ]


def band_limited_noise(
    count: int, rms_v: float, bandwidth_hz: float, dt: float, rng: np.random.Generator
) -> np.ndarray:
    """Gaussian noise samples of RMS ``rms_v`` (V) and bandwidth ``bandwidth_hz`` (Hz).

    White noise through a second-order Butterworth low-pass at the bandwidth (if below
    Nyquist), scaled by the filter's exact white-noise RMS gain, so the expected RMS is
    ``rms_v`` whatever the bandwidth. The filter starts in steady state (a warm-up of the
    same noise is run and discarded).
    """
    check_count(count, "count", 0)
    if rms_v == 0.0 or count == 0:
        return np.zeros(count)
    white_count = count
    nyquist = 0.5 / dt
    if not math.isfinite(bandwidth_hz) or bandwidth_hz >= nyquist:
        return rms_v * rng.standard_normal(white_count)
    from scipy.signal import butter, lfilter

    b, a = butter(2, bandwidth_hz, fs=1.0 / dt)
    warm = int(np.ceil(20.0 / (bandwidth_hz * dt))) + 10
    impulse = np.zeros(warm * 10)
    impulse[0] = 1.0
    gain = float(np.sqrt(np.sum(lfilter(b, a, impulse) ** 2)))
    shaped = lfilter(b, a, rng.standard_normal(count + warm))[warm:]
    return rms_v / gain * shaped


def emulate(
    plant: DiscreteModalPlant,
    controller: DiscreteController | None,
    hardware: Hardware,
    steps: int,
    *,
    disturbance: np.ndarray | None = None,
    initial_state: np.ndarray | None = None,
    control_from_step: int = 0,
    rng: np.random.Generator | None = None,
    sensor_gain_rad_per_v: float | None = None,
    actuator_gain_nm_per_v: float | None = None,
) -> EmulatorResult:
    """Run the lab loop for ``steps`` samples.

    Parameters
    ----------
    plant
        ZOH-discretized modal plant; input 0 is the actuator moment (N·m), output 0 the
        sensor angle (rad); other inputs (e.g. ``"hub_torque"``) take ``disturbance``.
        Its ``delay_s`` is the computation delay of the moment (exact, any fraction of
        a period).
    controller
        The real-time controller (C: rad → N·m, applied as M = −C θ), or ``None`` (open
        loop). Its state is not changed; the run starts from ``controller.state``. Any
        other object with ``dt``, ``reset()`` and ``step(e) → u`` (the compiled C
        controller, :func:`waveabsorb.export.compiled.compiled_loop_controller`) is reset
        and stepped sample by sample instead (:mod:`.stepped`).
    hardware
        Electronics; its sampling period must equal ``plant.dt``.
    steps
        Number of samples.
    disturbance
        Per-sample values added to each plant input, shape ``(steps, n_in)`` (N·m); the
        thesis' BEAM.M disturbance is column 0 (added to the actuator moment).
    initial_state
        Plant state ``[ω₁η₁, η̇₁, …]`` at sample 0 (default at rest).
    control_from_step
        Sample at which the controller is switched on (before it: zero output, state held).
    rng
        Source of the noise (default ``numpy.random.default_rng(0)``).
    sensor_gain_rad_per_v, actuator_gain_nm_per_v
        Transducer constants when the hardware leaves them ``None`` (e.g. the beam's patch).

    Returns
    -------
    EmulatorResult
        The records (sensor volts, amplifier volts, applied moment, outputs) and the
        saturation counts.

    Examples
    --------
    >>> import waveabsorb as wa
    >>> from waveabsorb.controllers.realtime import DiscreteController
    >>> from waveabsorb.experiment.hardware import Hardware
    >>> beam = wa.fss()
    >>> setup = wa.build_loop(beam, wa.LoopSettings(gain=3.0))
    >>> run = wa.emulate(setup.plant, DiscreteController.from_zpk(setup.controller),
    ...                  Hardware(), 500, sensor_gain_rad_per_v=beam.patch.sensor_gain_rad_per_v,
    ...                  actuator_gain_nm_per_v=beam.patch.actuator_gain_nm_per_v)
    >>> run.sensor_v.shape, run.saturation_events
    ((500,), 0)
    """
    steps = check_count(steps, "steps", 1)
    check_count(control_from_step, "control_from_step", 0)
    if not np.isclose(plant.dt, hardware.dt, rtol=1e-12, atol=0):
        raise ValueError(
            f"plant dt = {plant.dt:g} s differs from the hardware's 1/sample_rate_hz = "
            f"{hardware.dt:g} s"
        )
    if plant.method != "zoh":
        raise ValueError(f"the emulator needs the exact ZOH plant (got {plant.method!r})")
    if np.any(plant.feedthrough != 0.0):
        raise ValueError("the plant must be strictly proper (no feedthrough)")
    sensor_gain = _gain(hardware.sensor_gain_rad_per_v, sensor_gain_rad_per_v, "sensor")
    actuator_gain = _gain(hardware.actuator_gain_nm_per_v, actuator_gain_nm_per_v, "actuator")
    n_modes = plant.n_modes
    n_in = plant.input_blocks.shape[2]
    if disturbance is None:
        dist = np.zeros((steps, n_in))
    else:
        dist = np.asarray(disturbance, dtype=float)
        if dist.ndim == 1 and n_in == 1:
            dist = dist[:, None]
        if dist.shape != (steps, n_in) or not np.all(np.isfinite(dist)):
            raise ValueError(
                f"disturbance must be finite, shape ({steps}, {n_in}) (got {dist.shape})"
            )
    x0 = np.zeros(2 * n_modes) if initial_state is None else np.asarray(initial_state, float)
    if x0.shape != (2 * n_modes,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"initial_state must be {2 * n_modes} finite values (got {x0.shape})")
    external = controller is not None and not isinstance(controller, DiscreteController)
    if controller is None or external:
        ac, bc, cc, dc = np.zeros((0, 0)), np.zeros(0), np.zeros(0), 0.0
        xc0 = np.zeros(0)
    else:
        if not np.isclose(controller.dt, plant.dt, rtol=1e-12, atol=0):
            raise ValueError(f"controller dt = {controller.dt} differs from plant dt {plant.dt}")
        a, b, c, d = controller.matrices()
        ac, bc, cc, dc = a, b[:, 0].copy(), c[0].copy(), float(d[0, 0])
        xc0 = controller.state
    if external and not np.isclose(controller.dt, plant.dt, rtol=1e-12, atol=0):
        raise ValueError(f"controller dt = {controller.dt} differs from plant dt {plant.dt}")
    rng = np.random.default_rng(0) if rng is None else rng
    noise = band_limited_noise(
        steps, hardware.noise_rms_v, hardware.noise_bandwidth_hz, plant.dt, rng
    )
    if external:
        return _emulate_stepped(
            plant, controller, hardware, dist, noise, x0, control_from_step, sensor_gain,
            actuator_gain,
        )  # fmt: skip
    n_out = plant.output.shape[0]
    phi, h, gamma, cout, g_out, now, past = plant_layout(
        plant.blocks, plant.input_blocks, plant.output, moment_blocks(plant)
    )
    x = np.zeros((2, phi.shape[1]))
    x[:, :n_modes] = x0.reshape(n_modes, 2).T
    active = np.flatnonzero(np.any(dist != 0.0, axis=0)).astype(np.int64)
    layout = cascade_layout(ac, bc, cc)
    if layout is None:
        layout = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 8)))
    y = np.empty((steps, n_out))
    v_meas = np.empty(steps)
    v_amp = np.empty(steps)
    moment = np.empty(steps)
    counts = np.zeros(3, dtype=np.int64)
    lsb = hardware.adc_lsb_v
    max_step, xc_end = run_loop(
        phi, h, gamma, cout, g_out, now, past, active, *layout, np.ascontiguousarray(ac), bc,
        cc, dc, x[0], x[1], xc0, np.ascontiguousarray(dist), noise, sensor_gain, actuator_gain,
        hardware.amplifier_gain, hardware.adc_range_v, lsb,
        bool(hardware.quantization and lsb > 0.0), hardware.dac_limit_v,
        hardware.amplifier_limit_v, control_from_step, y, v_meas, v_amp, moment, counts,
    )  # fmt: skip
    return EmulatorResult(
        time_s=np.arange(steps) * plant.dt,
        outputs=y,
        output_names=plant.continuous.output_names,
        sensor_v=v_meas,
        actuator_v=v_amp,
        moment_nm=moment,
        disturbance=dist,
        adc_clips=int(counts[0]),
        dac_saturations=int(counts[1]),
        amplifier_saturations=int(counts[2]),
        max_voltage_step_v=float(max_step),
        final_state=x[:, :n_modes].T.ravel(),
        final_controller_state=xc_end,
    )


def moment_blocks(plant: DiscreteModalPlant) -> np.ndarray | None:
    """The moment's share of the next state ``(q + 1, n_modes, 2)``: of the moment now
    (lag 0) and of the moments j = 1 … q samples before, for a delayed plant (``None``
    without a delay: the moment is input 0)."""
    if plant.split_input_blocks is None:
        return None
    d, fraction = plant.delay_samples, plant.delay_fraction_s > 0.0
    lags = np.zeros((plant.delay_states + 1, plant.n_modes, 2))
    if fraction:
        lags[d] = plant.split_input_blocks[:, :, 0]
        lags[d + 1] = plant.split_input_blocks[:, :, 1]
    else:
        lags[d] = plant.input_blocks[:, :, 0]
    return lags


def _emulate_stepped(
    plant, controller, hardware, dist, noise, x0, control_from, sensor_gain, actuator_gain
) -> EmulatorResult:
    """:func:`emulate` with a controller that only offers ``step`` (e.g. compiled C)."""
    from waveabsorb.experiment.stepped import run_stepped

    a, b, c, _ = plant.state_space()
    moment_column = None
    if plant.delay_s:  # the moment through the delay, the disturbances not
        moment_column = b[:, 0].copy()
        _, b_now, _, _ = plant.undelayed_state_space()
        b = np.zeros_like(b)
        b[: b_now.shape[0]] = b_now
        x0 = np.concatenate([x0, np.zeros(a.shape[0] - x0.size)])
    lsb = hardware.adc_lsb_v
    y, v_meas, v_amp, moment, counts, max_step, x = run_stepped(
        a, b, c, controller, dist, noise, x0, moment_column=moment_column,
        sensor_gain=sensor_gain,
        actuator_gain=actuator_gain, amp_gain=hardware.amplifier_gain,
        adc_range=hardware.adc_range_v, lsb=lsb,
        quantize=bool(hardware.quantization and lsb > 0.0), dac_limit=hardware.dac_limit_v,
        amp_limit=hardware.amplifier_limit_v, control_from=control_from,
    )  # fmt: skip
    return EmulatorResult(
        time_s=np.arange(dist.shape[0]) * plant.dt,
        outputs=y,
        output_names=plant.continuous.output_names,
        sensor_v=v_meas,
        actuator_v=v_amp,
        moment_nm=moment,
        disturbance=dist,
        adc_clips=counts[0],
        dac_saturations=counts[1],
        amplifier_saturations=counts[2],
        max_voltage_step_v=float(max_step),
        final_state=x[: 2 * plant.n_modes],
        final_controller_state=np.zeros(0),  # the external controller keeps its own
    )


def _gain(configured: float | None, fallback: float | None, which: str) -> float:
    value = configured if configured is not None else fallback
    if value is None or not math.isfinite(value) or value == 0.0:
        raise ValueError(
            f"{which}_gain is not set: give it in the hardware or pass the beam patch's value"
        )
    return float(value)


def warm_up() -> None:
    """Compile (or load the cached) kernel on a one-mode, one-step problem."""
    from waveabsorb.plant.modal import ModalPlant
    from waveabsorb.plant.sampled import discretize_plant

    plant = ModalPlant(
        np.array([1.0]), np.array([0.0]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)),
        ("actuator",), ("sensor",),
    )  # fmt: skip
    hardware = Hardware(sample_rate_hz=100.0, sensor_gain_rad_per_v=1.0, actuator_gain_nm_per_v=1.0)
    controller = DiscreteController(np.zeros((1, 1)), [1.0], [1.0], [1.0], 0.01)
    emulate(discretize_plant(plant, 0.01), controller, hardware, 2)
