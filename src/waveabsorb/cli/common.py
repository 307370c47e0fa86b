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
    for column in columns:
        table.add_column(column, justify="right")
    for row in rows:
        table.add_row(*(_cell(v) for v in row))
    Console().print(table)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
