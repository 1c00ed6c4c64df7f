"""What the tests of pliant.cli share: the runner, the one-line error, the entry point."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from click.testing import Result
from typer.testing import CliRunner

from pliant import cli
from pliant.experiments.trial import TrialResult, TrialSpec

runner = CliRunner()


def one_line_error(result: Result) -> str:
    """The one line a failed command printed on stderr (asserted to be one, ``error: ...``)."""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    return lines[0]


def main_exit(args: list[str], capsys: pytest.CaptureFixture, monkeypatch) -> tuple[int, str]:
    """``pliant ARGS`` through the console entry point: its exit code and its one error line
    (typer's usage errors included, as a user sees them)."""
    monkeypatch.setattr(sys, "argv", ["pliant", *args])
    with pytest.raises(SystemExit) as exited:
        cli.main()
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return int(exited.value.code), lines[0]


def opened_result(spec: TrialSpec) -> TrialResult:
    """An opened trial without simulation, for tests of the command rather than the trial."""
    return TrialResult("opened", "stub", 0.36, 0.36, 1.0, 1.0, 0.0, {}, {"t_s": np.zeros(1)})
