"""Tests of benchmarks/paths_agree.py: the comparison of two benchmark directories."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "paths_agree.py"
_SPEC = importlib.util.spec_from_file_location("paths_agree", _PATH)
paths_agree = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(paths_agree)


def _record(bench: Path, name: str, outcome: str, **metrics: float | None) -> None:
    path = bench / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"result": {"outcome": outcome, "metrics": metrics}}))


def test_relative_difference() -> None:
    assert paths_agree.relative_difference(2.0, 2.0) == 0.0
    assert paths_agree.relative_difference(None, None) == 0.0
    assert paths_agree.relative_difference(None, 1.0) == 1.0
    assert paths_agree.relative_difference(1.0, 1.1) == pytest.approx(0.1 / 1.1)
    assert paths_agree.relative_difference(0.0, -1e-9) == 1.0


def test_compare_finds_outcomes_metrics_and_missing_trials(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    _record(a, "gated/drawer-0000", "opened", peak_f_perp_n=10.0, convergence=None)
    _record(b, "gated/drawer-0000", "opened", peak_f_perp_n=10.0 * (1 + 1e-9), convergence=None)
    _record(a, "gated/lid-0004", "opened", peak_f_perp_n=5.0)
    _record(b, "gated/lid-0004", "timeout", peak_f_perp_n=5.5)
    _record(a, "gated/flap-0005", "opened")
    _record(b, "quick/flap-0005", "opened")  # a method only one holds is not compared
    (a / "summary.json").write_text("{}")  # not a trial record
    result = paths_agree.compare(a, b, tolerance=1e-6)
    stats = result["methods"]["gated"]
    assert stats["trials"] == 2
    assert stats["outcome_differs"] == ["gated/lid-0004: opened / timeout"]
    assert stats["max_rel"] == pytest.approx(0.5 / 5.5)
    assert stats["worst"] == "gated/lid-0004 peak_f_perp_n"
    assert stats["above"] == ["gated/lid-0004"]  # 1e-9 is within the tolerance
    assert result["only_in_one"] == ["gated/flap-0005"]
    text = paths_agree.table(result)
    assert "| gated | 2 | 1 |" in text and "flap-0005" in text
