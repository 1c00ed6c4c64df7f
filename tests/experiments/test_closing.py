"""Closed loop in simulation: open a preset to a target, then close it with the same method
reversed (:mod:`pliant.experiments.closing`), one prismatic and one revolute, fixed seeds;
judged on ground truth only."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from pliant.experiments.closing import CLOSING_OUTCOMES, CLOSING_SPEED_FACTOR, closed_tolerance
from pliant.experiments.params import SUPERVISOR
from pliant.experiments.suites import draw_trial, suite_def
from pliant.experiments.trial import TrialSpec, build_world, run_trial
from pliant.sim.mechanisms import cupboard_door, drawer
from pliant.sim.stance import PATH_ARM_CLEARANCE_M, Placement


@pytest.mark.parametrize(
    ("mechanism", "goal", "placement", "seed"),
    [
        (drawer(), 0.15, Placement(0.02, -0.01, 0.05), 31),
        (cupboard_door(), math.radians(45.0), Placement(-0.02, 0.02, -0.05), 32),
    ],
    ids=["drawer", "cupboard_door"],
)
def test_a_preset_opened_to_a_target_closes_again_without_slamming(
    mechanism, goal, placement, seed
) -> None:
    spec = TrialSpec(mechanism, placement, v_d_m_s=0.04, seed=seed, goal=goal, then_close=True)
    result = run_trial(spec)
    assert result.outcome == "opened", result.reason
    assert result.goal == goal and goal <= result.opening < goal + 0.02  # the target, reported
    closing = result.closing
    assert closing is not None and closing["outcome"] in CLOSING_OUTCOMES
    assert closing["outcome"] == "closed", closing["reason"]
    assert closing["closed"] and abs(closing["opening"]) <= closed_tolerance(mechanism)
    assert closing["reason"].startswith("end stop")  # the controller found it, not the truth
    assert closing["opening_start"] == pytest.approx(result.opening, abs=0.01)
    assert closing["peak_force_n"] < SUPERVISOR.force_limit_n
    cap = CLOSING_SPEED_FACTOR * spec.v_d_m_s
    assert closing["max_speed_m_s"] == pytest.approx(cap)
    assert closing["impact_speed_m_s"] is not None and closing["impact_speed_m_s"] <= cap
    assert 0.0 < closing["time_to_close_s"] <= closing["duration_s"]
    summary = result.summary()
    assert json.loads(json.dumps(summary, allow_nan=False)) == summary
    assert result.series["t_s"][-1] > closing["duration_s"]  # the series covers the closing


def test_without_then_close_there_is_no_closing() -> None:
    spec = TrialSpec(drawer(), seed=3, goal=0.02, v_d_m_s=0.05)
    result = run_trial(spec)
    assert result.outcome == "opened" and result.closing is None
    assert result.summary()["closing"] is None


def test_a_wall_flap_whose_start_kept_the_wrist_near_its_cabinet_now_closes() -> None:
    """``smoke`` ``flap-0014`` (horizontal hinge at the top, 33 N catch): its first stance put
    the wrist 2.6 cm from the cabinet in the start pose, and the closing ended there, on the
    arm damper's 2 cm, 4.3° open. The stance search now keeps the arm 3 cm off the furniture
    at the start too (:data:`pliant.sim.stance.PATH_ARM_CLEARANCE_M`): no furniture in the
    arm's proximity at the start, and the closing ends on the end stop."""
    trial = draw_trial(suite_def("smoke").seed, 14)
    assert trial.name == "flap-0014"
    spec = dataclasses.replace(trial.spec, then_close=True)
    world = build_world(spec)
    near = world.measure().arm_proximity.distance_m
    assert near.size == 0 or near.min() >= PATH_ARM_CLEARANCE_M
    result = run_trial(spec, world)
    assert result.outcome == "opened", result.reason
    closing = result.closing
    assert closing is not None and closing["closed"], closing
    assert closing["reason"].startswith("end stop")
    assert closing["peak_force_n"] < SUPERVISOR.force_limit_n
