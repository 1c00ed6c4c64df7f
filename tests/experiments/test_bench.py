"""Tests of pliant.experiments.bench: the journal per method, resume, summary, Dask, the CLI."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pliant import cli
from pliant.errors import ParameterError
from pliant.experiments import journal
from pliant.experiments import runner as runner_module
from pliant.experiments.bench import (
    F_PERP_PNG,
    PLAN_FILE,
    SUCCESS_PNG,
    SUMMARY_JSON,
    SUMMARY_MD,
    bench_jobs,
    markdown,
    method_names,
    projection_effect,
    run_bench,
    summarize_bench,
    unlatched_table,
)
from pliant.experiments.methods import METHODS
from pliant.experiments.suites import suite, suite_description
from pliant.experiments.trial import TrialResult, TrialSpec
from pliant.sim.mechanisms import Prismatic

SHORT_S = 0.3  # simulated seconds of a bench-test trial
STATS_KEYS = {
    "trials",
    "success_rate",
    "median_peak_f_perp_n",
    "p95_peak_f_perp_n",
    "median_persistent_f_perp_n",
    "median_time_to_open_s",
    "median_direction_convergence_s",
    "outcomes",
    "identification",
}


@pytest.fixture(scope="module")
def trials() -> list[tuple[str, TrialSpec]]:
    """A drawer and a left door of the smoke suite, cut to SHORT_S."""
    return [
        (name, dataclasses.replace(spec, time_limit_s=SHORT_S)) for name, spec in suite("smoke", 2)
    ]


@pytest.fixture(scope="module")
def methods() -> list[str]:
    return list(METHODS)[:2]


def unreachable() -> TrialSpec:
    """A drawer whose handle is 2.5 m up: its World raises PlacementError."""
    mech = Prismatic(axis=(-1.0, 0.0, 0.0), handle_position_m=(0.765, 0.0, 2.5), travel_m=0.3)
    return TrialSpec(mech, time_limit_s=SHORT_S)


def test_jobs_change_only_the_method(trials: list, methods: list[str]) -> None:
    jobs = bench_jobs(trials, methods)
    assert [job.name for job in jobs[:2]] == [f"{m}/drawer-0000" for m in methods]
    for job in jobs:
        assert job.spec.method == job.tags["method"]
        assert job.spec.project == METHODS[job.tags["method"]].project
        assert job.description["mechanism"]["type"] in ("prismatic", "revolute")
    first, second = jobs[0].description, jobs[1].description
    same = {"method", "project"}
    assert {k: v for k, v in first.items() if k not in same} == {
        k: v for k, v in second.items() if k not in same
    }
    assert method_names() == list(METHODS)
    with pytest.raises(ParameterError, match="method must be one of"):
        method_names(["nope"])
    with pytest.raises(ParameterError, match="trial names must be"):
        bench_jobs([("wardrobe-0", trials[0][1])], methods)


def test_bench_journal_resume_and_summary(tmp_path: Path, trials: list, methods: list) -> None:
    planned = [*trials, ("drawer-0099", unreachable())]
    description = suite_description("smoke", len(planned))
    first = run_bench(planned, tmp_path, methods, workers=1, progress=False, suite=description)
    names = [f"{m}/{t}" for t, _ in planned for m in methods]
    assert first["ran"] == names and first["skipped"] == []
    for method in methods:
        for trial, _ in trials:
            record = json.loads((tmp_path / method / f"{trial}.json").read_text())
            assert record["method"] == method and record["trial"] == trial
            assert record["family"] == trial.rsplit("-", 1)[0]
            assert record["result"]["outcome"] == "timeout"
            assert record["spec"]["mechanism"]["type"] in ("prismatic", "revolute")
            assert (tmp_path / method / f"{trial}.npz").is_file()
    assert first["outcomes"][f"{methods[0]}/drawer-0099"] == journal.ERROR
    plan = json.loads((tmp_path / PLAN_FILE).read_text())
    assert plan["methods"] == methods and plan["trials"] == [t for t, _ in planned]

    deleted = tmp_path / methods[1] / "door_left-0001.json"
    kept = tmp_path / methods[0] / "drawer-0000.json"
    mtime = kept.stat().st_mtime_ns
    deleted.unlink()
    second = run_bench(planned, tmp_path, methods, workers=1, progress=False, suite=description)
    errors = [f"{m}/drawer-0099" for m in methods]  # errors are tried again
    assert sorted(second["ran"]) == sorted([f"{methods[1]}/door_left-0001", *errors])
    assert kept.stat().st_mtime_ns == mtime and deleted.is_file()

    summary = summarize_bench(tmp_path)
    assert json.loads((tmp_path / SUMMARY_JSON).read_text()) == summary
    assert summary["suite"]["name"] == "smoke" and list(summary["methods"]) == methods
    assert summary["projection"] is None  # no_projection did not run
    for stats in summary["methods"].values():
        assert STATS_KEYS <= set(stats)
        assert stats["trials"] == 3 and stats["success_rate"] == 0.0
        assert stats["outcomes"]["timeout"] == 2 and stats["outcomes"][journal.ERROR] == 1
        assert stats["median_peak_f_perp_n"] is not None and stats["median_time_to_open_s"] is None
        assert set(stats["families"]) == {"drawer", "door_left"}
        assert stats["families"]["drawer"]["trials"] == 2
        assert STATS_KEYS <= set(stats["families"]["door_left"])
        # 0.3 s: each trial reports what it identified, nothing yet (the error trial: no record)
        identification = stats["identification"]
        assert identification["trials"] == 2 and identification["identifier"]["identified"] == 0
        assert identification["epc"]["type_accuracy"] is None
    assert len(summary["failures"]) == 3 * len(methods)
    failure = next(f for f in summary["failures"] if f["outcome"] == journal.ERROR)
    assert failure["trial"] == "drawer-0099" and "PlacementError" in failure["reason"]
    assert set(failure) == {
        "method",
        "trial",
        "outcome",
        "reason",
        "breakaway_force_n",
        "d0_error_deg",
        "breakaway_push_n",
        "start_force_n",
        "start_push_n",
    }
    assert set(summary["beyond_force_limit"]) == {"drawer", "door_left"}
    free = [name for name, spec in planned if spec.mechanism.latch.breakaway_force_n == 0.0]
    for stats in summary["methods"].values():
        assert STATS_KEYS <= set(stats["unlatched"])
        assert stats["unlatched"]["trials"] == len(free)

    text = (tmp_path / SUMMARY_MD).read_text()
    assert text == markdown(summary)
    assert "| method | opened | peak f⊥ median / p95 [N] |" in text
    assert f"| {methods[0]} | 0/3 (0%) |" in text and "Opened, by family:" in text
    assert f"{methods[0]}/drawer-0099: error (PlacementError" in text
    assert f"| {methods[0]} | identifier | – | – | – | – | – |" in text  # 0.3 s: none yet
    for png in (SUCCESS_PNG, F_PERP_PNG):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _record(trial: str, outcome: str, persistent: float | None) -> dict:
    return {
        "trial": trial,
        "result": {"outcome": outcome, "metrics": {"persistent_f_perp_n": persistent}},
    }


def test_projection_is_compared_on_the_trials_both_methods_opened() -> None:
    records = {
        "paper": [
            _record("drawer-0000", "opened", 0.2),
            _record("drawer-0001", "opened", 0.4),
            _record("door_left-0002", "opened", 0.1),  # no_projection timed out here
            _record("door_left-0003", "timeout", None),
        ],
        "no_projection": [
            _record("drawer-0000", "opened", 4.0),
            _record("drawer-0001", "opened", 8.0),
            _record("door_left-0002", "timeout", 30.0),
            _record("door_left-0003", "opened", 9.0),  # paper timed out here
        ],
    }
    effect = projection_effect(records)
    assert effect is not None and effect["trials"] == 2
    assert effect["with"] == "paper" and effect["without"] == "no_projection"
    assert effect["median_persistent_f_perp_n_with"] == pytest.approx(0.3)
    assert effect["median_persistent_f_perp_n_without"] == pytest.approx(6.0)
    assert effect["ratio"] == pytest.approx(20.0)
    text = markdown({"suite": {}, "methods": {}, "projection": effect, "failures": []})
    assert "on the 2 trials that both `paper` and `no_projection` opened" in text
    assert "(without / with: 20.0)" in text
    records["no_projection"] = [_record("door_left-0003", "opened", 9.0)]
    none_common = projection_effect(records)
    assert none_common is not None and none_common["trials"] == 0
    assert none_common["ratio"] is None
    assert projection_effect({"paper": records["paper"]}) is None


def test_theunlatched_table_reads_each_methods_unlatched_statistics() -> None:
    def stats(trials: int, opened: int, peak: float | None, convergence: float | None) -> dict:
        return {
            "trials": trials,
            "successes": opened,
            "missing": 0,
            "success_rate": opened / trials if trials else None,
            "median_peak_f_perp_n": peak,
            "median_direction_convergence_s": convergence,
        }

    methods = {
        "paper": {"unlatched": stats(4, 3, 12.84, 0.35)},
        "quick": {"unlatched": stats(4, 4, 9.12, None)},
    }
    text = unlatched_table(methods)
    assert "Trials without a latch" in text
    assert "| paper | 3/4 (75%) | 12.8 | 0.35 |" in text
    assert "| quick | 4/4 (100%) | 9.1 | – |" in text
    assert unlatched_table({"paper": {"unlatched": stats(0, 0, None, None)}}) == ""
    assert unlatched_table({}) == ""


def test_a_directory_of_another_suite_is_refused(tmp_path: Path, trials: list) -> None:
    run_bench(trials[:1], tmp_path, ["gated"], workers=1, progress=False)
    other = [("drawer-0000", dataclasses.replace(trials[0][1], v_d_m_s=0.02))]
    with pytest.raises(ParameterError, match="different trial"):
        run_bench(other, tmp_path, ["gated"], workers=1, progress=False)


def stub_trial(spec: TrialSpec) -> TrialResult:
    """A timeout without simulation, for tests of the plan rather than of the trials."""
    return TrialResult("timeout", "stub", 0.0, float(spec.goal), None, 0.1, 0.0, {}, {})


def test_a_subset_run_adds_to_the_benchmark_and_never_shrinks_its_summary(
    tmp_path: Path, trials: list, methods: list, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(runner_module, "run_trial", stub_trial)
    full = suite_description("smoke", len(trials))
    run_bench(trials, tmp_path, methods, workers=1, progress=False, suite=full)
    before = summarize_bench(tmp_path)
    subset = suite_description("smoke", 1, ["drawer"])
    report = run_bench(trials[:1], tmp_path, methods[:1], workers=1, progress=False, suite=subset)
    assert report["ran"] == [] and report["skipped"] == [f"{methods[0]}/{trials[0][0]}"]
    after = summarize_bench(tmp_path)
    assert list(after["methods"]) == methods
    assert after["methods"] == before["methods"]  # every method, every trial still counted
    assert after["suite"]["trials"] == len(trials)
    assert set(after["suite"]["families"]) == set(full["families"])
    plan = json.loads((tmp_path / PLAN_FILE).read_text())
    assert plan["trials"] == [name for name, _ in trials] and plan["methods"] == methods
    with pytest.raises(ParameterError, match="holds a benchmark of suite smoke"):
        run_bench(
            trials[:1],
            tmp_path,
            methods[:1],
            workers=1,
            progress=False,
            suite=suite_description("standard", 1),
        )


@pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None, reason="needs the cluster extra"
)
def test_dask_runs_the_same_trials(tmp_path: Path, trials: list, methods: list) -> None:
    from distributed import LocalCluster

    local, remote = tmp_path / "local", tmp_path / "dask"
    run_bench(trials, local, methods, workers=1, progress=False)
    with LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        report = run_bench(
            trials, remote, methods, progress=False, scheduler=cluster.scheduler_address
        )
    assert sorted(report["ran"]) == sorted(f"{m}/{t}" for t, _ in trials for m in methods)
    for method in methods:
        for trial, _ in trials:
            a = json.loads((local / method / f"{trial}.json").read_text())
            b = json.loads((remote / method / f"{trial}.json").read_text())
            assert b["spec"] == a["spec"] and b["result"]["outcome"] == "timeout"
            assert b["result"]["metrics"] == a["result"]["metrics"]  # deterministic physics
            assert (remote / method / f"{trial}.npz").is_file()


runner = CliRunner()


def test_cli_help_and_a_bad_suite() -> None:
    result = runner.invoke(cli.app, ["bench", "--help"])
    assert result.exit_code == 0 and "--scheduler" in result.output
    result = runner.invoke(cli.app, ["bench", "--suite", "huge"])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: suite must be one of")


def test_cli_unlatched_runs_only_the_trials_no_latch_holds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(runner_module, "run_trial", stub_trial)
    drawn = suite("smoke", 9)
    free = [name for name, spec in drawn if spec.mechanism.latch.breakaway_force_n == 0.0]
    assert 0 < len(free) < len(drawn)  # the smoke suite has both kinds in its first nine
    args = ["bench", "--suite", "smoke", "--trials", "9", "--methods", "gated", "--workers", "1"]
    result = runner.invoke(cli.app, [*args, "--unlatched", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert json.loads((tmp_path / PLAN_FILE).read_text())["trials"] == free
    summary = json.loads((tmp_path / SUMMARY_JSON).read_text())
    assert summary["methods"]["gated"]["unlatched"]["trials"] == len(free)
