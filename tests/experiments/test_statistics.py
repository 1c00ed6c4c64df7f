"""Tests of pliant.experiments.statistics: values, medians, maxima and outcome counts over
journaled records, and the table number format."""

from __future__ import annotations

import pytest

from pliant.experiments import journal
from pliant.experiments.statistics import (
    ALL_OUTCOMES,
    maximum_or_none,
    median_or_none,
    metric_values,
    number,
    outcome_counts,
)
from pliant.experiments.trial import OUTCOMES


def record(outcome: str, time_to_open_s: float | None = None, **metrics: float | None) -> dict:
    return {"result": {"outcome": outcome, "time_to_open_s": time_to_open_s, "metrics": metrics}}


RECORDS = [
    record("opened", 12.5, peak_force_n=30.0),
    record("timeout", None, peak_force_n=None),
    record("force_limit", None, peak_force_n=81.0),
    record("opened", 20, peak_force_n=5),  # integers, as JSON may give them
    record(journal.ERROR),  # a set-up error: no metrics at all
]
RECORDS[0]["result"]["metrics"]["time_to_open_s"] = 99.0  # a decoy: not where it is read


def test_metric_values_skip_none_and_missing() -> None:
    values = metric_values(RECORDS, "peak_force_n")
    assert values == [30.0, 81.0, 5.0]
    assert all(type(value) is float for value in values)
    assert metric_values(RECORDS, "rms_f_perp_n") == []
    assert metric_values([], "peak_force_n") == []


def test_time_to_open_is_read_from_the_result_not_the_metrics() -> None:
    assert metric_values(RECORDS, "time_to_open_s") == [12.5, 20.0]


def test_median_or_none() -> None:
    assert median_or_none([]) is None
    assert median_or_none([4.0]) == 4.0
    assert median_or_none([3.0, 1.0, 2.0]) == 2.0
    assert median_or_none([1.0, 10.0, 2.0, 3.0]) == pytest.approx(2.5)
    assert median_or_none([0.0]) == 0.0  # a zero is a value, not "none"


def test_maximum_or_none() -> None:
    assert maximum_or_none([]) is None
    assert maximum_or_none([-2.0, -1.0]) == -1.0
    assert maximum_or_none([1.0, 81.0, 5.0]) == 81.0
    assert maximum_or_none([0.0]) == 0.0


def test_outcome_counts_list_every_outcome_and_count_errors() -> None:
    assert ALL_OUTCOMES == (*OUTCOMES, "error")
    counts = outcome_counts(RECORDS)
    assert list(counts) == list(ALL_OUTCOMES)  # every outcome, in order, zeros included
    assert counts["opened"] == 2 and counts["timeout"] == 1 and counts["force_limit"] == 1
    assert counts[journal.ERROR] == 1
    assert sum(counts.values()) == len(RECORDS)
    assert counts["grasp_lost"] == counts["unstable"] == 0
    assert outcome_counts([]) == dict.fromkeys(ALL_OUTCOMES, 0)


def test_number_formats_digits_and_an_en_dash_for_none() -> None:
    assert number(None) == "–" and number(None, 3) == "–"
    assert number(12.345) == "12.3"
    assert number(12.35, 0) == "12"
    assert number(2.0, 2) == "2.00"
    assert number(0.0) == "0.0"  # zero is a number, not "none"
    assert number(-0.04) == "-0.0"
