"""A :class:`~waveabsorb.structure.description.Structure` → the ``[structure]`` TOML that
:func:`waveabsorb.structure.parse.parse_structure` reads back to the same structure.

Floats are written by ``repr`` (tomli-w), so the numbers come back bit for bit; keys whose
value is a default or ``None`` are left out.
"""

from __future__ import annotations

from dataclasses import MISSING, fields

from waveabsorb.structure.description import Structure


def _entry(part) -> dict:
    table = {}
    for f in fields(part):
        if f.name.startswith("_"):
            continue
        value = getattr(part, f.name)
        if value is None or (f.default is not MISSING and value == f.default and f.name != "id"):
            continue
        table[f.name] = list(value) if isinstance(value, tuple) else value
    return table


def structure_table(structure: Structure) -> dict:
    """The ``[structure]`` table of a structure (plain dicts, lists and numbers)."""
    table: dict = {"name": structure.name}
    for key in ("nodes", "members", "lumped_masses", "actuators"):
        entries = [_entry(part) for part in getattr(structure, key)]
        if entries:
            table[key] = entries
    return table


def structure_toml(structure: Structure, comment: str = "") -> str:
    """The TOML text of a structure config, headed by ``comment`` (one ``#`` line each).

    Examples
    --------
    >>> from waveabsorb.structure.presets import structure_preset
    >>> from waveabsorb.structure.parse import parse_structure
    >>> import tomllib
    >>> frame = structure_preset("lframe")
    >>> parse_structure(tomllib.loads(structure_toml(frame))["structure"]) == frame
    True
    """
    import tomli_w

    head = "".join(f"# {line}\n" for line in comment.splitlines())
    return head + ("\n" if head else "") + tomli_w.dumps({"structure": structure_table(structure)})
