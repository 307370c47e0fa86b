"""A ``[structure]`` table (as read from TOML) → :class:`~waveabsorb.structure.Structure`.

The keys are the dataclasses' field names; an unknown key, a missing one or a value of the
wrong type is refused with a ValueError naming its path (``structure.members.2.area_m2``).
"""

from __future__ import annotations

from dataclasses import MISSING, fields

from waveabsorb.structure.description import (
    MAX_MEMBERS,
    SPATIAL_KEYS,
    Actuator,
    Member,
    Node,
    NodeMass,
    Structure,
)

_TABLES = {
    "nodes": Node,
    "members": Member,
    "lumped_masses": NodeMass,
    "actuators": Actuator,
}
MAX_ENTRIES = 20_000


def _entry(kind, data: object, where: str):
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a table (got {type(data).__name__})")
    known = {f.name for f in fields(kind) if not f.name.startswith("_")}
    for key in data:
        if key not in known:
            raise ValueError(f"{where}: unknown key {key!r} (known: {', '.join(sorted(known))})")
    if kind is Member and "second_moment_m4" not in data and any(k in data for k in SPATIAL_KEYS):
        data = {**data, "second_moment_m4": None}  # a 3-D member gives I_y and I_z
    for f in fields(kind):
        if f.name.startswith("_") or f.name in data:
            continue
        if f.default is MISSING and f.default_factory is MISSING:
            raise ValueError(f"{where}: missing key {f.name!r}")
    for key in ("id", "start", "end", "node", "member", "support", "joint", "kind"):
        if key in data and not isinstance(data[key], str):
            raise ValueError(f"{where}.{key} must be a string (got {data[key]!r})")
    try:
        return kind(**data)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def parse_structure(table: object) -> Structure:
    """Validate the contents of a ``[structure]`` table.

    Raises
    ------
    ValueError
        One line naming the key path or the member/node at fault.
    """
    if not isinstance(table, dict):
        raise ValueError("structure must be a table")
    for key in table:
        if key not in ("name", *_TABLES):
            raise ValueError(f"structure: unknown key {key!r} (known: name, {', '.join(_TABLES)})")
    name = table.get("name", "structure")
    if not isinstance(name, str) or not name or len(name) > 200 or not name.isprintable():
        raise ValueError(f"structure.name must be 1–200 printable characters (got {name!r})")
    parts = {}
    for key, kind in _TABLES.items():
        entries = table.get(key, [])
        if not isinstance(entries, list):
            raise ValueError(f"structure.{key} must be an array of tables ([[structure.{key}]])")
        most = MAX_MEMBERS if key == "members" else MAX_ENTRIES
        if len(entries) > most:  # before any entry is read
            raise ValueError(f"structure.{key}: {len(entries):,} entries (at most {most:,})")
        parts[key] = tuple(
            _entry(kind, data, f"structure.{key}.{k}") for k, data in enumerate(entries)
        )
    try:
        return Structure(
            name, parts["nodes"], parts["members"], parts["lumped_masses"], parts["actuators"]
        )
    except ValueError as exc:  # names the member or node; the table is the structure's
        raise ValueError(f"structure: {exc}") from None


def parse_actuators(entries: object, where: str = "structure.actuators") -> tuple[Actuator, ...]:
    """Validate an ``[[structure.actuators]]`` array on its own (each entry as in
    :func:`parse_structure`; whether its node and member exist is the structure's check).

    Raises
    ------
    ValueError
        One line naming the key path (``structure.actuators.0.kind``).
    """
    if not isinstance(entries, list):
        raise ValueError(f"{where} must be an array of tables ([[structure.actuators]])")
    if len(entries) > MAX_ENTRIES:
        raise ValueError(f"{where}: {len(entries):,} entries (at most {MAX_ENTRIES:,})")
    return tuple(_entry(Actuator, data, f"{where}.{k}") for k, data in enumerate(entries))
