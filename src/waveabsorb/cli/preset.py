"""``waveabsorb preset``: print a built-in beam description to copy and edit."""

from __future__ import annotations

import sys

import click

from waveabsorb.cli.common import json_option, print_json


@click.command()
@click.argument("name", required=False)
@click.option("--list", "list_names", is_flag=True, help="List the available presets.")
@json_option
def preset(name: str | None, list_names: bool, as_json: bool) -> None:
    """Print preset NAME as TOML (e.g. waveabsorb preset fss > mybeam.toml); with no
    NAME, or --list, the names of the presets (JSON: presets)."""
    from waveabsorb.config import parse_study, preset_names, preset_text

    if list_names and name is not None:
        raise click.UsageError("give a preset NAME or --list, not both")
    if list_names or name is None:
        names = preset_names()
        if as_json:
            print_json({"presets": names})
        else:
            sys.stdout.write("\n".join(names) + "\n")
        return
    text = preset_text(name)
    if as_json:
        print_json(parse_study(text, f"preset {name}").model_dump(mode="json", exclude_none=True))
    else:
        sys.stdout.write(text)
