"""Closing after opening on a suite: every trial opened, then closed by the same method reversed.

Runs the trials of a named suite (``smoke`` by default: 27 trials, three per family) with
``TrialSpec.then_close`` (:mod:`pliant.experiments.closing`) and prints, per family, how many
opened, how many of those closed again (ground truth: within 5 mm or 1° of closed), the peak
true grasp force while closing (median / max) and the handle's speed as it reached closed
(median / max), with the supervisor's force limit beside them.

Usage::

    python benchmarks/closing.py                        # smoke, a table
    python benchmarks/closing.py --json                 # one JSON object
    python benchmarks/closing.py --out results/closing  # also writes closing.json there
    python benchmarks/closing.py --families drawer,lid --trials 9
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from pliant import files
from pliant.experiments.params import SUPERVISOR
from pliant.experiments.runner import execute_trial
from pliant.experiments.suites import suite_trials


def run(suite: str, trials: int | None, families: list[str] | None) -> list[dict[str, Any]]:
    """Each trial's name, family, opening outcome and closing record (None if not opened)."""
    records = []
    for trial in suite_trials(suite, trials, families):
        spec = dataclasses.replace(trial.spec, then_close=True)
        executed = execute_trial(spec)
        result = executed.result
        record = {
            "name": trial.name,
            "family": trial.family,
            "outcome": "error" if result is None else result.outcome,
            "error": executed.error,
            "closing": None if result is None else result.closing,
            "wall_time_s": executed.wall_time_s,
        }
        closing = record["closing"]
        print(
            f"{trial.name}: {record['outcome']}"
            + ("" if closing is None else f", closing {closing['outcome']} ({closing['reason']})"),
            file=sys.stderr,
            flush=True,
        )
        records.append(record)
    return records


def _median_max(values: list[float]) -> dict[str, float | None]:
    return {
        "median": statistics.median(values) if values else None,
        "max": max(values) if values else None,
    }


def summarise(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per family and over all ("all"): trials, opened, closed, closing outcomes, the peak
    force [N] and the impact speed [m/s] (median and max over the closings)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for record in records:
        groups.setdefault(record["family"], []).append(record)
    groups["all"] = records
    summary = {}
    for family, group in groups.items():
        closings = [r["closing"] for r in group if r["closing"] is not None]
        outcomes: dict[str, int] = {}
        for closing in closings:
            outcomes[closing["outcome"]] = outcomes.get(closing["outcome"], 0) + 1
        impacts = [c["impact_speed_m_s"] for c in closings if c["impact_speed_m_s"] is not None]
        summary[family] = {
            "trials": len(group),
            "opened": sum(r["outcome"] == "opened" for r in group),
            "closed": sum(c["closed"] for c in closings),
            "closing_outcomes": outcomes,
            "peak_force_n": _median_max([c["peak_force_n"] for c in closings]),
            "impact_speed_m_s": _median_max(impacts),
            "time_to_close_s": _median_max(
                [c["time_to_close_s"] for c in closings if c["time_to_close_s"] is not None]
            ),
        }
    return summary


def table(summary: dict[str, dict[str, Any]]) -> str:
    """The summary as a Markdown table."""

    def pair(entry: dict[str, float | None], scale: float = 1.0) -> str:
        if entry["median"] is None:
            return "–"
        return f"{entry['median'] * scale:.1f} / {entry['max'] * scale:.1f}"

    limit = SUPERVISOR.force_limit_n
    lines = [
        f"| family | opened | closed / opened | peak ‖f‖ closing median / max [N] (limit "
        f"{limit:g}) | impact speed median / max [mm/s] | time to close median [s] |",
        "|---|---|---|---|---|---|",
    ]
    for family, row in summary.items():
        took = row["time_to_close_s"]["median"]
        lines.append(
            f"| {'**all**' if family == 'all' else family} | {row['opened']}/{row['trials']} "
            f"| {row['closed']}/{row['opened']} | {pair(row['peak_force_n'])} "
            f"| {pair(row['impact_speed_m_s'], 1e3)} | {'–' if took is None else f'{took:.1f}'} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="smoke", help="a named suite (default smoke)")
    parser.add_argument("--trials", type=int, default=None, help="only the first N trials")
    parser.add_argument("--families", default=None, help="comma-separated families")
    parser.add_argument("--out", type=Path, default=None, help="write closing.json here")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    started = time.perf_counter()
    families = None if args.families is None else args.families.split(",")
    records = run(args.suite, args.trials, families)
    summary = summarise(records)
    report = {
        "suite": args.suite,
        "summary": summary,
        "trials": records,
        "wall_time_s": time.perf_counter() - started,
    }
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        with files.atomic(args.out / "closing.json", ".tmp.json") as partial:
            partial.write_text(json.dumps(report, indent=1))
    print(json.dumps(report, indent=1) if args.json else table(summary))


if __name__ == "__main__":
    main()
