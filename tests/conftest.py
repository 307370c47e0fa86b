"""Shared fixtures and helpers for the test suite."""

from __future__ import annotations

import json

import pytest

from waveabsorb.cli import main


@pytest.fixture
def run_cli(capsys):
    """Run the command line in-process; returns (status, stdout, stderr)."""

    def run(*args: str) -> tuple[int, str, str]:
        status = main(list(args))
        captured = capsys.readouterr()
        return status, captured.out, captured.err

    return run


@pytest.fixture
def run_json(run_cli):
    """Run a command with --json and return the parsed output (asserting success)."""

    def run(*args: str) -> dict:
        status, out, err = run_cli(*args, "--json")
        assert status == 0, err
        return json.loads(out)

    return run
