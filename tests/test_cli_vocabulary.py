"""One vocabulary (issue 25): an option name means one thing, with one spelling, type,
metavar and default, in every command; a thing has one name; defaults show as
``[default: ...]``; folders are ``DIR`` and files ``FILE…``; the JSON key lists of the
epilogs keep their line breaks; an old spelling works for one release, with a notice.

Each check is a function that returns the problems it finds in a click group. It runs on
the real command line (no problems) and on a small command line made with the mistakes
issue 25 found (``--filter-cutoff`` beside ``--cutoff``, ``--order`` meaning two things,
``[0]``, ``--out TEXT``, a rewrapped key list), which it must flag: the test can fail.
"""

from __future__ import annotations

import json
import re

import click
import pytest
from click.core import UNSET
from click.testing import CliRunner

from waveabsorb.cli import cli

#: What each option shared by several commands means: a phrase its help holds in every one.
MEANINGS = {
    "--approximation": "√s approximation",
    "--band": "approximation band lo:hi (rad/s)",
    "--check-points": "check grid over the set's box",
    "--continuous": "continuous-time loop",
    "--controller": "a designed controller",
    "--convention": "gain convention",
    "--count": "number of modes",
    "--cutoff": "cutoff (rad/s) of the sensor low-pass filter",
    "--delay-s": "computation delay τ (s)",
    "--disturbance-hz": "disturbance frequency",
    "--force": "overwrite",
    "--gain": "gain factor",
    "--json": "machine-readable json",
    "--law": "control law",
    "--model": "model of the",
    "--modes": "modes n",
    "--order": "zero/pole pairs",
    "--out": "folder for",
    "--plant-discretization": "plant discretization",
    "--poles": "poles (rad/s)",
    "--resample": "differs from the file's design ts_s",
    "--scheduler": "where the designs run",
    "--seed": "seed of",
    "--ts": "sampling period t (s)",
    "--vary": "an uncertain parameter",
    "--zeros": "zeros (rad/s)",
    "--ignore-unsupported": "skip the cards waveabsorb does not read",
    "--pairs": "its first n",
    "--actuators-from": "layered on the deck",
}
#: Words that name a thing: an option whose help uses them is that thing's option.
CONCEPTS = {
    "--cutoff": r"\bcutoff\b",
    "--ts": r"\bsampling period\b",
    "--order": r"zero/pole pairs",
    "--gain": r"\bgain factor\b",
    "--seed": r"\bseed\b",
    "--law": r"\bcontrol law\b",
    "--out": r"\bfolder\b",
    "--scheduler": r"\bscheduler\b",
    "--band": r"\bapproximation band\b",
    "--modes": r"\bmodes n\b|\bretained modes\b",
    "--count": r"\bnumber of modes\b",
    "--controller": r"\ba designed controller\b",
    "--approximation": r"√s approximation",
}
#: Options whose names contain a shared option's name but that are another thing, and why.
DISTINCT = {
    "--gain-sweep": "a range of --gain values, swept",
    "--compare-law": "a law of the experiment carded beside a controller, not the loop's law",
    "--gain-margin-db": "a requirement on the loop's gain margin, not a gain",
    "--controller-c": "runs the exported C code of the built-in laws, not a controller file",
    "--band-hz": "the band (Hz) frf fits modes in, not the √s approximation band (rad/s)",
    "--target-modes": "the modes design's damping targets name, not the modes a model retains",
    "--fit-order": "the order of design's rational fit, not the Oustaloup zero/pole pairs "
    "(nor calibrate's --fit)",
    "--check-points": "the points of design's check grid over the model set, not its "
    "frequencies (--points)",
    "--input-range": "export's input range (clipped beyond; q31's full scale), not frf's "
    "input column (--input)",
    "--damping-target": "the damping ratios design aims for, not export's --target",
    "--actuators-from": "a TOML file of actuators layered on a NASTRAN deck, not placement's "
    "number of joints to control (--actuators)",
    "--modal-out": "a file (the beam's modal model, TOML), named with its own option, not a folder",
    "--input-unit": "the unit of a modes file's inputs, not frf's input column (--input)",
    "--output-unit": "the unit of a modes file's outputs, not frf's output column (--output)",
    "--inputs": "a UFF modes file's actuator points, not frf's input column (--input)",
    "--outputs": "a UFF modes file's sensor points, not frf's output column (--output)",
    "--moment-axis": "placement's direction of a 3-D structure's moment actuators, not the "
    "card's uncertain parameters (--axis)",
}
#: Shared options whose default is the command's own, and why.
OWN_DEFAULT = {
    "--count": "modes lists every FE mode (at most 16), exact finds 8 exact roots, placement "
    "ranks by the first 5 modes",
    "--gain": "exact closes a loop only when given a gain",
    "--modes": "the loop commands retain every mode; frf fits the resonances of one band; "
    "placement's FE plant keeps 20",
    "--model": "calibrate fits on a hub with the FE model; placement scores with the exact "
    "loop unless asked",
    "--scheduler": "a robust campaign (thousands of designs) is worth a local Dask cluster; "
    "a placement study (a few dozen) is not",
    "--out": "the folder rule (test_output_folders_follow_one_rule)",
    "--check-points": "design checks its whole box on a fine grid; the card checks every axis "
    "value on each loop of its set, so its set is the box's corners",
    "--vary": "design's model set has a default box (issue 15's); a robust campaign samples "
    "only the parameters it is given",
}
#: (command, option) whose choices are a subset of the shared option's, and why.
NARROWER = {("exact", "--law"): "the exact loop compares the ideal √s with its approximation"}
#: The commands whose job is to write files: their --out defaults to waveabsorb-out.
WRITERS = {"run", "report", "export", "robust"}
NO_DEFAULT = (None, "", ())


def _no_default(param) -> bool:
    return param.default is UNSET or param.default in NO_DEFAULT


def _options(group: click.Group):
    """(command name, context, option) of every visible long option of every command."""
    for name, command in sorted(group.commands.items()):
        ctx = click.Context(command, info_name=name)
        for param in command.params:
            if isinstance(param, click.Option) and not param.hidden:
                if any(o.startswith("--") for o in param.opts) and param.name != "help":
                    yield name, ctx, param


def _long(param) -> str:
    return next(o for o in param.opts if o.startswith("--"))


def _bracket(text: str, start: int) -> str:
    """The text inside the bracket opened at ``start`` (nested brackets kept)."""
    depth = 0
    for k in range(start, len(text)):
        depth += {"[": 1, "]": -1}.get(text[k], 0)
        if depth == 0:
            return text[start + 1 : k]
    return text[start + 1 :]


def _shown_default(ctx, param) -> str | None:
    """What ``--help`` shows as the default (``[default: X]``), or ``None``."""
    record = param.get_help_record(ctx)
    text = record[1] if record else ""
    at = text.rfind("[default: ")
    return None if at < 0 else _bracket(text, at)[len("default: ") :]


def _signature(ctx, param) -> tuple:
    choices = tuple(param.type.choices) if isinstance(param.type, click.Choice) else None
    return (param.type.name, choices, param.make_metavar(ctx), param.is_flag, param.multiple)


def _shared(group) -> dict[str, list]:
    uses: dict[str, list] = {}
    for name, ctx, param in _options(group):
        uses.setdefault(_long(param), []).append((name, ctx, param))
    return {option: rows for option, rows in uses.items() if len(rows) > 1}


def shared_option_problems(group: click.Group) -> list[str]:
    """A shared option: one type, metavar and default shown, and its one meaning."""
    problems = []
    for option, rows in _shared(group).items():
        if option not in MEANINGS:
            problems.append(f"{option} ({', '.join(r[0] for r in rows)}): no declared meaning")
            continue
        for name, _, param in rows:
            if MEANINGS[option] not in (param.help or "").lower():
                problems.append(f"{name} {option}: help does not say {MEANINGS[option]!r}")
        signatures = {name: _signature(ctx, param) for name, ctx, param in rows}
        full = {name: sig for name, sig in signatures.items() if (name, option) not in NARROWER}
        if len(set(full.values())) > 1:
            problems.append(f"{option}: type, metavar or kind differ {full}")
        choices = set(next(iter(full.values()))[1] or ())
        for name in signatures.keys() - full.keys():
            if not set(signatures[name][1]) <= choices:
                problems.append(f"{name} {option}: choices not a subset of {sorted(choices)}")
        if option not in OWN_DEFAULT:
            shown = {name: _shown_default(ctx, param) for name, ctx, param in rows}
            if len(set(shown.values())) > 1:
                problems.append(f"{option}: defaults differ {shown}")
    return problems


def one_name_problems(group: click.Group) -> list[str]:
    """A thing has one name: no option describes another's thing, or is named after
    another option without being declared another thing (DISTINCT)."""
    problems = []
    names = {_long(param) for _, _, param in _options(group)}
    for name, _, param in _options(group):
        option, text = _long(param), (param.help or "").lower()
        for concept, pattern in CONCEPTS.items():
            if option != concept and option not in DISTINCT and re.search(pattern, text):
                problems.append(f"{name} {option}: is it {concept}? its help says {text!r}")
        parts = option[2:].split("-")
        for other in names - {option}:
            words = other[2:].split("-")
            inside = any(parts[i : i + len(words)] == words for i in range(len(parts)))
            if inside and option not in DISTINCT:
                problems.append(f"{name} {option}: named after {other} but not declared distinct")
    return problems


def default_form_problems(group: click.Group) -> list[str]:
    """One default form: ``[default: X]`` by show_default for a value, in the help text only
    for a computed default; never ``[0]``-style brackets."""
    problems = []
    for name, _, param in _options(group):
        option, text = f"{name} {_long(param)}", param.help or ""
        if re.search(r"\[\s*[-+0-9.eE]+\s*\]", text):
            problems.append(f"{option}: a bare bracketed default in {text!r}")
        stripped = text.rstrip(" .")
        if stripped.endswith("]"):
            depth, k = 0, len(stripped) - 1
            for k in range(len(stripped) - 1, -1, -1):
                depth += {"]": 1, "[": -1}.get(stripped[k], 0)
                if depth == 0:
                    break
            if not stripped[k:].startswith("[default: "):
                problems.append(f"{option}: trailing {stripped[k:]!r} is not [default: ...]")
        if param.is_flag or param.multiple:
            continue
        written = "[default: " in text
        if written and (param.show_default or not _no_default(param)):
            problems.append(f"{option}: default both written in the help and shown")
        if written and re.search(r"\[default: [-+0-9.eE]+\]", text):
            problems.append(f"{option}: a literal default written in the help, not the option's")
        if not written and not _no_default(param) and not param.show_default:
            problems.append(f"{option}: default {param.default!r} not shown")
    return problems


def metavar_problems(group: click.Group) -> list[str]:
    """Every text option says what it takes; a folder is DIR, a file FILE…"""
    problems = []
    for name, ctx, param in _options(group):
        option, metavar = f"{name} {_long(param)}", param.make_metavar(ctx)
        if metavar == "TEXT":
            problems.append(f"{option}: metavar TEXT says nothing")
        folder = param.name.endswith("_dir") or (param.help or "").startswith("Folder")
        if folder != (metavar == "DIR"):
            problems.append(f"{option}: a folder option is DIR, and only a folder one ({metavar})")
        if param.name.endswith(("_file", "_path")) and not re.fullmatch(r"FILE(\.\w+)?", metavar):
            problems.append(f"{option}: a file option's metavar is FILE… (got {metavar})")
    for name, command in group.commands.items():
        ctx = click.Context(command, info_name=name)
        for param in command.params:
            if isinstance(param, click.Argument) and isinstance(param.type, click.Path):
                metavar = param.make_metavar(ctx)
                if not re.fullmatch(r"\[?(CONFIG|FILE(\.\w+)?)\]?", metavar):
                    problems.append(f"{name} {param.name}: argument metavar {metavar}")
    return problems


def epilog_problems(group: click.Group) -> list[str]:
    """Every line of an epilog's key list is a line of ``--help`` (click rewraps a
    paragraph that no ``\\b`` marks)."""
    problems = []
    runner = CliRunner()
    for name, command in group.commands.items():
        if not command.epilog:
            continue
        result = runner.invoke(group, [name, "--help"], terminal_width=80)
        shown = {line.strip() for line in result.output.splitlines()}
        for line in command.epilog.splitlines():
            line = line.strip()
            if line and line != "\b" and line not in shown:
                problems.append(f"{name} --help: epilog line rewrapped: {line!r}")
    return problems


CHECKS = (shared_option_problems, one_name_problems, default_form_problems, metavar_problems,
          epilog_problems)  # fmt: skip


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
def test_the_command_line_speaks_one_vocabulary(check):
    assert check(cli) == []


def _old_mistakes() -> click.Group:
    """A command line with the mistakes issue 25 found (as design, loop and export had)."""
    group = click.Group("old")

    @group.command("loop", epilog="\b\nJSON keys: a, b,\nc, d.\n")
    @click.option(
        "--cutoff",
        type=float,
        default=30.0,
        show_default=True,
        help="Cutoff (rad/s) of the sensor low-pass filter (the *-filter laws).",
    )
    @click.option(
        "--order",
        type=int,
        default=6,
        show_default=True,
        help="Zero/pole pairs of the (refined) Oustaloup approximation.",
    )
    @click.option(
        "--ts", type=float, default=0.01, show_default=True, help="Sampling period T (s)."
    )
    @click.option(
        "--out",
        "out_dir",
        default=None,
        metavar="DIR",
        help="Folder for bode.png [default: none written].",
    )
    def loop(**_):
        pass

    @group.command("design", epilog="\b\nJSON keys:\n  a   one\n\nWith options:\n  b   two\n")
    @click.option(
        "--filter-cutoff",
        type=float,
        default=None,
        help="Sensor filter cutoff (rad/s) in the fixed part [default: 30].",
    )
    @click.option("--order", type=int, default=None, help="Order of the fit [default: 4].")
    @click.option("--ts", type=float, default=None, help="Sampling period T (s) [default: 0.01].")
    @click.option("--seed", type=int, default=None, help="Search seed [0].")
    @click.option("--out", "out_dir", default=None, help="Write DIR/controller.json.")
    def design(**_):
        pass

    return group


def test_the_checks_can_fail():
    found = {check.__name__: check(_old_mistakes()) for check in CHECKS}
    text = {name: "\n".join(problems) for name, problems in found.items()}
    assert "design --order: help does not say 'zero/pole pairs'" in text["shared_option_problems"]
    assert "design --ts: a literal default written in the help" in text["default_form_problems"]
    assert "--out: type, metavar or kind differ" in text["shared_option_problems"]  # TEXT, DIR
    assert "design --filter-cutoff: is it --cutoff?" in text["one_name_problems"]
    assert "design --filter-cutoff: named after --cutoff" in text["one_name_problems"]
    assert "design --seed: a bare bracketed default" in text["default_form_problems"]
    assert "design --out: metavar TEXT" in text["metavar_problems"]
    assert "design --help: epilog line rewrapped: 'b   two'" in text["epilog_problems"]
    # the options spelled as the real command line spells them are not flagged
    assert not [p for problems in found.values() for p in problems if p.startswith("loop ")]


def test_output_folders_follow_one_rule():
    """--out is a folder; the commands whose job is to write files write them to
    waveabsorb-out/ by default (the quick start's), every other only where it is told."""
    seen = set()
    for name, ctx, param in _options(cli):
        if _long(param) != "--out":
            continue
        seen.add(name)
        shown = _shown_default(ctx, param)
        assert shown == ("waveabsorb-out" if name in WRITERS else "none written"), (name, shown)
    assert seen >= WRITERS


def test_design_choices_are_the_librarys():
    from waveabsorb.cli.design import MAX_FIT_ORDER
    from waveabsorb.cli.design import OBJECTIVES as CHOICES
    from waveabsorb.robust.design_spec import MAX_DESIGN_ORDER, OBJECTIVES

    assert CHOICES == OBJECTIVES and MAX_FIT_ORDER == MAX_DESIGN_ORDER


def test_design_help_states_the_weighted_designs_band():
    import dataclasses

    from click.testing import CliRunner

    from waveabsorb.cli.design import WEIGHTED_BAND
    from waveabsorb.robust.design_spec import DesignSpec

    spec = {f.name: f.default for f in dataclasses.fields(DesignSpec)}
    assert WEIGHTED_BAND == {name: spec[name] for name in WEIGHTED_BAND}
    text = " ".join(CliRunner().invoke(cli, ["design", "--help"]).output.split())
    assert f"the weighted design's: {spec['fmin_hz']:g}" in text
    assert f"the weighted design's: {spec['points']}" in text


# Old spellings, kept for one release ------------------------------------------------------

#: command, the old spellings with their values, the same with the new spellings, more args.
RENAMED = [
    ("design", ["--filter-cutoff", "25", "--order", "2", "--modes", "2"],
     ["--cutoff", "25", "--fit-order", "2", "--target-modes", "2"],
     ["--points", "20", "--check-points", "0"]),
    ("robust", ["--method", "lhs"], ["--sampling", "lhs"],
     ["--vary", "gain=1:2", "--samples", "3", "--scheduler", "serial", "--out", "{tmp}/r",
      "--force"]),
    ("calibrate", ["--out", "{tmp}/c.toml"], ["--updated-config", "{tmp}/c.toml"],
     ["preset:fss", "--measured", "preset:fss-table3", "--fit", "second_moment_m4", "--force"]),
    ("frf", ["--band", "2:20"], ["--band-hz", "2:20"],
     ["{tmp}/record.csv", "--input", "force", "--output", "tip", "--segment-s", "20"]),
]  # fmt: skip


def _record(tmp_path) -> None:
    from tests.test_frf import _record as simulated

    t, u, y = simulated(0, duration_s=100.0)
    rows = "\n".join(f"{a:.6f},{b:.9g},{c:.9g}" for a, b, c in zip(t, u, y, strict=True))
    (tmp_path / "record.csv").write_text("time_s,force,tip\n" + rows + "\n")


def _pairs(args: list[str]) -> list[tuple[str, str]]:
    return list(zip(args[::2], args[1::2], strict=True))


@pytest.mark.parametrize(("command", "old", "new", "more"), RENAMED, ids=[r[0] for r in RENAMED])
def test_an_old_spelling_works_with_a_notice(run_cli, tmp_path, command, old, new, more):
    if command == "frf":
        _record(tmp_path)

    def run(spelled):
        argv = [a.replace("{tmp}", str(tmp_path)) for a in [command, *more, *spelled, "--json"]]
        return run_cli(*argv)

    status, out, err = run(new)
    assert status == 0 and err == "", err
    expected = json.loads(out)
    status, out, err = run(old)
    assert status == 0, err
    assert json.loads(out) == expected  # stdout: the one JSON document, the same numbers
    notices = {f"waveabsorb: warning: {o} is deprecated; use {n}"
               for (o, _), (n, _) in zip(_pairs(old), _pairs(new), strict=True)}  # fmt: skip
    assert sorted(err.splitlines()) == sorted(notices)  # one line each, on stderr
    # hidden from --help, and never together with the new spelling
    status, help_text, _ = run_cli(command, "--help")
    assert status == 0 and not any(re.search(rf"{o}\b(?!-)", help_text) for o, _ in _pairs(old))
    for (o, v), (n, w) in zip(_pairs(old), _pairs(new), strict=True):
        status, out, err = run([o, v, n, w])
        assert status == 2 and out == "" and err.count("\n") == 1, err
        assert f"{o} is the old spelling of {n}: give {n} only" in err


def test_every_hidden_option_is_an_old_spelling_with_its_test():
    tested = {(c, o) for c, old, _, _ in RENAMED for o, _ in _pairs(old)}
    hidden = {
        (name, param.opts[0])
        for name, command in cli.commands.items()
        for param in command.params
        if getattr(param, "hidden", False)
    }
    assert hidden == tested


def test_a_message_names_the_option_of_the_running_command(run_cli):
    # The library's "order" is --order in loop but --fit-order in design; its
    # "filter_cutoff_rad_s" is design's --cutoff.
    assert "error: --fit-order must be" in run_cli("design", "--fit-order", "0")[2]
    assert "error: --order must be" in run_cli("loop", "--order", "0")[2]
    assert "error: --target-modes must be" in run_cli("design", "--target-modes", "0")[2]
    assert "error: --cutoff = 400 rad/s" in run_cli("design", "--cutoff", "400")[2]


def test_exact_closes_the_loop_with_the_law_every_command_defaults_to():
    shown = {name: _shown_default(ctx, p) for name, ctx, p in _options(cli) if _long(p) == "--law"}
    assert set(shown.values()) == {"sqrt-filter"} and "exact" in shown
