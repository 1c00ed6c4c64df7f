"""The robot model: structure, limits, stability, F/T sensor convention, collisions."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.sim.robot import (
    ARM_JOINTS,
    BASE_ACTUATORS,
    BASE_BODY,
    BASE_JOINTS,
    FT_SITE,
    GRASP_SITE,
    GRIPPER_BODY,
    JOINTS,
    LIFT_JOINT,
    MANIPULATOR_ACTUATORS,
    MANIPULATOR_JOINTS,
    Q_READY,
    ROBOT_XML,
    SELF_COLLISION_PAIRS,
    RobotIndices,
    load_robot_spec,
    robot_model,
)

N_BASE = 3
LIFT = 3  # index of the lift in q
ARM = slice(4, 11)  # the arm joints in q
STRETCHED = np.zeros(8)  # lift at 0, arm straight forward at shoulder height


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return robot_model()


@pytest.fixture(scope="module")
def idx(model: mujoco.MjModel) -> RobotIndices:
    return RobotIndices.from_model(model)


def _at(model: mujoco.MjModel, q_manipulator: np.ndarray) -> mujoco.MjData:
    """Data with the base at the origin and lift and arm at ``q_manipulator`` (8,), after
    mj_forward."""
    data = mujoco.MjData(model)
    data.qpos[RobotIndices.from_model(model).qpos_adr[N_BASE:]] = q_manipulator
    mujoco.mj_forward(model, data)
    return data


def _contact_pairs(model: mujoco.MjModel, data: mujoco.MjData) -> set[frozenset[str]]:
    return {
        frozenset((model.geom(c.geom1).name, model.geom(c.geom2).name))
        for c in data.contact[: data.ncon]
    }


# --- structure -------------------------------------------------------------------------------


def test_scene_compiles_with_the_documented_names_and_options(model: mujoco.MjModel) -> None:
    assert (model.nq, model.nv, model.nu) == (11, 11, 11)
    assert [model.joint(i).name for i in range(model.njnt)] == list(JOINTS)
    assert JOINTS == (*BASE_JOINTS, LIFT_JOINT, *ARM_JOINTS)
    assert MANIPULATOR_JOINTS == (LIFT_JOINT, *ARM_JOINTS)
    assert [model.actuator(i).name for i in range(model.nu)] == [
        *BASE_ACTUATORS,
        *MANIPULATOR_ACTUATORS,
    ]
    lift = model.joint(LIFT_JOINT)
    assert lift.type[0] == mujoco.mjtJoint.mjJNT_SLIDE
    np.testing.assert_array_equal(lift.axis, [0.0, 0.0, 1.0])
    assert model.body(lift.bodyid[0]).name == "torso"
    assert model.opt.timestep == pytest.approx(0.001)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert (
        model.site(GRASP_SITE).bodyid == model.site(FT_SITE).bodyid == model.body(GRIPPER_BODY).id
    )
    assert model.body(GRIPPER_BODY).parentid == model.body("link7").id


def test_spec_takes_mechanisms_and_indices_follow(idx: RobotIndices) -> None:
    spec = load_robot_spec()
    drawer = spec.worldbody.add_body(name="drawer", pos=[0.8, 0, 0.8])
    drawer.add_joint(name="slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    drawer.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1])
    model = spec.compile()
    assert model.nq == 12
    moved = RobotIndices.from_model(model)
    np.testing.assert_array_equal(moved.qpos_adr, idx.qpos_adr)
    np.testing.assert_array_equal(moved.q_upper, idx.q_upper)


def test_indices_hold_when_other_joints_come_first() -> None:
    xml = f"""<mujoco>
      <worldbody><body name="box" pos="2 0 0.5"><freejoint/><geom size="0.1"/></body></worldbody>
      <include file="{ROBOT_XML}"/>
    </mujoco>"""
    model = mujoco.MjSpec.from_string(xml).compile()
    idx = RobotIndices.from_model(model)
    np.testing.assert_array_equal(idx.qpos_adr, np.arange(7, 18))  # after the free joint's 7
    np.testing.assert_array_equal(idx.dof_adr, np.arange(6, 17))  # ... and its 6 dofs
    np.testing.assert_array_equal(idx.manipulator_actuator_ids, np.arange(3, 11))
    assert model.sensor("ft_torque").adr[0] == idx.ft_torque_adr
    with pytest.raises(ValueError, match="read-only"):
        idx.qpos_adr[0] = 0


def test_missing_robot_raises_parameter_error() -> None:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(ParameterError, match="base_x"):
        RobotIndices.from_model(model)


def test_masses_are_human_scale(model: mujoco.MjModel) -> None:
    mass = {model.body(i).name: model.body_mass[i] for i in range(model.nbody)}
    assert mass["base"] == pytest.approx(60)
    assert mass["torso"] == pytest.approx(12)  # carried by the lift
    assert mass["link3"] == pytest.approx(2.0)  # upper arm
    assert mass["link5"] == pytest.approx(1.5)  # forearm
    assert mass["gripper"] == pytest.approx(0.8)  # sensor, palm and fingers
    assert model.body_subtreemass[model.body("link1").id] == pytest.approx(7.65)


# --- limits ----------------------------------------------------------------------------------


def test_joint_ranges_are_sane(model: mujoco.MjModel, idx: RobotIndices) -> None:
    assert np.all(np.isinf(idx.q_lower[:3])) and np.all(np.isinf(idx.q_upper[:3]))
    lower, upper = idx.q_lower[N_BASE:], idx.q_upper[N_BASE:]
    assert np.all(lower < upper)
    assert np.all(upper - lower < 2 * np.pi)  # no full circles
    assert (lower[0], upper[0]) == (-0.55, 0.25)  # lift [m]
    assert (lower[4], upper[4]) == (0.0, 2.4)  # elbow: straight to well bent
    assert (lower[6], upper[6]) == (-2.0, 2.0)  # wrist yaw, widened
    assert (lower[7], upper[7]) == (-2.0, 2.0)  # wrist pitch, widened
    for name in (*BASE_JOINTS, LIFT_JOINT):
        assert model.joint(name).damping[0] > 0
    assert model.dof_armature[idx.dof_adr[LIFT]] > 0  # the lift's screw
    arm_dofs = idx.dof_adr[ARM]
    assert np.all(np.diff(model.dof_armature[arm_dofs]) <= 0)  # heavier drives near the shoulder
    assert np.all(model.dof_armature[arm_dofs] > 0) and np.all(model.dof_damping[arm_dofs] > 0)


def test_actuator_limits(idx: RobotIndices) -> None:
    np.testing.assert_array_equal(idx.manipulator_force_limit, [600, 80, 80, 60, 50, 15, 15, 15])
    np.testing.assert_array_equal(idx.base_velocity_limit, [0.5, 0.5, 1.0])


def test_ready_posture_is_comfortable(model: mujoco.MjModel, idx: RobotIndices) -> None:
    assert Q_READY.shape == (len(MANIPULATOR_JOINTS),)
    assert Q_READY[0] == 0.0  # the lift at its zero
    margin = np.minimum(Q_READY - idx.q_lower[N_BASE:], idx.q_upper[N_BASE:] - Q_READY)
    assert margin[1:].min() >= 0.3  # the arm joints [rad]
    assert margin[0] > 0.1  # the lift [m]
    data = _at(model, Q_READY)
    np.testing.assert_allclose(data.site_xpos[idx.grasp_site_id], [0.68, 0.0, 0.90], atol=2e-3)
    R = data.site_xmat[idx.grasp_site_id].reshape(3, 3)
    np.testing.assert_allclose(R, np.eye(3), atol=2e-3)  # approach +x, bar axis vertical
    elbow, shoulder = data.xpos[model.body("link4").id], data.xpos[model.body("link1").id]
    assert elbow[2] < shoulder[2] - 0.2  # elbow down
    assert data.ncon == 0
    gravity_torque = data.qfrc_bias[idx.dof_adr[N_BASE:]]
    assert np.all(np.abs(gravity_torque) < 0.5 * idx.manipulator_force_limit)
    # the lift carries torso and arm
    torso_and_arm = model.body_subtreemass[model.body("torso").id]
    assert gravity_torque[0] == pytest.approx(torso_and_arm * 9.81, rel=1e-6)


@pytest.mark.parametrize(("lift", "height"), [(-0.55, 0.50), (0.0, 1.05), (0.25, 1.30)])
def test_the_lift_moves_the_shoulder_over_its_documented_heights(
    model: mujoco.MjModel, lift: float, height: float
) -> None:
    q = Q_READY.copy()
    q[0] = lift
    data = _at(model, q)
    at_zero = _at(model, Q_READY)
    shoulder = data.xpos[model.body("link1").id]
    assert shoulder[2] == pytest.approx(height, abs=1e-9)
    np.testing.assert_allclose(shoulder[:2], [0.18, -0.12], atol=1e-12)
    # the whole arm rides on it: the hand moves by the same height, nothing else changes
    grasp = model.site(GRASP_SITE).id
    np.testing.assert_allclose(
        data.site_xpos[grasp] - at_zero.site_xpos[grasp], [0.0, 0.0, lift], atol=1e-12
    )
    np.testing.assert_allclose(data.site_xmat[grasp], at_zero.site_xmat[grasp], atol=1e-12)


def test_the_column_stays_on_the_base_below_the_torso_top_at_every_lift(
    model: mujoco.MjModel, idx: RobotIndices
) -> None:
    column, torso = model.geom("column"), model.geom("torso")
    assert model.body(column.bodyid[0]).name == BASE_BODY
    assert model.body(torso.bodyid[0]).name == "torso"
    for lift in (idx.q_lower[LIFT], 0.0, idx.q_upper[LIFT]):
        data = _at(model, np.r_[lift, STRETCHED[1:]])  # (the ready elbow meets the chassis low)
        column_top = data.geom_xpos[column.id][2] + column.size[2]
        torso_bottom = data.geom_xpos[torso.id][2] - torso.size[2]
        torso_top = data.geom_xpos[torso.id][2] + torso.size[2]
        assert column_top == pytest.approx(0.65)  # fixed on the base
        assert torso_bottom == pytest.approx(0.58 + lift)
        assert column_top <= torso_top + 1e-9  # the column never pokes out above the torso
        assert torso_bottom > 0.02  # nor does the torso reach the floor
        assert data.ncon == 0  # the torso sinks into the chassis, its parent's: no contact


def test_self_collision_pairs_name_colliding_geoms_that_are_apart_at_ready(
    model: mujoco.MjModel,
) -> None:
    data = _at(model, Q_READY)
    assert len(set(SELF_COLLISION_PAIRS)) == len(SELF_COLLISION_PAIRS)
    for a, b in SELF_COLLISION_PAIRS:
        ga, gb = model.geom(a), model.geom(b)  # KeyError for a name the model lacks
        assert ga.contype[0] and gb.contype[0]
        assert ga.bodyid[0] != gb.bodyid[0]
        assert model.body_parentid[ga.bodyid[0]] != gb.bodyid[0]  # never a link and its parent
        assert mujoco.mj_geomDistance(model, data, ga.id, gb.id, 1.0, None) > 0.0
    assert ("forearm", "column") in SELF_COLLISION_PAIRS


# --- dynamics --------------------------------------------------------------------------------


@pytest.mark.parametrize("q_arm", [STRETCHED, Q_READY], ids=["stretched", "ready"])
def test_passive_arm_falls_and_settles(model: mujoco.MjModel, q_arm: np.ndarray) -> None:
    data = _at(model, q_arm)
    # The lift motor carries the torso's and arm's weight (a limp lift would drop the torso and
    # throw the arm); the arm has zero torque, the base servos zero velocity.
    lift_motor = RobotIndices.from_model(model).manipulator_actuator_ids[0]
    data.ctrl[lift_motor] = model.body_subtreemass[model.body("torso").id] * 9.81
    peak_speed = 0.0
    for _ in range(10_000):  # 10 s
        mujoco.mj_step(model, data)
        peak_speed = max(peak_speed, float(np.abs(data.qvel).max()))
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert peak_speed < 10.0
    assert np.abs(data.qvel).max() < 0.05  # settled
    assert np.abs(data.qpos[:3]).max() < 0.01  # the base held its place


@pytest.mark.parametrize("q_arm", [STRETCHED, Q_READY], ids=["stretched", "ready"])
def test_gravity_compensation_holds_the_posture(
    model: mujoco.MjModel, idx: RobotIndices, q_arm: np.ndarray
) -> None:
    data = _at(model, q_arm)
    q0 = data.qpos.copy()
    # at rest: gravity only, the lift's weight included
    data.ctrl[idx.manipulator_actuator_ids] = data.qfrc_bias[idx.dof_adr[N_BASE:]]
    for _ in range(3000):
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.qpos, q0, atol=1e-6)


def test_base_servos_track_velocity_commands(model: mujoco.MjModel, idx: RobotIndices) -> None:
    data = _at(model, Q_READY)
    data.ctrl[idx.base_actuator_ids] = idx.base_velocity_limit * [1, -1, 1]
    for _ in range(1000):
        data.ctrl[idx.manipulator_actuator_ids] = data.qfrc_bias[idx.dof_adr[N_BASE:]]
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.qvel[idx.dof_adr[:3]], [0.5, -0.5, 1.0], rtol=0.02)


def test_base_servos_hold_their_command_under_a_steady_load(
    model: mujoco.MjModel, idx: RobotIndices
) -> None:
    # An arm pushing a latch loads the base: 50 N back along x and 30 N m about z, while the
    # base is commanded forward at 2 cm/s. It must keep to the integrated command (no slip).
    data = _at(model, Q_READY)
    base = model.body(BASE_BODY).id
    data.ctrl[idx.base_actuator_ids] = (0.02, 0.0, 0.0)
    for _ in range(3000):
        data.ctrl[idx.manipulator_actuator_ids] = data.qfrc_bias[idx.dof_adr[N_BASE:]]
        data.xfrc_applied[base] = (-50.0, 0.0, 0.0, 0.0, 0.0, 30.0)
        mujoco.mj_step(model, data)
    x, y, yaw = data.qpos[idx.qpos_adr[:3]]
    # 3 s at 2 cm/s, less a constant lag (kv u + load) / kp = 3 mm; a slipping servo
    # (force = kv (u - v)) would lose 50 N / kv = 1 cm/s, 3 cm here.
    assert x == pytest.approx(0.06, abs=4e-3)
    np.testing.assert_allclose(data.qvel[idx.dof_adr[:3]], (0.02, 0.0, 0.0), atol=2e-4)
    assert abs(y) < 1e-3
    assert abs(yaw) < 3e-3


# --- F/T sensor ------------------------------------------------------------------------------


@pytest.mark.parametrize("external", [False, True], ids=["gravity", "gravity+applied"])
def test_ft_sensor_reads_the_arm_on_gripper_wrench(
    model: mujoco.MjModel, idx: RobotIndices, external: bool
) -> None:
    """Measured convention: reading = wrench of link7 on the gripper, site frame, about site.

    The arm is held static (``qfrc_applied`` cancels gravity and the applied wrench, so
    ``qacc = 0``); the gripper's equilibrium then fixes the arm-side wrench.
    """
    data = _at(model, Q_READY)
    g = idx.gripper_body_id
    force = np.array([3.0, -2.0, 5.0]) if external else np.zeros(3)  # world, at the gripper CoM
    torque = np.array([0.4, 0.1, -0.3]) if external else np.zeros(3)
    data.xfrc_applied[g] = np.concatenate([force, torque])
    generalized = np.zeros(model.nv)
    mujoco.mj_applyFT(model, data, force, torque, data.xipos[g], g, generalized)
    data.qfrc_applied[:] = data.qfrc_bias - generalized
    mujoco.mj_forward(model, data)
    assert np.abs(data.qacc).max() < 1e-9

    # Wrench of the tool side (gravity + applied) about the sensor origin, world frame.
    p_sensor = data.site_xpos[idx.ft_site_id]
    R_world_sensor = data.site_xmat[idx.ft_site_id].reshape(3, 3)
    f_tool = model.body_mass[g] * model.opt.gravity + force
    m_tool = np.cross(data.xipos[g] - p_sensor, f_tool) + torque
    f_read = data.sensordata[idx.ft_force_adr : idx.ft_force_adr + 3]
    m_read = data.sensordata[idx.ft_torque_adr : idx.ft_torque_adr + 3]
    np.testing.assert_allclose(f_read, -R_world_sensor.T @ f_tool, atol=1e-9)
    np.testing.assert_allclose(m_read, -R_world_sensor.T @ m_tool, atol=1e-9)
    if not external:  # hanging gripper: the arm holds it up along world +z
        np.testing.assert_allclose(R_world_sensor @ f_read, [0, 0, 0.8 * 9.81], atol=1e-9)


# --- collisions ------------------------------------------------------------------------------


def test_geom_classes_separate_visual_and_collision(model: mujoco.MjModel) -> None:
    robot = [i for i in range(model.ngeom) if model.geom_bodyid[i] != 0]
    visual = [i for i in robot if model.geom_group[i] == 2]
    collision = [i for i in robot if model.geom_group[i] == 3]
    # footprint points of the base's proximity sensing: points, hidden, touching nothing
    points = [i for i in robot if model.geom(i).name.startswith("probe_")]
    assert len(visual) + len(collision) + len(points) == len(robot) and collision
    assert all(model.geom_contype[i] == model.geom_conaffinity[i] == 0 for i in visual + points)
    assert all(model.geom_group[i] not in (2, 3) for i in points)
    assert all(model.geom_contype[i] == model.geom_conaffinity[i] == 1 for i in collision)
    assert model.nexclude == 0


@pytest.mark.parametrize("q_arm", [STRETCHED, Q_READY], ids=["stretched", "ready"])
def test_nominal_postures_are_collision_free(model: mujoco.MjModel, q_arm: np.ndarray) -> None:
    assert _at(model, q_arm).ncon == 0


@pytest.mark.parametrize(
    ("q_arm", "pair"),
    [
        ([0, -1.7, 0, 0, 0, 0, 0, 0], {"palm", "chassis"}),  # hanging arm: hand on the chassis
        ([0, 0, 1.0, -1.57, 2.4, 0, 0, 0], {"palm", "torso"}),  # hand folded back to the torso
        ([0, 0, 0, 0, 3.1, 0, 0, 0], {"upper_arm", "forearm"}),  # past the elbow limit
        ([0, 0, 0, 0, 3.1, 0, 0, 0], {"shoulder", "wrist"}),  # non-adjacent joint housings
    ],
)
def test_arm_collides_with_robot(model: mujoco.MjModel, q_arm: list[float], pair: set) -> None:
    assert frozenset(pair) in _contact_pairs(model, _at(model, np.array(q_arm)))


def test_arm_collides_with_furniture() -> None:
    spec = load_robot_spec()
    spec.worldbody.add_geom(
        name="cupboard",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.1, 0.3, 0.3],
        pos=[0.95, -0.12, 1.05],
    )  # default contacts
    model = spec.compile()
    pairs = _contact_pairs(model, _at(model, STRETCHED))  # arm stretched into the cupboard
    assert frozenset({"finger_left", "cupboard"}) in pairs


def test_robot_model_gives_each_caller_a_model_of_its_own() -> None:
    first, second = robot_model(), robot_model()
    assert first is not second
    first.opt.timestep = 0.5
    first.dof_damping[:] = 7.0
    assert second.opt.timestep == 0.001
    assert robot_model().dof_damping.tobytes() == load_robot_spec().compile().dof_damping.tobytes()
