"""``waveabsorb design``: the H∞ wave-absorbing gain at the beam root, and the power optimum."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table
from waveabsorb.waves.summary import (
    DEFAULT_FMAX_HZ,
    DEFAULT_FMIN_HZ,
    DEFAULT_POINTS,
    METHODS,
)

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
  kh_beam_m                       BEAM.M's kh = 0.182926 (N·m·s^½/rad)
  kh_relative_difference          (kappa_hinf − kh)/kh

With any design option (--weight, --filter-cutoff, --ts, --sensor-offset-m, --order,
--objective, --vary, --out): the weighted, fixed-part-aware design (docs/design.md):
  sigma_bound, sigma_fit          weighted σ̄: per-frequency optimum, and the fitted controller's
  fit_*                           the rational fit (method, order, errors, roots in the LHP)
  search                          the objective's optimizer, value, evaluations, seed, and
                                  the epigraph refinement (max-damping: runs, loops it added)
  controller                      the implemented C(s) (zeros_rad_s, poles_rad_s as [re, im])
  set                             the model set and the damping on each loop
  grid                            the check grid over the set's box: loops, unstable loops,
                                  largest spectral radius, worst damping ratios
  predicted                       stable (every loop of the set and the grid),
                                  mode1_damping (nominal), gain_margin_db (nominal, from
                                  the loop's poles)
  files                           DIR/controller.json with --out
"""
_DESIGN_OPTIONS = ("weight", "filter_cutoff", "ts", "sensor_offset_m", "order", "objective",
                   "vary", "out_dir", "damping_target", "modes", "gain_margin_db", "seed",
                   "maxiter", "popsize", "refine_runs", "check_points",
                   "min_decay_per_s")  # fmt: skip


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
    help="Lowest design frequency (Hz).",
)
@click.option(
    "--fmax-hz",
    type=float,
    default=DEFAULT_FMAX_HZ,
    show_default=True,
    help="Highest design frequency (Hz).",
)
@click.option(
    "--points",
    type=int,
    default=DEFAULT_POINTS,
    show_default=True,
    help="Design frequencies (log-spaced).",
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
    "'effort' (repeatable; default reflected=1, no effort term).",
)
@click.option(
    "--filter-cutoff",
    type=float,
    default=None,
    help="Sensor filter cutoff (rad/s) in the fixed part [default: 30].",
)
@click.option("--ts", type=float, default=None, help="Sampling period T (s) [default: 0.01].")
@click.option(
    "--sensor-offset-m",
    type=float,
    default=None,
    help="Sensor centre outboard of the actuator's (m); the FSS patch: 0.0498.",
)
@click.option("--order", type=int, default=None, help="Order of the fit, 1..32 [default: 4].")
@click.option(
    "--objective",
    type=click.Choice(("none", "max-damping", "absorbed-power")),
    default=None,
    help="Search after the fit [default: none].",
)
@click.option(
    "--vary",
    multiple=True,
    metavar="NAME=SPEC",
    help="Model set (max-damping): corners of these specs and the nominal "
    "[default: E×[0.85,1.05], tip mass×[0.9,1.1]].",
)
@click.option(
    "--damping-target",
    default=None,
    metavar="Z1,Z2,…",
    help="max-damping: ζ targets of modes 1..k [default: 0.037,0.01,0.01].",
)
@click.option("--modes", type=int, default=None, help="max-damping: modes 1..k [default: 3].")
@click.option(
    "--gain-margin-db",
    type=float,
    default=None,
    help="max-damping: nominal gain margin (dB) [default: 6].",
)
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Search seed [0].")
@click.option("--maxiter", type=int, default=None, help="Search generations [60].")
@click.option("--popsize", type=int, default=None, help="Search population factor [12].")
@click.option(
    "--check-points",
    type=int,
    default=None,
    help="Check grid over the set's box: points per parameter (0: none) [21 for 2 parameters].",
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
    default=None,
    help="max-damping: most SLSQP runs refining the population's best (0: none) [12].",
)
@click.option("--out", "out_dir", default=None, help="Write DIR/controller.json.")
@click.option("--force", is_flag=True, help="Replace a controller.json already in --out.")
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
        for name in (*_DESIGN_OPTIONS, "fmin_hz", "fmax_hz", "points")
        if context.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE
    }
    if typed & set(_DESIGN_OPTIONS):
        if context.get_parameter_source("method") == click.core.ParameterSource.COMMANDLINE:
            raise click.UsageError(
                "--method belongs to the closed-form design, not the weighted one"
            )
        _weighted(config, fmin_hz, fmax_hz, points, typed, options, force, as_json)
        return
    from waveabsorb.config import load_study
    from waveabsorb.report.serialize import design_document
    from waveabsorb.waves.summary import root_design

    beam = load_study(config).beam
    result = root_design(beam, fmin_hz=fmin_hz, fmax_hz=fmax_hz, points=points, method=method)
    document = design_document(result)
    if as_json:
        print_json(document)
        return
    rows = [(key, "—" if value is None else value) for key, value in document.items()]
    print_table(f"H∞ wave-absorbing design: {beam.name}", ["quantity", "value"], rows)


def _weighted(config, fmin_hz, fmax_hz, points, typed, options, force, as_json) -> None:
    from waveabsorb.config import load_study
    from waveabsorb.report.files import check_outputs, write_outputs
    from waveabsorb.report.serialize import dumps
    from waveabsorb.report.serialize_design import controller_document, design_controller_document
    from waveabsorb.robust.synthesis import DesignSpec, design_controller

    fields = {}
    for text in options["weight"]:
        name, weight = parse_weight(text)
        fields[name if name == "effort" else "reflected"] = weight
    renames = {"filter_cutoff": "filter_cutoff_rad_s", "ts": "ts_s", "sensor_offset_m":
               "sensor_offset_m", "order": "order", "objective": "objective", "modes": "modes",
               "gain_margin_db": "gain_margin_db", "seed": "seed", "maxiter": "maxiter",
               "popsize": "popsize", "refine_runs": "refine_runs",
               "check_points": "check_points", "min_decay_per_s": "min_decay_per_s"}  # fmt: skip
    for option, field in renames.items():
        if options[option] is not None:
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
    study = load_study(config)
    result = design_controller(study.beam, spec, study.experiment)
    files = []
    if out_dir is not None:
        files = write_outputs(out_dir, {"controller.json": dumps(controller_document(result))},
                              force)  # fmt: skip
    document = design_controller_document(result, files) | {"beam": study.beam.name}
    if as_json:
        print_json(document)
        return
    predicted = document["predicted"]
    rows = [
        ("junction", document["junction"]),
        ("sensor_offset_m", spec.sensor_offset_m),
        ("sigma_bound (per-frequency optimum)", document["sigma_bound"]),
        ("sigma_fit (fitted controller)", document["sigma_fit"]),
        ("fit_order", spec.order),
        ("fit_max_relative_error", document["fit_max_relative_error"]),
        ("objective", spec.objective),
        ("worst damping ratios over the set", ", ".join(
            "—" if z is None else f"{z:.4g}" for z in document["set"]["worst_damping_ratios"])),
        ("check grid: loops, unstable", "—" if document["grid"] is None else
         f"{document['grid']['loops']}, {document['grid']['unstable_loops']}"),
        ("worst damping ratios over the grid", "—" if document["grid"] is None else ", ".join(
            "—" if z is None else f"{z:.4g}" for z in document["grid"]["worst_damping_ratios"])),
        ("predicted stable (set and grid)", predicted["stable"]),
        ("predicted mode1_damping (nominal)", predicted["mode1_damping"]),
        ("predicted gain_margin_db (nominal)", predicted["gain_margin_db"]),
        ("files", ", ".join(files) or "—"),
    ]  # fmt: skip
    print_table(f"Weighted wave design: {study.beam.name}", ["quantity", "value"], rows)
