"""Tests of pliant.experiments.identification: the identifier of a trial fed, judged against
the simulated mechanism, with the EPC-style fit beside it.

The recorder is fed the true handle path of a preset here (no controller); whole trials, where
it sees the controller's hand and force, are in test_closed_loop.py.
"""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from pliant.control.identification import ArticulationIdentifierParams, ArticulationType
from pliant.experiments.identification import (
    CONFIDENT,
    EARLY_ANGLE_RAD,
    EARLY_TRAVEL_M,
    IdentificationRecorder,
    judge,
)
from pliant.sim.mechanisms import ArticulationTruth, cupboard_door, drawer
from pliant.sim.world import World

DT = 1e-3
DOOR = ArticulationTruth("revolute", np.array([0.0, 0.0, 1.0]), np.array([0.8, -0.2, 1.0]), 0.4)
SLIDE = ArticulationTruth("prismatic", np.array([-1.0, 0.0, 0.0]), None, None)


def test_judge_compares_like_with_like():
    tilted = np.array([math.sin(0.01), 0.0, -math.cos(0.01)])  # 0.57° off, the other sense
    right = judge(ArticulationType.REVOLUTE, tilted, 0.41, DOOR)
    assert right["type_correct"] is True
    assert right["axis_error_deg"] == pytest.approx(math.degrees(0.01))  # lines: sense ignored
    assert right["radius_error_m"] == pytest.approx(0.01)  # signed: identified − true
    wrong = judge(ArticulationType.PRISMATIC, np.array([-1.0, 0.0, 0.0]), None, DOOR)
    assert wrong == {"type_correct": False, "axis_error_deg": None, "radius_error_m": None}
    slide = judge(ArticulationType.PRISMATIC, np.array([0.0, 1.0, 0.0]), None, SLIDE)
    assert slide["axis_error_deg"] == pytest.approx(90.0) and slide["radius_error_m"] is None


@pytest.fixture(scope="module")
def worlds() -> dict[str, World]:
    return {"drawer": World(drawer()), "door": World(cupboard_door())}


def handle_path(world: World, opening: float, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """The preset's handle positions (ticks, 3) from closed to ``opening`` and the openings,
    from the model's kinematics (the world's own state is left as it was)."""
    data = mujoco.MjData(world.model)
    qadr = world.model.joint(world.names.joint).qposadr[0]
    site = world.model.site(world.names.handle_site).id
    qs = np.linspace(0.0, opening, ticks)
    path = np.empty((ticks, 3))
    for i, q in enumerate(qs):
        data.qpos[qadr] = q
        mujoco.mj_kinematics(world.model, data)
        path[i] = data.site_xpos[site]
    return path, qs


@pytest.mark.parametrize(("name", "opening"), [("drawer", 0.3), ("door", math.radians(80.0))])
def test_a_preset_s_path_is_identified_and_judged(worlds, name, opening):
    world = worlds[name]
    recorder = IdentificationRecorder(ArticulationIdentifierParams(), world)
    path, qs = handle_path(world, opening, 8000)
    noisy = path + np.random.default_rng(0).normal(0.0, 3e-4, path.shape)
    for i, (p, q) in enumerate(zip(noisy, qs, strict=True)):
        recorder.tick(DT, p, np.zeros(3), i * DT, float(q))
    report = recorder.report()
    assert json.loads(json.dumps(report, allow_nan=False)) == report
    assert report["truth"]["type"] == recorder.truth.type
    assert report["type"] == report["truth"]["type"] and report["type_correct"] is True
    assert report["type_confidence"] > CONFIDENT
    assert report["axis_error_deg"] < 0.5
    if name == "door":
        assert report["truth"]["radius_m"] == pytest.approx(cupboard_door().path_radius_m)
        assert abs(report["radius_error_m"]) < 2e-3 and report["centre_error_m"] < 2e-3
        assert report["radius_std_m"] > 0.0 and report["point_m"] is None
        early = EARLY_ANGLE_RAD
    else:
        assert report["radius_m"] is None and report["radius_error_m"] is None
        assert report["centre_m"] is None and len(report["point_m"]) == 3
        early = EARLY_TRAVEL_M
    assert recorder.early_opening == early
    assert report["early"]["opening"] >= early and report["early"]["type_correct"] is True
    assert report["early"]["epc"]["type"] == report["truth"]["type"]
    # no force: the uncorrected identifier saw the same path, the EPC-style fit its points
    assert report["uncorrected"]["type"] == report["type"]
    assert report["uncorrected"]["axis"] == report["axis"]
    assert report["uncorrected"]["correct_from_s"] == report["correct_from_s"]
    assert report["early"]["uncorrected"]["type_correct"] is True
    assert report["correct_from_opening"] <= report["early"]["opening"]
    assert report["correct_from_s"] <= report["confident_from_s"]
    assert report["epc"]["type_correct"] is True and report["epc"]["axis_error_deg"] < 0.5
    assert report["points"] <= ArticulationIdentifierParams().capacity


def test_the_type_is_right_from_the_first_of_the_last_run_of_right_refits(worlds):
    """``correct_from`` is the refit from which every refit has the right type (the first
    refits of 2.5 cm of path may say prismatic)."""
    recorder = IdentificationRecorder(ArticulationIdentifierParams(), worlds["door"])
    path, qs = handle_path(worlds["door"], math.radians(40.0), 4000)
    for i, (p, q) in enumerate(zip(path, qs, strict=True)):
        recorder.tick(DT, p, np.zeros(3), i * DT, float(q))
    truth = recorder.truth.type
    refits = recorder.refits
    assert refits, "the door's path gives refits"
    first_right = next(
        k for k in range(len(refits)) if all(r.type.value == truth for r in refits[k:])
    )
    report = recorder.report()
    assert report["correct_from_s"] == refits[first_right].t_s
    assert report["correct_from_opening"] == refits[first_right].opening


def test_without_motion_nothing_is_identified(worlds):
    recorder = IdentificationRecorder(ArticulationIdentifierParams(), worlds["drawer"])
    p = worlds["drawer"].mechanism.handle_position_m
    for i in range(500):
        recorder.tick(DT, p, np.zeros(3), i * DT, 0.0)
    report = recorder.report()
    assert report["type"] is None and report["truth"]["type"] == "prismatic"
    assert json.loads(json.dumps(report, allow_nan=False)) == report
