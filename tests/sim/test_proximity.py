"""The simulated proximity sensing (``pliant/sim/proximity.py``) as the controller reads it
through ``World.measure()``: the furniture near the base and near the arm."""

import math

import mujoco
import numpy as np
import pytest

from pliant.control.limits import (
    ArmProximity,
    BaseProximity,
    arm_obstacle_distances,
    base_obstacle_distances,
)
from pliant.sim.kinematics import BoundingSpheres, MujocoKinematics
from pliant.sim.mechanisms import drawer
from pliant.sim.proximity import (
    ARM_PROXIMITY_LINKS,
    ARM_PROXIMITY_RANGE_M,
    FOOTPRINT_PREFIX,
    PROXIMITY_OUTLINE,
    PROXIMITY_PERIOD_S,
    PROXIMITY_RANGE_M,
)
from pliant.sim.robot import GRASP_SITE, JOINTS, N_BASE, robot_model
from pliant.sim.sensors import ForceTorqueNoise
from pliant.sim.world import World

NO_NOISE = ForceTorqueNoise(0.0, 0.0, 0.0, 0.0)

# ---------------------------------------------------------------------------- base proximity

CHASSIS_FRONT = (0.20, 0.22)  # the chassis' front ahead of the base centre, half width [m]
PLINTH_FRONT_X = 0.82  # the drawer preset's plinth: from the floor up to its carcass, front x [m]


def _scan(world, x, y, yaw):
    """The base moved to (x, y, yaw), lift and arm as at the start, and a fresh scan (the
    reading is held for PROXIMITY_PERIOD_S): what measure() reports of the furniture."""
    q = world.q_start.copy()
    q[:N_BASE] = (x, y, yaw)
    world.data.qpos[world.robot.qpos_adr] = q
    mujoco.mj_forward(world.model, world.data)
    world.data.time += PROXIMITY_PERIOD_S
    return q, world.measure().base_proximity


def _footprint_radius(world):
    """The radius of the footprint points (small spheres at the outline's corners and edges)."""
    points = [
        g for g in range(world.model.ngeom) if world.model.geom(g).name.startswith(FOOTPRINT_PREFIX)
    ]
    assert points
    return float(world.model.geom_size[points[0]][0])


def _world_x(q, point_base):
    c, s = math.cos(q[2]), math.sin(q[2])
    return q[0] + c * point_base[:, 0] - s * point_base[:, 1]


@pytest.fixture(scope="module")
def drawer_world():
    return World(drawer(), noise=NO_NOISE)


@pytest.mark.parametrize(
    ("y", "yaw", "corner_y"), [(0.0, 0.0, None), (0.05, 0.3, -0.22), (-0.03, -0.3, 0.22)]
)
def test_base_proximity_reports_the_plinth_ahead_of_the_chassis(drawer_world, y, yaw, corner_y):
    """The chassis' front 22 cm (straight) or less (turned: its front corner leads) before the
    plinth under the drawer: the nearest reading is at that distance (less the footprint
    point's radius), seen from the chassis' leading point, from the obstacle towards the robot
    along −x."""
    world = drawer_world
    q, proximity = _scan(world, 0.40, y, yaw)
    assert isinstance(proximity, BaseProximity)
    r = _footprint_radius(world)
    lx, ly = CHASSIS_FRONT
    lead = lx if corner_y is None else lx * math.cos(yaw) - corner_y * math.sin(yaw)
    nearest = int(np.argmin(proximity.distance_m))
    assert proximity.distance_m[nearest] == pytest.approx(
        PLINTH_FRONT_X - 0.40 - lead - r, abs=1e-9
    )
    np.testing.assert_allclose(proximity.direction_world[nearest], [-1.0, 0.0], atol=1e-9)
    point = proximity.point_base_m[nearest]
    if corner_y is None:
        assert point[0] == pytest.approx(lx + r, abs=1e-9) and abs(point[1]) <= ly + 1e-9
    else:
        assert np.linalg.norm(point - [lx, corner_y]) <= r + 1e-9  # at the leading corner
    # the outline's own nearest point is there too, at the outline's distance
    assert np.any(np.isclose(proximity.distance_m, PLINTH_FRONT_X - 0.40 - lead, atol=1e-9))
    # every reading facing the plinth's front: its point lies its distance before that front
    facing = np.isclose(proximity.direction_world[:, 0], -1.0, atol=1e-9)
    assert facing.sum() >= 1
    ends = _world_x(q, proximity.point_base_m[facing]) + proximity.distance_m[facing]
    np.testing.assert_allclose(ends, PLINTH_FRONT_X, atol=1e-9)
    assert np.all(proximity.distance_m < PROXIMITY_RANGE_M)
    np.testing.assert_allclose(np.linalg.norm(proximity.direction_world, axis=1), 1.0, atol=1e-12)


def test_base_proximity_is_empty_out_of_range_and_negative_in_contact(drawer_world):
    world = drawer_world
    _, far = _scan(world, 0.40 - PROXIMITY_RANGE_M, 0.0, 0.0)  # 0.47 m off: nothing in range
    assert far.distance_m.shape == (0,) and far.point_base_m.shape == (0, 2)
    assert far.direction_world.shape == (0, 2)
    _, near = _scan(world, 0.65, 0.0, 0.0)  # 3 cm into the plinth
    assert near.distance_m.min() == pytest.approx(-0.03 - _footprint_radius(world), abs=1e-9)
    inside = near.distance_m < 0.0
    np.testing.assert_allclose(
        near.direction_world[inside], [[-1.0, 0.0]] * inside.sum(), atol=1e-9
    )


def test_base_proximity_is_held_between_scans(drawer_world):
    """The range sensor scans every PROXIMITY_PERIOD_S: in between, measure() repeats the last
    scan, even though the base moved."""
    world = drawer_world
    _, first = _scan(world, 0.40, 0.0, 0.0)
    q = world.q_start.copy()
    q[:N_BASE] = (0.45, 0.0, 0.0)
    world.data.qpos[world.robot.qpos_adr] = q
    mujoco.mj_forward(world.model, world.data)
    world.data.time += 0.5 * PROXIMITY_PERIOD_S
    held = world.measure().base_proximity
    np.testing.assert_array_equal(held.distance_m, first.distance_m)
    world.data.time += 0.5 * PROXIMITY_PERIOD_S
    fresh = world.measure().base_proximity
    assert fresh.distance_m.min() == pytest.approx(first.distance_m.min() - 0.05, abs=1e-9)


def test_base_proximity_rows_predict_how_the_world_distance_changes(drawer_world):
    """base_obstacle_distances of the world's reading: J q̇ dt is the change of the reported
    distance when the base moves by q̇ dt (x, y and a turn)."""
    world = drawer_world
    q, proximity = _scan(world, 0.40, 0.05, 0.3)
    rows = base_obstacle_distances(proximity, q)
    assert rows.J.shape == (len(proximity.distance_m), len(q))
    np.testing.assert_array_equal(rows.J[:, N_BASE:], 0.0)  # lift and arm do not move the base
    for step in ([1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 1e-4], [-5e-5, 3e-5, -1e-4]):
        _, moved = _scan(world, *(q[:N_BASE] + step))
        change = moved.distance_m - rows.distance_m
        # (to first order: a corner facing a carcass edge, not a face, curves by ~1e-8 here)
        np.testing.assert_allclose(change, rows.J[:, :N_BASE] @ step, atol=1e-7)


# ---------------------------------------------------------------------------- arm proximity


def _arm_scan(world, q):
    world.data.qpos[world.robot.qpos_adr] = q
    mujoco.mj_forward(world.model, world.data)
    world.data.time += PROXIMITY_PERIOD_S
    return world.measure().arm_proximity


def test_arm_proximity_reports_the_carcass_near_the_wrist_and_predicts_its_rate(drawer_world):
    """The robot 10 cm nearer the drawer, its arm as at the start: the wrist within range of
    the carcass front; the reading's rate through the robot model's point Jacobian (what the
    controller computes) matches how the world's readings change."""
    world = drawer_world
    q = world.q_start.copy()
    q[0] += 0.10
    proximity = _arm_scan(world, q)
    assert isinstance(proximity, ArmProximity)
    assert len(proximity.distance_m) > 0
    assert np.all(proximity.distance_m < ARM_PROXIMITY_RANGE_M)
    assert set(proximity.link) <= {"link2", "link3", "link4", "link5", "link6"}  # arm to wrist
    np.testing.assert_allclose(np.linalg.norm(proximity.direction_world, axis=1), 1.0, atol=1e-12)
    kinematics = MujocoKinematics(robot_model(), GRASP_SITE, JOINTS)
    rows = arm_obstacle_distances(proximity, kinematics, q)
    for joint in (N_BASE, N_BASE + 2, N_BASE + 4):  # the lift, the upper-arm roll, the forearm roll
        step = np.zeros(len(q))
        step[joint] = 1e-5
        moved = _arm_scan(world, q + step)
        assert moved.link == proximity.link
        np.testing.assert_allclose(
            moved.distance_m - proximity.distance_m, rows.J @ step, atol=1e-8
        )


def test_arm_proximity_leaves_the_hand_and_the_moving_part_out(drawer_world):
    """At the start the hand holds the drawer's bar, centimetres from its front: no reading."""
    proximity = _arm_scan(drawer_world, drawer_world.q_start)
    assert len(proximity.distance_m) == 0
    assert proximity.p_world_m.shape == (0, 3) and proximity.direction_world.shape == (0, 3)


# ---------------------------------------------------------------------------- broad phase


@pytest.mark.parametrize("distance_m", [ARM_PROXIMITY_RANGE_M, PROXIMITY_RANGE_M])
def test_the_scans_leave_out_only_pairs_out_of_range(drawer_world, distance_m):
    """The scans measure only the pairs their bounding-sphere test gives: at random base poses
    and postures near the drawer, no robot geom the sensing watches (outline, footprint
    points, arm links) comes within range of a furniture geom without the test giving it."""
    model, data = drawer_world.model, drawer_world.data
    names = drawer_world.names
    furniture = [
        g
        for g in range(model.ngeom)
        if model.body(model.geom_bodyid[g]).name in (names.static_body, names.moving_body)
    ]
    watched = [model.geom(name).id for name in (*PROXIMITY_OUTLINE, *ARM_PROXIMITY_LINKS)]
    watched += [g for g in range(model.ngeom) if model.geom(g).name.startswith(FOOTPRINT_PREFIX)]
    pairs = [(a, b) for a in watched for b in furniture]
    spheres = BoundingSpheres(model, pairs)
    rng = np.random.default_rng(5)
    fromto = np.empty(6)
    given = in_range = 0
    for _ in range(200):
        q = drawer_world.q_start.copy()
        q[:N_BASE] += rng.uniform([-0.3, -0.3, -0.5], [0.3, 0.3, 0.5])
        q[N_BASE:] += rng.uniform(-0.3, 0.3, q.size - N_BASE)
        data.qpos[drawer_world.robot.qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        near = set(spheres.within(data, distance_m))
        for index, (a, b) in enumerate(pairs):
            if mujoco.mj_geomDistance(model, data, a, b, distance_m, fromto) < distance_m:
                assert index in near, (model.geom(a).name, model.geom(b).name)
                in_range += 1
        given += len(near)
    drawer_world.reset()
    assert 0 < in_range <= given < 200 * len(pairs)
