"""Options given twice: click keeps the last value of a single-valued option and drops the
first in silence (``loop --gain 1 --gain 2`` analysed gain 2), so the command would answer
a question the user did not ask. Such a command line is refused before any work; options
that collect their values (``--vary``, ``--fit``, ``--weight``, ...) and flags, whose
repetition changes nothing, stay as they are."""

from __future__ import annotations

from collections import Counter

import click


def repeated_option(group: click.Group, args: list[str]) -> str | None:
    """The message for a single-valued option of the command named first in ``args`` that
    is given more than once (in any spelling: ``--gain 1``, ``--gain=2``, a short or an old
    name of the same option), or ``None``.

    Nothing is converted or checked here: a command line that does not parse is left to the
    command itself, which reports its own error.

    Examples
    --------
    >>> from waveabsorb.cli import cli
    >>> repeated_option(cli, ["loop", "--gain", "1", "--gain=2"])
    '--gain is given twice (1, 2): give it once'
    >>> repeated_option(cli, ["robust", "--vary", "gain=1:2", "--vary", "ts_s=±5%"]) is None
    True
    """
    command = group.commands.get(args[0]) if args else None
    if command is None or any(a in ("-h", "--help") for a in args[1:]):
        return None
    context = click.Context(command, info_name=args[0], resilient_parsing=True)
    try:
        parser = command.make_parser(context)
        _, _, order = parser.parse_args(list(args[1:]))
    except click.ClickException:
        return None
    counts = Counter(
        param.name
        for param in order
        if isinstance(param, click.Option)
        and not (param.multiple or param.is_flag or param.count)
        and param.nargs == 1
    )
    name = next((n for n, k in counts.items() if k > 1), None)
    if name is None:
        return None
    param = next(p for p in command.params if p.name == name)
    spelling = max(param.opts, key=len)
    values = _values_of(param, args[1:])
    shown = f" ({', '.join(values)})" if len(values) == counts[name] else ""
    times = "twice" if counts[name] == 2 else f"{counts[name]} times"
    return f"{spelling} is given {times}{shown}: give it once"


def _values_of(param: click.Option, args: list[str]) -> list[str]:
    """The values typed for ``param`` (``--opt VALUE`` and ``--opt=VALUE``), as typed."""
    values, k = [], 0
    while k < len(args):
        arg = args[k]
        if arg == "--":
            break
        if arg in param.opts and k + 1 < len(args):
            values.append(args[k + 1])
            k += 2
            continue
        head, _, tail = arg.partition("=")
        if tail is not None and "=" in arg and head in param.opts:
            values.append(tail)
        k += 1
    return [repr(v) if v.strip() != v or v == "" else v for v in values]
