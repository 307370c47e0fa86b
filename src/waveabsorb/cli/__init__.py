"""The ``waveabsorb`` command line.

Every command accepts ``--json``. Errors (bad options, bad config, bad values) print one
line on stderr and exit with status 2; there are no tracebacks for user mistakes.
"""

from __future__ import annotations

import errno
import re
import sys
from signal import SIGTERM

import click

from waveabsorb.cli.approximation import approximation
from waveabsorb.cli.calibrate import calibrate
from waveabsorb.cli.card import card
from waveabsorb.cli.design import design
from waveabsorb.cli.exact import exact
from waveabsorb.cli.experiment import experiment
from waveabsorb.cli.explore import explore
from waveabsorb.cli.export import export
from waveabsorb.cli.frf import frf
from waveabsorb.cli.identify import identify
from waveabsorb.cli.import_deck import import_deck
from waveabsorb.cli.loop import loop
from waveabsorb.cli.modes import modes
from waveabsorb.cli.placement import placement
from waveabsorb.cli.preset import preset
from waveabsorb.cli.repeated import repeated_option
from waveabsorb.cli.report import report
from waveabsorb.cli.robust import robust
from waveabsorb.cli.run import run
from waveabsorb.cli.simulate import simulate

EXIT_USAGE = 2


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="waveabsorb")
def cli() -> None:
    """Wave-absorbing vibration control of flexible beams (after Strong, 1994)."""


cli.add_command(run)
cli.add_command(modes)
cli.add_command(exact)
cli.add_command(preset)
cli.add_command(loop)
cli.add_command(simulate)
cli.add_command(approximation)
cli.add_command(design)
cli.add_command(experiment)
cli.add_command(identify)
cli.add_command(export)
cli.add_command(robust)
cli.add_command(card)
cli.add_command(placement)
cli.add_command(import_deck)
cli.add_command(frf)
cli.add_command(calibrate)
cli.add_command(report)
cli.add_command(explore)


#: Library argument names and the option that sets each, one spelling for every command.
#: Library messages name their argument first ("dt must be ..."); the command line names
#: the option the user typed instead. Where one argument name is set by different options
#: in different commands (``order``: the √s approximation's in ``loop``, the design's fit in
#: ``design``), the first of them that the running command has.
OPTION_OF_ARGUMENT: dict[str, str | tuple[str, ...]] = {
    "dt": "--ts",
    "delay_s": "--delay-s",
    "cutoff_rad_s": "--cutoff",
    "filter_cutoff_rad_s": "--cutoff",
    "gain": "--gain",
    "gains": "--gain-sweep",
    "modes": ("--modes", "--target-modes"),
    "order": ("--order", "--fit-order"),
    "band_rad_s": "--band",
    "zeros_rad_s": "--zeros",
    "poles_rad_s": "--poles",
    "points": "--points",
    "fmin_hz": "--fmin-hz",
    "fmax_hz": "--fmax-hz",
    "count": "--count",
    "alpha": "--alpha",
    "frequency_hz": "--disturbance-hz",
    "amplitude_nm": "--amplitude-nm",
    "mode_hz": "--mode-hz",
    "highpass_hz": "--highpass-hz",
    "saturation": "--saturation-v",
    "input_range": "--input-range",
    "name": "--name",
    "samples": "--samples",
    "vary": "--vary",
    "scheduler": "--scheduler",
    "resume": "--resume",
    "grid": "--grid",
    "segment_s": "--segment-s",
    "band_hz": "--band-hz",
    "noise_percent": "--noise-percent",
    "stability_orders": "--stability",
    "port": "--port",
    "maxiter": "--maxiter",
    "popsize": "--popsize",
    "refine_runs": "--refine-runs",
    "refine_rounds": "--refine-rounds",
    "check_points": "--check-points",
    "min_decay_per_s": "--min-decay-per-s",
    "gain_margin_db": "--gain-margin-db",
    "candidates": "--candidates",
    "actuators": "--actuators",
}
# Where a library message names an argument: at its start, before " = " or " must", or,
# for names with an underscore (never ordinary words), anywhere.
_NAMES = "|".join(sorted(OPTION_OF_ARGUMENT, key=len, reverse=True))
_ARGUMENT = re.compile(
    rf"(?<![\w.-])(?:(?P<lead>^(?:{_NAMES}))\b|(?P<named>{_NAMES})(?= =| must)"
    rf"|(?P<any>{'|'.join(n for n in OPTION_OF_ARGUMENT if '_' in n)})\b)"
)


def option_message(message: str, options: set[str] | None = None) -> str:
    """A library message with the arguments it names spelled as command-line options: only
    as ``options`` (the running command's flags, when given), so that a name the command
    has no option for (``frequency_hz``, a column of a measured file) stays as written."""

    def spell(match: re.Match) -> str:
        spellings = OPTION_OF_ARGUMENT[match.group(0)]
        spellings = (spellings,) if isinstance(spellings, str) else spellings
        if options is None:
            return spellings[0]
        return next((option for option in spellings if option in options), match.group(0))

    return _ARGUMENT.sub(spell, message)


def _options_of(args: list[str]) -> set[str] | None:
    """The flags of the command named first in ``args`` (``None`` if it names none), not
    the old spellings it still accepts (a message names the current one)."""
    command = cli.commands.get(args[0]) if args else None
    if command is None:
        return None
    return {
        flag
        for param in command.params
        if not getattr(param, "hidden", False)
        for flag in getattr(param, "opts", ())
    }


EXIT_INTERNAL = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it
EXIT_TERMINATED = 143  # 128 + SIGTERM


def one_line(message: str) -> str:
    """The message on one line, every control character escaped (no newline can split it,
    no terminal escape from a config value or file name can reach the terminal)."""
    return "".join(
        ch if ch.isprintable() else repr(ch)[1:-1] for ch in (message.strip() or "failed")
    )


def _fail(message: str, status: int = EXIT_USAGE) -> int:
    sys.stderr.write(f"waveabsorb: error: {one_line(message)}\n")
    return status


class Interrupted(BaseException):
    """SIGINT or SIGTERM, raised where the process is. Not KeyboardInterrupt: click would
    catch that and print a blank line of its own."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.status = EXIT_TERMINATED if signum == SIGTERM else EXIT_INTERRUPTED


_DEFERRED: list[int] = []
"""Signals received after the outputs started moving into place (then the work is done)."""


def _raise_interrupted(signum, frame) -> None:
    if _DEFERRED:  # committing or committed: finish quietly rather than leave half a report
        _DEFERRED.append(signum)
        return
    raise Interrupted(signum)


def _defer_interrupts() -> None:
    if not _DEFERRED:
        _DEFERRED.append(0)


def _interrupted_cause(exc: BaseException) -> Interrupted | None:
    """The interrupt behind an exception a compiled callback wrapped (e.g. SystemError)."""
    seen = exc
    for _ in range(10):
        seen = seen.__cause__ or seen.__context__
        if seen is None:
            return None
        if isinstance(seen, Interrupted):
            return seen
    return None


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns (and, as a script, exits with) the status.

    Status 0 on success; 2 with one line on stderr for bad input (options, config values,
    files), which names the option or key as the user typed it; 130 or 143 with one line
    on SIGINT or SIGTERM, leaving no partial output; 1 with one line for an internal error
    (``WAVEABSORB_DEBUG=1`` shows its traceback). Under ``--json`` stdout holds exactly
    one JSON document or nothing: whatever else is written to it while the command runs,
    native libraries' chatter included, goes to stderr.

    Floating-point warnings are silenced here: every result the commands print is checked
    (stability verdicts, NaN for undefined quantities), and a user's stderr must hold
    nothing but the one error line.
    """
    import os
    import signal
    import threading
    import warnings

    from waveabsorb.cli.common import json_stdout
    from waveabsorb.report.files import COMMIT_HOOKS

    args = sys.argv[1:] if argv is None else list(argv)
    _DEFERRED.clear()
    if _defer_interrupts not in COMMIT_HOOKS:
        COMMIT_HOOKS.append(_defer_interrupts)
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous[signum] = signal.signal(signum, _raise_interrupted)
    try:
        twice = repeated_option(cli, args)
        if twice is not None:
            return _fail(twice)
        with warnings.catch_warnings(), json_stdout("--json" in args):
            warnings.simplefilter("ignore")
            result = cli.main(args=args, prog_name="waveabsorb", standalone_mode=False)
    except click.exceptions.NoArgsIsHelpError as exc:
        click.echo(exc.ctx.get_help() if exc.ctx else "", err=False)
        return 0
    except click.ClickException as exc:
        return _fail(exc.format_message())
    except (click.exceptions.Abort, KeyboardInterrupt):
        return _fail("interrupted", EXIT_INTERRUPTED)
    except Interrupted as exc:
        return _fail("terminated" if exc.status == EXIT_TERMINATED else "interrupted", exc.status)
    except RecursionError:
        return _fail("input nested too deeply")
    except MemoryError:
        return _fail("out of memory: the request is too large for this machine (docs/limits.md)")
    except ValueError as exc:
        return _fail(option_message(str(exc), _options_of(args)))
    except FileExistsError as exc:
        return _fail(_exists_message(exc, args))
    except BrokenPipeError:  # the reader went away (e.g. `| head`): nothing more to say
        _silence_stdout()
        return 0
    except OSError as exc:  # missing files, unwritable paths, a full disk
        detail = f"{exc.filename}: {exc.strerror}" if exc.filename and exc.strerror else exc
        blocked = _blocked(exc.filename) if exc.errno in _BLOCKED_ERRNOS else None
        return _fail(blocked or str(detail))
    except Exception as exc:
        cause = _interrupted_cause(exc)
        if cause is not None:  # an interrupt that surfaced through a compiled call
            return _fail("terminated" if cause.status == EXIT_TERMINATED else "interrupted",
                         cause.status)  # fmt: skip
        if os.environ.get("WAVEABSORB_DEBUG"):
            raise
        return _fail(f"internal error ({type(exc).__name__}: {exc}); please report it", 1)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return result if isinstance(result, int) else 0


_BLOCKED_ERRNOS = (errno.ENOTDIR, errno.EEXIST, errno.EACCES, errno.EPERM, errno.EROFS)
"""Errors of an output path that :func:`_blocked` may explain better than strerror."""


def _blocked(filename) -> str | None:
    """The real reason an output path cannot be made (a folder above it is a file, ...)."""
    from waveabsorb.report.files import blocked_path

    return blocked_path(filename) if isinstance(filename, str) and filename else None


def _exists_message(exc: FileExistsError, args: list[str]) -> str:
    """The message for a path in the way: "pass --force" only where --force would help, not
    where a folder above the path is a file, nor where the path is a file that a folder was
    to be made in (--force given)."""
    from pathlib import Path

    name = exc.filename
    reason = _blocked(name)
    if reason is not None:
        return reason
    if name and "--force" in args and Path(name).exists() and not Path(name).is_dir():
        return f"{name} is a file where a folder is needed (--force replaces files, not that)"
    return f"{name} exists; pass --force to overwrite it"


def _silence_stdout() -> None:
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def entry_point() -> None:
    """The console script: exit with :func:`main`'s status. Once the command has finished,
    a late signal is ignored: the work is complete and the interpreter is only tearing
    down."""
    import signal

    status = main()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    sys.exit(status)
