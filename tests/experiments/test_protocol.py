"""Tests of pliant.experiments.protocol: the paper's trials and their draws, their journal
names and plan, the summary. The runner itself (resume, workers, errors, Dask) is tested in
test_runner.py."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.experiments import journal
from pliant.experiments.protocol import (
    DEVICES,
    OFFSET_M,
    YAW_RAD,
    markdown,
    paper_protocol,
    projection_ablation,
    protocol_description,
    run_protocol,
    summarize,
)
from pliant.experiments.trial import TrialSpec
from pliant.sim.mechanisms import Prismatic
from pliant.sim.world import World

SHORT_S = 0.3  # simulated seconds of a journal-test trial


def short(trials: list[tuple[str, TrialSpec]]) -> list[tuple[str, TrialSpec]]:
    return [(device, dataclasses.replace(spec, time_limit_s=SHORT_S)) for device, spec in trials]


def unreachable() -> TrialSpec:
    """A drawer whose handle is 2.5 m up: its World raises PlacementError."""
    mech = Prismatic(axis=(-1.0, 0.0, 0.0), handle_position_m=(0.765, 0.0, 2.5), travel_m=0.3)
    return TrialSpec(mech, time_limit_s=SHORT_S)


def test_protocol_is_reproducible() -> None:
    first = [(d, s.describe()) for d, s in paper_protocol()]
    assert first == [(d, s.describe()) for d, s in paper_protocol()]
    assert first != [(d, s.describe()) for d, s in paper_protocol(seed=7)]
    # trial i of a device does not depend on the number of trials per device
    assert [s.describe() for d, s in paper_protocol(3) if d == "microwave_door"] == [
        s.describe() for d, s in paper_protocol(20) if d == "microwave_door"
    ][:3]


def test_protocol_follows_the_paper() -> None:
    trials = paper_protocol()
    assert [d for d, _ in trials] == [d for d in DEVICES for _ in range(20)]
    specs = [s for _, s in trials]
    v_d = np.array([s.v_d_m_s for s in specs])
    window = np.array([s.window_s for s in specs])
    assert np.all((v_d >= 0.01) & (v_d <= 0.05)) and np.ptp(v_d) > 0.03
    assert np.all((window >= 0.3) & (window <= 1.0)) and np.ptp(window) > 0.5
    for spec in specs:
        assert spec.d0_error_rad == pytest.approx(math.pi / 4)
        assert spec.d0_roll_rad == 0.0
        assert spec.project and spec.method == "gated" and not spec.fixed_base
        p = spec.placement
        assert abs(p.forward_m) <= OFFSET_M and abs(p.lateral_m) <= OFFSET_M
        assert abs(p.yaw_rad) <= YAW_RAD
    assert len({s.seed for s in specs}) == len(specs)
    assert protocol_description()["trials_per_device"] == 20


def test_every_protocol_placement_builds_a_world() -> None:
    for _, spec in paper_protocol():
        World(spec.mechanism, spec.placement, seed=spec.seed)  # no PlacementError


def test_projection_ablation_pairs_differ_only_in_the_projection() -> None:
    trials = projection_ablation()
    on = [s for d, s in trials if d == "with_projection"]
    off = [s for d, s in trials if d == "without_projection"]
    assert len(on) == len(off) == 5
    for a, b in zip(on, off, strict=True):
        assert a.project and not b.project
        assert {**a.describe(), "project": None} == {**b.describe(), "project": None}
        assert a.mechanism.latch.breakaway_force_n == 20.0


def test_bad_counts_and_trials_raise(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="trials_per_device"):
        paper_protocol(0)
    with pytest.raises(ParameterError, match="trials"):
        projection_ablation(trials=0)
    spec = unreachable()
    for device in ("", "a/b", 3):
        with pytest.raises(ParameterError, match="device names"):
            run_protocol([(device, spec)], tmp_path, workers=1, progress=False)
    with pytest.raises(ParameterError, match="TrialSpec"):
        run_protocol([("drawer", "not a spec")], tmp_path, workers=1, progress=False)
    assert not any(tmp_path.iterdir())


def test_journal_names_plan_and_summary(tmp_path: Path) -> None:
    trials = [*short(paper_protocol(1)[:2]), ("drawer", unreachable())]
    description = protocol_description(1)
    report = run_protocol(trials, tmp_path, workers=1, progress=False, description=description)
    names = ["drawer-0", "cupboard_door-0", "drawer-1"]
    assert report["ran"] == names and report["skipped"] == []
    assert report["outcomes"] == {
        "drawer-0": "timeout",
        "cupboard_door-0": "timeout",
        "drawer-1": "error",
    }
    plan = json.loads((tmp_path / journal.PLAN_FILE).read_text())
    assert plan == {"description": journal.json_ready(description), "trials": names}
    records = {name: json.loads(journal.record_path(tmp_path, name).read_text()) for name in names}
    assert records["drawer-0"]["device"] == "drawer" and records["drawer-0"]["index"] == 0
    assert records["drawer-1"]["device"] == "drawer" and records["drawer-1"]["index"] == 1
    assert records["drawer-0"]["spec"] == journal.json_ready(trials[0][1].describe())
    assert records["drawer-0"]["result"]["metrics"]["peak_force_n"] > 0.0
    assert journal.series_path(tmp_path, "drawer-0").is_file()
    assert "PlacementError" in records["drawer-1"]["result"]["reason"]

    summary = summarize(tmp_path)
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
    assert summary["protocol"] == journal.json_ready(description)
    drawer = summary["devices"]["drawer"]
    assert drawer["trials"] == 2 and drawer["successes"] == 0
    assert drawer["outcomes"]["timeout"] == 1 and drawer["outcomes"]["error"] == 1
    assert drawer["median_time_to_open_s"] is None
    assert drawer["median_peak_force_n"] == drawer["max_peak_force_n"] > 0.0
    assert summary["total"]["trials"] == 3 and summary["total"]["missing"] == 0
    assert {f["trial"] for f in summary["failures"]} == set(names)
    text = (tmp_path / "summary.md").read_text()
    assert text == markdown(summary)
    assert text.startswith("| device | successes/trials | peak f⊥ median / max [N] |")
    assert "| drawer | 0/2 |" in text and "drawer-1: error (PlacementError" in text


def test_summary_counts_missing_trials(tmp_path: Path) -> None:
    trials = short(paper_protocol(1)[:1])
    run_protocol(trials, tmp_path, workers=1, progress=False)
    plan = json.loads((tmp_path / "protocol.json").read_text())
    plan["trials"].append("drawer-1")
    (tmp_path / "protocol.json").write_text(json.dumps(plan))
    summary = summarize(tmp_path)
    assert summary["devices"]["drawer"]["missing"] == 1
    assert "0/1 (1 missing)" in (tmp_path / "summary.md").read_text()


def test_a_directory_of_another_protocol_is_refused(tmp_path: Path) -> None:
    """Another seed draws other trials under the same names (the runner refuses them)."""
    run_protocol(short(paper_protocol(1)[:1]), tmp_path, workers=1, progress=False)
    other = short(paper_protocol(1, seed=1)[:1])
    with pytest.raises(ParameterError, match="different trial"):
        run_protocol(other, tmp_path, workers=1, progress=False)


def test_ablation_is_summarized_with_the_protocol(tmp_path: Path) -> None:
    run_protocol(short(paper_protocol(1)[:1]), tmp_path, workers=1, progress=False)
    ablation = short(projection_ablation(trials=1))
    run_protocol(ablation, tmp_path / "ablation", workers=1, progress=False)
    summary = summarize(tmp_path)
    arms = summary["projection_ablation"]["devices"]
    assert set(arms) == {"with_projection", "without_projection"}
    assert "Projection ablation" in (tmp_path / "summary.md").read_text()
