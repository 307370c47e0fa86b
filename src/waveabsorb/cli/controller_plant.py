"""Which plant a command given ``--controller FILE`` analyses, and what it says about it.

A controller file written by ``waveabsorb design --out`` carries the plant it was designed
for (:mod:`waveabsorb.controllers.design_plant`): the config the design read, embedded with
its SHA-256, and the loop it built from it (the config's beam on the experiment's hub, every
mode, ZOH at ``ts_s``). Every command given the file:

* without a config analyses that plant, and says so in one line on stderr
  (``waveabsorb: plant: fss on the experiment's hub …, from the controller file …``);
* with a config whose loop is the same beam (the same physical beam, whatever its name or
  the config's text) analyses it exactly as without one, and says nothing;
* with another config analyses the config's beam, as asked, and warns on stderr that it
  differs from the design's plant, naming both.

A file without the block (written before it existed) works as before, and the line says that
its plant is unknown. The embedded config is read by the config loader with all its checks
(a message names ``plant.config_toml``), whatever the command and whether or not a config is
given.
"""

from __future__ import annotations

from dataclasses import fields

import click
from click.core import ParameterSource

from waveabsorb.cli.common import warn

_META_KEY = "waveabsorb.designed_controller"


def remember(designed) -> None:
    """Keep the controller file's :class:`DesignedController` for the running command (the
    law options read the file before the command's body runs)."""
    context = click.get_current_context(silent=True)
    if context is not None:
        context.meta[_META_KEY] = designed


def remembered():
    """The running command's controller file (:func:`remember`), or ``None``."""
    context = click.get_current_context(silent=True)
    return None if context is None else context.meta.get(_META_KEY)


def given(name: str) -> bool:
    """Whether the running command's option ``name`` was typed (as
    :func:`waveabsorb.cli.loop_options.given`, which imports this module)."""
    context = click.get_current_context(silent=True)
    if context is None:
        return False
    return context.get_parameter_source(name) not in (
        None, ParameterSource.DEFAULT, ParameterSource.DEFAULT_MAP,
    )  # fmt: skip


def note(message: str) -> None:
    """One line on stderr (stdout may hold the one JSON document)."""
    click.echo(f"waveabsorb: plant: {message}", err=True)


def embedded_study(designed):
    """The :class:`~waveabsorb.config.Study` of the file's ``plant.config_toml``, read by the
    config loader with its checks (a message names the file and ``plant.config_toml``)."""
    from waveabsorb.config import MODAL_COMMANDS, parse_study

    plant = designed.plant
    if plant.mount == "modal":
        raise ValueError(
            f"{designed.source} was designed for the modal model {plant.name!r}; this command "
            f"needs a beam (modal models work with {MODAL_COMMANDS}, given as CONFIG)"
        )
    study = parse_study(plant.config_toml, f"{designed.source}: plant.config_toml")
    if study.beam.name != plant.name:
        raise ValueError(
            f"{designed.source}: plant.name = {plant.name!r} is not the beam of "
            f"plant.config_toml (named {study.beam.name!r})"
        )
    return study


def design_beam(study):
    """The beam the design's loop closes around: the study's beam on its experiment's hub."""
    from waveabsorb.experiment.rig import hub_variant

    return hub_variant(study.beam, study.experiment)


def same_beam(a, b) -> bool:
    """Two beams are one plant when they differ at most in their name."""
    return a.model_copy(update={"name": ""}) == b.model_copy(update={"name": ""})


def _described(designed, beam, modes: str = "") -> str:
    plant = designed.plant
    where = (
        f"{plant.name} on the experiment's hub (J = {beam.hub_inertia_kg_m2:g} kg·m², "
        f"R = {beam.hub_radius_m:g} m)"
    )
    return f"{where}{modes}, from the controller file (config {plant.source}, sha256 " + (
        f"{plant.short_hash}…)"
    )


def _beam_words(beam) -> str:
    hub = f", J = {beam.hub_inertia_kg_m2:g} kg·m²" if beam.root == "hub" else ""
    return f"{beam.name}, {beam.root} root{hub}"


def _unknown(designed, analysed: str) -> None:
    note(
        f"unknown: {designed.source} does not record the plant it was designed for (written "
        f"before controller files carried it); analysing {analysed}"
    )


def _differs(config, designed, beam, plant_beam) -> None:
    warn(
        f"the beam of {config} ({_beam_words(beam)}) differs from the plant {designed.source} "
        f"was designed for ({designed.plant.name} on the experiment's hub, J = "
        f"{plant_beam.hub_inertia_kg_m2:g} kg·m², config {designed.plant.source}): "
        f"analysing {config}'s"
    )


def loop_plant(config, settings, *, keep_modes: bool = True, command: str = ""):
    """The beam (and settings) of a loop command (loop, simulate, export, robust, report).

    Parameters
    ----------
    config
        The command's CONFIG argument (``None``: none given).
    settings
        The :class:`~waveabsorb.loop.setup.LoopSettings` of the law options.
    keep_modes
        Whether the command retains the plant's mode count (``settings.modes``, unless
        ``--modes`` is typed); ``False`` for those that fix their own (robust, report: at
        most 16), which the line then states.
    command
        The command's name if it does not take a modal model yet (a ``[modal]`` config is
        then refused in one line).

    Returns
    -------
    beam, settings
        The beam, or the config's modal model
        (:class:`~waveabsorb.modal.description.ModalDescription`).
    """
    from waveabsorb.config import load_modal, load_study

    designed = remembered()
    modal = load_modal(config)
    if modal is not None and command:
        from waveabsorb.config import MODAL_COMMANDS, ConfigError

        raise ConfigError(f"{config}: a [modal] model works with {MODAL_COMMANDS}; {command} "
                          "needs a [beam] config")  # fmt: skip
    if modal is not None:  # a [modal] config: analysed as given, whatever the file's plant
        if designed is not None and designed.plant is not None:
            if _same_modal(modal, designed.plant, designed.source):
                _record("config, the controller file's plant", designed.plant)
                return modal, _plant_settings(designed.plant, settings, keep_modes)
            where = ("a modal model" if designed.plant.mount == "modal"
                     else "a beam on the experiment's hub")  # fmt: skip
            warn(f"{config} ({modal.name}) is not the plant {designed.source} was designed "
                 f"for ({designed.plant.name}, {where}): analysing {config}'s")  # fmt: skip
            _record("config, not the controller file's plant", designed.plant)
        return modal, settings
    if designed is not None and designed.plant is not None and designed.plant.mount == "modal":
        if config is not None:  # a beam config: not the file's plant
            warn(f"{config} is a beam; {designed.source} was designed for the modal model "
                 f"{designed.plant.name}: analysing {config}'s")  # fmt: skip
            _record("config, not the controller file's plant", designed.plant)
            return load_study(config).beam, settings
        if command:
            from waveabsorb.config import MODAL_COMMANDS, ConfigError

            raise ConfigError(f"{designed.source} was designed for the modal model "
                              f"{designed.plant.name!r} (modal models work with "
                              f"{MODAL_COMMANDS}); {command} needs a beam")  # fmt: skip
        modal = _embedded_modal(designed.plant, designed.source)
        settings = _plant_settings(designed.plant, settings, keep_modes)
        note(f"the modal model {modal.name}, from the controller file (config "
             f"{designed.plant.source}, sha256 {designed.plant.short_hash}…)")  # fmt: skip
        _record("controller file", designed.plant)
        return modal, settings
    if designed is None:
        return load_study(config).beam, settings
    if designed.plant is None:
        beam = load_study(config).beam
        _unknown(designed, "the built-in FSS beam (clamped root)" if config is None else config)
        _record("unknown", None)
        return beam, settings
    plant_beam = design_beam(embedded_study(designed))
    if config is not None:
        beam = load_study(config).beam
        if not same_beam(beam, plant_beam):
            _differs(config, designed, beam, plant_beam)
            _record("config, not the controller file's plant", designed.plant)
            return beam, settings
    settings = _plant_settings(designed.plant, settings, keep_modes)
    if config is None:
        note(_described(designed, plant_beam, _modes(designed.plant, settings, keep_modes)))
    _record("controller file" if config is None else "config, the controller file's plant",
            designed.plant)  # fmt: skip
    return plant_beam, settings


def _embedded_modal(plant, source: str):
    """The modal model a controller file's plant embeds (its ``config_toml``), checked as a
    config is."""
    from waveabsorb.config import parse_modal_config

    model = parse_modal_config(plant.config_toml, f"{source}: plant.config_toml")
    if plant.modes > model.n_modes:  # else the loop's refusal would name a --modes not given
        raise ValueError(f"{source}: plant.loop.modes = {plant.modes}, but plant.config_toml's "
                         f"modal model has {model.n_modes} modes")  # fmt: skip
    return model


def _same_modal(modal, plant, source: str) -> bool:
    """Whether a controller file's plant is this modal model (the same modes, inputs and
    outputs, whatever its name or the file's layout). A broken embedded model is refused
    (naming ``source``), with a config as without one: it is no "other model"."""
    from dataclasses import replace

    if plant.mount != "modal":
        return False
    embedded = _embedded_modal(plant, source)
    return replace(embedded, name="-") == replace(modal, name="-")


def _record(source: str, plant) -> None:
    """Keep what :func:`plant_field` reports (the plant analysed, for ``--json``)."""
    context = click.get_current_context(silent=True)
    if context is None:
        return
    field = {"source": source}
    if plant is not None:
        field |= {"name": plant.name, "mount": plant.mount, "config": plant.source,
                  "sha256": plant.sha256}  # fmt: skip
    context.meta[_META_KEY + ".field"] = field


def plant_field() -> dict:
    """``{"plant": {...}}`` for a command's JSON when it was given a controller file (the
    plant's ``source``: ``controller file``, ``config, the controller file's plant``,
    ``config, not the controller file's plant`` or ``unknown``; and the file's ``name``,
    ``mount``, ``config``, ``sha256``), else ``{}``."""
    context = click.get_current_context(silent=True)
    field = None if context is None else context.meta.get(_META_KEY + ".field")
    return {} if field is None else {"plant": field}


def _plant_settings(plant, settings, keep_modes: bool):
    changes = {}
    if keep_modes and not given("modes"):
        changes["modes"] = plant.modes
    names = {f.name for f in fields(settings)}
    if plant.delay_s and "delay_s" in names and not given("delay_s"):
        changes["delay_s"] = plant.delay_s
    return settings.with_(**changes) if changes else settings


def _modes(plant, settings, keep_modes: bool) -> str:
    """How many of the plant's modes the command retains, in words."""
    from waveabsorb.beam.modal import default_mode_count

    if given("modes"):
        kept = settings.modes
    else:
        kept = plant.modes if keep_modes else default_mode_count(plant.modes)
    if kept >= plant.modes:
        return f", all {plant.modes} modes"
    return f", {kept} of its {plant.modes} modes"


def run_beam(config, designed):
    """The beam of ``waveabsorb run`` with a controller file (``designed``, or ``None``):
    as :func:`loop_plant`, the run's own mode count (at most 16)."""
    from waveabsorb.beam.modal import default_mode_count
    from waveabsorb.config import load_study

    if designed is None:
        return load_study(config).beam
    if designed.plant is None:
        beam = load_study(config).beam
        _unknown(designed, "the built-in FSS beam (clamped root)" if config is None else config)
        return beam
    plant_beam = design_beam(embedded_study(designed))
    if config is None:
        total = designed.plant.modes
        kept = default_mode_count(total)
        note(_described(designed, plant_beam, f", {kept} of its {total} modes" if kept < total
                        else f", all {total} modes"))  # fmt: skip
        return plant_beam
    beam = load_study(config).beam
    if not same_beam(beam, plant_beam):
        _differs(config, designed, beam, plant_beam)
    return beam


def experiment_study(config, designed):
    """The study of ``waveabsorb experiment`` with a controller file (or ``None``): without a
    config, the file's embedded one (the rig is the design's loop); with one, the config,
    with a warning if its beam on the hub is not the design's."""
    from waveabsorb.config import load_study

    if designed is None:
        return load_study(config)
    if designed.plant is None:
        _unknown(designed, "the built-in FSS beam on the experiment's hub" if config is None
                 else f"{config} on the experiment's hub")  # fmt: skip
        return load_study(config)
    embedded = embedded_study(designed)
    plant_beam = design_beam(embedded)
    if config is None:
        note(_described(designed, plant_beam, ", all its modes"))
        return embedded
    study = load_study(config)
    beam = design_beam(study)
    if not same_beam(beam, plant_beam):
        _differs(config, designed, beam, plant_beam)
    return study
