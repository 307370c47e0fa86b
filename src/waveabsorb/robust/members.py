"""The implementation dimensions of a design set: what the rig gets wrong besides the beam.

A member of the design set (:class:`~waveabsorb.robust.models.ModelSet`) is a sampled hub
loop, a loop-gain factor and its own sampling period. Beside the beam's parameters, three
``--vary`` names set them:

| name           | what it is                                           | a spec, e.g. |
|----------------|------------------------------------------------------|--------------|
| ``delay_s``    | computation delay τ (s): the controller's output     | ``0:0.005``  |
|                | reaches the D/A τ after its sample (the exact        |              |
|                | delayed ZOH, :mod:`waveabsorb.plant.delay`)          |              |
| ``ts_s``       | the clock: the plant is sampled at T′ while the      | ``±2%``      |
|                | controller keeps the coefficients designed for T     |              |
| ``loop_gain_db`` | sensor × actuator gain error (dB): the loop is     | ``-2:2``,    |
|                | closed by 10^(dB/20)·C                               | ``±2``       |

``delay_s`` and ``ts_s`` are read as any uncertain parameter
(:func:`~waveabsorb.robust.uncertainty.parse_uncertain`, nominal τ = the design's delay and
T); ``loop_gain_db`` takes ``LOW:HIGH`` or ``±HALF`` (dB, nominal 0 dB) within
±:data:`MAX_LOOP_GAIN_DB`. A member's damping is that of its own clock: a pole λ of a loop
sampled at T′ is the continuous s = ln λ / T′, the physical decay of the rig whose clock
runs at T′.
"""

from __future__ import annotations

import math
import re

import numpy as np

from waveabsorb.controllers.zpk import Zpk
from waveabsorb.robust.uncertainty import Uncertain, parse_uncertain

LOOP_DIMENSIONS = ("delay_s", "ts_s", "loop_gain_db")
"""The implementation dimensions a design set may vary."""
MAX_LOOP_GAIN_DB = 40.0
"""The largest loop-gain error (dB) a set may span: a factor 100 either way is beyond any
sensor or amplifier calibration (and :mod:`~waveabsorb.robust.card` searches ±40 dB)."""
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_INTERVAL = re.compile(rf"^({_NUMBER})\s*:\s*({_NUMBER})$")
_HALF = re.compile(rf"^(?:±|\+-|\+/-)\s*({_NUMBER})$")


def parse_loop_gain(text: str, option: str = "vary") -> Uncertain:
    """``loop_gain_db=LOW:HIGH`` or ``loop_gain_db=±HALF`` (dB) as a uniform parameter.

    Raises
    ------
    ValueError
        A malformed spec, LOW ≥ HIGH, or an end beyond ±:data:`MAX_LOOP_GAIN_DB`; the
        message begins with ``option``.
    """
    spec = text.partition("=")[2].strip()
    if (match := _INTERVAL.match(spec)) is not None:
        low, high = float(match.group(1)), float(match.group(2))
    elif (match := _HALF.match(spec)) is not None:
        low, high = -float(match.group(1)), float(match.group(1))
    else:
        raise ValueError(
            f"{option} loop_gain_db: cannot read {spec!r} (give LOW:HIGH or ±HALF in dB, e.g. -2:2)"
        )
    if not low < high:
        raise ValueError(f"{option} loop_gain_db: the interval {spec!r} needs low < high")
    if low < -MAX_LOOP_GAIN_DB or high > MAX_LOOP_GAIN_DB:
        raise ValueError(
            f"{option} loop_gain_db={spec} reaches {low:g}..{high:g} dB, but a loop-gain "
            f"error must lie within ±{MAX_LOOP_GAIN_DB:g} dB"
        )
    return Uncertain("loop_gain_db", "uniform", low, high)


def parse_dimension(text: str, beam, loop: dict[str, float], option: str = "vary") -> Uncertain:
    """A ``--vary`` text of the design set: a beam parameter or a :data:`LOOP_DIMENSIONS`
    one (module docstring); ``loop`` holds the nominal ``ts_s`` and ``delay_s``."""
    name = text.partition("=")[0].strip() if isinstance(text, str) else ""
    if name == "loop_gain_db":
        return parse_loop_gain(text, option)
    return parse_uncertain(text, beam, loop, option)


def check_dimensions(uncertain: list[Uncertain], dt: float, option: str = "vary") -> None:
    """Refuse a loop setting the set cannot vary, a clock that reaches T′ ≤ 0 and a delay
    beyond :data:`~waveabsorb.plant.delay.MAX_DELAY_SAMPLES` periods of the shortest T′."""
    from waveabsorb.robust.uncertainty import LOOP_PARAMETERS, check_delay

    ranges = {u.name: u.support() for u in uncertain}
    for name in ranges:
        if name in LOOP_PARAMETERS and name not in LOOP_DIMENSIONS:
            hint = {"gain": " (a gain error is loop_gain_db)",
                    "clock_factor": " (the set's clock error is ts_s)"}.get(name, "")  # fmt: skip
            raise ValueError(
                f"{option} {name}: the design set varies the beam, delay_s, ts_s and "
                f"loop_gain_db; the controller's {name} is what is designed{hint}"
            )
    if "ts_s" in ranges and not ranges["ts_s"][0] > 0:
        raise ValueError(f"{option} ts_s reaches {ranges['ts_s'][0]:g} s: T′ must stay > 0")
    check_delay(ranges, {"ts_s": dt, "delay_s": 0.0}, option)


def split_row(names: tuple[str, ...], row, dt: float, delay_s: float = 0.0):
    """A set row as ``(beam names, beam values, T′, τ, gain factor)``."""
    beam_names, beam_values = [], []
    period, delay, gain = float(dt), float(delay_s), 1.0
    for name, value in zip(names, row, strict=True):
        if name == "ts_s":
            period = float(value)
        elif name == "delay_s":
            delay = float(value)
        elif name == "loop_gain_db":
            gain = 10.0 ** (float(value) / 20.0)
        else:
            beam_names.append(name)
            beam_values.append(float(value))
    return tuple(beam_names), tuple(beam_values), period, delay, gain


def member_controller(controller: Zpk, plant) -> Zpk:
    """The discrete ``controller`` (its coefficients, designed at its own T) run on a loop
    sampled at ``plant.dt``: the same z-domain roots and gain, the member's clock."""
    if math.isclose(controller.dt, plant.dt, rel_tol=1e-12):
        return controller
    return Zpk(controller.zeros, controller.poles, controller.gain, plant.dt)


def siso_plant(rig):
    """The rig's continuous actuator → sensor plant (every mode), as
    :meth:`~waveabsorb.experiment.rig.Rig.analysis_plant` samples it."""
    from waveabsorb.plant.modal import ModalPlant

    p = rig.plant
    return ModalPlant(
        p.natural_frequencies_rad_s, p.damping_ratios, p.modal_input[:, :1],
        p.modal_output[:1], p.modal_output_rate[:1], ("actuator",), ("sensor",),
    )  # fmt: skip


def sampled(rig, period: float, delay_s: float):
    """The rig's loop plant sampled at ``period`` with a computation delay ``delay_s``."""
    from waveabsorb.plant.sampled import discretize_plant

    return discretize_plant(siso_plant(rig), period, delay_s=delay_s)


def nominal_row(names: tuple[str, ...], beam_nominal, dt: float, delay_s: float) -> list:
    """The nominal values of ``names``: the beam's, T, the design's delay, 0 dB."""
    loop = {"ts_s": float(dt), "delay_s": float(delay_s), "loop_gain_db": 0.0}
    return [loop[n] if n in loop else beam_nominal(n) for n in names]


def gains_db(gains: np.ndarray) -> np.ndarray:
    """Linear factors in dB."""
    return 20.0 * np.log10(np.asarray(gains, dtype=float))
