"""Configuration: TOML files and built-in presets → validated :class:`Study` objects.

A config file is a TOML document with a ``[beam]`` table (see
:class:`waveabsorb.beam.description.Beam`). Presets are TOML files shipped in
``waveabsorb/presets``; ``fss`` (the thesis beam) is the default when no file is given.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from pydantic import BaseModel, ConfigDict, ValidationError

from waveabsorb._checks import describe_validation_error, read_input_text
from waveabsorb.beam.description import Beam
from waveabsorb.experiment.hardware import ExperimentSettings

DEFAULT_PRESET = "fss"
MAX_CONFIG_BYTES = 1 << 20
"""Largest config accepted (1 MiB): a beam of 20,000 listed elements is ~0.5 MB of TOML."""


class ConfigError(ValueError):
    """A config file or preset that cannot be read or validated; the message is one line."""


class Study(BaseModel):
    """Everything a config file describes (``[experiment]``: the lab emulator's hardware,
    wheel and hub, defaulting to the thesis' values)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    beam: Beam
    experiment: ExperimentSettings = ExperimentSettings()


def preset_names() -> list[str]:
    """Names of the built-in presets."""
    folder = resources.files("waveabsorb.presets")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def preset_text(name: str) -> str:
    """The TOML text of a built-in preset."""
    if name in STRUCTURE_PRESETS:
        raise ConfigError(
            f"preset {name!r} is a structure: modes, exact, design, loop, run and placement "
            "take it as preset:" + name
        )
    if name not in preset_names():
        raise ConfigError(f"unknown preset {name!r} (available: {', '.join(preset_names())})")
    return resources.files("waveabsorb.presets").joinpath(f"{name}.toml").read_text("utf-8")


def parse_study(text: str, source: str = "<config>") -> Study:
    """Validate TOML text into a :class:`Study`.

    Raises
    ------
    ConfigError
        Malformed TOML or a field that fails validation; the message names the source
        and the field.
    """
    data = _toml_table(text, source)
    if isinstance(data, dict) and "structure" in data:
        raise ConfigError(
            f"{source}: a [structure] config works with modes, exact, design, loop, run and "
            "placement; this command needs a [beam] table"
        )
    if isinstance(data, dict) and "modal" in data:
        raise ConfigError(f"{source}: a [modal] model works with {MODAL_COMMANDS}; this "
                          "command needs a [beam] table")  # fmt: skip
    try:
        return Study.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{source}: {describe_validation_error(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{source}: values nested too deeply") from None


def load_study(path: str | Path | None = None) -> Study:
    """Load a config file, or the default preset when ``path`` is ``None``.

    Parameters
    ----------
    path
        A TOML file (a pipe such as ``/dev/stdin`` too), ``-`` for standard input,
        ``preset:NAME`` for a built-in preset, or ``None`` for ``fss``.

    Returns
    -------
    Study
        The beam and the experiment settings.

    Raises
    ------
    ConfigError
        A file that cannot be read or a value that fails validation (one line naming the
        file and the key).

    Examples
    --------
    >>> import waveabsorb as wa
    >>> wa.load_study("preset:fss").experiment.hardware.sample_rate_hz
    100.0
    """
    text, source, _ = read_config(path)
    return parse_study(text, source)


def read_config(path: str | Path | None = None) -> tuple[str, str, str]:
    """The text of a config as :func:`load_study` reads it, and how to name it.

    Parameters
    ----------
    path
        As for :func:`load_study`.

    Returns
    -------
    text
        The config's TOML text (a preset's as shipped).
    source
        Its name in messages (``"preset fss"``, the path).
    origin
        Where it came from, as a record: ``"preset:NAME"`` (``None`` is ``"preset:fss"``),
        ``"standard input"`` for ``-``, or the path as given.

    Examples
    --------
    >>> from waveabsorb.config import read_config
    >>> read_config()[1:]
    ('preset fss', 'preset:fss')
    """
    if path is None:
        path = f"preset:{DEFAULT_PRESET}"
    path_text = str(path)
    if path_text.startswith("preset:"):
        name = path_text.removeprefix("preset:")
        return preset_text(name), f"preset {name}", path_text
    from waveabsorb.io import is_deck

    if is_deck(path_text):
        raise ConfigError(
            f"{path_text}: a NASTRAN deck describes a structure: modes, exact, design, loop, "
            "run and placement take it; this command needs a [beam] config"
        )
    text, source = _config_text(path)
    return text, source, "standard input" if path_text == "-" else path_text


_READ_ONCE: dict[str, tuple[str, str]] = {}
"""Configs read from standard input or a pipe (path: text and name): a stream can be read
only once, and both the structure loader and the beam loader look at it."""


def _config_text(path: str | Path) -> tuple[str, str]:
    """The text of a config file and its name in messages (a stream's from its one read)."""
    key = str(path)
    if key in _READ_ONCE:
        return _READ_ONCE[key]
    try:
        regular = key != "-" and Path(key).is_file()
    except OSError:
        regular = False
    try:
        text, source = read_input_text(path, MAX_CONFIG_BYTES, "config file")
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    if not regular:
        _READ_ONCE[key] = (text, source)
    return text, source


def load_beam(path: str | Path | None = None) -> Beam:
    """The beam of a config file (see :func:`load_study`; ``None``: the FSS beam).

    Parameters
    ----------
    path
        A TOML file with a ``[beam]`` table, ``preset:NAME``, or ``None``.

    Returns
    -------
    Beam

    Examples
    --------
    >>> import waveabsorb as wa
    >>> beam = wa.load_beam("preset:fss")
    >>> beam.n_elements, beam.root, beam.tip
    (8, 'clamped', 'free')
    """
    return load_study(path).beam


def default_beam() -> Beam:
    """The built-in FSS beam: the thesis' Flexible Spacecraft Simulator beam as BEAM.M
    builds it (8 elements, clamped root, tip mass, piezo patch on element 1).

    Returns
    -------
    Beam

    Examples
    --------
    >>> import waveabsorb as wa
    >>> round(wa.fss().flexural_rigidity_n_m2, 6)  # EI = 71 GPa × 8.46825e-12 m⁴
    0.601246
    """
    return load_study().beam


STRUCTURE_PRESETS = ("fss-members", "lframe", "truss10", "minimast", "truss3d-100")
"""Built-in structures (``preset:lframe``, ``preset:truss10``; see
:mod:`waveabsorb.structure.presets`; ``preset:fss-members``: the FSS beam as a chain of
one-element members). The beam presets stay beams."""


def load_structure(
    path: str | Path | None,
    *,
    actuators: str | Path | None = None,
    ignore_unsupported: bool = False,
):
    """The structure of a config with a ``[structure]`` table or of a NASTRAN deck, or
    ``None`` for a beam config.

    Parameters
    ----------
    path
        A TOML file, a NASTRAN bulk data deck (``.bdf``, ``.dat``, ``.nas``; read by
        :func:`waveabsorb.io.nastran.read_nastran`), ``preset:lframe`` / ``preset:truss10``,
        ``-`` or a pipe (read once: the beam loader gets the same text), or ``None`` / a
        beam preset (taken as beams).
    actuators
        A deck only: a TOML file of ``[[structure.actuators]]`` layered on it.
    ignore_unsupported
        A deck only: skip the cards waveabsorb does not read (see :func:`load_deck`).

    Returns
    -------
    waveabsorb.structure.description.Structure or None

    Raises
    ------
    ConfigError
        An unreadable file, a bad ``[structure]`` table or deck (one line naming the key,
        card, member or node).

    Examples
    --------
    >>> from waveabsorb.config import load_structure
    >>> len(load_structure("preset:truss10").members)
    40
    """
    from waveabsorb.io import is_deck

    if path is not None and is_deck(path):
        return load_deck(path, actuators=actuators, ignore_unsupported=ignore_unsupported).structure
    if actuators is not None or ignore_unsupported:
        raise ConfigError(
            f"{path}: actuators and ignore_unsupported apply to a NASTRAN deck (.bdf, .dat, "
            ".nas); a TOML structure lists its own [[structure.actuators]]"
        )
    return _toml_structure(path)


def load_deck(
    path: str | Path, *, actuators: str | Path | None = None, ignore_unsupported: bool = False
):
    """A NASTRAN deck as the structure it describes, with the cards it ignored.

    Parameters
    ----------
    path
        The deck (small, large or free field; see ``docs/structures.md``, "NASTRAN import").
    actuators
        A TOML file holding only ``[[structure.actuators]]`` entries (the keys of a
        structure config), layered on the deck: their nodes are grid ids, their members
        the ids the import gives (``waveabsorb import`` shows them).
    ignore_unsupported
        Skip, and list, the cards waveabsorb does not read instead of refusing the deck.

    Returns
    -------
    waveabsorb.io.nastran.NastranImport

    Raises
    ------
    ConfigError
        One line naming the file, the line, the card and the field.
    """
    from waveabsorb.io.nastran import load_nastran

    layer = () if actuators is None else _actuator_layer(actuators)
    try:
        return load_nastran(path, ignore_unsupported=ignore_unsupported, actuators=layer)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _toml_table(text: str, source: str) -> dict:
    """``text`` read as TOML; a malformed or too deeply nested one is a ConfigError."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: malformed TOML: {exc}") from None
    except RecursionError:  # tomllib recurses once per nesting level
        raise ConfigError(f"{source}: arrays or tables nested too deeply") from None
    except ValueError:  # int() past Python's 4,300-digit limit, which tomllib lets through
        raise ConfigError(
            f"{source}: malformed TOML: an integer of more than 4,300 digits"
        ) from None


def _actuator_layer(path: str | Path) -> tuple:
    """The actuators of a TOML file that holds nothing else."""
    from waveabsorb.structure.parse import parse_actuators

    text, source = _config_text(path)
    data = _toml_table(text, source)
    table = data.get("structure")
    extra = sorted(set(data) - {"structure"}) + sorted(
        set(table) - {"actuators"} if isinstance(table, dict) else ()
    )
    if not isinstance(table, dict) or extra or "actuators" not in table:
        found = f" (found {extra[0]!r})" if extra else ""
        raise ConfigError(f"{source}: an actuator layer holds only [[structure.actuators]] "
                          f"entries{found}")  # fmt: skip
    try:
        return parse_actuators(table["actuators"])
    except ValueError as exc:
        raise ConfigError(f"{source}: {exc}") from None


MODAL_COMMANDS = "modes, loop, simulate, robust and design"
"""The commands that take a [modal] model, in the words of a refusal."""


def load_modal(path: str | Path | None):
    """The modal model of a ``[modal]`` config, or ``None`` for any other config.

    Parameters
    ----------
    path
        As for :func:`load_study` (a preset or ``None`` is never a modal model).

    Returns
    -------
    ModalDescription or None

    Raises
    ------
    ConfigError
        A ``[modal]`` table that fails validation, or one combined with another table (one
        line naming the file and the key).
    """
    from waveabsorb.io import is_deck
    from waveabsorb.modal.parse import parse_modal

    if path is None or str(path).startswith("preset:") or is_deck(str(path)):
        return None
    return _only_table(path, "modal", parse_modal)


def parse_modal_config(text: str, source: str):
    """The modal model of a ``[modal]`` config's text, checked as :func:`load_modal` checks
    a file's (a controller file's embedded plant; a text without ``[modal]`` is refused)."""
    from waveabsorb.modal.parse import parse_modal

    model = _table_in(text, source, "modal", parse_modal)
    if model is None:
        raise ConfigError(f"{source}: no [modal] table")
    return model


def _only_table(path: str | Path, key: str, parse):
    """``parse`` of a config's ``[key]`` table, ``None`` if it has none (:func:`_table_in`)."""
    return _table_in(*_config_text(path), key, parse)  # a stream's text is kept for the rest


def _table_in(text: str, source: str, key: str, parse):
    """``parse`` of a config text's ``[key]`` table, ``None`` if it has none; a table beside
    it or a value ``parse`` refuses is a ConfigError naming ``source``."""
    data = _toml_table(text, source)
    if key not in data:
        return None
    extra = sorted(set(data) - {key})
    if extra:
        raise ConfigError(f"{source}: {extra[0]!r} cannot be combined with [{key}]")
    try:
        return parse(data[key])
    except ValueError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def _toml_structure(path: str | Path | None):
    from waveabsorb.structure.parse import parse_structure
    from waveabsorb.structure.presets import structure_preset

    if path is None:
        return None
    path_text = str(path)
    if path_text.startswith("preset:"):
        name = path_text.removeprefix("preset:")
        if name == "fss-members":
            from waveabsorb.structure.presets import structure_from_beam

            return structure_from_beam(default_beam())
        return structure_preset(name) if name in STRUCTURE_PRESETS else None
    return _only_table(path, "structure", parse_structure)
