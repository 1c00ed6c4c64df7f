"""Tests of the start pose: Placement, rotation_error, stance() and the pose IK pose_hand()."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.mechanisms import PRESETS, add_mechanism, drawer
from pliant.sim.robot import GRASP_SITE, JOINTS, Q_ARM_READY, RobotIndices, load_robot_spec
from pliant.sim.stance import (
    PLACEMENT_MARGIN_RAD,
    Placement,
    PlacementError,
    pose_hand,
    rotation_error,
    stance,
)
from pliant.sim.world import World

PLACEMENTS = [Placement(), Placement(0.1, -0.1, 0.26), Placement(-0.1, 0.1, -0.26)]


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _axis_angle(axis, angle):
    """(3, 3) rotation by ``angle`` about the unit ``axis``, by Rodrigues' formula."""
    K = _skew(np.asarray(axis, dtype=float) / np.linalg.norm(axis))
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _random_rotation(rng):
    return _axis_angle(rng.normal(size=3), rng.uniform(0.0, math.pi))


def _angle_between(R_a, R_b):
    """The angle of the rotation from R_b to R_a [rad], from its matrix (no MuJoCo)."""
    R = R_a @ R_b.T
    sin = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    cos = 0.5 * (np.trace(R) - 1.0)
    return math.atan2(sin, cos)


def _compiled(mech):
    """The world's model (robot and one mechanism) and the id of its handle site."""
    spec = load_robot_spec()
    names = add_mechanism(spec, mech)
    model = spec.compile()
    return model, model.site(names.handle_site).id


def _pose(model, q):
    """Data with the robot at q (10,) and everything else at qpos0, after mj_kinematics."""
    data = mujoco.MjData(model)
    data.qpos[RobotIndices.from_model(model).qpos_adr] = q
    mujoco.mj_kinematics(model, data)
    return data


# ---------------------------------------------------------------------------- Placement


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("forward_m", 0.31),
        ("forward_m", -0.31),
        ("lateral_m", 0.31),
        ("lateral_m", -0.31),
        ("yaw_rad", math.pi / 4 + 0.01),
        ("yaw_rad", -math.pi / 4 - 0.01),
        ("forward_m", math.nan),
        ("yaw_rad", math.inf),
    ],
)
def test_placement_out_of_range_raises_naming_the_field(field, value):
    with pytest.raises(ParameterError, match=field):
        Placement(**{field: value})


def test_placement_accepts_its_range_ends_as_floats():
    placement = Placement(forward_m=-0.3, lateral_m=0.3, yaw_rad=math.pi / 4)
    assert (placement.forward_m, placement.lateral_m, placement.yaw_rad) == (
        -0.3,
        0.3,
        math.pi / 4,
    )
    assert type(Placement(0, 0, 0).yaw_rad) is float
    with pytest.raises(dataclasses.FrozenInstanceError):
        placement.forward_m = 0.0


def test_bad_placement_fails_with_the_parameter_name():
    with pytest.raises(ValueError, match="forward_m"):
        Placement(forward_m=1.0)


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


# ---------------------------------------------------------------------------- stance


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("placement", PLACEMENTS)
def test_stance_puts_the_grasp_site_on_the_handle_site_inside_the_margins(preset, placement):
    model, handle = _compiled(PRESETS[preset]())
    q = stance(model, handle, placement)
    assert q.shape == (len(JOINTS),)
    data = _pose(model, q)
    grasp = model.site(GRASP_SITE).id
    position_error = np.linalg.norm(data.site_xpos[grasp] - data.site_xpos[handle])
    angle = _angle_between(
        data.site_xmat[grasp].reshape(3, 3), data.site_xmat[handle].reshape(3, 3)
    )
    assert position_error < 1e-5
    assert angle < 1e-4
    robot = RobotIndices.from_model(model)
    assert np.all(q[3:] >= robot.q_lower[3:] + PLACEMENT_MARGIN_RAD)
    assert np.all(q[3:] <= robot.q_upper[3:] - PLACEMENT_MARGIN_RAD)


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_stance_offsets_the_base_in_the_nominal_base_frame(preset):
    """The placement moves the base from the nominal stance: forward along the handle's
    approach axis (projected on the floor), lateral to its left, and turns it by yaw_rad."""
    model, handle = _compiled(PRESETS[preset]())
    nominal = stance(model, handle, Placement())
    placement = Placement(forward_m=0.1, lateral_m=-0.05, yaw_rad=0.2)
    placed = stance(model, handle, placement)
    approach = _pose(model, nominal).site_xmat[handle].reshape(3, 3)[:2, 0]
    heading = approach / np.linalg.norm(approach)
    left = np.array([-heading[1], heading[0]])
    np.testing.assert_allclose(nominal[2], math.atan2(heading[1], heading[0]), atol=1e-12)
    np.testing.assert_allclose(placed[:2] - nominal[:2], 0.1 * heading - 0.05 * left, atol=1e-12)
    np.testing.assert_allclose(placed[2] - nominal[2], 0.2, atol=1e-12)


def test_stance_is_deterministic():
    model, handle = _compiled(drawer())
    placement = Placement(0.1, -0.1, 0.26)
    np.testing.assert_array_equal(
        stance(model, handle, placement), stance(model, handle, placement)
    )


def test_a_vertical_approach_axis_is_refused_with_a_clear_message():
    """A drawer pulled straight up (a sliding lid): its handle's approach axis points down,
    there is no floor direction to stand in front of it."""
    lid = dataclasses.replace(drawer(), axis=(0.0, 0.0, 1.0), handle_bar_axis=(0.0, 1.0, 0.0))
    model, handle = _compiled(lid)
    data = _pose(model, np.r_[0.0, 0.0, 0.0, Q_ARM_READY])
    np.testing.assert_allclose(data.site_xmat[handle].reshape(3, 3)[:, 0], [0, 0, -1], atol=1e-12)
    with pytest.raises(PlacementError, match="approach axis is too steep"):
        stance(model, handle, Placement())


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("placement", PLACEMENTS)
def test_placement_poses_the_hand_on_the_handle_within_limits(preset, placement):
    world = World(PRESETS[preset](), placement)
    q = world.q_start
    lower, upper = world.robot.q_lower, world.robot.q_upper
    assert np.all(q >= lower) and np.all(q <= upper)
    truth = world.truth()
    hand = world.data.site_xpos[world.robot.grasp_site_id]
    np.testing.assert_allclose(hand, truth.mechanism.p_world_handle, atol=1e-5)
    assert truth.collisions == ()
    assert truth.grasp_held


def test_unreachable_placement_is_refused_with_the_residual():
    with pytest.raises(PlacementError, match="residual"):
        World(drawer(), Placement(forward_m=-0.3, lateral_m=0.3))


# ---------------------------------------------------------------------------- pose_hand


@pytest.fixture(scope="module")
def hand():
    """The grasp site of the world with a drawer, its arm limits minus the stance margin."""
    model, _ = _compiled(drawer())
    robot = RobotIndices.from_model(model)
    limits = (
        robot.q_lower[3:] + PLACEMENT_MARGIN_RAD,
        robot.q_upper[3:] - PLACEMENT_MARGIN_RAD,
    )
    return MujocoKinematics(model, GRASP_SITE, JOINTS), limits


FREE_MASKS = {
    "arm": [False] * 3 + [True] * 7,
    "base_xy_and_arm": [True, True, False] + [True] * 7,
    "base_only": [True] * 3 + [False] * 7,
    "shoulder_and_wrist": [False] * 3 + [True, True, False, False, False, True, True],
    "random": list(np.random.default_rng(3).random(10) < 0.5),
}


@pytest.mark.parametrize("pull", [False, True])
@pytest.mark.parametrize("mask", sorted(FREE_MASKS))
def test_pose_hand_never_moves_joints_that_are_not_free(hand, mask, pull):
    kinematics, limits = hand
    free = np.array(FREE_MASKS[mask])
    rng = np.random.default_rng(11)
    q0 = np.r_[0.1, -0.05, 0.1, Q_ARM_READY]
    q_goal = q0 + free * np.r_[rng.uniform(-0.1, 0.1, 3), rng.uniform(-0.3, 0.3, 7)]
    goal = kinematics.evaluate(q_goal)
    target = (goal.p_world_hand.copy(), goal.R_world_hand.copy())
    q, residual = pose_hand(
        kinematics, q0, target, free, limits, pull_to=Q_ARM_READY if pull else None
    )
    np.testing.assert_array_equal(q[~free], q0[~free])
    assert np.abs(q[free] - q0[free]).max() > 1e-3  # the free joints did the work
    start = kinematics.evaluate(q0)
    assert residual[0] < 0.1 * np.linalg.norm(target[0] - start.p_world_hand)


def test_pose_hand_reaches_a_reachable_pose_and_reports_the_residual(hand):
    kinematics, limits = hand
    free = np.array([False] * 3 + [True] * 7)
    q_goal = np.r_[0.0, 0.0, 0.0, Q_ARM_READY + 0.2]
    goal = kinematics.evaluate(q_goal)
    target = (goal.p_world_hand.copy(), goal.R_world_hand.copy())
    q, residual = pose_hand(
        kinematics, np.r_[0.0, 0.0, 0.0, Q_ARM_READY], target, free, limits, None
    )
    reached = kinematics.evaluate(q)
    assert residual[0] < 1e-6 and residual[1] < 1e-5
    np.testing.assert_allclose(np.linalg.norm(reached.p_world_hand - target[0]), residual[0])
    assert _angle_between(reached.R_world_hand, target[1]) == pytest.approx(residual[1], abs=1e-9)


def test_pose_hand_does_not_clip_a_fixed_joint_outside_the_limits(hand):
    kinematics, limits = hand
    upper = limits[1]
    free = np.array([False] * 3 + [True] * 7)
    free[4] = False  # arm_2 fixed ...
    q0 = np.r_[0.0, 0.0, 0.0, Q_ARM_READY]
    q0[4] = upper[1] + 0.5 * PLACEMENT_MARGIN_RAD  # ... inside the margin, above `upper`
    target_q = q0 + free * 0.1
    goal = kinematics.evaluate(target_q)
    q, _ = pose_hand(kinematics, q0, (goal.p_world_hand, goal.R_world_hand), free, limits, None)
    assert q[4] == q0[4]
