"""Pieces shared by the commands: the config argument, the options every command spells
the same way, JSON and table output.

One vocabulary: an option name means one thing, with one default, in every command
(``tests/test_cli_vocabulary.py`` checks it). ``--out DIR`` is always a folder: the commands
whose job is to write files (``run``, ``report``, ``export``, ``robust``) write them to
:data:`OUT_DIR` unless given another; every other command writes files only into a folder
it is given. A file named on the command line is ``FILE…`` (``--controller FILE.json``).
"""

from __future__ import annotations

import contextlib
import functools
import os
import re
import sys
from collections.abc import Callable, Sequence
from typing import Any

import click
from click.core import ParameterSource

OUT_DIR = "waveabsorb-out"
"""The output folder of the commands whose job is to write files (the quick start's)."""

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


def out_option(what: str, *, writes: bool = False):
    """``--out DIR``: the folder for ``what``. A command whose job is to write files
    (``writes``) writes them to :data:`OUT_DIR` by default; any other writes none unless
    given a folder."""
    if writes:
        return click.option("--out", "out_dir", default=OUT_DIR, show_default=True,
                            metavar="DIR", help=f"Folder for {what}.")  # fmt: skip
    return click.option("--out", "out_dir", default=None, metavar="DIR",
                        help=f"Folder for {what} [default: none written].")  # fmt: skip


def force_option(what: str):
    """``--force``: overwrite what the command would otherwise refuse to replace."""
    return click.option("--force", is_flag=True, help=f"Overwrite {what}.")


def seed_option(what: str, **attrs):
    """``--seed``: the seed (≥ 0, default 0) of the command's random numbers."""
    attrs = {"default": 0, "show_default": True} | attrs
    return click.option("--seed", type=click.IntRange(min=0), help=f"Seed of {what}.", **attrs)


def scheduler_option(default: str):
    """``--scheduler``: where the designs are evaluated (the default is the command's: a
    campaign of thousands of designs is worth a local cluster, a few dozen are not)."""
    return click.option(
        "--scheduler", default=default, show_default=True, metavar="SCHEDULER",
        help="Where the designs run: serial, processes (a local Dask cluster) or "
        "tcp://HOST:PORT (a running Dask scheduler).",
    )  # fmt: skip


class LibraryDefault(click.Option):
    """An option whose ``default`` is a function that reads the default from the library
    when it is needed (``--help`` or a run of the command), so that starting the command
    line does not import the module that owns it. Shown as ``[default: VALUE]``."""

    def get_default(self, ctx: click.Context, call: bool = True) -> Any:
        value = super().get_default(ctx, call=False)
        return value() if callable(value) else value


def warn(message: str) -> None:
    """One line on stderr (never on stdout, which may hold the one JSON document)."""
    click.echo(f"waveabsorb: warning: {message}", err=True)


def renamed_option(old: str, new: str, type: Any = None) -> Callable:
    """Keep ``old``, the previous spelling of the option ``new``, for one release.

    The old spelling is hidden from ``--help``; given, its value goes to ``new`` with a
    one-line notice on stderr (``waveabsorb: warning: OLD is deprecated; use NEW``); given
    together with ``new``, it is refused. Decorates the command function, among its options.
    """
    name = "renamed_" + old.lstrip("-").replace("-", "_")

    def decorate(func: Callable) -> Callable:
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            value = kwargs.pop(name)
            context = click.get_current_context()
            if context.get_parameter_source(name) is ParameterSource.COMMANDLINE:
                target = next(p for p in context.command.params if new in getattr(p, "opts", ()))
                if context.get_parameter_source(target.name) is ParameterSource.COMMANDLINE:
                    raise click.UsageError(f"{old} is the old spelling of {new}: give {new} only")
                warn(f"{old} is deprecated; use {new}")
                kwargs[target.name] = context.params[target.name] = value
                context.set_parameter_source(target.name, ParameterSource.COMMANDLINE)
            return func(*args, **kwargs)

        return click.option(old, name, type=type, default=None, hidden=True,
                            help=f"Old spelling of {new}.")(wrapper)  # fmt: skip

    return decorate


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


TABLE_WIDTH_OFF_TERMINAL = 200
"""Width of a table on a pipe or file without ``COLUMNS``: wide, so that nothing wraps."""
TEXT_FOLD_MIN = 10
"""A word without a digit may be folded over lines down to this many characters a line."""
_NUMBER_WORD = re.compile(r"(?:[≥≤<>≈~] )?\S*\d\S*")
"""A word holding a digit (a number, ``1e-3``, ``0.0783/0.0116``, with a leading ``≥ ``):
never broken, so its column is at least this wide."""


def print_table(
    title: str,
    columns: Sequence[str],
    rows: Sequence[Sequence[Any]],
    *,
    digits: int = 6,
    labels: bool = False,
) -> None:
    """A rich table on stdout (rich is imported only when a table is printed).

    Floats are shown at ``digits`` significant digits. No number is ever cut: text and
    headers wrap (or fold) first, every word holding a digit keeps its whole width, and a
    table that cannot fit the terminal so is split into parts of its columns, each part
    repeating the first column (as pandas prints a wide frame). ``labels``: the first
    column names the rows (left-aligned).

    The width is the terminal's, or ``COLUMNS`` where set, or
    :data:`TABLE_WIDTH_OFF_TERMINAL` on a pipe. Every text is shown literally: rich markup
    in a name (``[red]``) stays text, and any control character (a terminal escape in a
    file name) is shown escaped."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    header = [_printable(c) for c in columns]
    cells = [[_cell(v, digits) for v in row] + [""] * (len(header) - len(row)) for row in rows]
    piped = not sys.stdout.isatty() and not os.environ.get("COLUMNS", "").isdigit()
    width = TABLE_WIDTH_OFF_TERMINAL if piped else Console().width
    for part, (chosen, widths, needed) in enumerate(_layout(header, cells, width)):
        name = _printable(title) + (" (continued)" if part else "")
        table = Table(title=Text(name))
        for k, column_width in zip(chosen, widths, strict=True):
            left = labels and k == 0
            table.add_column(
                Text(header[k]),
                justify="left" if left else "right",
                overflow="fold",
                width=column_width,
            )
        for row in cells:
            table.add_row(*(Text(row[k]) for k in chosen))
        Console(width=max(width, needed)).print(table)


def _layout(header: list[str], cells: list[list[str]], width: int):
    """Per part of the table: its columns, their widths (``None``: natural) and its width."""
    from rich.cells import cell_len

    texts = [[head, *(row[k] for row in cells)] for k, head in enumerate(header)]
    natural = [max(cell_len(text) for text in column) for column in texts]
    least = [max(_least(text) for text in column) for column in texts]

    def total(chosen: list[int], sizes) -> int:  # the heavy-head box: │ x │ y │
        return sum(sizes[k] for k in chosen) + 3 * len(chosen) + 1

    rest = list(range(1, len(header)))
    parts = [] if rest else [list(range(len(header)))]
    while rest:  # greedy: as many columns as fit, the first column in every part
        chosen = [0, rest.pop(0)]
        while rest and total([*chosen, rest[0]], least) <= width:
            chosen.append(rest.pop(0))
        parts.append(chosen)
    for chosen in parts:
        if total(chosen, natural) <= width:
            yield chosen, [None] * len(chosen), total(chosen, natural)
            continue
        sizes = {k: natural[k] for k in chosen}
        while total(chosen, sizes) > width:  # narrow the widest column that may narrow
            shrinkable = [k for k in chosen if sizes[k] > least[k]]
            if not shrinkable:
                break
            sizes[max(shrinkable, key=lambda k: sizes[k])] -= 1
        yield chosen, [sizes[k] for k in chosen], total(chosen, sizes)


def _least(text: str) -> int:
    """Narrowest a cell may become: its longest word with a digit in it; other words fold
    over lines down to :data:`TEXT_FOLD_MIN` characters."""
    from rich.cells import cell_len

    numbers = [cell_len(w) for w in _NUMBER_WORD.findall(text)]
    words = [cell_len(w) for w in _NUMBER_WORD.sub(" ", text).split()]
    return max([1, *numbers, *(min(w, TEXT_FOLD_MIN) for w in words)])


def _printable(value: Any) -> str:
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(value))


def _cell(value: Any, digits: int = 6) -> str:
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return _printable(value)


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


def parse_direction(text: str, name: str) -> tuple[float, float, float]:
    """Parse ``"ax,ay,az"``: three finite numbers, not all zero (a direction)."""
    import math

    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(map(math.isfinite, values)) or not any(values):
        raise click.BadParameter(
            f"{text!r} is not three finite numbers, not all zero (e.g. 0,1,0)", param_hint=name
        )
    return values
