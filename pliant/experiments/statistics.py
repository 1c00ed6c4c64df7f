"""Statistics over journaled trial records: metric values, medians, outcome counts, numbers
and counts as words.

The summaries of the protocol (:mod:`pliant.experiments.protocol`) and of the benchmark
(:mod:`pliant.experiments.bench`) are built from these.
"""

from __future__ import annotations

import statistics
from typing import Any

from pliant.experiments import journal
from pliant.experiments.trial import OUTCOMES

ALL_OUTCOMES = (*OUTCOMES, journal.ERROR)
"""Every outcome a record can have: those of a trial, and ``error`` (its set-up raised)."""


def metric_values(records: list[dict[str, Any]], key: str) -> list[float]:
    """The non-None values of ``key`` (a metric, or ``time_to_open_s``) over ``records``."""
    values = []
    for record in records:
        result = record["result"]
        value = result.get(key) if key == "time_to_open_s" else result["metrics"].get(key)
        if value is not None:
            values.append(float(value))
    return values


def median_or_none(values: list[float]) -> float | None:
    """The median of ``values``, None if there are none."""
    return statistics.median(values) if values else None


def outcome_counts(records: list[dict[str, Any]]) -> dict[str, int]:
    """How many of ``records`` ended in each outcome (every outcome and ``error`` listed)."""
    outcomes = dict.fromkeys(ALL_OUTCOMES, 0)
    for record in records:
        outcome = record["result"]["outcome"]
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
    return outcomes


def maximum_or_none(values: list[float]) -> float | None:
    """The largest of ``values``, None if there are none."""
    return max(values) if values else None


def number(value: float | None, digits: int = 1) -> str:
    """``value`` with ``digits`` decimals for a table, an en dash for None."""
    return "–" if value is None else f"{value:.{digits}f}"


def plural(count: int, noun: str) -> str:
    """``count`` and ``noun``, in the plural unless ``count`` is 1: "1 trial", "3 trials"."""
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"
