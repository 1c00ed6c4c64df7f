"""Tests of pliant.cli.info: view without a display, the list of names."""

from __future__ import annotations

import json
import sys

import pytest

from pliant import cli
from pliant.experiments.families import FAMILIES
from pliant.experiments.faults import FAULTS
from pliant.experiments.methods import METHODS
from pliant.experiments.suites import SUITES
from pliant.sim.approaches import APPROACHES
from pliant.sim.mechanisms import PRESETS
from tests.cli.helpers import one_line_error, runner


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="display check is Linux's")
def test_view_without_display_exits_1(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    result = runner.invoke(cli.app, ["view", "drawer"])
    assert result.exit_code == 1
    assert "no display" in one_line_error(result)


def test_list_names_every_preset_method_suite_fault_family_and_approach() -> None:
    result = runner.invoke(cli.app, ["list"])
    assert result.exit_code == 0
    for name in [*PRESETS, *METHODS, *SUITES, *FAULTS, *FAMILIES, *APPROACHES]:
        assert name in result.stdout, name
    result = runner.invoke(cli.app, ["list", "--json"])
    data = json.loads(result.stdout)
    assert list(data["presets"]) == list(PRESETS) and list(data["methods"]) == list(METHODS)
    assert list(data["suites"]) == list(SUITES) and data["families"] == list(FAMILIES)
    assert data["approaches"] == [*APPROACHES, "auto"]
    assert list(data["faults"]) == list(FAULTS)
