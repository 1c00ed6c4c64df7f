"""Tests of pliant.cli.faults: the table on stdout, exit codes, bad names."""

from __future__ import annotations

import dataclasses
import json

from pliant import cli
from pliant.cli.faults import FAULT_FAILED
from pliant.experiments import faults as fault_suite
from tests.cli.helpers import one_line_error, runner


def test_faults_prints_the_table_of_the_chosen_faults() -> None:
    result = runner.invoke(cli.app, ["faults", "--fault", "NaN burst"])
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert lines[0].startswith("| fault | kind | strikes |") and len(lines) == 3
    assert lines[2].startswith("| NaN burst | sensor | moving | invalid_input | invalid_input |")
    assert "[1/1] NaN burst: invalid_input" in result.stderr
    result = runner.invoke(cli.app, ["faults", "--fault", "NaN burst", "--json"])
    data = json.loads(result.stdout)
    assert data["preset"] == "drawer" and [f["name"] for f in data["faults"]] == ["NaN burst"]
    assert data["faults"][0]["passed"] is True


def test_a_fault_that_ends_otherwise_than_documented_exits_3(monkeypatch) -> None:
    wrong = dataclasses.replace(fault_suite.FAULTS["NaN burst"], expected="opened")
    monkeypatch.setitem(fault_suite.FAULTS, "NaN burst", wrong)
    result = runner.invoke(cli.app, ["faults", "--fault", "NaN burst"])
    assert result.exit_code == FAULT_FAILED == 3
    assert result.stdout.strip().splitlines()[2].endswith("| **no** |")
    assert result.stderr.strip().splitlines()[-1] == "error: not as documented: NaN burst"


def test_an_unknown_fault_or_preset_is_one_line_exit_2() -> None:
    result = runner.invoke(cli.app, ["faults", "--fault", "meteor"])
    assert result.exit_code == 2
    assert "--fault: unknown fault 'meteor'; choose among spike 1e3 N" in one_line_error(result)
    result = runner.invoke(cli.app, ["faults", "--preset", "oven"])
    assert result.exit_code == 2
    assert "--preset: preset must be one of drawer" in one_line_error(result)
