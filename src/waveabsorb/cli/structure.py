"""The structure branch of ``modes``, ``exact``, ``loop`` and ``run`` (``placement``:
:mod:`waveabsorb.cli.placement`).

A config with a ``[structure]`` table (or ``preset:lframe``, ``preset:truss10``, or a
NASTRAN deck: ``.bdf``, ``.dat``, ``.nas``) takes this branch; every beam config keeps its
own commands unchanged. Options that only mean
something for a beam are refused for a structure rather than ignored.
"""

from __future__ import annotations

import functools

import click

from waveabsorb.cli.common import (
    echo,
    print_json,
    print_table,
)

_TWO_PI = 6.283185307179586


_DECK = "waveabsorb.deck"
"""Where :func:`deck_options` leaves its values in the click context, for :func:`structure_of`."""
DECK_OPTIONS = ("actuators_file", "ignore_unsupported")


ignore_unsupported_option = click.option(
    "--ignore-unsupported", is_flag=True,
    help="With a NASTRAN deck: skip the cards waveabsorb does not read, naming them on "
    "stderr, instead of refusing the deck.",
)  # fmt: skip
actuators_from_option = click.option(
    "--actuators-from", "actuators_file", default=None, metavar="FILE.toml",
    help="With a NASTRAN deck: the [[structure.actuators]] of this TOML file, layered on the "
    "deck.",
)  # fmt: skip


def deck_options(actuators: bool = True):
    """``--ignore-unsupported`` and (``actuators``) ``--actuators-from FILE.toml``: how a
    NASTRAN deck given as CONFIG is read. The command function does not see them;
    :func:`structure_of` takes them from the context."""

    def decorate(func):
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            given = {name: kwargs.pop(name, None) for name in DECK_OPTIONS}
            click.get_current_context().meta[_DECK] = given
            return func(*args, **kwargs)

        wrapped = ignore_unsupported_option(wrapper)
        return actuators_from_option(wrapped) if actuators else wrapped

    return decorate


def structure_of(config: str | None):
    """The structure a config (a TOML file, a preset or a NASTRAN deck) describes, or
    ``None`` for a beam config; a deck's ignored cards are named on stderr."""
    from waveabsorb.cli.common import warn
    from waveabsorb.config import load_deck, load_structure
    from waveabsorb.io import is_deck

    given = click.get_current_context().meta.get(_DECK, {})
    actuators, ignore = given.get("actuators_file"), bool(given.get("ignore_unsupported"))
    if config is None or not is_deck(config):
        for flag, value in (("--actuators-from", actuators), ("--ignore-unsupported", ignore)):
            if value:
                raise click.UsageError(
                    f"{flag} applies to a NASTRAN deck (.bdf, .dat, .nas) as CONFIG; a TOML "
                    "structure lists its own [[structure.actuators]]"
                )
        return load_structure(config)
    loaded = load_deck(config, actuators=actuators, ignore_unsupported=ignore)
    if loaded.ignored:
        warn(f"{config}: ignored unsupported cards: " + ", ".join(
            f"{name} ({count})" for name, count in loaded.ignored))  # fmt: skip
    return loaded.structure


def refuse_beam_options(allowed: tuple[str, ...], kind: str = "") -> None:
    """Refuse every option of the running command given on the command line but not in
    ``allowed`` (they configure a beam's loop, not a structure's; ``kind``: the words for
    another kind of config, ``"a modal model (its modes are given)"``)."""
    from click.core import ParameterSource

    context = click.get_current_context()
    for param in context.command.params:
        if param.name in allowed or param.name in ("config", *DECK_OPTIONS):
            continue
        if context.get_parameter_source(param.name) not in (ParameterSource.DEFAULT, None):
            flag = param.opts[-1] if getattr(param, "opts", None) else param.name
            kind = kind or (
                "a structure (a structure's controllers are its [[structure.actuators]], "
                "designed joint by joint)"
            )
            raise click.UsageError(f"{flag} applies to a beam config, not to {kind}")


def _modes(structure, count: int):
    from waveabsorb.structure.study import structure_modes

    return structure_modes(structure, count)


def modes_command(structure, count: int | None, as_json: bool) -> None:
    """Exact (Wittrick–Williams) and FE natural frequencies of a structure."""
    from waveabsorb.report.serialize_structure import structure_modes_document

    modes = _modes(structure, 10 if count is None else count)
    if as_json:
        print_json(structure_modes_document(modes))
        return
    rows = [
        (k + 1, e / _TWO_PI, f / _TWO_PI, r)
        for k, (e, f, r) in enumerate(
            zip(modes.exact_rad_s, modes.fe_rad_s, modes.relative_error, strict=True)
        )
    ]
    print_table(
        f"Natural frequencies: {structure.name} ({modes.fe_dofs} FE DOFs)",
        ["mode", "frequency_hz", "fe_frequency_hz", "relative_error"],
        rows,
    )


def _loop_rows(study) -> list[tuple]:
    loop = study.loop
    fe = loop.fe_damping
    return [
        (
            k + 1,
            w / _TWO_PI,
            abs(p) / _TWO_PI,
            loop.exact_damping[k],
            fe[k] if fe is not None else "",
        )
        for k, (w, p) in enumerate(zip(loop.open_loop_rad_s, loop.exact_poles, strict=True))
    ]


def design_command(structure, band_hz: tuple[float | None, float | None], as_json: bool) -> None:
    """Each actuator's local design: κ and the absorbed fraction of incident wave power."""
    from waveabsorb.report.serialize_structure import structure_design_document
    from waveabsorb.structure.control import design_controllers
    from waveabsorb.structure.study import design_band

    band = design_band(structure, band_hz)
    document = structure_design_document(structure, band, design_controllers(structure, band))
    if as_json:
        print_json(document)
        return
    rows = [
        (c["node"], c["member"], c["kind"], c["gain"], c["gain_unit"], c["absorbed_fraction"])
        for c in document["controllers"]
    ]
    low, high = document["band_hz"]
    print_table(
        f"{structure.name}: joint wave-absorbing designs, {low:.4g}–{high:.4g} Hz",
        ["node", "member", "kind", "gain", "gain_unit", "absorbed_fraction"],
        rows,
    )


def typed(name: str):
    """An option's value if it was typed on the command line, else ``None``."""
    from click.core import ParameterSource

    context = click.get_current_context()
    if context.get_parameter_source(name) in (ParameterSource.DEFAULT, None):
        return None
    return context.params[name]


def typed_ts() -> float | None:
    """The ``--ts`` value if it was typed on the command line (a structure's loop is
    continuous unless a sampling period is asked for)."""
    from click.core import ParameterSource

    context = click.get_current_context()
    if context.get_parameter_source("ts") in (ParameterSource.DEFAULT, None):
        return None
    return context.params["ts"]


def loop_command(
    structure, count: int, out_dir: str | None, force: bool, as_json: bool, dt=None
) -> None:
    """Joint-by-joint wave-absorbing design, all loops closed, damping per mode; with
    ``dt`` the sampled loop too."""
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize_structure import structure_loop_document
    from waveabsorb.report.structure_figures import STRUCTURE_DAMPING, damping_png
    from waveabsorb.structure.study import structure_loop

    if out_dir is not None:
        check_outputs(out_dir, (STRUCTURE_DAMPING,), force)
    study = structure_loop(structure, count, dt=dt)
    document = structure_loop_document(study)
    if out_dir is not None:
        document["figures"] = write_outputs(out_dir, {STRUCTURE_DAMPING: damping_png(study)}, force)
    if as_json:
        print_json(document)
        return
    _print_loop(study, document)


def _print_loop(study, document) -> None:
    for c in document["controllers"]:
        echo(
            f"{c['kind']} controller at {c['node']} ({c['member']}): gain {c['gain']:.4g} "
            f"{c['gain_unit']}, absorbs {100 * c['absorbed_fraction']:.3g} % of incident wave power"
        )
    verdict = "stable" if document["fe_stable"] else "UNSTABLE (FE closed loop)"
    columns = ["mode", "open_frequency_hz", "frequency_hz", "damping_exact", "damping_fe"]
    rows = _loop_rows(study)
    if study.sampled is not None:
        state = "stable" if study.sampled.stable else "UNSTABLE"
        verdict += f"; sampled at {study.sampled.dt:g} s: {state}"
        columns.append("damping_sampled")
        rows = [(*row, z) for row, z in zip(rows, study.sampled_damping, strict=True)]
    print_table(f"{study.loop.structure.name}: closed loop — {verdict}", columns, rows)
    if "figures" in document:
        echo("figures: " + ", ".join(document["figures"]))


def run_command(structure, out_dir: str, force: bool, as_json: bool) -> None:
    """Modes, the closed loop (if the structure has actuators), both figures (PNG) and the
    HTML report (the same figures inline as SVG: each drawn once, rendered once per format)."""
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize_structure import (
        structure_loop_document,
        structure_modes_document,
    )
    from waveabsorb.report.structure_figures import (
        STRUCTURE_DAMPING,
        STRUCTURE_MODES,
        damping,
        mode_shapes,
    )
    from waveabsorb.report.structure_html import STRUCTURE_REPORT, structure_report_html
    from waveabsorb.structure.study import structure_loop

    names = (STRUCTURE_MODES, STRUCTURE_DAMPING) if structure.actuators else (STRUCTURE_MODES,)
    check_outputs(out_dir, (*names, STRUCTURE_REPORT), force)
    if structure.actuators:  # refuse a model too large for the loop before any work
        from waveabsorb.structure.exact_loop import check_loop_size

        check_loop_size(structure)  # the FE loop keeps the lowest modes of a large model
    modes = _modes(structure, 10)
    shapes = mode_shapes(modes, ("png", "svg"))
    files = {STRUCTURE_MODES: shapes["png"]}
    document = {"modes": structure_modes_document(modes)}
    study = loop_svg = None
    if structure.actuators:
        study = structure_loop(structure, 10)
        drawn = damping(study, ("png", "svg"))
        files[STRUCTURE_DAMPING], loop_svg = drawn["png"], drawn["svg"]
        document["loop"] = structure_loop_document(study)
    files[STRUCTURE_REPORT] = structure_report_html(document, shapes["svg"], loop_svg)
    written = write_outputs(out_dir, files, force)
    document["figures"], document["report"] = written[:-1], written[-1:]  # as the beam's run
    if as_json:
        print_json(document)
        return
    modes_rows = [
        (k + 1, e / _TWO_PI, r)
        for k, (e, r) in enumerate(zip(modes.exact_rad_s, modes.relative_error, strict=True))
    ]
    print_table(
        f"{structure.name}: modes", ["mode", "frequency_hz", "fe_relative_error"], modes_rows
    )
    if study is not None:
        _print_loop(study, {**document["loop"], "figures": document["figures"]})
    else:
        echo("figures: " + ", ".join(document["figures"]))
    echo("report: " + ", ".join(document["report"]))
