"""``waveabsorb exact``: exact (non-truncated) natural frequencies against the FE model."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, json_option, print_json, print_table


@click.command()
@config_argument
@click.option("--count", type=int, default=8, show_default=True, help="Number of modes.")
@json_option
def exact(config: str | None, count: int, as_json: bool) -> None:
    """Exact natural frequencies of the beam in CONFIG and the error of its FE mesh.

    The exact model treats every element as a uniform Euler–Bernoulli segment (no
    truncation); the FE model is the configured Hermite mesh (for the FSS beam, BEAM.M).
    """
    import numpy as np

    from waveabsorb.beam.exact import exact_beam, natural_frequencies
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import modal_analysis
    from waveabsorb.config import load_study

    if count < 1:
        raise ValueError(f"--count must be a positive integer (got {count})")
    beam = load_study(config).beam
    omega = natural_frequencies(exact_beam(beam, damping="none"), count)
    fe = assemble(beam)
    fe_count = min(count, fe.n_dof)
    fe_omega = np.full(count, np.nan)
    fe_omega[:fe_count] = modal_analysis(fe, fe_count).natural_frequencies_rad_s
    with np.errstate(divide="ignore", invalid="ignore"):
        error = np.where(omega > 0, fe_omega / omega - 1.0, np.nan)
    payload = {
        "beam": beam.name,
        "frequencies_hz": omega / (2 * np.pi),
        "fe_frequencies_hz": fe_omega / (2 * np.pi),
        "relative_error": error,
    }
    if as_json:
        print_json(payload)
        return
    rows = [
        (k + 1, f, g, e)
        for k, (f, g, e) in enumerate(
            zip(payload["frequencies_hz"], payload["fe_frequencies_hz"], error, strict=True)
        )
    ]
    print_table(
        f"Exact vs finite-element natural frequencies: {beam.name}",
        ["mode", "frequency_hz", "fe_frequency_hz", "relative_error"],
        rows,
    )
