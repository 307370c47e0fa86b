"""A ``[modal]`` table (as read from TOML) → :class:`~.description.ModalDescription`, and
back to TOML text.

The keys are the dataclasses' field names; an unknown key, a missing one or a value of the
wrong type is refused with a ValueError naming its path (``modal.modes[3].damping_ratio``).
"""

from __future__ import annotations

from dataclasses import MISSING, fields

from waveabsorb.modal.description import MAX_MODES, ModalDescription, Mode, WaveMedium

_TOP = {f.name for f in fields(ModalDescription)}


def _keys(data: object, kind, where: str) -> dict:
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a table (got {type(data).__name__})")
    known = {f.name for f in fields(kind)}
    for key in data:
        if key not in known:
            raise ValueError(f"{where}: unknown key {key!r} (known: {', '.join(sorted(known))})")
    for f in fields(kind):
        if f.name not in data and f.default is MISSING and f.default_factory is MISSING:
            raise ValueError(f"{where}: missing key {f.name!r}")
    return data


def parse_modal(table: object) -> ModalDescription:
    """Validate the contents of a ``[modal]`` table.

    Raises
    ------
    ValueError
        One line naming the key path at fault.
    """
    data = dict(_keys(table, ModalDescription, "modal"))
    for key in ("name", "input_unit", "output_unit", "source"):
        if key in data and not isinstance(data[key], str):
            raise ValueError(f"modal.{key} must be a string (got {data[key]!r})")
    modes = data["modes"]
    if not isinstance(modes, list):
        raise ValueError("modal.modes must be an array of tables ([[modal.modes]])")
    if len(modes) > MAX_MODES:  # before any mode is read
        raise ValueError(f"modal.modes: {len(modes):,} modes (at most {MAX_MODES:,})")
    data["modes"] = tuple(
        Mode(**_keys(mode, Mode, f"modal.modes[{k}]")) for k, mode in enumerate(modes)
    )
    if "wave_medium" in data:
        data["wave_medium"] = WaveMedium(**_keys(data["wave_medium"], WaveMedium,
                                                 "modal.wave_medium"))  # fmt: skip
    return ModalDescription(**data)


def modal_toml(model: ModalDescription) -> str:
    """The TOML text of ``model`` (floats as Python writes them: read back, bit for bit)."""
    import tomli_w

    table: dict = {"name": model.name}
    if model.source:
        table["source"] = model.source
    table |= {
        "inputs": list(model.inputs),
        "outputs": list(model.outputs),
        "input_unit": model.input_unit,
        "output_unit": model.output_unit,
    }
    if model.wave_medium is not None:
        medium = model.wave_medium
        table["wave_medium"] = {
            "flexural_rigidity_n_m2": medium.flexural_rigidity_n_m2,
            "linear_density_kg_m": medium.linear_density_kg_m,
        }
    if model.kappa_nm_s05_per_rad is not None:
        table["kappa_nm_s05_per_rad"] = list(model.kappa_nm_s05_per_rad)
    table["modes"] = [
        {
            "frequency_hz": m.frequency_hz,
            **({} if m.natural_frequency_rad_s is None
               else {"natural_frequency_rad_s": m.natural_frequency_rad_s}),
            "damping_ratio": m.damping_ratio,
            "input_gains": list(m.input_gains),
            "output_gains": list(m.output_gains),
        }
        for m in model.modes
    ]  # fmt: skip
    return tomli_w.dumps({"modal": table})
