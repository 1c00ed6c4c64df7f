"""Tests of pliant.experiments.conditions: the force a trial needs along d0, and the trials
beyond the force limit."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest

from pliant.experiments.conditions import FORCE_LIMIT_N, beyond_force_limit, failure_conditions
from pliant.experiments.trial import TrialSpec
from pliant.sim.mechanisms import drawer


def described(breakaway_n: float, d0_error_deg: float) -> dict[str, Any]:
    """A level drawer's described spec: its start force is the break-away alone."""
    return TrialSpec(drawer(breakaway_n), d0_error_rad=math.radians(d0_error_deg)).describe()


def test_failure_conditions_give_the_push_along_d0_that_starts_the_mechanism() -> None:
    conditions = failure_conditions(described(40.0, 60.0))
    assert conditions["breakaway_force_n"] == 40.0
    assert conditions["d0_error_deg"] == pytest.approx(60.0)
    assert conditions["breakaway_push_n"] == pytest.approx(80.0)  # 40 N / cos 60°
    assert conditions["start_force_n"] == pytest.approx(40.0)
    assert conditions["start_push_n"] == pytest.approx(80.0)


def test_without_a_latch_the_friction_is_what_starts_it() -> None:
    spec = described(0.0, 10.0)  # how the suites draw "no latch"
    conditions = failure_conditions(spec)
    assert conditions["breakaway_force_n"] is None and conditions["breakaway_push_n"] is None
    friction = spec["mechanism"]["friction_n"]
    assert conditions["start_force_n"] == pytest.approx(friction)
    assert conditions["start_push_n"] == pytest.approx(friction / math.cos(math.radians(10.0)))


def _record(trial: str, spec: dict[str, Any], outcome: str) -> dict[str, Any]:
    return {"trial": trial, "spec": copy.deepcopy(spec), "result": {"outcome": outcome}}


def test_beyond_force_limit_counts_each_trial_once_and_what_each_method_opened() -> None:
    hard = described(45.0, 30.0)  # 52 N along d0 with a 45 N latch: within 80 N
    beyond = described(45.0, 60.0)  # 90 N along d0
    assert failure_conditions(beyond)["start_push_n"] > FORCE_LIMIT_N
    records = {
        "a": [
            _record("drawer-0000", hard, "opened"),
            _record("drawer-0009", beyond, "opened"),
            _record("door_left-0001", beyond, "force_limit"),
        ],
        "b": [
            _record("drawer-0000", hard, "opened"),
            _record("drawer-0009", beyond, "force_limit"),
            _record("door_left-0001", beyond, "force_limit"),
        ],
    }
    counts = beyond_force_limit(records)
    assert counts == {
        "drawer": {"trials": 2, "beyond": 1, "opened": {"a": 1, "b": 0}},
        "door_left": {"trials": 1, "beyond": 1, "opened": {"a": 0, "b": 0}},
    }
    assert beyond_force_limit(records, limit_n=100.0)["drawer"]["beyond"] == 0
