"""The lab's hardware, momentum wheel and hub: validated, immutable settings.

These are the ``[experiment]`` table of a config file (``[experiment.hardware]``,
``[experiment.wheel]``, ``[experiment.hub]``). Defaults are the thesis' values where it
gives them (Strong 1994, §§II.D, IV.A–B) and documented assumptions where it does not:

| setting               | default         | source                                          |
|-----------------------|-----------------|-------------------------------------------------|
| sample rate           | 100 Hz          | thesis §IV.B.1 (50, 200, 400 Hz also tried)     |
| sensor gain           | patch value     | −1.378e-4 rad/V, eq. 2.72 (from ``beam.patch``) |
| actuator gain         | patch value     | 0.01675 N·m/V, eq. 2.79 (from ``beam.patch``)   |
| D/A range             | ±10 V           | thesis §IV.A (AC-100 output)                    |
| amplifier gain, limit | 7.5, ±75 V      | thesis §IV.A (two Kepco amplifiers in series)   |
| sensor noise          | 0.02 V RMS      | assumption (1)                                  |
| noise bandwidth       | 200 Hz          | assumption (wide-band: aliases at 100 Hz)       |
| A/D                   | 12 bit ±10 V    | assumption (not given)                          |
| wheel scale           | 300 RPM/V       | thesis §IV.A                                    |
| wheel inertia         | 0.01 kg·m²      | assumption: a small reaction wheel (not given)  |
| wheel modulation      | ±1.5 mV         | assumption (2)                                  |
| hub inertia, radius   | 10 kg·m², 0.3 m | assumption (3)                                  |

(1) The thesis reports "high frequency noise" but no level. (2) Not given: with the
inertia above, the open-loop resonant sensor reading is ~5 V, half the A/D range (a deeper
modulation clips it). (3) The FSS centre body, a ~90 kg disc ~0.95 m across; not given.

Limits may be ``inf`` (no saturation); ``quantization = false`` turns the A/D rounding
off (its range clipping stays, unless ``adc_range_v = inf``).
"""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field, model_validator

from waveabsorb.beam.description import Real

_SETTINGS = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=True)

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
SAMPLE_RATE_HZ = (40.0, 2_000.0)
"""Controller rates accepted (Hz): the runs record 60–120 s, so 2 kHz is a quarter of a
million samples a run, and the whole experiment stays within seconds; below 40 Hz the
Nyquist frequency falls under the 14 Hz high-pass that isolates mode 2 (thesis §IV.B.2).
The thesis ran 50–400 Hz."""
VOLTS = (1e-6, 1e6)
"""Ranges, limits and noise levels in volts."""
GAIN_RANGE = (1e-6, 1e6)
"""An amplifier's gain, a transducer's constant (in its own units, by magnitude)."""


def _finite(model: BaseModel, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(model, name)
        if value is not None and not math.isfinite(value):
            raise ValueError(f"{name} must be finite (got {value!r})")


class Hardware(BaseModel):
    """The digital loop's electronics (thesis Fig. 14).

    Attributes
    ----------
    sample_rate_hz
        Controller sampling rate (Hz); the sampling period is its inverse.
    sensor_gain_rad_per_v, actuator_gain_nm_per_v
        Transducer constants; ``None`` takes them from the beam's patch.
    noise_rms_v, noise_bandwidth_hz
        Additive sensor noise: RMS (V) and the bandwidth (Hz) of the low-pass that shapes
        white noise (``inf`` or ≥ Nyquist: white at the sample rate).
    adc_bits, adc_range_v, quantization
        A/D converter: resolution, input range ±``adc_range_v`` (V, clipped), rounding on.
    dac_limit_v, amplifier_gain, amplifier_limit_v
        D/A output range ±V, amplifier gain (V/V) and output limit ±V.
    sensor_filter_rad_s
        Optional extra second-order (ζ = 0.707) digital low-pass on the A/D reading
        before the control law (rad/s); ``None`` for none (the laws carry their own).
    computation_delay_s
        The time from a sample to its command reaching the D/A (s): conversion and
        computation. The hold switches that far into the period (exact delayed ZOH,
        :mod:`waveabsorb.plant.delay`); 0 for the thesis' rig, at most 100 periods.
    """

    model_config = _SETTINGS

    sample_rate_hz: Real = Field(100.0, ge=SAMPLE_RATE_HZ[0], le=SAMPLE_RATE_HZ[1])
    sensor_gain_rad_per_v: Real | None = None
    actuator_gain_nm_per_v: Real | None = None
    noise_rms_v: Real = Field(0.02, ge=0, le=VOLTS[1])
    noise_bandwidth_hz: Real = Field(200.0, gt=0)
    adc_bits: int = Field(12, ge=1, le=32, strict=True)
    adc_range_v: Real = Field(10.0, ge=VOLTS[0])
    quantization: bool = Field(True, strict=True)
    dac_limit_v: Real = Field(10.0, ge=VOLTS[0])
    amplifier_gain: Real = Field(7.5, ge=GAIN_RANGE[0], le=GAIN_RANGE[1])
    amplifier_limit_v: Real = Field(75.0, ge=VOLTS[0])
    sensor_filter_rad_s: Real | None = Field(None, gt=0)
    computation_delay_s: Real = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _check(self) -> Hardware:
        _finite(
            self,
            ("sample_rate_hz", "sensor_gain_rad_per_v", "actuator_gain_nm_per_v",
             "noise_rms_v", "amplifier_gain", "sensor_filter_rad_s", "computation_delay_s"),
        )  # fmt: skip
        from waveabsorb.plant.delay import MAX_DELAY_SAMPLES

        if self.computation_delay_s > MAX_DELAY_SAMPLES / self.sample_rate_hz:
            raise ValueError(
                f"computation_delay_s = {self.computation_delay_s!r} s is more than "
                f"{MAX_DELAY_SAMPLES} sampling periods of {1 / self.sample_rate_hz:g} s"
            )
        for name in ("sensor_gain_rad_per_v", "actuator_gain_nm_per_v"):
            value = getattr(self, name)
            if value is not None and not GAIN_RANGE[0] * 1e-6 <= abs(value) <= GAIN_RANGE[1]:
                raise ValueError(f"{name} must have a magnitude in [1e-12, 1e6] (got {value!r})")
        for name in ("adc_range_v", "dac_limit_v", "amplifier_limit_v"):
            value = getattr(self, name)
            if math.isfinite(value) and value > VOLTS[1]:
                raise ValueError(f"{name} must be at most {VOLTS[1]:g} V or inf (got {value!r})")
        if self.noise_bandwidth_hz < 1e-3 * self.sample_rate_hz:
            # The noise filter's warm-up is 20/bandwidth seconds: bounded by this.
            raise ValueError(
                f"noise_bandwidth_hz = {self.noise_bandwidth_hz:g} Hz is below 1/1000 of the "
                f"sample rate ({self.sample_rate_hz:g} Hz)"
            )
        if self.sensor_filter_rad_s is not None and (
            self.sensor_filter_rad_s >= math.pi * self.sample_rate_hz
        ):
            raise ValueError(
                f"sensor_filter_rad_s = {self.sensor_filter_rad_s:g} rad/s is not below the "
                f"Nyquist frequency {math.pi * self.sample_rate_hz:g} rad/s"
            )
        return self

    @property
    def dt(self) -> float:
        """Sampling period (s)."""
        return 1.0 / self.sample_rate_hz

    @property
    def adc_lsb_v(self) -> float:
        """A/D step (V): full range 2·``adc_range_v`` over 2^bits codes (0 if unbounded)."""
        if not math.isfinite(self.adc_range_v):
            return 0.0
        return 2.0 * self.adc_range_v / 2**self.adc_bits

    def linear(self) -> Hardware:
        """The same loop with noise, quantization and every saturation switched off."""
        return self.model_copy(
            update={
                "noise_rms_v": 0.0,
                "quantization": False,
                "adc_range_v": math.inf,
                "dac_limit_v": math.inf,
                "amplifier_limit_v": math.inf,
            }
        )


class Wheel(BaseModel):
    """The momentum wheel used as a disturbance source (thesis §IV.A).

    The wheel is spun to ``set_speed_v`` (×``rpm_per_v``) and its speed command is
    modulated by ±``modulation_v`` at the disturbance frequency f. With an ideal speed
    loop the reaction torque on the hub is τ = −I_w dΩ/dt, amplitude
    I_w · ``rpm_per_v`` · 2π/60 · ``modulation_v`` · 2πf.
    """

    model_config = _SETTINGS

    inertia_kg_m2: Real = Field(0.01, gt=0, le=1e3)
    rpm_per_v: Real = Field(300.0, gt=0, le=1e6)
    set_speed_v: Real = Field(5.0, ge=0)
    modulation_v: Real = Field(0.0015, gt=0)

    @model_validator(mode="after")
    def _check(self) -> Wheel:
        _finite(self, ("inertia_kg_m2", "rpm_per_v", "set_speed_v", "modulation_v"))
        if self.set_speed_v + self.modulation_v > 10.0:
            raise ValueError(
                f"set_speed_v + modulation_v = {self.set_speed_v + self.modulation_v:g} V "
                "exceeds the ±10 V D/A range"
            )
        return self

    def torque_amplitude_nm(self, frequency_hz: float) -> float:
        """Amplitude (N·m) of the hub torque when modulated at ``frequency_hz``."""
        omega = 2.0 * math.pi * frequency_hz
        return self.inertia_kg_m2 * self.rpm_per_v * RPM_TO_RAD_S * self.modulation_v * omega


class Hub(BaseModel):
    """The simulator's centre body, for the hub variant of a clamped beam."""

    model_config = _SETTINGS

    inertia_kg_m2: Real = Field(10.0, gt=0, le=1e6)
    radius_m: Real = Field(0.3, ge=0, le=100.0)

    @model_validator(mode="after")
    def _check(self) -> Hub:
        _finite(self, ("inertia_kg_m2", "radius_m"))
        return self


class ExperimentSettings(BaseModel):
    """The ``[experiment]`` config table."""

    model_config = _SETTINGS

    hardware: Hardware = Hardware()
    wheel: Wheel = Wheel()
    hub: Hub = Hub()
