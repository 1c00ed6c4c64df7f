"""Tests of the robot's contact ground truth: subtree, RobotContacts.contacts, self_clearance_m."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pliant.sim.contacts import SELF_CLEARANCE_CAP_M, RobotContacts, subtree
from pliant.sim.robot import (
    BASE_BODY,
    FLOOR_GEOM,
    Q_READY,
    UPPER_ARM_BODY,
    RobotIndices,
    load_robot_spec,
    robot_model,
)

N_BASE = 3
ARM_GEOMS = ("upper_arm", "elbow", "forearm", "wrist", "ft_body", "palm", "finger_left")
ARM_GEOMS += ("finger_right",)
BODY_GEOMS = ("chassis", "column", "torso")
# forearm swung in, the wrist on the torso (lift at 0)
FOLDED = np.array([0.0, -0.8, 1.0, -1.5, 2.4, 0.0, 0.0, 0.0])
STRETCHED = np.zeros(8)  # the arm straight forward at shoulder height: far from the body


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return robot_model()


def _at(model: mujoco.MjModel, q_manipulator: np.ndarray) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[RobotIndices.from_model(model).qpos_adr[N_BASE:]] = q_manipulator
    mujoco.mj_forward(model, data)
    return data


def _names(model, bodies):
    return {model.body(b).name for b in bodies}


# ---------------------------------------------------------------------------- subtree


def test_subtree_is_the_body_and_everything_below_it(model):
    assert _names(model, subtree(model, model.body(BASE_BODY).id)) == {
        "base",
        "torso",
        *(f"link{i}" for i in range(1, 8)),
        "gripper",
    }
    assert _names(model, subtree(model, model.body(UPPER_ARM_BODY).id)) == {
        *(f"link{i}" for i in range(3, 8)),
        "gripper",
    }
    assert _names(model, subtree(model, model.body("gripper").id)) == {"gripper"}
    assert subtree(model, 0) == frozenset(range(model.nbody))  # the world holds everything


def test_the_robot_bodies_leave_out_furniture_added_to_the_scene():
    spec = load_robot_spec()
    cupboard = spec.worldbody.add_body(name="cupboard", pos=[1.0, 0.0, 0.5])
    cupboard.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1])
    model = spec.compile()
    contacts = RobotContacts(model)
    assert model.body("cupboard").id not in contacts.robot_bodies
    assert 0 not in contacts.robot_bodies  # the world body (floor) is not the robot
    assert len(contacts.robot_bodies) == 10


# ---------------------------------------------------------------------------- contacts


def test_a_free_posture_touches_nothing(model):
    contacts = RobotContacts(model)
    for q in (STRETCHED, Q_READY):
        data = _at(model, q)
        assert contacts.contacts(data) == ()
        assert contacts.contacts(data, itself=True) == ()


def test_the_robot_touching_itself_is_reported_either_way(model):
    data = _at(model, FOLDED)
    contacts = RobotContacts(model)
    pairs = {frozenset(pair) for pair in contacts.contacts(data)}
    assert frozenset(("wrist", "torso")) in pairs
    assert {frozenset(pair) for pair in contacts.contacts(data, itself=True)} == pairs
    assert all(isinstance(a, str) and isinstance(b, str) for a, b in contacts.contacts(data))


def test_touching_the_world_is_a_contact_but_not_a_self_contact():
    """The stretched arm in a cupboard and the hanging hand on the floor: reported by
    contacts(), left out by contacts(itself=True); a box lying on the floor is not the robot's."""
    spec = load_robot_spec()
    spec.worldbody.add_geom(
        name="cupboard",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.1, 0.3, 0.3],
        pos=[0.95, -0.12, 1.05],
    )
    box = spec.worldbody.add_body(name="box", pos=[-1.0, 1.0, 0.05])
    box.add_freejoint()
    box.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.051])
    model = spec.compile()
    contacts = RobotContacts(model)
    data = _at(model, STRETCHED)
    assert any(model.geom(g).name == "box" for c in data.contact[: data.ncon] for g in c.geom)
    pairs = {frozenset(pair) for pair in contacts.contacts(data)}
    assert frozenset(("finger_left", "cupboard")) in pairs
    assert all("box" not in pair for pair in pairs)
    assert contacts.contacts(data, itself=False) and contacts.contacts(data, itself=True) == ()
    lowered = STRETCHED.copy()
    lowered[:2] = (-0.40, -1.0)  # the torso down, the arm pitched down: the fingers on the floor
    data = _at(model, lowered)
    floor_pairs = [pair for pair in contacts.contacts(data) if FLOOR_GEOM in pair]
    assert floor_pairs
    assert all(FLOOR_GEOM not in pair for pair in contacts.contacts(data, itself=True))


# ---------------------------------------------------------------------------- self clearance


def _brute_force_clearance(model, data):
    """min over (arm geom, chassis / column / torso) of the MuJoCo distance, and its pair."""
    best = (np.inf, None)
    for a in ARM_GEOMS:
        for b in BODY_GEOMS:
            distance = mujoco.mj_geomDistance(
                model, data, model.geom(a).id, model.geom(b).id, 1.0, None
            )
            best = min(best, (distance, b))
    return best


def test_self_clearance_is_capped_far_from_the_body(model):
    data = _at(model, STRETCHED)
    assert _brute_force_clearance(model, data)[0] > SELF_CLEARANCE_CAP_M  # the premise
    assert RobotContacts(model).self_clearance_m(data) == SELF_CLEARANCE_CAP_M
    assert SELF_CLEARANCE_CAP_M == 0.10


def test_self_clearance_is_negative_when_the_arm_touches_the_body(model):
    data = _at(model, FOLDED)
    assert RobotContacts(model).self_clearance_m(data) < 0.0
    clear = FOLDED.copy()
    clear[4] = 1.5  # the elbow less flexed: the hand stays in front of the torso
    assert 0.0 < RobotContacts(model).self_clearance_m(_at(model, clear)) <= SELF_CLEARANCE_CAP_M


def test_self_clearance_is_the_nearest_arm_to_body_distance(model):
    """Random lift and arm postures: below the cap and apart, the clearance is the smallest
    distance from any arm geom (upper arm to fingers) to the chassis, column or torso."""
    robot = RobotIndices.from_model(model)
    contacts = RobotContacts(model)
    rng = np.random.default_rng(5)
    data = mujoco.MjData(model)
    nearest = set()
    checked = 0
    for _ in range(1500):
        data.qpos[robot.qpos_adr[N_BASE:]] = rng.uniform(
            robot.q_lower[N_BASE:], robot.q_upper[N_BASE:]
        )
        mujoco.mj_forward(model, data)
        clearance = contacts.self_clearance_m(data)
        expected, which = _brute_force_clearance(model, data)
        if expected >= 0.0:  # (in penetration MuJoCo's depth depends on the query's bound)
            assert clearance == pytest.approx(min(expected, SELF_CLEARANCE_CAP_M), abs=1e-12)
            if expected < SELF_CLEARANCE_CAP_M:
                nearest.add(which)
                checked += 1
        else:
            assert clearance < 0.0
    assert checked > 100
    assert {"chassis", "torso"} <= nearest


def test_self_clearance_counts_the_lift_column(model):
    """The torso raised 0.17 m, the hand folded back low under it: the fingers 4 mm from the
    exposed column, nearer than to anything else of the body."""
    q = np.array([0.174, -1.52, 0.127, -1.845, 0.116, -1.736, -1.075, 0.145])
    data = _at(model, q)
    expected, which = _brute_force_clearance(model, data)
    assert which == "column" and 0.0 < expected < 0.01  # the premise
    assert RobotContacts(model).self_clearance_m(data) == pytest.approx(expected, abs=1e-12)


def _arm_in_a_cupboard():
    """The stretched arm in a cupboard (a world geom), and a box standing clear of the robot."""
    spec = load_robot_spec()
    cupboard = spec.worldbody.add_body(name="cupboard_body")
    cupboard.add_geom(
        name="cupboard",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.1, 0.3, 0.3],
        pos=[0.95, -0.12, 1.05],
    )
    box = spec.worldbody.add_body(name="box_body", pos=[2.0, 0.0, 0.5])
    box.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1])
    model = spec.compile()
    return model, RobotContacts(model), _at(model, STRETCHED)


def test_contacts_with_ignored_bodies_are_left_out():
    model, contacts, data = _arm_in_a_cupboard()
    cupboard = frozenset({model.body("cupboard_body").id})
    assert any("cupboard" in pair for pair in contacts.contacts(data))
    assert all("cupboard" not in pair for pair in contacts.contacts(data, ignored=cupboard))


def test_clearance_to_bodies_is_their_nearest_robot_distance_capped():
    model, contacts, data = _arm_in_a_cupboard()
    cupboard = frozenset({model.body("cupboard_body").id})
    box = frozenset({model.body("box_body").id})
    assert contacts.clearance_m(data, cupboard, 0.05) < 0.0  # the fingers inside it
    robot = [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] in contacts.robot_bodies and model.geom_contype[g]
    ]
    nearest = min(
        mujoco.mj_geomDistance(model, data, g, model.geom("box").id, 5.0, None) for g in robot
    )
    assert contacts.clearance_m(data, box, 5.0) == pytest.approx(nearest, abs=1e-12)
    assert contacts.clearance_m(data, box, 0.05) == 0.05  # beyond the cap
