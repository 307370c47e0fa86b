"""The plant a controller file was designed for: its ``plant`` block.

``waveabsorb design --out DIR`` writes into ``controller.json`` the config the design read
(its exact text, or a preset's text, with the text's SHA-256) and the loop it built from it
(:mod:`waveabsorb.robust.models`: the config's beam on the experiment's hub, every mode,
actuator → sensor, zero-order hold at ``ts_s``), so that every command given the file alone
analyses that plant, and a command given another config can say that it differs::

    "plant": {
      "name": "fss",                      # the beam's name in the config
      "mount": "hub",                     # the beam on the experiment's hub ([experiment.hub])
      "source": "preset:fss",             # where the design read the config
      "config_toml": "...",               # the config's text
      "sha256": "...",                    # SHA-256 (hex) of config_toml's UTF-8 bytes
      "loop": {"ts_s": 0.01, "plant_discretization": "zoh", "modes": 17, "delay_s": 0.0,
               "input": "actuator", "output": "sensor"},
      "description": "...", "added": "..."  # free text for the reader (optional)
    }

This module checks the block's shape and its hash (a changed text with the old hash is
refused, naming ``plant.config_toml``); that the text is a config, and the beam it names, is
checked where configs are read (:func:`waveabsorb.config.parse_study`, by the command line).
Files written before the block existed have none: :attr:`DesignedController.plant
<waveabsorb.controllers.designed.DesignedController.plant>` is then ``None``.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass

from waveabsorb._checks import shown

MOUNTS = ("hub", "modal")
"""How the design set holds the config's plant: its beam on the experiment's hub (the
emulated rig; a hub root is kept as it is), or a ``[modal]`` model's first input → first
output loop as the model gives it."""
PLANT_KEYS = ("name", "mount", "source", "config_toml", "sha256", "loop", "description", "added")
LOOP_KEYS = ("ts_s", "plant_discretization", "modes", "delay_s", "input", "output")
LOOP_FIXED = {"plant_discretization": "zoh", "input": "actuator", "output": "sensor"}
"""The design's loop has one discretization (exact ZOH) and one input/output pair."""
MAX_DELAY_S = 1e6
"""Longest computation delay (s) a file may state, as its longest period."""
_HEX64 = re.compile(r"[0-9a-f]{64}")


@dataclass(frozen=True)
class DesignPlant:
    """The plant block of a controller file (module docstring), checked.

    Attributes
    ----------
    name
        The beam's name in the config.
    mount
        ``"hub"``: the config's beam on the experiment's hub; ``"modal"``: the config is a
        modal model, its loop as given.
    source
        Where the design read its config (``"preset:fss"``, a path, ``"standard input"``).
    config_toml
        The config's text (TOML).
    sha256
        The SHA-256 (hex) of ``config_toml``'s UTF-8 bytes (checked).
    ts_s
        The loop's sampling period (s).
    plant_discretization
        ``"zoh"``.
    modes
        Modes the design's loop retained (all the hub beam's model has: 17 for the FSS).
    delay_s
        The computation delay (s) of the design's loop.
    added
        How the block was made, if not by the design itself (``""``: by the design).
    """

    name: str
    mount: str
    source: str
    config_toml: str
    sha256: str
    ts_s: float
    modes: int
    delay_s: float = 0.0
    plant_discretization: str = "zoh"
    added: str = ""

    @property
    def short_hash(self) -> str:
        """The first 12 hex digits of :attr:`sha256` (for one-line messages)."""
        return self.sha256[:12]

    def document(self, description: str = "") -> dict:
        """The block as the file holds it (:func:`plant_from_document` reads it back)."""
        block = {
            "name": self.name,
            "mount": self.mount,
            "source": self.source,
            "config_toml": self.config_toml,
            "sha256": self.sha256,
            "loop": {
                "ts_s": self.ts_s,
                "plant_discretization": self.plant_discretization,
                "modes": self.modes,
                "delay_s": self.delay_s,
                "input": LOOP_FIXED["input"],
                "output": LOOP_FIXED["output"],
            },
        }
        if description:
            block["description"] = description
        if self.added:
            block["added"] = self.added
        return block


def text_sha256(text: str) -> str:
    """SHA-256 (hex) of ``text``'s UTF-8 bytes: the hash ``plant.sha256`` holds."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _string(block: dict, key: str, where: str, *, required: bool = True) -> str:
    value = block.get(key, None if required else "")
    if not isinstance(value, str) or (required and not value):
        raise ValueError(f"{where}: plant.{key} must be a non-empty string (got {shown(value)})")
    return value


def _unknown(block: dict, keys: tuple[str, ...], prefix: str, where: str) -> None:
    extra = [k for k in block if k not in keys]
    if extra:  # a misspelt key would be ignored in silence
        raise ValueError(
            f"{where}: {prefix}.{extra[0]} is not a key of {prefix} (keys: {', '.join(keys)})"
        )


def _loop(block, where: str, ts_s: float | None) -> dict:
    if not isinstance(block, dict):
        raise ValueError(f"{where}: plant.loop must be an object (got {shown(block)})")
    _unknown(block, LOOP_KEYS, "plant.loop", where)
    missing = [k for k in LOOP_KEYS if k not in block]
    if missing:
        raise ValueError(f"{where}: plant.loop.{missing[0]} is missing")
    for key, value in LOOP_FIXED.items():
        if block[key] != value:
            raise ValueError(
                f"{where}: plant.loop.{key} must be {value!r}, the design's "
                f"(got {shown(block[key])})"
            )
    ts = block["ts_s"]
    if not (_is_number(ts) and 0 < ts <= 1e6 and math.isfinite(ts)):
        raise ValueError(f"{where}: plant.loop.ts_s must be a positive period (got {shown(ts)})")
    if ts_s is not None and abs(ts - ts_s) > 1e-12 * ts_s:
        raise ValueError(
            f"{where}: plant.loop.ts_s = {ts!r} s differs from fixed_part.ts_s = {ts_s!r} s"
        )
    from waveabsorb.beam.modal import MAX_MODE_COUNT

    modes = block["modes"]
    if not (isinstance(modes, int) and not isinstance(modes, bool) and 1 <= modes):
        raise ValueError(
            f"{where}: plant.loop.modes must be a positive integer (got {shown(modes)})"
        )
    if modes > MAX_MODE_COUNT:
        raise ValueError(
            f"{where}: plant.loop.modes must be at most {MAX_MODE_COUNT} (got {modes})"
        )
    delay = block["delay_s"]
    if not (_is_number(delay) and 0 <= delay <= MAX_DELAY_S and math.isfinite(delay)):
        raise ValueError(
            f"{where}: plant.loop.delay_s must be a delay of 0 to {MAX_DELAY_S:g} s "
            f"(got {shown(delay)})"
        )
    return {"ts_s": float(ts), "modes": modes, "delay_s": float(delay)}


def plant_from_document(document: dict, where: str, ts_s: float | None) -> DesignPlant | None:
    """The checked ``plant`` block of a controller document, or ``None`` without one.

    Parameters
    ----------
    document
        The parsed controller file.
    where
        The file's name in messages.
    ts_s
        The file's ``fixed_part.ts_s`` (s), which ``plant.loop.ts_s`` must equal, or ``None``.

    Raises
    ------
    ValueError
        A block of the wrong shape, an unknown key, or a ``plant.sha256`` that is not the
        hash of ``plant.config_toml`` (one line naming the file and the key).
    """
    if "plant" not in document:
        return None
    block = document["plant"]
    if not isinstance(block, dict):
        raise ValueError(f"{where}: plant must be an object (got {shown(block)})")
    _unknown(block, PLANT_KEYS, "plant", where)
    text = block.get("config_toml")
    if not isinstance(text, str) or not text.strip():
        raise ValueError(
            f"{where}: plant.config_toml must be the design's config as TOML text "
            f"(got {shown(text)})"
        )
    digest = block.get("sha256")
    if not isinstance(digest, str) or not _HEX64.fullmatch(digest):
        raise ValueError(
            f"{where}: plant.sha256 must be 64 lowercase hex digits (got {shown(digest)})"
        )
    actual = text_sha256(text)
    if actual != digest:
        raise ValueError(
            f"{where}: plant.config_toml does not match plant.sha256 (its SHA-256 is "
            f"{actual[:12]}…, the file states {digest[:12]}…): the embedded config was changed"
        )
    mount = _string(block, "mount", where)
    if mount not in MOUNTS:
        raise ValueError(f"{where}: plant.mount must be one of {MOUNTS} (got {shown(mount)})")
    for key in ("description", "added"):
        _string(block, key, where, required=False)
    loop = _loop(block.get("loop"), where, ts_s)
    return DesignPlant(
        name=_string(block, "name", where), mount=mount, source=_string(block, "source", where),
        config_toml=text, sha256=digest, added=block.get("added", ""), **loop,
    )  # fmt: skip
