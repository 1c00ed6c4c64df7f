"""Tests of pliant.cli (the app and its entry point): help, -h, --version, usage errors."""

from __future__ import annotations

import re
import sys

import pytest

from pliant import cli
from tests.cli.helpers import runner


@pytest.mark.parametrize("command", [[], ["run"], ["reproduce"], ["figures"], ["view"]])
def test_help(command: list[str]) -> None:
    result = runner.invoke(cli.app, [*command, "--help"])
    assert result.exit_code == 0, result.output
    assert "Usage" in result.output


def test_console_entry_point_turns_usage_errors_into_one_line():
    import subprocess

    done = subprocess.run(
        [sys.executable, "-m", "pliant", "run", "drawer", "--v-d", "abc"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "--v-d" in lines[0]


def test_h_is_help_and_version_prints_the_version(capsys, monkeypatch) -> None:
    for args in (["-h"], ["run", "-h"], ["bench", "-h"]):
        result = runner.invoke(cli.app, args)
        assert result.exit_code == 0 and "Usage" in result.output, args
    result = runner.invoke(cli.app, ["--version"])
    assert result.exit_code == 0
    assert re.fullmatch(r"pliant (\d+\.\d+\.\d+\S*|\(not installed: no version\))\n", result.stdout)
