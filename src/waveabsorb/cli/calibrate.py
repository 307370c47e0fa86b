"""``waveabsorb calibrate``: fit the beam's parameters to measured natural frequencies."""

from __future__ import annotations

import click

from waveabsorb.cli.common import (
    echo,
    force_option,
    json_option,
    parse_range,
    print_json,
    print_table,
    renamed_option,
)

_KEYS_HELP = """\b
JSON keys: parameters ({NAME: {value, standard_error, start, relative_change, lower_bound,
upper_bound}}), correlation ({NAME: {NAME: r}}), identifiable, identifiability_reason,
condition_number, singular_values, unseparated, at_bounds, error_scale, residual_variance,
modes (mode, measured_hz, model_hz, residual, weight, model_mode, mac), damping, model, cost,
evaluations, success, vary (specs for robust --vary), updated_config (its path, or null).
"""


def _bounds(texts: tuple[str, ...]) -> dict[str, tuple[float, float]]:
    bounds = {}
    for text in texts:
        name, sep, spec = text.partition("=")
        if not sep or not name.strip():
            raise click.BadParameter(f"{text!r} is not NAME=LO:HI", param_hint="--bounds")
        low, high = parse_range(spec, "--bounds", 2)
        if name.strip() in bounds:  # the later would replace the earlier in silence
            raise click.BadParameter(f"{name.strip()} is given twice", param_hint="--bounds")
        bounds[name.strip()] = (low, high)
    return bounds


@click.command(epilog=_KEYS_HELP)
@click.argument("config", type=click.Path(dir_okay=False, path_type=str), metavar="CONFIG")
@click.option(
    "--measured", required=True, metavar="FILE", help="Measured modes: CSV mode,frequency_hz"
    "[,damping_ratio][,weight] or TOML [[modes]]; preset:fss-table3 for the thesis' Table 3.",
)  # fmt: skip
@click.option(
    "--fit",
    "fit",
    multiple=True,
    required=True,
    metavar="NAME",
    help="A config key to fit (repeat).",
)
@click.option("--bounds", "bounds", multiple=True, metavar="NAME=LO:HI", help="Bounds (repeat).")
@click.option(
    "--noise-percent", type=float, default=None,
    help="Relative standard deviation (%) of a measured frequency; standard errors scale with "
    "it [default: with the residual variance].",
)  # fmt: skip
@click.option(
    "--model",
    type=click.Choice(["exact", "fe"]),
    default=None,
    help="Model of the frequencies [default: exact; fe with --on-hub].",
)
@click.option(
    "--on-hub", is_flag=True,
    help="The modes were measured on the experiment's hub ([experiment.hub]): fit the beam "
    "as mounted there (finite elements of the config's mesh).",
)  # fmt: skip
@click.option(
    "--updated-config", "out_path", default=None, metavar="FILE.toml",
    help="Write the calibrated config to this file.",
)  # fmt: skip
@renamed_option("--out", "--updated-config")
@force_option("an existing --updated-config file")
@json_option  # fmt: skip
def calibrate(
    config, measured, fit, bounds, noise_percent, model, on_hub, out_path, force, as_json
) -> None:
    """Fit beam parameters (config keys) to measured natural frequencies by bounded
    least squares on the exact model; standard errors, correlation, identifiability."""
    from waveabsorb.calibrate.fit import calibrate as run_calibration
    from waveabsorb.calibrate.measured import load_measured
    from waveabsorb.config import load_study
    from waveabsorb.report.files import check_file, write_atomic
    from waveabsorb.report.serialize_calibration import calibration_document, study_toml

    if out_path is not None:
        check_file(out_path, force)
    study = load_study(config)
    modes = load_measured(measured)
    mount = None
    if on_hub:
        from waveabsorb.experiment.rig import hub_variant

        if model == "exact":
            raise ValueError("--on-hub needs --model fe (the exact model has no hub)")
        model = "fe"

        def mount(beam):
            return hub_variant(beam, study.experiment)

    result = run_calibration(
        study.beam, modes, list(fit), bounds=_bounds(bounds), noise_percent=noise_percent,
        model=model or "exact", mount=mount,
    )  # fmt: skip
    written = None
    if out_path is not None:
        if not result.identifiable:
            raise ValueError(f"not written: not identifiable ({result.reason})")
        updated = study.model_copy(update={"beam": result.beam})
        text = study_toml(updated, f"calibrated by waveabsorb from {config} to {measured}")
        written = str(write_atomic(out_path, text, force=force))
    if as_json:
        print_json(calibration_document(result, written))
        return
    print_table(
        f"Calibrated parameters ({result.error_scale})",
        ["parameter", "start", "value", "standard_error", "change %"],
        [(p.name, p.start, p.value if p.determined else "not determined", p.standard_error,
          100 * (p.value / p.start - 1)) for p in result.parameters],
    )  # fmt: skip
    print_table(
        f"Measured and model natural frequencies ({result.model} model)",
        ["mode", "model mode", "MAC", "measured_hz", "start model_hz", "model_hz", "residual"],
        [(r.mode, r.model_mode, "" if r.mac is None else r.mac, r.measured_hz,
          r.start_model_hz, r.model_hz, r.residual) for r in result.modes],
    )  # fmt: skip
    echo(("identifiable: " if result.identifiable else "NOT identifiable: ") + result.reason)
    if written:
        echo(f"updated config: {written}")
