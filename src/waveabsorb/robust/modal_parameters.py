"""The uncertain parameters of a modal model (:mod:`waveabsorb.modal`), in the ``--vary``
language of :mod:`waveabsorb.robust.uncertainty`.

| name                   | what varies                                       | e.g.            |
|------------------------|---------------------------------------------------|-----------------|
| ``frequency_hz``       | every mode's frequency, each independently        | ``±20%``        |
| ``frequency_hz[k]``    | mode k's (1-based, in ascending frequency)        | ``3:3.2``       |
| ``frequency_scale``    | one factor on every frequency (nominal 1)         | ``±5%``         |
| ``damping_ratio``      | every mode's damping ratio, each independently    | ``0.0002:0.02`` |
| ``damping_ratio[k]``   | mode k's                                          | ``±50%``        |
| ``damping_ratio[all]`` | one damping ratio shared by every mode            | ``0.0002:0.02`` |
| ``residue_scale``      | every mode's residues, each by its own factor     | ``±10%``        |
| ``residue_scale[k]``   | mode k's residues (its output gains) by a factor  | ``0.8:1.2``     |

and the loop's settings (``gain``, ``cutoff_rad_s``, ``ts_s``, ``delay_s``,
``clock_factor``) as for a beam. A name without ``[k]`` becomes one column per mode
(``frequency_hz[1]`` … ``frequency_hz[n]``; ``frequency_hz`` and ``damping_ratio`` skip the
rigid modes, at 0 Hz); a ±P % spec takes each mode's own nominal. A
frequency interval for every mode at once is refused (it would give every mode one range),
and so is a ±P % on a shared damping ratio whose modes' ratios differ.

A perturbed model is validated as a file is (:class:`~waveabsorb.modal.description.
ModalDescription`): its modes are again sorted, so "mode k" of a result is its k-th lowest.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

from waveabsorb.modal.description import ModalDescription

PER_MODE = ("frequency_hz", "damping_ratio", "residue_scale")
"""The per-mode parameters (``NAME`` for every mode, ``NAME[k]`` for one)."""
SHARED = ("frequency_scale", "damping_ratio[all]")
MODAL_RANGES = {
    "frequency_hz": (0.0, 1e7),
    "damping_ratio": (0.0, 1.0),
    "residue_scale": (0.0, math.inf),
    "frequency_scale": (0.0, math.inf),
}
"""Valid ranges by base name (``[k]`` dropped); every one is open at 0 but the damping ratio,
which is open at 1 (a critically damped mode is no longer a mode)."""
OPEN_AT_LOW = {"frequency_hz", "residue_scale", "frequency_scale"}
OPEN_AT_HIGH = {"damping_ratio"}
_INDEXED = re.compile(r"^(\w+)\[(\d+|all)\]$")


def base_name(name: str) -> str:
    """``frequency_hz[3]`` → ``frequency_hz``; any other name as it is."""
    match = _INDEXED.match(name)
    return match.group(1) if match else name


def modal_parameter_names(model: ModalDescription) -> list[str]:
    """Every parameter of this modal model that may vary, per-mode ones once unindexed."""
    indexed = [f"{name}[{k}]" for name in PER_MODE for k in range(1, model.n_modes + 1)]
    return [*PER_MODE, *SHARED, *indexed]


def modal_nominal(model: ModalDescription, name: str) -> float:
    """The model's value of ``name`` (factors: 1)."""
    if name == "frequency_scale" or base_name(name) == "residue_scale":
        return 1.0
    if name == "damping_ratio[all]":
        ratios = {m.damping_ratio for m in model.modes}
        if len(ratios) > 1:
            raise ValueError(
                "the modes' damping ratios differ: give damping_ratio[all] an interval, or "
                "damping_ratio=±P% (each mode about its own)"
            )
        return ratios.pop()
    match = _INDEXED.match(name)
    if match is None:
        raise ValueError(f"{name} is per mode: its nominal is a mode's")
    return float(getattr(model.modes[int(match.group(2)) - 1], match.group(1)))


def expand_per_mode(text: str, model: ModalDescription) -> list[str]:
    """``NAME=SPEC`` of a per-mode NAME without ``[k]`` as one ``NAME[k]=SPEC`` per mode;
    any other text as it is."""
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or name not in PER_MODE:
        return [text]
    modes = list(range(1, model.n_modes + 1))
    if name != "residue_scale":
        # A rigid mode's frequency is 0 by what it is, and its damping acts through 2ζω = 0:
        # neither is a parameter (a ±P% of 0 is no range, and a dimension that changes no
        # loop doubles the design set's corners). Its residues do act: residue_scale keeps it.
        modes = [k for k in modes if model.modes[k - 1].frequency_hz > 0] or modes
    if name == "frequency_hz" and ":" in spec and len(modes) > 1:
        raise ValueError(
            f"vary frequency_hz={spec}: one interval for every mode's frequency would give "
            "them all one range; give ±P% (each mode about its own) or frequency_hz[k]=LO:HI"
        )
    return [f"{name}[{k}]={spec}" for k in modes]


def perturbed(model: ModalDescription, names, values) -> ModalDescription:
    """``model`` with the named parameters set to ``values`` (loop settings skipped)."""
    modes = list(model.modes)
    scale, shared = 1.0, None
    for name, value in zip(names, values, strict=True):
        value = float(value)
        if name == "frequency_scale":
            scale = value
        elif name == "damping_ratio[all]":
            shared = value
        elif (match := _INDEXED.match(name)) is not None:
            k, kind = int(match.group(2)) - 1, match.group(1)
            mode = modes[k]
            if kind == "residue_scale":
                modes[k] = replace(mode, output_gains=tuple(g * value for g in mode.output_gains))
            elif kind == "frequency_hz":  # a new frequency: the FE's exact ω no longer holds
                modes[k] = replace(mode, frequency_hz=value, natural_frequency_rad_s=None)
            else:
                modes[k] = replace(mode, **{kind: value})
    modes = [
        m
        if scale == 1.0
        else replace(m, frequency_hz=m.frequency_hz * scale, natural_frequency_rad_s=None)
        for m in modes
    ]
    if shared is not None:
        modes = [replace(m, damping_ratio=shared) for m in modes]  # fmt: skip
    return replace(model, modes=tuple(modes))
