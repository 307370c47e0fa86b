"""The ``waveabsorb`` command line.

Every command accepts ``--json``. Errors (bad options, bad config, bad values) print one
line on stderr and exit with status 2; there are no tracebacks for user mistakes.
"""

from __future__ import annotations

import re
import sys

import click

from waveabsorb.cli.approximation import approximation
from waveabsorb.cli.design import design
from waveabsorb.cli.exact import exact
from waveabsorb.cli.experiment import experiment
from waveabsorb.cli.identify import identify
from waveabsorb.cli.loop import loop
from waveabsorb.cli.modes import modes
from waveabsorb.cli.preset import preset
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


#: Library argument names and the option that sets each, one spelling for every command.
#: Library messages name their argument first ("dt must be ..."); the command line names
#: the option the user typed instead.
OPTION_OF_ARGUMENT = {
    "dt": "--ts",
    "cutoff_rad_s": "--cutoff",
    "gain": "--gain",
    "gains": "--gain-sweep",
    "modes": "--modes",
    "order": "--order",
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
}
_LEADING_NAME = re.compile(r"^(\w+)\b")


def option_message(message: str) -> str:
    """A library message with its leading argument name spelled as the command-line option."""
    match = _LEADING_NAME.match(message)
    if match and match.group(1) in OPTION_OF_ARGUMENT:
        return OPTION_OF_ARGUMENT[match.group(1)] + message[match.end() :]
    return message


def _fail(message: str) -> int:
    sys.stderr.write(f"waveabsorb: error: {message.splitlines()[0] if message else 'failed'}\n")
    return EXIT_USAGE


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns (and, as a script, exits with) the status.

    Floating-point warnings are silenced here: every result the commands print is checked
    (stability verdicts, NaN for undefined quantities), and a user's stderr must hold
    nothing but the one error line.
    """
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            result = cli.main(args=argv, prog_name="waveabsorb", standalone_mode=False)
    except click.exceptions.NoArgsIsHelpError as exc:
        click.echo(exc.ctx.get_help() if exc.ctx else "", err=False)
        return 0
    except click.ClickException as exc:
        return _fail(exc.format_message())
    except click.exceptions.Abort:
        return _fail("aborted")
    except ValueError as exc:
        return _fail(option_message(str(exc)))
    except FileExistsError as exc:
        return _fail(f"{exc.filename} exists; pass --force to overwrite it")
    except OSError as exc:  # missing files, existing outputs, unwritable paths
        detail = f"{exc.strerror}: {exc.filename}" if exc.filename and exc.strerror else exc
        return _fail(str(detail))
    return result if isinstance(result, int) else 0


def entry_point() -> None:
    sys.exit(main())
