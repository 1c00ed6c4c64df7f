"""Tests of the set-up's pose IK: rotation_error and pose_hand()."""

import math

import numpy as np
import pytest

from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.mechanisms import drawer
from pliant.sim.pose_ik import pose_hand, rotation_error
from pliant.sim.robot import GRASP_SITE, JOINTS, Q_READY, RobotIndices
from pliant.sim.stance import PLACEMENT_MARGIN_RAD
from tests.sim.helpers import angle_between, compiled_world


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _axis_angle(axis, angle):
    """(3, 3) rotation by ``angle`` about the unit ``axis``, by Rodrigues' formula."""
    K = _skew(np.asarray(axis, dtype=float) / np.linalg.norm(axis))
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _random_rotation(rng):
    return _axis_angle(rng.normal(size=3), rng.uniform(0.0, math.pi))


# ---------------------------------------------------------------------------- rotation_error


@pytest.mark.parametrize("seed", range(5))
def test_rotation_error_is_zero_for_equal_rotations(seed):
    R = _random_rotation(np.random.default_rng(seed))
    np.testing.assert_allclose(rotation_error(R, R), np.zeros(3), atol=1e-12)


@pytest.mark.parametrize("angle", [1e-4, 0.3, 1.5, 3.0])
@pytest.mark.parametrize("seed", range(3))
def test_rotation_error_is_the_world_rotation_vector_from_R_to_the_target(seed, angle):
    """R_target = Rot(axis, angle) · R, the rotation about a world axis: the error is
    angle · axis, in world coordinates (not in R's frame)."""
    rng = np.random.default_rng(seed)
    R = _random_rotation(rng)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    R_target = _axis_angle(axis, angle) @ R
    np.testing.assert_allclose(rotation_error(R_target, R), angle * axis, atol=1e-9)


def test_rotation_error_about_world_z_of_a_tilted_frame():
    """A hand-made case: a frame tilted 90° about x, then turned 0.2 rad about world z."""
    R = _axis_angle([1.0, 0.0, 0.0], math.pi / 2)
    R_target = _axis_angle([0.0, 0.0, 1.0], 0.2) @ R
    np.testing.assert_allclose(rotation_error(R_target, R), [0.0, 0.0, 0.2], atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_rotation_error_is_antisymmetric(seed):
    rng = np.random.default_rng(seed)
    R_a, R_b = _random_rotation(rng), _random_rotation(rng)
    error = rotation_error(R_a, R_b)
    assert np.linalg.norm(error) > 1e-3
    np.testing.assert_allclose(rotation_error(R_b, R_a), -error, atol=1e-12)


# ---------------------------------------------------------------------------- pose_hand


@pytest.fixture(scope="module")
def hand():
    """The grasp site of the world with a drawer, its arm limits minus the stance margin."""
    model, _ = compiled_world(drawer())
    robot = RobotIndices.from_model(model)
    limits = (
        robot.q_lower[3:] + PLACEMENT_MARGIN_RAD,
        robot.q_upper[3:] - PLACEMENT_MARGIN_RAD,
    )
    return MujocoKinematics(model, GRASP_SITE, JOINTS), limits


FREE_MASKS = {
    "manipulator": [False] * 3 + [True] * 8,
    "arm": [False] * 4 + [True] * 7,
    "base_xy_and_manipulator": [True, True, False] + [True] * 8,
    "base_only": [True] * 3 + [False] * 8,
    "lift_shoulder_and_wrist": [False] * 3 + [True, True, True, False, False, False, True, True],
    "random": list(np.random.default_rng(3).random(11) < 0.5),
}


@pytest.mark.parametrize("pull", [False, True])
@pytest.mark.parametrize("mask", sorted(FREE_MASKS))
def test_pose_hand_never_moves_joints_that_are_not_free(hand, mask, pull):
    kinematics, limits = hand
    free = np.array(FREE_MASKS[mask])
    rng = np.random.default_rng(11)
    q0 = np.r_[0.1, -0.05, 0.1, Q_READY]
    q_goal = q0 + free * np.r_[rng.uniform(-0.1, 0.1, 4), rng.uniform(-0.3, 0.3, 7)]
    goal = kinematics.evaluate(q_goal)
    target = (goal.p_world_hand.copy(), goal.R_world_hand.copy())
    q, residual = pose_hand(kinematics, q0, target, free, limits, pull_to=Q_READY if pull else None)
    np.testing.assert_array_equal(q[~free], q0[~free])
    assert np.abs(q[free] - q0[free]).max() > 1e-3  # the free joints did the work
    start = kinematics.evaluate(q0)
    assert residual[0] < 0.1 * np.linalg.norm(target[0] - start.p_world_hand)


def test_pose_hand_reaches_a_reachable_pose_and_reports_the_residual(hand):
    kinematics, limits = hand
    free = np.array([False] * 3 + [True] * 8)
    q_goal = np.r_[0.0, 0.0, 0.0, Q_READY + 0.2]
    goal = kinematics.evaluate(q_goal)
    target = (goal.p_world_hand.copy(), goal.R_world_hand.copy())
    q, residual = pose_hand(kinematics, np.r_[0.0, 0.0, 0.0, Q_READY], target, free, limits, None)
    reached = kinematics.evaluate(q)
    assert residual[0] < 1e-6 and residual[1] < 1e-5
    np.testing.assert_allclose(np.linalg.norm(reached.p_world_hand - target[0]), residual[0])
    assert angle_between(reached.R_world_hand, target[1]) == pytest.approx(residual[1], abs=1e-9)
    error = rotation_error(target[1], reached.R_world_hand)  # the error the loop drives to 0
    assert residual[1] == math.sqrt(error.dot(error))


def test_pose_hand_does_not_clip_a_fixed_joint_outside_the_limits(hand):
    kinematics, limits = hand
    upper = limits[1]
    free = np.array([False] * 3 + [True] * 8)
    free[5] = False  # arm_2 fixed ...
    q0 = np.r_[0.0, 0.0, 0.0, Q_READY]
    q0[5] = upper[2] + 0.5 * PLACEMENT_MARGIN_RAD  # ... inside the margin, above `upper`
    target_q = q0 + free * 0.1
    goal = kinematics.evaluate(target_q)
    q, _ = pose_hand(kinematics, q0, (goal.p_world_hand, goal.R_world_hand), free, limits, None)
    assert q[5] == q0[5]


@pytest.mark.parametrize("angle", [0.0, 0.7, -2.0])
def test_pose_hand_moves_the_base_only_along_the_base_line(hand, angle):
    """With ``base_line``, base x and y move as one coordinate along it: the hand goal 8 cm
    ahead and 5 cm to the side is reached with the base on the line and the arm taking the rest."""
    kinematics, limits = hand
    line = np.array([math.cos(angle), math.sin(angle)])
    q0 = np.r_[0.2, -0.1, 0.3, Q_READY]
    start = kinematics.evaluate(q0)
    R_yaw = _axis_angle([0.0, 0.0, 1.0], 0.3)
    goal_p = start.p_world_hand + R_yaw @ [0.08, 0.05, 0.02]
    free = np.r_[True, True, False, [True] * 8]
    q, residual = pose_hand(
        kinematics, q0, (goal_p, start.R_world_hand), free, limits, Q_READY, base_line=line
    )
    assert residual[0] < 1e-6 and residual[1] < 1e-5
    moved = q[:2] - q0[:2]
    assert abs(moved[0] * line[1] - moved[1] * line[0]) < 1e-12  # on the line
    assert q[2] == q0[2]
    free_base, _ = pose_hand(kinematics, q0, (goal_p, start.R_world_hand), free, limits, Q_READY)
    off_line = free_base[:2] - q0[:2]
    assert abs(off_line[0] * line[1] - off_line[1] * line[0]) > 1e-4  # without it, it leaves
