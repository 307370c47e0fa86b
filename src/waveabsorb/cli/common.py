"""Pieces shared by the commands: the config argument, JSON and table output."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from typing import Any

import click

config_argument = click.argument(
    "config", required=False, type=click.Path(dir_okay=False, path_type=str), metavar="[CONFIG]"
)
json_option = click.option("--json", "as_json", is_flag=True, help="Print machine-readable JSON.")


def _finite(value: Any) -> Any:
    """Make a result JSON-clean: NumPy scalars and arrays to Python, non-finite to None."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def print_json(payload: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(_finite(payload), indent=2) + "\n")


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """A rich table on stdout (rich is imported only when a table is printed)."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    # Piped output has no terminal width; do not squeeze numbers into 80 columns.
    console = Console() if sys.stdout.isatty() else Console(width=200)
    for column in columns:
        table.add_column(column, justify="right")
    for row in rows:
        table.add_row(*(_cell(v) for v in row))
    console.print(table)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def parse_range(text: str, name: str, parts: int) -> tuple[float, ...]:
    """Parse ``"a:b"`` or ``"a:b:n"`` option values."""
    pieces = text.split(":")
    try:
        values = tuple(float(p) for p in pieces)
    except ValueError:
        raise click.BadParameter(
            f"{text!r} is not {':'.join('X' * parts)}", param_hint=name
        ) from None
    if len(values) != parts:
        raise click.BadParameter(
            f"{text!r} must have {parts} parts separated by ':'", param_hint=name
        )
    return values


def check_outputs(folder: str, names, force: bool) -> None:
    """Refuse early (before any work) when an output would overwrite a file without --force,
    or when ``folder`` is not a folder."""
    from pathlib import Path

    target = Path(folder)
    if target.exists() and not target.is_dir():
        raise ValueError(f"--out {target} exists and is not a folder")
    if not force:
        existing = [name for name in names if (target / name).exists()]
        if existing:
            raise FileExistsError(f"{target / existing[0]} exists; pass --force to overwrite it")


def write_outputs(folder: str, files: dict[str, bytes | str], force: bool) -> list[str]:
    """Write several files into ``folder`` atomically; refuse (before writing any) if one
    exists and ``force`` is false."""
    from pathlib import Path

    from waveabsorb.report.files import write_atomic

    check_outputs(folder, files, force)
    target = Path(folder)
    return [str(write_atomic(target / name, data, force=True)) for name, data in files.items()]
