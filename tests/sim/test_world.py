"""Tests of the trial world: holding still, sensors through the world, ground truth.

The start pose is tested in test_stance.py, the grasp spring in test_grasp.py."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from pliant.sim.contacts import SELF_CLEARANCE_CAP_M
from pliant.sim.mechanisms import PRESETS, Latch, Revolute, cupboard_door, drawer
from pliant.sim.sensors import ForceTorqueNoise
from pliant.sim.stance import Placement, PlacementError
from pliant.sim.world import (
    Obstacle,
    World,
    standing_side,
    start_failure,
)

NO_NOISE = ForceTorqueNoise(0.0, 0.0, 0.0, 0.0)
# lift [N/m, N·s/m], then the arm [N·m/rad, N·m·s/rad]
KP = np.array([20000.0, 1500.0, 1500.0, 800.0, 800.0, 100.0, 100.0, 100.0])
KD = np.array([1500.0, 30.0, 30.0, 15.0, 15.0, 1.0, 1.0, 1.0])
N_BASE = 3
LIFT = 3  # the lift's index in q


class Holder:
    """Holds the start posture: joint PD on low-passed encoder velocity plus gravity."""

    def __init__(self, world):
        self.world = world
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * 20.0 * world.control_dt_s)
        self.v = np.zeros(8)

    def tick(self):
        world = self.world
        m = world.measure()
        self.v += self.alpha * (m.qdot[3:] - self.v)
        tau = KP * (world.q_start[3:] - m.q[3:]) - KD * self.v + world.gravity_torque(m.q)
        world.step(tau, np.zeros(3))
        return m


def hold(world, seconds):
    holder = Holder(world)
    for _ in range(round(seconds / world.control_dt_s)):
        m = holder.tick()
    return m


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_holding_still_keeps_the_grasp_quiet_and_the_mechanism_closed(preset):
    world = World(PRESETS[preset](), noise=NO_NOISE)
    hold(world, 2.0)
    truth = world.truth()
    assert truth.grasp_held
    assert np.linalg.norm(truth.wrench_world[:3]) < 3.0
    assert abs(truth.mechanism.q) < 1e-3
    assert np.all(np.isfinite(world.data.qpos))


def test_ft_sensor_reads_a_known_push_on_the_handle():
    """A free, frictionless drawer pushed with 15 N along its axis is held by the hand: the
    sensor reads the grasp wrench plus the gripper's weight, in the raw-reading convention of
    docs/conventions.md, and the grasp wrench is the push."""
    mech = dataclasses.replace(drawer(), latch=Latch(0.0), friction_n=0.0)
    world = World(mech, noise=NO_NOISE)
    push = 15.0 * np.asarray(mech.axis)
    world.handle_push_n = push
    holder = Holder(world)
    for _ in range(1000):
        holder.tick()
    sensed, grasp = [], []
    for _ in range(1000):
        m = holder.tick()
        _, R = world.sensor_pose()
        sensed.append(R @ m.wrench_sensor[:3])
        grasp.append(world.truth().wrench_world[:3])
    gripper_mass = world.model.body_subtreemass[world.robot.gripper_body_id]
    weight = gripper_mass * np.array([0.0, 0.0, -9.81])
    np.testing.assert_allclose(np.mean(sensed, axis=0), np.mean(grasp, axis=0) + weight, atol=0.3)
    # The hand holds the drawer: the grasp carries the push (the arm's sag adds a little).
    np.testing.assert_allclose(np.mean(grasp, axis=0), push, atol=3.0)
    assert np.mean(grasp, axis=0) @ mech.axis == pytest.approx(15.0, abs=0.5)


def test_sensor_noise_is_seeded_and_measurement_is_quantised():
    a, b = World(drawer(), seed=7), World(drawer(), seed=7)
    ma, mb = a.measure(), b.measure()
    np.testing.assert_array_equal(ma.wrench_sensor, mb.wrench_sensor)
    # Motor-side encoders: one count is 2π/(4096 · gear ratio) at the joint.
    counts = ma.q[4:] / (2.0 * math.pi / (4096 * 100))
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    joint_side = World(drawer(), encoder_gear_ratio=1.0).measure()
    counts = joint_side.q[4:] / (2.0 * math.pi / 4096)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert np.abs(joint_side.q[4:] - ma.q[4:]).max() > 1e-4
    # The lift's encoder counts 10 µm whatever the arm's gear ratio; so do x and y.
    for m in (ma, joint_side):
        counts = m.q[[0, 1, LIFT]] / 1e-5
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert ma.q[LIFT] == joint_side.q[LIFT]
    assert abs(ma.q[LIFT] - a.q_start[LIFT]) <= 0.5e-5
    assert not np.array_equal(World(drawer(), seed=8).measure().wrench_sensor, ma.wrench_sensor)


def test_collisions_are_reported():
    world = World(drawer(), noise=NO_NOISE)
    world.release_grasp()
    for _ in range(1500):  # the arm falls limp onto the robot's own base or the furniture
        world.step(np.zeros(8), np.zeros(3))
    assert world.truth().collisions


def test_self_clearance_is_the_arm_to_body_distance_and_negative_in_contact():
    world = World(drawer(), noise=NO_NOISE)
    assert 0.02 < world.self_clearance_m() <= SELF_CLEARANCE_CAP_M  # the preset's stance
    model, data = world.model, world.data
    folded = world.q_start.copy()
    folded[3:] = (0.0, -0.8, 1.0, -1.5, 2.4, 0.0, 0.0, 0.0)  # forearm in, wrist at the torso
    clear = folded.copy()
    clear[7] = 1.5  # the elbow less flexed: the hand stays in front of the torso
    for q, touching in ((folded, True), (clear, False)):
        data.qpos[world.robot.qpos_adr] = q
        mujoco.mj_forward(model, data)
        pairs = {frozenset(pair) for pair in world.collisions()}  # MuJoCo's own contacts
        assert (frozenset(("wrist", "torso")) in pairs) == touching
        assert (world.self_clearance_m() < 0.0) == touching


def test_bad_parameters_fail_with_the_parameter_name():
    with pytest.raises(ValueError, match="control_dt_s"):
        World(drawer(), control_dt_s=0.0015)
    with pytest.raises(ValueError, match=r"^obstacle half_size_m must be > 0 in every entry"):
        World(drawer(), obstacles=[Obstacle((0.0, 0.0, 0.0), (0.1, 0.0, 0.1))])


# ---------------------------------------------------------------------------- faults


def _pushed_open(world, seconds, push_n=15.0):
    """Push the drawer open by its handle for ``seconds`` with the arm held; its opening."""
    world.handle_push_n = push_n * np.asarray(world.mechanism.axis)
    holder = Holder(world)
    for _ in range(round(seconds / world.control_dt_s)):
        holder.tick()
    return world.truth().mechanism.q


def test_a_locked_mechanism_moves_neither_way_until_reset():
    free = dataclasses.replace(drawer(), latch=Latch(0.0), friction_n=0.0)
    world = World(free, noise=NO_NOISE)
    world.release_grasp()  # the drawer alone: pushed by its handle
    opened = _pushed_open(world, 0.3)
    assert opened > 0.01, "the premise: a free drawer moves under 15 N"
    world.lock_mechanism()
    assert _pushed_open(world, 0.3) == pytest.approx(opened, abs=2e-4)
    assert _pushed_open(world, 0.3, push_n=-15.0) == pytest.approx(opened, abs=2e-4)
    world.reset()
    world.release_grasp()
    assert _pushed_open(world, 0.3) == pytest.approx(opened, abs=1e-6)  # free again


def test_a_weakened_grasp_lets_go_at_its_new_force_until_reset():
    free = dataclasses.replace(drawer(), latch=Latch(0.0), friction_n=0.0)
    world = World(free, noise=NO_NOISE)
    _pushed_open(world, 0.5)  # the held hand holds the pushed drawer: the grasp carries 15 N
    assert world.grasp_held, "the 100 N grip holds 15 N"
    assert np.linalg.norm(world.grasp_wrench[:3]) > 12.0
    world.weaken_grasp(10.0)
    _pushed_open(world, 0.05)
    assert not world.grasp_held
    world.reset()
    _pushed_open(world, 0.5)
    assert world.grasp_held, "reset restores the grip"


def test_an_obstacle_is_furniture_the_base_sees_and_may_touch():
    wall = Obstacle((0.0, 0.45, 0.40), (0.60, 0.05, 0.40))  # 0.18 m beside the chassis' left
    plain, walled = (
        World(drawer(), noise=NO_NOISE),
        World(drawer(), noise=NO_NOISE, obstacles=[wall]),
    )
    np.testing.assert_allclose(walled.q_start, plain.q_start)  # beside the path: same stance
    assert not walled.collisions()
    seen = walled.measure().base_proximity
    assert len(seen.distance_m) > len(plain.measure().base_proximity.distance_m)
    beside = seen.direction_world[:, 1] < -0.9  # from the wall towards the robot: −y
    assert beside.any() and seen.distance_m[beside].min() > 0.1
    data = walled.data
    data.qpos[walled.robot.qpos_adr[1]] = 0.2  # the base driven sideways into the wall
    mujoco.mj_forward(walled.model, data)
    assert any("obstacle0" in pair for pair in walled.collisions())


# ---------------------------------------------------------------------------- set-up


def test_standing_side_is_in_front_of_the_device_or_by_the_hinge_of_a_lid():
    np.testing.assert_allclose(standing_side(drawer()), [-1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(standing_side(cupboard_door()), [-1.0, 0.0, 0.0], atol=1e-12)
    turned = dataclasses.replace(drawer(), axis=(-0.6, 0.0, 0.8), front_normal=(-0.6, 0.0, 0.8))
    np.testing.assert_allclose(standing_side(turned), [-1.0, 0.0, 0.0], atol=1e-12)
    lid = Revolute(
        hinge_axis=(0.0, 1.0, 0.0),
        hinge_point_m=(1.2, 0.0, 0.8),
        handle_radius_m=0.4,
        opening_range_rad=1.7,
        front_normal=(0.0, 0.0, 1.0),
        leaf_size_m=(0.02, 0.45, 0.6),
    )
    np.testing.assert_allclose(standing_side(lid), lid.handle_direction, atol=1e-12)
    sliding_lid = dataclasses.replace(drawer(), axis=(0.0, 0.0, 1.0), front_normal=None)
    with pytest.raises(PlacementError) as error:
        standing_side(sliding_lid)
    assert error.value.constraint == "approach"


def test_the_world_takes_the_approach_and_holds_the_stance_grasp():
    """The world poses the robot by the stance of its approach, and the grasp spring holds the
    stance's grasp frame: a start rolled by π (the bar in the fingers the other way up) is at
    rest in the spring, as a start along the handle frame is."""
    side_door = dataclasses.replace(cupboard_door(), handle_standoff_m=0.06)
    assert World(side_door, approach="side").stance.approach == "side"
    with pytest.raises(PlacementError) as error:
        World(cupboard_door(), approach="above")
    assert error.value.constraint == "approach"
    world = World(cupboard_door(), Placement(0.1, -0.1, 0.26), noise=NO_NOISE)
    np.testing.assert_allclose(world.stance.R_handle_grasp, np.diag([1.0, -1.0, -1.0]), atol=1e-9)
    hold(world, 0.3)
    truth = world.truth()
    assert truth.grasp_held
    assert np.linalg.norm(truth.wrench_world[3:]) < 0.3  # [N·m]; π off would release (15 N·m)
    assert np.linalg.norm(truth.wrench_world[:3]) < 3.0


def _model_bytes(model):
    """Every array of a compiled model, as bytes (equal for equal models)."""
    return {
        name: value.tobytes()
        for name in dir(model)
        if not name.startswith("_") and isinstance(value := getattr(model, name), np.ndarray)
    }


def test_a_remembered_world_is_the_one_built_afresh_and_its_own(monkeypatch):
    import pliant.sim.world as world_module

    placement = Placement(forward_m=0.03, lateral_m=-0.02, yaw_rad=0.05)
    first = World(drawer(), placement)
    found = []  # stance searches made from now on
    search = world_module.stance
    monkeypatch.setattr(world_module, "stance", lambda *args: found.append(args) or search(*args))
    again = World(drawer(), placement)
    assert not found  # the start and the model were remembered
    assert again.model is not first.model
    assert _model_bytes(again.model) == _model_bytes(first.model)
    assert again.q_start.tobytes() == first.q_start.tobytes()
    assert again.stance.R_handle_grasp.tobytes() == first.stance.R_handle_grasp.tobytes()
    # each world owns its model and start: editing one leaves the other and the next alone
    first.lock_mechanism()
    first.q_start[0] += 1.0
    assert again.model.jnt_range[again._joint].tobytes() == again._joint_range.tobytes()
    third = World(drawer(), placement)
    assert third.q_start.tobytes() == again.q_start.tobytes()
    # another placement is another start, searched for
    World(drawer(), Placement(forward_m=0.031, lateral_m=-0.02, yaw_rad=0.05))
    assert len(found) == 1
    world_module._MODELS.clear()
    world_module._STANCES.clear()
    fresh = World(drawer(), placement)
    assert _model_bytes(fresh.model) == _model_bytes(again.model)
    assert fresh.q_start.tobytes() == again.q_start.tobytes()


SLIDING_LID = dataclasses.replace(  # its front faces up and it has no hinge: nowhere to stand
    drawer(), axis=(0.0, 0.0, 1.0), front_normal=None, handle_position_m=(0.765, 0.0, 0.85)
)


@pytest.mark.parametrize(
    ("mech", "placement"),
    [
        (drawer(), Placement(0.05, 0.02, -0.1)),
        (drawer(), Placement(forward_m=-0.3, lateral_m=-0.3)),
        (SLIDING_LID, None),
    ],
)
def test_start_failure_is_what_building_the_world_raises_or_none(mech, placement):
    failure = start_failure(mech, placement)
    try:
        World(mech, placement)
    except PlacementError as error:
        assert failure is not None
        assert (failure.constraint, failure.message) == (error.constraint, error.message)
    else:
        assert failure is None
