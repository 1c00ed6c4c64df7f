"""Tests of pliant.cli.experiments: reproduce and figures (bench: tests/experiments)."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import pytest

from pliant import cli
from pliant.cli import experiments as cli_experiments
from pliant.experiments.protocol import paper_protocol
from tests.cli.helpers import runner


def test_reproduce_runs_summarizes_and_makes_figures(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def short_protocol(trials: int, seed: int):
        return [
            (device, dataclasses.replace(spec, time_limit_s=0.2))
            for device, spec in paper_protocol(trials, seed)[:: 3 * trials]
        ]

    made: list[Path] = []
    monkeypatch.setattr(cli_experiments, "paper_protocol", short_protocol)
    monkeypatch.setattr(
        cli_experiments, "_make_figures", lambda out, workers: made.append(out) or []
    )
    out = tmp_path / "repro"
    args = ["reproduce", "--trials", "1", "--workers", "1", "--no-ablation", "--out", str(out)]
    result = runner.invoke(cli.app, args)
    assert result.exit_code == 0, result.output
    assert "| drawer | 0/1 |" in result.stdout
    assert json.loads((out / "summary.json").read_text())["protocol"]["trials_per_device"] == 1
    assert made == [out]
    again = runner.invoke(cli.app, [*args, "--json", "--no-figures"])  # resumed: nothing runs
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout) == json.loads((out / "summary.json").read_text())


def test_figures_takes_workers_and_defaults_to_at_most_4(monkeypatch, tmp_path: Path) -> None:
    made: list[tuple[Path, int]] = []
    monkeypatch.setattr(
        cli_experiments, "_make_figures", lambda out, workers: made.append((out, workers))
    )
    for extra in (["--workers", "1"], []):
        assert runner.invoke(cli.app, ["figures", "--out", str(tmp_path), *extra]).exit_code == 0
    assert made == [(tmp_path, 1), (tmp_path, min(4, os.cpu_count() or 1))]
    assert runner.invoke(cli.app, ["figures", "--workers", "0"]).exit_code == 2
