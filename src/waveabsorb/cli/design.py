"""``waveabsorb design``: the H∞ wave-absorbing gain at the beam root, and the power optimum."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    LibraryDefault,
    config_argument,
    echo,
    force_option,
    json_option,
    out_option,
    print_json,
    print_table,
    renamed_option,
    seed_option,
)
from waveabsorb.cli.loop_options import CUTOFF_HELP, cutoff_option, ts_option
from waveabsorb.cli.structure import deck_options
from waveabsorb.waves.summary import (
    DEFAULT_FMAX_HZ,
    DEFAULT_FMIN_HZ,
    DEFAULT_POINTS,
    METHODS,
)

OBJECTIVES = ("none", "max-damping", "absorbed-power")  # robust.design_spec.OBJECTIVES
MAX_FIT_ORDER = 32  # robust.design_spec.MAX_DESIGN_ORDER

_KEYS_HELP = """\b
JSON keys (dimensionless unless a unit is given):
  beam, junction, frequency_min_hz, frequency_max_hz, points   the design grid
  method                          closed-form (eq. 2.66, evaluated on the grid) or numerical
  kappa_hinf                      H∞ gain κ of M = −κ√s θ (N·m·s^½/rad)
  kappa_hinf_closed_form          (√2/3)(EI)^¾(ρA)^¼, eq. 2.66 (N·m·s^½/rad)
  controller_exponent             α of C = κ s^α (½ for a moment actuator)
  x_opt                           loop gain X (eq. 2.57; ½ for the thesis junction)
  sigma_min                       sup over ω of σ̄(S_cl) (1/√2 for the thesis junction)
  absorbed_fraction_hinf          incident power absorbed with κ_hinf (worst over the grid)
  kappa_power                     gain maximizing the absorbed fraction (N·m·s^½/rad)
  absorbed_fraction_power         fraction absorbed at kappa_power
  kappa_power_over_kappa_hinf     their ratio (3 for the thesis junction)
  kh_beam_m                       BEAM.M's kh = 0.182926 (N·m·s^½/rad); null but for the
                                  FSS beam (its properties, whatever its name)
  kh_relative_difference          (kappa_hinf − kh)/kh (> 0: κ above kh); null likewise

\b
With any option of the weighted design (--weight, --cutoff, --ts, --sensor-offset-m,
--fit-order, --objective and the options after it, --out): the weighted, fixed-part-aware
design (docs/design.md):
  sigma_bound, sigma_fit          weighted σ̄: per-frequency optimum, and the fitted controller's
  fit_*                           the rational fit (method, order, errors, roots in the LHP)
  search                          the objective's optimizer, value, evaluations, seed, and
                                  the epigraph refinement (max-damping: runs, loops it added)
  controller                      the implemented C(s) (zeros_rad_s, poles_rad_s as [re, im])
  set                             the model set: dimensions (beam parameters, delay_s,
                                  ts_s, loop_gain_db with their ranges), each loop's
                                  sample_period_s, delay_s, loop_gain_db, damping and
                                  gain_margin_db; worst_damping_ratios, min_gain_margin_db,
                                  modes (retained, the FE model's degrees of freedom)
  grid                            the check grid over the set's box: loops, unstable loops,
                                  largest spectral radius, worst damping ratios,
                                  min_gain_margin_db, loops_below_gain_margin
  predicted                       stable (every loop of the set and the grid),
                                  mode1_damping (nominal), gain_margin_db (nominal, from
                                  the loop's poles)
  files                           DIR/controller.json with --out
"""
#: The options that ask for the weighted design, and the DesignSpec field each one sets.
_DESIGN_FIELDS = {
    "weight": None, "cutoff": "filter_cutoff_rad_s", "ts": "ts_s",
    "sensor_offset_m": "sensor_offset_m", "fit_order": "order", "objective": "objective",
    "vary": None, "out_dir": None, "damping_target": None, "target_modes": "modes",
    "gain_margin_db": "gain_margin_db", "seed": "seed", "maxiter": "maxiter",
    "popsize": "popsize", "refine_runs": "refine_runs", "refine_rounds": "refine_rounds",
    "check_points": "check_points",
    "min_decay_per_s": "min_decay_per_s",
}  # fmt: skip


#: The search options and the objectives whose search reads them: typed for another
#: objective they would be ignored in silence, so they are refused.
_SEARCH_OPTIONS = {
    "damping_target": ("max-damping",), "gain_margin_db": ("max-damping",),
    "seed": ("max-damping",), "popsize": ("max-damping",), "refine_runs": ("max-damping",),
    "refine_rounds": ("max-damping",),
    "min_decay_per_s": ("max-damping",), "maxiter": ("max-damping", "absorbed-power"),
}  # fmt: skip


def _refuse_unsearched(typed: set[str], objective: str) -> None:
    ignored = [
        "--" + name.replace("_", "-")
        for name, objectives in _SEARCH_OPTIONS.items()
        if name in typed and objective not in objectives
    ]
    if ignored:
        why = (
            "--objective none has no search"
            if objective == "none"
            else (f"--objective {objective} does not read them")
        )
        raise click.UsageError(f"these options would be ignored: {', '.join(ignored)} ({why})")


WEIGHTED_BAND = {"fmin_hz": 0.3, "fmax_hz": 8.0, "points": 60}
"""DesignSpec's own band, which the weighted design uses where --fmin-hz, --fmax-hz and
--points are not typed (the closed-form design's defaults are the ones shown). Written out so
that --help does not import the design layer; tests/test_cli_vocabulary.py checks it."""


def _spec(field: str):
    """The default of :class:`~waveabsorb.robust.design_spec.DesignSpec`'s ``field``, read
    when it is needed (``--help`` or a run): the design layer is not imported at start-up."""

    def default():
        import dataclasses

        from waveabsorb.robust.design_spec import DesignSpec

        value = next(f.default for f in dataclasses.fields(DesignSpec) if f.name == field)
        return ",".join(f"{v:g}" for v in value) if isinstance(value, tuple) else value

    return default


def _library(**attrs):
    """Attributes of an option whose default is DesignSpec's (shown as [default: ...])."""
    return {"cls": LibraryDefault, "show_default": True} | attrs


def parse_weight(text: str):
    """``NAME=GAIN[:ZERO_RAD_S[:POLE_RAD_S]]`` with NAME ``reflected`` or ``effort``."""
    from waveabsorb.waves.weighted import Weight

    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or name not in ("reflected", "effort"):
        raise ValueError(f"--weight must be reflected=GAIN[:ZERO:POLE] or effort=… (got {text!r})")
    parts = [p.strip() for p in spec.split(":")]
    if len(parts) > 3:
        raise ValueError(f"--weight {name}: at most GAIN:ZERO_RAD_S:POLE_RAD_S (got {spec!r})")
    try:
        values = [float(p) if p not in ("", "-") else None for p in parts]
    except ValueError:
        raise ValueError(f"--weight {name}: {spec!r} is not numbers") from None
    values += [None] * (3 - len(values))
    if values[0] is None or not values[0] > 0 or any(v is not None and not v > 0 for v in values):
        raise ValueError(f"--weight {name}: weights must be positive (got {spec!r})")
    return name, Weight(*values)


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option(
    "--fmin-hz",
    type=float,
    default=DEFAULT_FMIN_HZ,
    show_default=True,
    help=f"Lowest design frequency (Hz); the weighted design's: {WEIGHTED_BAND['fmin_hz']:g}.",
)
@click.option(
    "--fmax-hz",
    type=float,
    default=DEFAULT_FMAX_HZ,
    show_default=True,
    help=f"Highest design frequency (Hz); the weighted design's: {WEIGHTED_BAND['fmax_hz']:g}.",
)
@click.option(
    "--points",
    type=int,
    default=DEFAULT_POINTS,
    show_default=True,
    help=f"Design frequencies (log-spaced); the weighted design's: {WEIGHTED_BAND['points']}.",
)
@click.option(
    "--method",
    type=click.Choice(METHODS),
    default="auto",
    show_default=True,
    help="auto: the closed form where the junction has one, else the numerical design.",
)
@click.option(
    "--weight",
    multiple=True,
    metavar="NAME=GAIN[:ZERO:POLE]",
    help="Weight W = GAIN(1+s/ZERO)/(1+s/POLE) (rad/s) on 'reflected' waves or "
    "'effort' (repeatable) [default: reflected=1, no effort term].",
)
@cutoff_option(f"{CUTOFF_HELP} (in the designed controller).",
               **_library(default=_spec("filter_cutoff_rad_s")))  # fmt: skip
@renamed_option("--filter-cutoff", "--cutoff", float)
@ts_option(**_library(default=_spec("ts_s")))
@click.option(
    "--sensor-offset-m",
    type=float,
    help="Sensor centre outboard of the actuator's (m); the FSS patch: 0.0498.",
    **_library(default=_spec("sensor_offset_m")),
)
@click.option(
    "--fit-order",
    type=int,
    help=f"Order of the designed controller's rational fit, 1..{MAX_FIT_ORDER}.",
    **_library(default=_spec("order")),
)
@renamed_option("--order", "--fit-order", int)
@click.option(
    "--objective",
    type=click.Choice(OBJECTIVES),
    help="Search after the fit.",
    **_library(default=_spec("objective")),
)
@click.option(
    "--vary",
    multiple=True,
    metavar="NAME=SPEC",
    help="An uncertain parameter of the model set (max-damping: its corners and the "
    "nominal): a beam parameter, or delay_s=LOW:HIGH (computation delay, s), ts_s=±2% (the "
    "clock: plant sampled at T′, controller coefficients of T), loop_gain_db=-2:2 (sensor × "
    "actuator gain error) [default: E×[0.85,1.05], tip mass×[0.9,1.1]].",
)
@click.option(
    "--damping-target",
    metavar="Z1,Z2,…",
    help="max-damping: ζ targets of modes 1..K (the last holds for the rest).",
    **_library(default=_spec("targets")),
)
@click.option(
    "--target-modes",
    type=int,
    help="max-damping: the modes 1..K whose damping the targets hold.",
    **_library(default=_spec("modes")),
)
@renamed_option("--modes", "--target-modes", int)
@click.option(
    "--gain-margin-db",
    type=float,
    help="max-damping: gain margin (dB) on every loop of the set, above its own gain.",
    **_library(default=_spec("gain_margin_db")),
)
@seed_option("the search", **_library(default=_spec("seed")))
@click.option(
    "--maxiter", type=int, help="Search generations.", **_library(default=_spec("maxiter"))
)
@click.option(
    "--popsize", type=int, help="Search population factor.", **_library(default=_spec("popsize"))
)
@click.option(
    "--check-points",
    type=int,
    default=None,
    help="Check grid over the set's box: points per parameter (0: none) [default: the most, "
    "up to 21, with at most 4096 loops: 21 for 2 parameters].",
)
@click.option(
    "--min-decay-per-s",
    type=float,
    default=None,
    help="max-damping: least decay rate (1/s) of every other closed-loop pole, aliased modes "
    "included [default: the mode-1 target's ζ₁·ω₁].",
)
@click.option(
    "--refine-runs",
    type=int,
    help="max-damping: most SLSQP runs refining the population's best (0: none).",
    **_library(default=_spec("refine_runs")),
)
@click.option(
    "--refine-rounds",
    type=int,
    help="max-damping: most rounds adding the check grid's worst loop to the set and "
    "refining again (0: the grid only checks).",
    **_library(default=_spec("refine_rounds")),
)
@click.option(
    "--pairs",
    type=int,
    default=None,
    metavar="N",
    help="A modal model: choose the gain factors of its first N pairs' wave designs (each "
    "pair alone, and together) for the least damping of modes 1..--target-modes over the "
    "--vary set (docs/modal.md) [default: one loop].",
)
@out_option("controller.json")
@force_option("a controller.json already in --out")
@deck_options()
@json_option  # fmt: skip
def design(config, fmin_hz, fmax_hz, points, method, as_json, force, **options) -> None:
    """H∞ wave-absorbing design at the root of the beam in CONFIG (default: the FSS beam).

    A clamped, pinned or hub root with the root moment actuator is the thesis junction
    (closed form, eq. 2.66); a free root is driven by the moment alone; a guided root holds
    the rotation, so a moment actuator cannot act there (error).

    With design options: the weighted H∞ design of the closed-loop scattering with the
    filter and the sample-and-hold inside it, the noncollocated sensor, a stable,
    minimum-phase rational fit and an optional robust objective (docs/design.md).
    """
    from waveabsorb.cli.structure import refuse_beam_options, structure_of

    structure = structure_of(config)
    if structure is not None:  # a [structure] config: one design per controlled joint
        from waveabsorb.cli.structure import design_command
        from waveabsorb.cli.structure import typed as given

        refuse_beam_options(("fmin_hz", "fmax_hz", "as_json"))
        return design_command(structure, (given("fmin_hz"), given("fmax_hz")), as_json)
    context = click.get_current_context()
    typed = {
        name
        for name in (*_DESIGN_FIELDS, "fmin_hz", "fmax_hz", "points")
        if context.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE
    }
    if options["pairs"] is not None:
        from waveabsorb.cli.design_table import pairs_design

        return pairs_design(config, typed, options, as_json)
    if typed & set(_DESIGN_FIELDS):
        if context.get_parameter_source("method") == click.core.ParameterSource.COMMANDLINE:
            raise click.UsageError(
                "--method belongs to the closed-form design, not the weighted one"
            )
        _refuse_unsearched(typed, options["objective"])
        _weighted(config, fmin_hz, fmax_hz, points, typed, options, force, as_json)
        return
    from waveabsorb.config import load_modal, load_study
    from waveabsorb.report.serialize import design_document
    from waveabsorb.waves.summary import root_design

    if load_modal(config) is not None:
        raise click.UsageError(
            f"{config} is a modal model: its design is the weighted one over a set (give "
            "--objective max-damping and --vary, docs/modal.md)"
        )
    beam = load_study(config).beam
    result = root_design(beam, fmin_hz=fmin_hz, fmax_hz=fmax_hz, points=points, method=method)
    document = design_document(result)
    if as_json:
        print_json(document)
        return
    beam_m = ("kh_beam_m", "kh_relative_difference")  # BEAM.M's kh: the FSS beam's only
    rows = [
        (key, "—" if value is None else value)
        for key, value in document.items()
        if not (key in beam_m and value is None)
    ]
    print_table(f"H∞ wave-absorbing design: {beam.name}", ["quantity", "value"], rows, labels=True)
    if result.kh_comparison is not None:
        echo(result.kh_comparison)


def _weighted(config, fmin_hz, fmax_hz, points, typed, options, force, as_json) -> None:
    from waveabsorb.cli.design_table import print_weighted
    from waveabsorb.config import _config_text, load_modal, parse_study, read_config
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import dumps
    from waveabsorb.report.serialize_design import (
        controller_document,
        design_controller_document,
        design_plant,
    )
    from waveabsorb.robust.synthesis import DesignSpec, design_controller

    fields = {}
    for text in options["weight"]:
        name, weight = parse_weight(text)
        if name in fields:  # the later would replace the earlier in silence
            raise ValueError(f"--weight {name} is given twice: give each weight once")
        fields[name] = weight
    for option, field in _DESIGN_FIELDS.items():
        if field is not None and options[option] is not None:
            fields[field] = options[option]
    if "fmin_hz" in typed or "fmax_hz" in typed:
        fields.update(fmin_hz=fmin_hz, fmax_hz=fmax_hz)
    if "points" in typed:
        fields["points"] = points
    if options["vary"]:
        fields["vary"] = tuple(options["vary"])
    if options["damping_target"] is not None:
        try:
            fields["targets"] = tuple(float(v) for v in options["damping_target"].split(","))
        except ValueError:
            raise ValueError(
                f"--damping-target must be comma-separated numbers "
                f"(got {options['damping_target']!r})"
            ) from None
    out_dir = options["out_dir"]
    if out_dir is not None:
        check_outputs(out_dir, ["controller.json"], force)
    spec = DesignSpec(**fields)
    modal = load_modal(config)
    text, source, origin = (
        read_config(config) if modal is None else (*_config_text(config), str(config))
    )  # the file records this text as its plant
    if modal is None:
        study = parse_study(text, source)
        model, experiment, name = study.beam, study.experiment, study.beam.name
    else:  # a [modal] model: its own loop, no rig
        model, experiment, name = modal, None, modal.name
    result = design_controller(model, spec, experiment)
    card = None
    if spec.objective == "max-damping" and modal is None:  # how far beyond its set it holds
        from waveabsorb.robust.card import design_card

        card = design_card(model, result, experiment)
    files = []
    if out_dir is not None:
        plant = design_plant(result, text, origin, name, "hub" if modal is None else "modal")
        written = {"controller.json": dumps(controller_document(result, plant, card))}
        files = write_outputs(out_dir, written, force)
    document = design_controller_document(result, files, card) | {
        "beam" if modal is None else "modal": name
    }
    if as_json:
        print_json(document)
        return
    print_weighted(document, spec, card, files, name)
