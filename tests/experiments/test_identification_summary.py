"""Tests of pliant.experiments.identification_summary: type accuracy and median errors over
journaled records, for the identifier and the EPC-style fit, and their markdown table."""

from __future__ import annotations

import pytest

from pliant.experiments.identification_summary import identification_stats, identification_table


def _judged(type_: str | None, correct: bool, axis: float | None, radius: float | None) -> dict:
    return {
        "type": type_,
        "type_correct": correct,
        "axis_error_deg": axis,
        "radius_error_m": radius,
    }


def _record(
    outcome: str,
    end: dict,
    early: dict | None,
    correct_from: float | None,
    epc: dict,
    early_epc: dict | None = None,
) -> dict:
    """A record whose identifier and uncorrected identifier agree (the same ``end``,
    ``early``, ``correct_from``), and an EPC-style fit of its own."""
    since = {
        "correct_from_s": None if correct_from is None else 10.0 * correct_from,
        "correct_from_opening": correct_from,
    }
    identified = {
        **end,
        **since,
        "early": None
        if early is None
        else {"opening": 0.35, **early, "uncorrected": early, "epc": early_epc},
        "uncorrected": {**end, **since},
        "epc": epc,
    }
    return {"result": {"outcome": outcome, "identified": identified}}


RECORDS = [
    _record(
        "opened",
        _judged("revolute", True, 0.2, -0.004),
        _judged("revolute", True, 1.0, 0.01),
        0.1,  # right before the early opening (0.35 rad)
        _judged("revolute", True, 0.3, 0.002),
        _judged("prismatic", False, None, None),
    ),
    _record(
        "opened",
        _judged("revolute", True, 0.4, 0.002),
        _judged("prismatic", False, None, None),
        0.5,  # right only after it
        _judged("revolute", True, 0.5, 0.006),
        _judged("revolute", True, 2.0, 0.05),
    ),
    _record(
        "timeout",
        _judged("prismatic", False, None, None),
        None,  # never got that far
        None,
        _judged("prismatic", False, None, None),
    ),
    {"result": {"outcome": "error", "metrics": {}}},  # its set-up raised: nothing identified
]


def test_stats_count_types_and_median_errors_of_both_fits():
    stats = identification_stats(RECORDS)
    assert stats["trials"] == 3
    ident = stats["identifier"]
    assert ident["identified"] == 3 and ident["type_accuracy"] == pytest.approx(2 / 3)
    assert ident["median_axis_error_deg"] == pytest.approx(0.3)
    assert ident["median_radius_error_m"] == pytest.approx(0.003)  # |−4 mm|, 2 mm
    assert ident["early"] == 2 and ident["early_type_accuracy"] == pytest.approx(0.5)
    assert ident["correct_since_early"] == pytest.approx(0.5)
    assert ident["median_correct_from_s"] == pytest.approx(3.0)
    epc = stats["epc"]
    assert epc["type_accuracy"] == pytest.approx(2 / 3)
    assert epc["median_radius_error_m"] == pytest.approx(0.004)
    assert epc["early"] == 2 and epc["early_type_accuracy"] == pytest.approx(0.5)
    assert "correct_since_early" not in epc
    assert stats["uncorrected"] == ident  # the records' two identifiers agree


def test_no_records_give_nones():
    stats = identification_stats([])
    assert stats["trials"] == 0
    assert stats["identifier"]["type_accuracy"] is None
    assert stats["epc"]["median_axis_error_deg"] is None


def test_the_tables_have_three_rows_per_method():
    stats = identification_stats(RECORDS)
    empty = identification_stats([])
    methods = {
        "gated": {
            "identification": stats,
            "families": {"door_left": {"identification": stats}, "lid": {"identification": empty}},
        }
    }
    text = identification_table(methods)
    assert "| method | fit | type right | at 5 cm / 20° | from then on |" in text
    assert "| gated | identifier | 2/3 | 50.0% | 50.0% | 0.300 | 3.00 |" in text
    assert "| gated | uncorrected | 2/3 | 50.0% | 50.0% | 0.300 | 3.00 |" in text
    assert "| gated | EPC-style fit | 2/3 | 50.0% | – | 0.400 | 4.00 |" in text
    assert "| method | fit | door_left | lid |" in text
    assert "| gated | identifier | 2/3 | – |" in text
    assert identification_table({"gated": {"families": {}}}) == ""
    assert identification_table({"gated": {"identification": empty, "families": {}}}) == ""
