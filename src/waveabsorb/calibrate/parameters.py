"""Which beam parameters a calibration may fit, their values, and a beam with new values.

Names are the config keys, spelled as the robustness layer spells them
(:func:`waveabsorb.robust.uncertainty.parameter_names`: ``youngs_modulus_pa``,
``lumped_masses[0].mass_kg``, …), plus the root springs. Only parameters that change the
natural frequencies are offered for a frequency fit; ``damping_ratio`` is taken from the
measured damping ratios directly (proportional damping does not couple with frequency).
"""

from __future__ import annotations

import re

from waveabsorb.beam.description import SPRING_CONSTRAINT, Beam
from waveabsorb.robust.uncertainty import LOOP_PARAMETERS, nominal_value, parameter_names

DAMPING = "damping_ratio"
SPRINGS = tuple(SPRING_CONSTRAINT)
SPRING_START_FACTOR = 100.0
"""An unset root spring starts at 100·EI/L (N·m/rad) or 100·EI/L³ (N/m): stiff enough that
the clamp is nearly rigid, soft enough that the frequencies feel it (−2 % on the FSS mode 1)."""
_PATH = re.compile(r"^lumped_masses\[(\d+)\]\.(mass_kg|rotary_inertia_kg_m2)$")
_HUB = ("hub_inertia_kg_m2", "hub_radius_m")


def frequency_parameters(beam: Beam) -> list[str]:
    """Names a frequency fit may vary on this beam (config keys; module docstring)."""
    names = [
        n
        for n in parameter_names(beam)
        if n not in LOOP_PARAMETERS
        and not n.startswith("patch.")
        and n != DAMPING
        and (n not in _HUB or beam.root == "hub")  # a hub root's own (FE model)
    ]
    names += [key for key, roots in SPRING_CONSTRAINT.items() if beam.root in roots]
    return names


def start_value(beam: Beam, name: str) -> float:
    """The configured value of a parameter; an unset root spring gets its default start."""
    if name in SPRINGS:
        value = getattr(beam, name)
        if value is not None:
            return float(value)
        length = beam.total_length_m
        ei = beam.flexural_rigidity_n_m2
        scale = ei / length if "rotational" in name else ei / length**3
        return SPRING_START_FACTOR * scale
    return nominal_value(beam, name, {})


def beam_data(beam: Beam) -> dict:
    """The beam as plain, mutable data (lists of dicts for its tables)."""
    data = beam.model_dump(exclude_none=True)
    data["lumped_masses"] = [dict(m) for m in data.get("lumped_masses", ())]
    if "patch" in data:
        data["patch"] = dict(data["patch"])
    return data


def with_values(data: dict, values: dict[str, float]) -> Beam:
    """A validated beam from plain ``data`` with ``values`` (``{name: value}``) set."""
    changed = {**data, "lumped_masses": [dict(m) for m in data.get("lumped_masses", ())]}
    for name, value in values.items():
        match = _PATH.match(name)
        if match is not None:
            changed["lumped_masses"][int(match.group(1))][match.group(2)] = float(value)
        elif name == DAMPING:
            changed[name] = value
        else:
            changed[name] = float(value)
    return Beam.model_validate(changed)
