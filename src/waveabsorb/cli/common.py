"""Pieces shared by the commands: the config argument, JSON and table output."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Sequence
from typing import Any

import click

config_argument = click.argument(
    "config", required=False, type=click.Path(dir_okay=False, path_type=str), metavar="[CONFIG]"
)
json_option = click.option("--json", "as_json", is_flag=True, help="Print machine-readable JSON.")
controller_file_option = click.option(
    "--controller",
    "controller_file",
    default=None,
    metavar="FILE.json",
    help="Also run a designed controller ('waveabsorb design --out'), as the law 'designed'.",
)


def disturbance_option(default_hz: float, help_text: str):
    """``--disturbance-hz`` (Hz), one spelling for every command that drives the beam."""
    return click.option(
        "--disturbance-hz", type=float, default=default_hz, show_default=True, help=help_text
    )


_JSON_FD: list[int] = []
"""While :func:`json_stdout` is active: the file descriptor of the real standard output."""


@contextlib.contextmanager
def json_stdout(active: bool):
    """Keep stdout for the one JSON document: while the command runs, file descriptor 1
    points at stderr, so that anything else written to it (LAPACK's "** On entry to ..."
    lines, a library's print) lands there; :func:`print_json` writes to the real stdout.

    Only where stdout is a real file descriptor (not under a test's capture)."""
    try:
        fd = sys.stdout.fileno() if active else -1
    except (AttributeError, OSError, ValueError):
        fd = -1
    if fd != 1:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    _JSON_FD.append(saved)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        _JSON_FD.pop()


def print_json(document: dict[str, Any]) -> None:
    """Print one JSON document on stdout (see :mod:`waveabsorb.report.serialize`)."""
    from waveabsorb.report.serialize import dumps

    text = dumps(document)
    if _JSON_FD:
        data = text.encode("utf-8")
        while data:
            data = data[os.write(_JSON_FD[-1], data) :]
    else:
        sys.stdout.write(text)


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """A rich table on stdout (rich is imported only when a table is printed).

    Every text is shown literally: rich markup in a name (``[red]``) is escaped, and so is
    any control character (a terminal escape in a file name)."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=_text(title))
    # Piped output has no terminal width; do not squeeze numbers into 80 columns.
    console = Console() if sys.stdout.isatty() else Console(width=200)
    for column in columns:
        table.add_column(_text(column), justify="right")
    for row in rows:
        table.add_row(*(_cell(v) for v in row))
    console.print(table)


def _text(value: str) -> str:
    from rich.markup import escape

    printable = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(value))
    return escape(printable)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return _text(value)


def echo(text: str) -> None:
    """One line of text on stdout, control characters escaped."""
    click.echo("".join(c if c.isprintable() else repr(c)[1:-1] for c in text))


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
