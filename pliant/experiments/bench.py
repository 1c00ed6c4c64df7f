"""The benchmark: every method on a randomized suite, journaled, summarized and plotted.

Each trial of a suite (:mod:`pliant.experiments.suites`) runs once per method of
:data:`pliant.experiments.methods.METHODS`, the same spec with only the method changed, through
the resumable runner (:func:`pliant.experiments.runner.run_trials`), on local
processes or a Dask cluster. Layout of a benchmark directory::

    out/bench.json                    the plan: the suite's description, methods, trial names
    out/<method>/<family>-<i>.json    one record per finished trial (spec, result, tags)
    out/<method>/<family>-<i>.npz     its time series
    out/summary.json, summary.md      per method and family: success, forces, time, failures
    out/success_rate.png, f_perp.png  the plots

Forces are ground truth (:func:`pliant.experiments.trial.run_trial`): f⊥ is the grasp force
across the true path tangent, ``peak`` its maximum over the trial, ``persistent`` its mean over
the last quarter of the motion.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from pliant import files
from pliant.errors import ParameterError
from pliant.experiments import journal
from pliant.experiments.conditions import FORCE_LIMIT_N, beyond_force_limit, trial_conditions
from pliant.experiments.identification_summary import identification_stats, identification_table
from pliant.experiments.methods import METHODS, method
from pliant.experiments.runner import Job, Plan, run_trials
from pliant.experiments.statistics import (
    median_or_none,
    metric_values,
    number,
    outcome_counts,
    plural,
)
from pliant.experiments.suites import FAMILIES, family_of
from pliant.experiments.trial import TrialSpec

PLAN_FILE = "bench.json"
SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"
SUCCESS_PNG = "success_rate.png"
F_PERP_PNG = "f_perp.png"

FAILURES_SHOWN = 20
"""Failures listed per method in ``summary.md`` (all of them are in ``summary.json``)."""

LOG_FLOOR_N = 0.01
"""Forces below this are drawn at it on the log-scale plots [N]."""

DPI = 120

PROJECTION_PAIR = ("paper", "no_projection")
"""The two methods that differ only in eq. (3): the paper's estimator with and without it."""

_RECORD_KEYS = ("method", "trial", "family", "index", "spec", "result")


# ------------------------------------------------------------------------------ running


def method_names(methods: Sequence[str] | None = None) -> list[str]:
    """``methods`` checked against the registry, or every registered method when None."""
    names = list(METHODS) if methods is None else list(methods)
    if not names:
        raise ParameterError("methods must name at least one method")
    for name in names:
        method(name)  # ParameterError listing the known ones
    if len(set(names)) != len(names):
        raise ParameterError(f"methods must not repeat, got {', '.join(names)}")
    return names


def bench_jobs(trials: Sequence[tuple[str, TrialSpec]], methods: Sequence[str]) -> list[Job]:
    """One job per (trial, method), trial by trial: ``<method>/<family>-<index>``.

    The spec is the suite's with only the method changed (and eq. (3) as the method sets it).
    """
    jobs = []
    for name, spec in trials:
        if not isinstance(spec, TrialSpec):
            raise ParameterError(f"trials must hold (name, TrialSpec) pairs, got {spec!r}")
        family = family_of(name)
        index = int(name.rpartition("-")[2])
        for chosen in methods:
            variant = dataclasses.replace(spec, method=chosen, project=None)
            tags = {"method": chosen, "trial": name, "family": family, "index": index}
            jobs.append(Job(f"{chosen}/{name}", variant, variant.describe(), tags))
    return jobs


def run_bench(
    trials: Sequence[tuple[str, TrialSpec]],
    out_dir: str | os.PathLike[str],
    methods: Sequence[str] | None = None,
    workers: int | None = os.cpu_count(),
    progress: bool = True,
    scheduler: str | None = None,
    suite: Mapping[str, Any] | None = None,
    redraws: Mapping[str, Sequence[str]] | None = None,
) -> dict[str, Any]:
    """Run every trial for every method into the benchmark directory ``out_dir``, resumably.

    Args:
        trials: (name, spec) pairs with names ``<family>-<index>``, e.g. from
            :func:`pliant.experiments.suites.suite`.
        out_dir: the benchmark directory (created if needed).
        methods: method names; None = every method of the registry.
        workers: local worker processes, >= 1 (ignored with ``scheduler``).
        progress: show a rich progress bar.
        scheduler: a Dask scheduler's address to run the trials on instead.
        suite: the suite's description, stored in the plan and the summary.
        redraws: per trial name, the constraint of each draw its reachability refused
            (:attr:`pliant.experiments.suites.SuiteTrial.redraws`), stored in the plan.

    Returns:
        As :func:`pliant.experiments.runner.run_trials`.
    """
    out = Path(out_dir)
    names = method_names(methods)
    jobs = bench_jobs(trials, names)
    description = dict(suite or {})
    plan = {
        "suite": description,
        "methods": names,
        "trials": [name for name, _ in trials],
        "redraws": {name: list(found) for name, found in (redraws or {}).items()},
    }
    label = f"{description.get('name', out.name)} × {plural(len(names), 'method')}"
    merged = Plan(out / PLAN_FILE, merge_plans(out / PLAN_FILE, plan))
    return run_trials(jobs, out, workers, progress, label, scheduler, merged)


def merge_plans(path: Path, plan: Mapping[str, Any]) -> dict[str, Any]:
    """``plan`` joined to the plan already at ``path``: a run never shrinks a benchmark.

    A run of fewer trials, methods or families into a benchmark directory adds what it runs
    to what the directory covers, so the summary still covers every trial and method run
    there before (the earlier ones first). A plan of another suite (another name or seed) is
    refused with ParameterError.
    """
    if not path.is_file():
        return dict(plan)
    old = journal.read_json(path)
    old_suite, new_suite = old.get("suite", {}), plan["suite"]
    for key in ("name", "seed"):
        if old_suite and new_suite and old_suite.get(key) != new_suite.get(key):
            raise ParameterError(
                f"{path.parent} holds a benchmark of suite {old_suite.get('name')} (seed "
                f"{old_suite.get('seed')}), not {new_suite.get('name')} (seed "
                f"{new_suite.get('seed')}): choose another output directory"
            )
    trials = list(dict.fromkeys([*old.get("trials", []), *plan["trials"]]))
    suite = {**old_suite, **new_suite}
    if suite:
        families = {**old_suite.get("families", {}), **new_suite.get("families", {})}
        suite.update(trials=len(trials), families=families)
    return {
        "suite": suite,
        "methods": list(dict.fromkeys([*old.get("methods", []), *plan["methods"]])),
        "trials": trials,
        "redraws": {**old.get("redraws", {}), **plan["redraws"]},
    }


# ----------------------------------------------------------------------------- summary


def _stats(records: list[dict[str, Any]], planned: int) -> dict[str, Any]:
    """Success, outcomes, force/time statistics and the identification (:func:`~pliant.
    experiments.identification_summary.identification_stats`) of ``records`` (None: no value)."""
    outcomes = outcome_counts(records)
    peak = metric_values(records, "peak_f_perp_n")
    return {
        "trials": len(records),
        "successes": outcomes["opened"],
        "missing": planned - len(records),
        "success_rate": outcomes["opened"] / len(records) if records else None,
        "median_peak_f_perp_n": median_or_none(peak),
        "p95_peak_f_perp_n": float(np.percentile(peak, 95.0)) if peak else None,
        "median_persistent_f_perp_n": median_or_none(metric_values(records, "persistent_f_perp_n")),
        "median_time_to_open_s": median_or_none(metric_values(records, "time_to_open_s")),
        "median_direction_convergence_s": median_or_none(
            metric_values(records, "direction_convergence_s")
        ),
        "outcomes": outcomes,
        "identification": identification_stats(records),
    }


def read_bench(
    out_dir: str | os.PathLike[str],
) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    """The plan of ``out_dir`` and, per planned method, its records of the planned trials."""
    out = Path(out_dir)
    plan_path = out / PLAN_FILE
    if not plan_path.is_file():
        raise ParameterError(f"{out} is not a benchmark directory: it has no {PLAN_FILE}")
    plan = journal.read_json(plan_path)
    planned = set(plan.get("trials", []))
    records = {}
    for name in plan.get("methods", []):
        found = journal.read_folder(out / journal.check_name(name), _RECORD_KEYS)
        chosen = [record for record in found if record["trial"] in planned]
        records[name] = sorted(chosen, key=lambda record: record["index"])
    return plan, records


def projection_effect(records: Mapping[str, list[dict[str, Any]]]) -> dict[str, Any] | None:
    """Eq. (3) on the same trials: median persistent f⊥ with and without projection.

    Compares the methods of :data:`PROJECTION_PAIR` on the trials that both opened (each has a
    persistent f⊥ then), so that neither side is judged on mechanisms the other failed.

    Returns:
        ``{"with", "without"`` (method names), ``"trials"`` (how many both opened),
        ``"median_persistent_f_perp_n_with"``, ``"..._without"`` and ``"ratio"`` (without /
        with)``}``; None when either method is not in ``records``. Medians and ratio are None
        without common trials (the ratio also when the median with projection is 0).
    """
    with_name, without_name = PROJECTION_PAIR
    if with_name not in records or without_name not in records:
        return None

    def persistent(name: str) -> dict[str, float]:
        values = {}
        for record in records[name]:
            value = record["result"]["metrics"].get("persistent_f_perp_n")
            if record["result"]["outcome"] == "opened" and value is not None:
                values[record["trial"]] = float(value)
        return values

    with_values, without_values = persistent(with_name), persistent(without_name)
    common = sorted(with_values.keys() & without_values.keys())
    median_with = median_or_none([with_values[trial] for trial in common])
    median_without = median_or_none([without_values[trial] for trial in common])
    ratio = None
    if median_with and median_without is not None:
        ratio = median_without / median_with
    return {
        "with": with_name,
        "without": without_name,
        "trials": len(common),
        "median_persistent_f_perp_n_with": median_with,
        "median_persistent_f_perp_n_without": median_without,
        "ratio": ratio,
    }


def summarize_bench(out_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """Summarize the benchmark of ``out_dir``: ``summary.json``, ``summary.md`` and the plots.

    Covers the trials and methods of the plan (every run into ``out_dir`` so far,
    :func:`merge_plans`): per method and per family the
    success rate, median and 95th percentile of the peak f⊥, median persistent f⊥, median time
    to open (opened trials only) and the outcome counts; ``missing`` counts planned trials
    without a record. Failures (every outcome but ``opened``, errors included) are listed.

    The projection of eq. (3) is compared on the same trials (:func:`projection_effect`). Each
    method's ``unlatched`` entry has the same statistics over the trials without a latch (or
    with a 0 N one), where the estimate's start costs force and time for nothing.

    Returns:
        ``{"suite": ..., "methods": {method: {stats..., "families": {family: stats},
        "unlatched": stats}},
        "projection": projection_effect(...), "failures": [{"method", "trial", "outcome",
        "reason", **failure_conditions}], "beyond_force_limit": {family: ...}}``
        (:func:`pliant.experiments.conditions.beyond_force_limit`).
    """
    out = Path(out_dir)
    plan, records = read_bench(out)
    trials: list[str] = list(plan.get("trials", []))
    planned_families = [family_of(name) for name in trials]
    families = [family for family in FAMILIES if family in planned_families]
    conditions = trial_conditions(records)  # one MuJoCo build per trial, not per record
    summary: dict[str, Any] = {
        "suite": plan.get("suite", {}),
        "methods": {},
        "projection": projection_effect(records),
        "redraws": redraw_shares(plan.get("redraws", {}), trials),
        "beyond_force_limit": beyond_force_limit(records, conditions=conditions),
        "failures": [],
    }
    unlatched = {trial for trial, found in conditions.items() if found["breakaway_force_n"] is None}
    for name, chosen in records.items():
        stats = _stats(chosen, len(trials))
        stats["unlatched"] = _stats(
            [record for record in chosen if record["trial"] in unlatched], len(unlatched)
        )
        stats["families"] = {
            family: _stats(
                [record for record in chosen if record["family"] == family],
                planned_families.count(family),
            )
            for family in families
        }
        summary["methods"][name] = stats
        summary["failures"] += [
            {
                "method": name,
                "trial": record["trial"],
                "outcome": record["result"]["outcome"],
                "reason": record["result"]["reason"],
                **conditions[record["trial"]],
            }
            for record in chosen
            if record["result"]["outcome"] != "opened"
        ]
    journal.write_json(out / SUMMARY_JSON, summary)
    journal.write_text(out / SUMMARY_MD, markdown(summary))
    plot_success(summary, out / SUCCESS_PNG)
    plot_f_perp(records, out / F_PERP_PNG)
    return journal.json_ready(summary)


def redraw_shares(
    redraws: Mapping[str, Sequence[str]], trials: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """Per family: how many of its planned trials were redrawn for reachability, the share,
    and the constraints that refused the draws (:func:`pliant.experiments.suites.draw_trial`).
    Empty when the plan has no record of the draws."""
    if not redraws:
        return {}
    shares: dict[str, dict[str, Any]] = {}
    for name in trials:
        entry = shares.setdefault(
            family_of(name), {"trials": 0, "redrawn": 0, "share": 0.0, "constraints": {}}
        )
        found = redraws.get(name, [])
        entry["trials"] += 1
        entry["redrawn"] += bool(found)
        for constraint in found:
            entry["constraints"][constraint] = entry["constraints"].get(constraint, 0) + 1
    for entry in shares.values():
        entry["share"] = entry["redrawn"] / entry["trials"]
    return shares


def _opened(stats: Mapping[str, Any]) -> str:
    text = f"{stats['successes']}/{stats['trials']}"
    if stats["success_rate"] is not None:
        text += f" ({stats['success_rate']:.0%})"
    if stats["missing"]:
        text += f", {stats['missing']} missing"
    return text


def markdown(summary: Mapping[str, Any]) -> str:
    """The summary as markdown: key numbers, success per family, identification, failures."""
    suite = summary["suite"]
    methods: Mapping[str, Any] = summary["methods"]
    text = ""
    if suite:
        text += f"Suite `{suite.get('name')}` (seed {suite.get('seed')}): "
        text += f"{plural(suite.get('trials'), 'trial')} × {plural(len(methods), 'method')}.\n\n"
    text += (
        "| method | opened | peak f⊥ median / p95 [N] | persistent f⊥ median [N] "
        "| time to open median [s] | not opened |\n|---|---|---|---|---|---|\n"
    )
    for name, stats in methods.items():
        failed = ", ".join(
            f"{outcome} {count}"
            for outcome, count in stats["outcomes"].items()
            if count and outcome != "opened"
        )
        text += (
            f"| {name} | {_opened(stats)} "
            f"| {number(stats['median_peak_f_perp_n'])} / "
            f"{number(stats['p95_peak_f_perp_n'])} "
            f"| {number(stats['median_persistent_f_perp_n'], 2)} "
            f"| {number(stats['median_time_to_open_s'])} | {failed or '–'} |\n"
        )
    families = list(next(iter(methods.values()))["families"]) if methods else []
    if families:
        text += "\nOpened, by family:\n\n| method | " + " | ".join(families) + " |\n"
        text += "|---" * (len(families) + 1) + "|\n"
        for name, stats in methods.items():
            cells = [_opened(stats["families"][family]) for family in families]
            text += f"| {name} | " + " | ".join(cells) + " |\n"
    text += unlatched_table(methods)
    text += identification_table(methods)
    redraws = summary.get("redraws")
    if redraws:
        text += (
            "\nRedrawn for reachability (trials whose first draws gave no valid start):\n\n"
            "| family | redrawn | refused draws by constraint |\n|---|---|---|\n"
        )
        for family, entry in redraws.items():
            refused = ", ".join(f"{c} {n}" for c, n in sorted(entry["constraints"].items()))
            text += (
                f"| {family} | {entry['redrawn']}/{entry['trials']} ({entry['share']:.0%}) "
                f"| {refused or '–'} |\n"
            )
    beyond = summary.get("beyond_force_limit")
    if beyond and any(entry["beyond"] for entry in beyond.values()):
        text += (
            f"\nTrials that need more than the force limit ({FORCE_LIMIT_N:.0f} N) along d0 to "
            "start (latch, weight and spring over cos of the d0 error; "
            "docs/benchmark.md):\n\n| family | beyond the limit | opened of those |\n"
            "|---|---|---|\n"
        )
        for family, entry in beyond.items():
            opened = ", ".join(f"{m} {n}" for m, n in entry["opened"].items())
            text += f"| {family} | {entry['beyond']}/{entry['trials']} | {opened or '–'} |\n"
    projection = summary.get("projection")
    if projection and projection["trials"]:
        text += (
            f"\nProjection, eq. (3), on the {projection['trials']} trials that both "
            f"`{projection['with']}` and `{projection['without']}` opened: median persistent "
            f"f⊥ {number(projection['median_persistent_f_perp_n_with'], 2)} N with, "
            f"{number(projection['median_persistent_f_perp_n_without'], 2)} N without"
        )
        ratio = projection["ratio"]
        text += f" (without / with: {ratio:.1f}).\n" if ratio is not None else ".\n"
    failures = summary["failures"]
    if failures:
        text += f"\nNot opened ({len(failures)}):\n\n"
        for name in methods:
            own = [failure for failure in failures if failure["method"] == name]
            if not own:
                continue
            latched = sum(failure["breakaway_force_n"] is not None for failure in own)
            text += f"- **{name}**: {len(own)}, {latched} of them on a latched mechanism\n"
            for failure in own[:FAILURES_SHOWN]:
                text += f"  - {name}/{failure['trial']}: {failure['outcome']} "
                text += f"({failure['reason']}); {_conditions(failure)}\n"
            if len(own) > FAILURES_SHOWN:
                text += f"  - … and {len(own) - FAILURES_SHOWN} more ({SUMMARY_JSON})\n"
    return text


def unlatched_table(methods: Mapping[str, Any]) -> str:
    """The methods on the trials where no latch holds the mechanism: what the estimate costs
    before it trusts the motion (issue 13: peak f⊥ and the time to a direction within 5°)."""
    if not methods or not any(stats["unlatched"]["trials"] for stats in methods.values()):
        return ""
    text = (
        "\nTrials without a latch (nothing holds the mechanism):\n\n"
        "| method | opened | peak f⊥ median [N] | direction within 5° [s after motion starts], "
        "median |\n"
        "|---|---|---|---|\n"
    )
    for name, stats in methods.items():
        own = stats["unlatched"]
        text += (
            f"| {name} | {_opened(own)} | {number(own['median_peak_f_perp_n'])} "
            f"| {number(own['median_direction_convergence_s'], 2)} |\n"
        )
    return text


def _conditions(failure: Mapping[str, Any]) -> str:
    text = f"d0 {failure['d0_error_deg']:.0f}° off"
    latch = failure["breakaway_force_n"]
    text += ", no latch" if latch is None else f", latch {latch:.0f} N"
    push = failure["start_push_n"]
    if push is None:
        return text + ", opens by itself"
    return text + f"; ≈ {push:.0f} N along d0 to start"


# ------------------------------------------------------------------------------- plots


def _save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically (temporary name, then rename)."""
    with files.atomic(path) as partial:
        fig.savefig(partial, format="png", dpi=DPI)
    return path


def plot_success(summary: Mapping[str, Any], path: Path) -> Path:
    """Bar chart: success rate [%] per family (and over all), one bar per method."""
    methods: Mapping[str, Any] = summary["methods"]
    families = list(next(iter(methods.values()))["families"]) if methods else []
    groups = [*families, "all"]
    fig = Figure(figsize=(10.0, 4.5), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / max(len(methods), 1)
    x = np.arange(len(groups))
    for k, (name, stats) in enumerate(methods.items()):
        rates = [
            stats["families"][group]["success_rate"] if group != "all" else stats["success_rate"]
            for group in groups
        ]
        heights = [100.0 * rate if rate is not None else 0.0 for rate in rates]
        ax.bar(x - 0.4 + (k + 0.5) * width, heights, width, label=name)
    ax.set_xticks(x, groups)
    ax.set_ylim(0.0, 105.0)
    ax.set_ylabel("opened [%]")
    suite = summary["suite"].get("name", "")
    ax.set_title(f"success rate per method and family{f' (suite {suite})' if suite else ''}")
    if methods:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)


def plot_f_perp(records: Mapping[str, list[dict[str, Any]]], path: Path) -> Path:
    """Box plots per method of the peak and the persistent f⊥ [N], log scale."""
    fig = Figure(figsize=(10.0, 4.5), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    names = list(records)
    for ax, key, title in zip(
        axes,
        ("peak_f_perp_n", "persistent_f_perp_n"),
        ("peak f⊥ (whole trial)", "persistent f⊥ (last quarter of the motion)"),
        strict=True,
    ):
        data = [
            np.maximum(np.asarray(metric_values(records[name], key), dtype=float), LOG_FLOOR_N)
            for name in names
        ]
        labels = [f"{name}\nn = {len(values)}" for name, values in zip(names, data, strict=True)]
        ax.boxplot(data, tick_labels=labels, showfliers=True)
        ax.set_yscale("log")
        ax.set_title(title)
        ax.tick_params(axis="x", labelrotation=30)
        ax.grid(axis="y", which="both", alpha=0.3)
    axes[0].set_ylabel(f"f⊥ [N] (values below {LOG_FLOOR_N} N drawn at it)")
    return _save(fig, path)
