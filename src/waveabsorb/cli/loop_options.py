"""The control-law options shared by ``loop``, ``simulate``, ``export``, ``robust`` and
``report`` (the sampling period and the computation delay among them), and their pieces
that ``exact``, ``run``, ``design`` and ``approximation`` take.

Every default and every list of choices is read from the library, where it lives once.
"""

from __future__ import annotations

import functools
import re

import click
from click.core import ParameterSource

from waveabsorb.cli.common import parse_range
from waveabsorb.controllers.laws import (
    APPROXIMATIONS,
    DEFAULT_BAND_RAD_S,
    DEFAULT_CUTOFF_RAD_S,
    DEFAULT_ORDER,
    LAWS,
)
from waveabsorb.loop.setup import CONVENTIONS, DEFAULT_DT_S
from waveabsorb.plant.sampled import PLANT_DISCRETIZATIONS

BAND_TEXT = f"{DEFAULT_BAND_RAD_S[0]:g}:{DEFAULT_BAND_RAD_S[1]:g}"
CUTOFF_HELP = "Cutoff (rad/s) of the sensor low-pass filter"


# The options below are spelled, explained and defaulted once, for every command that takes
# them (loop, simulate, export, robust, report; exact, run, design, approximation in part).
def law_option(choices=LAWS, help_text: str = "Control law."):
    return click.option("--law", type=click.Choice(choices), default="sqrt-filter",
                        show_default=True, help=help_text)  # fmt: skip


def cutoff_option(help_text: str = f"{CUTOFF_HELP} (the *-filter laws).", **attrs):
    attrs = {"default": DEFAULT_CUTOFF_RAD_S, "show_default": True} | attrs
    return click.option("--cutoff", type=float, help=help_text, **attrs)


def ts_option(**attrs):
    attrs = {"default": DEFAULT_DT_S, "show_default": True} | attrs
    return click.option("--ts", type=float, help="Sampling period T (s).", **attrs)


DELAY_HELP = (
    "Computation delay τ (s): the controller's output reaches the D/A τ after its sample "
    "(exact at any fraction of T; at most 100 T; sampled ZOH loop only)."
)


def delay_option(help_text: str = DELAY_HELP):
    return click.option("--delay-s", "delay_s", type=float, default=0.0, show_default=True,
                        help=help_text)  # fmt: skip


RESAMPLE_HELP = (
    "With --controller: realize the file's C(s) at --ts even where --ts differs from the "
    "file's design ts_s (its digital filter was designed at ts_s)."
)


def resample_option(help_text: str = RESAMPLE_HELP):
    return click.option("--resample", is_flag=True, help=help_text)


def given(name: str) -> bool:
    """Whether the option ``name`` was given (typed), not defaulted; outside a click command
    every value counts as given."""
    context = click.get_current_context(silent=True)
    if context is None:
        return True
    source = context.get_parameter_source(name)
    return source not in (None, ParameterSource.DEFAULT, ParameterSource.DEFAULT_MAP)


def refuse_resample_alone(controller_file, resample: bool) -> None:
    """``--resample`` typed without ``--controller``: refused, as every ignored option."""
    if controller_file is None and resample:
        raise click.UsageError(
            "these options would be ignored: --resample (no --controller file to resample)"
        )


def controller_dt(designed, ts: float | None, ts_given: bool, resample: bool) -> float | None:
    """The sampling period (s) of a loop with a controller file's controller.

    Parameters
    ----------
    designed
        The :class:`~waveabsorb.controllers.designed.DesignedController`.
    ts
        ``--ts`` (s), or ``None`` for a continuous loop.
    ts_given
        Whether ``--ts`` was typed: if not, the file's design period ``ts_s`` is used (when
        the file states one) in place of the default.
    resample
        ``--resample``: realize the controller at a typed ``--ts`` other than ``ts_s``.

    Raises
    ------
    ValueError
        A typed ``--ts`` that differs from ``ts_s``, without ``resample`` (one line naming
        both periods and the file).
    """
    if ts is None:
        return None
    if not ts_given and designed.ts_s is not None:
        return designed.ts_s
    if isinstance(ts, int | float) and ts > 0:  # a bad --ts is refused by LoopSettings
        designed.check_ts(ts, resample, what=f"--ts {ts!r} s", remedy="--resample")
    return ts


def approximation_option():
    return click.option("--approximation", type=click.Choice(APPROXIMATIONS),
                        default="oustaloup", show_default=True,
                        help="√s approximation.")  # fmt: skip


def order_option():
    return click.option("--order", type=int, default=DEFAULT_ORDER, show_default=True,
                        help="Zero/pole pairs of the (refined) Oustaloup "
                             "approximation.")  # fmt: skip


def band_option():
    return click.option("--band", default=BAND_TEXT, show_default=True, metavar="LO:HI",
                        help="Approximation band LO:HI (rad/s).")  # fmt: skip


def law_options(func):
    """Decorate a command with the law/sampling options; it receives ``settings``."""
    options = [
        law_option(),
        click.option("--gain", type=float, default=1.0, show_default=True,
                     help="Gain factor (waveabsorb: 1 = κ√s; thesis: BEAM.M factor)."),
        cutoff_option(),
        click.option("--modes", type=int, default=None,
                     help="Retained modes N [default: all, at most 16]."),
        ts_option(),
        delay_option(),
        click.option("--continuous", is_flag=True, help="Analyse the continuous-time loop."),
        approximation_option(),
        order_option(),
        band_option(),
        click.option("--plant-discretization", type=click.Choice(PLANT_DISCRETIZATIONS),
                     default="zoh", show_default=True, help="Plant discretization."),
        click.option("--convention", type=click.Choice(CONVENTIONS),
                     default="waveabsorb", show_default=True,
                     help="Gain convention; 'thesis' = BEAM.M literally."),
        click.option("--zeros", default="", metavar="Z,…",
                     help="Rational law: zeros (rad/s), comma-separated, e.g. -1,-2+3j."),
        click.option("--poles", default="", metavar="P,…",
                     help="Rational law: poles (rad/s), comma-separated."),
        click.option("--controller", "controller_file", default=None, metavar="FILE.json",
                     help="A designed controller ('waveabsorb design --out'), in place of "
                          "--law: the law 'designed'."),
        resample_option(),
    ]  # fmt: skip

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        kwargs["settings"] = settings_from_options(kwargs)
        return func(*args, **kwargs)

    for option in reversed(options):
        wrapper = option(wrapper)
    return wrapper


def _complex_list(text: str, name: str) -> tuple[complex, ...]:
    if not text.strip():
        return ()
    try:
        # 2+3i is accepted for 2+3j; "inf" keeps its i.
        return tuple(
            complex(re.sub(r"(?<=[\d.])i$", "j", item.strip())) for item in text.split(",")
        )
    except ValueError:
        raise click.BadParameter(
            f"{text!r} is not a comma-separated list", param_hint=name
        ) from None


def _refuse_ignored(kwargs: dict) -> None:
    """Options the user typed that the chosen law or convention would silently ignore."""
    context = click.get_current_context(silent=True)
    if context is None:
        return

    def typed(name: str) -> bool:
        return context.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE

    law, thesis = kwargs["law"], kwargs["convention"] == "thesis"
    ignored = []
    if kwargs.get("controller_file") is not None:
        clash = [f"--{n}" for n in ("law", "zeros", "poles", "cutoff") if typed(n)]
        if clash:
            raise click.UsageError(
                f"--controller replaces {', '.join(clash)} (its filter is in the file)"
            )
        law = "designed"
    if typed("cutoff") and not law.endswith("-filter"):
        ignored.append(f"--cutoff (law {law} has no filter)")
    if law not in ("sqrt", "sqrt-filter") or kwargs["approximation"] == "thesis" or thesis:
        why = "eq. 2.67 is fixed" if law in ("sqrt", "sqrt-filter") else f"law {law}"
        ignored += [f"--{n} ({why})" for n in ("order", "band") if typed(n)]
    if law not in ("sqrt", "sqrt-filter") and typed("approximation"):
        ignored.append(f"--approximation (law {law} has no √s)")
    if kwargs["continuous"] and typed("plant_discretization"):
        ignored.append("--plant-discretization (the loop is continuous)")
    if thesis and typed("plant_discretization"):
        ignored.append("--plant-discretization (the thesis convention is Tustin)")
    if kwargs["continuous"] and typed("ts"):
        ignored.append("--ts (the loop is continuous)")
    if kwargs["continuous"] and typed("delay_s") and kwargs.get("delay_s") == 0:
        ignored.append("--delay-s (the loop is continuous)")
    if typed("resample") and kwargs["continuous"]:
        ignored.append("--resample (the loop is continuous)")
    if typed("resample") and kwargs.get("controller_file") is None:
        ignored.append("--resample (no --controller file to resample)")
    if ignored:
        raise click.UsageError("these options would be ignored: " + "; ".join(ignored))


def settings_from_options(kwargs: dict):
    """The validated :class:`~waveabsorb.loop.setup.LoopSettings` of the options."""
    from waveabsorb.loop.setup import LoopSettings

    _refuse_ignored(kwargs)
    band = parse_range(kwargs.pop("band"), "--band", 2)
    continuous = kwargs.pop("continuous")
    ts = kwargs.pop("ts")
    ts = None if continuous else ts
    resample = kwargs.pop("resample", False)
    path = kwargs.pop("controller_file", None)
    zeros = _complex_list(kwargs.pop("zeros"), "--zeros")
    poles = _complex_list(kwargs.pop("poles"), "--poles")
    rational_gain, provenance = 1.0, {}
    if path is not None:
        from waveabsorb.cli.controller_plant import remember
        from waveabsorb.controllers.designed import load_controller

        designed = load_controller(path)
        remember(designed)  # the command analyses the plant it carries (cli.controller_plant)
        ts = controller_dt(designed, ts, given("ts"), resample)
        if ts is not None and ts > 0:  # a bad --ts is refused below
            designed.check_sampling(ts)
        kwargs["law"] = "designed"
        zeros, poles = designed.zeros_rad_s, designed.poles_rad_s
        rational_gain = designed.gain
        provenance = {"controller_source": designed.source, "controller_sha256": designed.sha256}
    return LoopSettings(
        law=kwargs.pop("law"),
        gain=kwargs.pop("gain"),
        cutoff_rad_s=kwargs.pop("cutoff"),
        modes=kwargs.pop("modes"),
        dt=ts,
        approximation=kwargs.pop("approximation"),
        order=kwargs.pop("order"),
        band_rad_s=band,
        plant_discretization=kwargs.pop("plant_discretization"),
        convention=kwargs.pop("convention"),
        zeros_rad_s=zeros,
        poles_rad_s=poles,
        rational_gain=rational_gain,
        delay_s=kwargs.pop("delay_s"),
        **provenance,
    )
