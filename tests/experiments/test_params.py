"""Tests of pliant.experiments.params: the one controller parameter set, bound to the simulated
robot of a MuJoCo model (limits and tool read from the model, whole body or arm alone)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.controller import ControllerParams, WholeBodyController
from pliant.control.estimator import DirectionEstimatorParams
from pliant.control.identification import ArticulationIdentifierParams
from pliant.control.limits import CollisionAvoidanceParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.control.supervisor import SupervisorParams
from pliant.errors import ParameterError
from pliant.experiments.params import (
    BASE_FOLLOW_GAIN_1_S,
    BASE_QDOT_MAX,
    BASE_WEIGHT,
    HAND_IN_BASE_M,
    LIFT_WEIGHT,
    MANIPULATOR_D_GAIN,
    MANIPULATOR_P_GAIN,
    MANIPULATOR_QDOT_MAX,
    controller_params,
    identifier_params,
)
from pliant.sim.grasp import GraspParams
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.mechanisms import cupboard_door, drawer
from pliant.sim.robot import (
    FT_SITE,
    GRASP_SITE,
    GRIPPER_BODY,
    JOINTS,
    MANIPULATOR_ACTUATORS,
    MANIPULATOR_JOINTS,
    N_BASE,
    Q_READY,
    robot_model,
)
from pliant.sim.world import World

V_D = 0.03  # [m/s]
D0 = np.array([0.0, -1.0, -1.0]) / math.sqrt(2.0)
DIRECTION = DirectionEstimatorParams(0.5, D0)


@pytest.fixture(scope="module")
def world() -> World:
    return World(drawer(), seed=0)


def limits(model: mujoco.MjModel, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the named joints read from the model, ±inf where unlimited."""
    lower, upper = [], []
    for name in names:
        joint = model.joint(name)
        limited = bool(model.jnt_limited[joint.id])
        lower.append(joint.range[0] if limited else -np.inf)
        upper.append(joint.range[1] if limited else np.inf)
    return np.array(lower), np.array(upper)


def tool(model: mujoco.MjModel) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and grasp point (sensor coordinates) of the gripper subtree, summed
    body by body here (tool_conditioning reads MuJoCo's subtree quantities instead)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    root = model.body(GRIPPER_BODY).id
    bodies = [root]
    for body in range(root + 1, model.nbody):
        if model.body_parentid[body] in bodies:
            bodies.append(body)
    masses = model.body_mass[bodies]
    com_world = (masses[:, None] * data.xipos[bodies]).sum(axis=0) / masses.sum()
    sensor = model.site(FT_SITE).id
    R = data.site_xmat[sensor].reshape(3, 3)
    origin = data.site_xpos[sensor]
    grasp = data.site_xpos[model.site(GRASP_SITE).id]
    return float(masses.sum()), R.T @ (com_world - origin), R.T @ (grasp - origin)


@pytest.mark.parametrize("source", ["robot", "world"])
def test_whole_body_params_for_the_simulated_robot(world: World, source: str) -> None:
    model = robot_model() if source == "robot" else world.model
    params = controller_params(model, V_D, DIRECTION)
    assert isinstance(params, ControllerParams)
    assert params.ik.n_joints == len(JOINTS) == 11 and params.ik.n_base == N_BASE == 3
    assert params.joint_pd.n_joints == len(MANIPULATOR_JOINTS) == 8  # lift and arm
    lower, upper = limits(model, JOINTS)
    np.testing.assert_array_equal(params.ik.q_lower, lower)
    np.testing.assert_array_equal(params.ik.q_upper, upper)
    assert np.all(np.isinf(lower[:2])) and np.all(np.isfinite(lower[3:]))  # base x, y free
    np.testing.assert_array_equal(params.ik.qdot_max, [*BASE_QDOT_MAX, *MANIPULATOR_QDOT_MAX])
    assert MANIPULATOR_QDOT_MAX == (0.15, *(1.5,) * 7)  # the lift [m/s], the arm [rad/s]
    assert params.ik.base_speed_max_m_s == BASE_QDOT_MAX[0]
    assert params.ik.base_yaw_rate_max_rad_s == BASE_QDOT_MAX[2]
    np.testing.assert_array_equal(
        params.ik.joint_weights, [BASE_WEIGHT] * 3 + [LIFT_WEIGHT] + [1.0] * 7
    )
    np.testing.assert_array_equal(params.ik.q_comfort_arm, Q_READY)
    # the base follows the hand, and the self-collision damper is on
    np.testing.assert_array_equal(params.ik.hand_in_base_m, HAND_IN_BASE_M)
    assert params.ik.base_follow_gain_1_s == BASE_FOLLOW_GAIN_1_S > 0.0
    assert isinstance(params.ik.collision, CollisionAvoidanceParams)


def test_the_comfort_posture_can_be_the_start_posture(world: World) -> None:
    start = world.q_start[N_BASE:]
    assert not np.allclose(start, Q_READY)  # a real test: the start is not the ready posture
    for fixed_base in (False, True):
        params = controller_params(
            world.model, V_D, DIRECTION, fixed_base=fixed_base, q_comfort_arm=start
        )
        np.testing.assert_array_equal(params.ik.q_comfort_arm, start)


def test_fixed_base_params_control_the_arm_alone(world: World) -> None:
    params = controller_params(world.model, V_D, DIRECTION, fixed_base=True)
    assert params.ik.n_joints == 8 and params.ik.n_base == 0  # lift and arm
    assert params.joint_pd.n_joints == 8
    lower, upper = limits(world.model, MANIPULATOR_JOINTS)
    np.testing.assert_array_equal(params.ik.q_lower, lower)
    np.testing.assert_array_equal(params.ik.q_upper, upper)
    np.testing.assert_array_equal(params.ik.qdot_max, MANIPULATOR_QDOT_MAX)
    np.testing.assert_array_equal(params.ik.q_comfort_arm, Q_READY)
    np.testing.assert_array_equal(params.ik.joint_weights, [LIFT_WEIGHT] + [1.0] * 7)
    assert params.ik.hand_in_base_m is None  # no base to follow
    whole = controller_params(world.model, V_D, DIRECTION)
    # the rest of the controller is the same one parameter set
    np.testing.assert_array_equal(params.joint_pd.p_gain, whole.joint_pd.p_gain)
    np.testing.assert_array_equal(
        params.operator.conditioning.tool_com_sensor_m,
        whole.operator.conditioning.tool_com_sensor_m,
    )


def test_the_torque_limits_are_the_model_s(world: World) -> None:
    model = world.model
    expected = [
        model.actuator(name).ctrlrange[1] * model.actuator(name).gear[0]
        for name in MANIPULATOR_ACTUATORS
    ]
    assert len(expected) == 8
    assert all(limit > 0.0 for limit in expected)
    for fixed_base in (False, True):
        params = controller_params(model, V_D, DIRECTION, fixed_base=fixed_base)
        np.testing.assert_array_equal(params.joint_pd.torque_max, expected)
        np.testing.assert_array_equal(params.joint_pd.p_gain, MANIPULATOR_P_GAIN)
        np.testing.assert_array_equal(params.joint_pd.d_gain, MANIPULATOR_D_GAIN)


def test_the_tool_is_the_gripper_subtree_of_the_model(world: World) -> None:
    for model in (robot_model(), world.model):
        mass, com, grasp = tool(model)
        conditioning = controller_params(model, V_D, DIRECTION).operator.conditioning
        assert mass > 0.1 and np.linalg.norm(com) > 1e-3  # a real tool, off the sensor origin
        assert conditioning.tool_mass_kg == pytest.approx(mass, rel=1e-12)
        np.testing.assert_allclose(conditioning.tool_com_sensor_m, com, atol=1e-12)
        np.testing.assert_allclose(conditioning.p_sensor_grasp_m, grasp, atol=1e-12)
    # the mechanism in front does not change the robot's tool
    door = World(cupboard_door(), seed=0).model
    assert controller_params(door, V_D, DIRECTION).operator.conditioning.tool_mass_kg == (
        pytest.approx(tool(world.model)[0], rel=1e-12)
    )


def test_the_method_settings_reach_the_operator(world: World) -> None:
    supervisor = SupervisorParams(force_limit_n=60.0)
    params = controller_params(world.model, 0.02, DIRECTION, project=False, supervisor=supervisor)
    assert params.operator.v_d_m_s == 0.02
    assert params.operator.estimator is DIRECTION
    assert params.operator.translation.project is False
    assert params.supervisor is supervisor
    default = controller_params(world.model, V_D, DIRECTION)
    assert default.operator.translation.project is True
    assert default.supervisor.force_limit_n == SupervisorParams().force_limit_n == 80.0
    # The library's sensor checks, and the frozen-stream check the noisy simulated sensor
    # allows (docs/faults.md); the library's 100 Hz low-pass on the wrench.
    assert default.supervisor.max_repeated_readings == 10
    assert default.supervisor.force_range_n == SupervisorParams().force_range_n == 400.0
    assert default.operator.conditioning.cutoff_hz == 100.0


def test_gains_of_one_s_own_reach_the_operator_and_projection_stays_the_method_s(
    world: World,
) -> None:
    translation = TranslationalAdmittanceParams(mass_kg=4.0, damping_n_s_m=40.0, project=True)
    rotation = RotationalFollowerParams(inertia_kg_m2=0.1, damping_nm_s_rad=0.5)
    params = controller_params(
        world.model, V_D, DIRECTION, project=False, translation=translation, rotation=rotation
    )
    operator = params.operator
    np.testing.assert_array_equal(operator.translation.damping_n_s_m, 40.0 * np.eye(3))
    np.testing.assert_array_equal(operator.translation.mass_kg, 4.0 * np.eye(3))
    assert operator.translation.project is False  # eq. (3) is the method's, not the gains'
    assert operator.rotation is rotation
    default = controller_params(world.model, V_D, DIRECTION).operator
    np.testing.assert_array_equal(default.translation.damping_n_s_m, 150.0 * np.eye(3))
    np.testing.assert_array_equal(default.rotation.damping_nm_s_rad, 2.0 * np.eye(3))


@pytest.mark.parametrize("fixed_base", [False, True], ids=["whole_body", "fixed_base"])
def test_the_params_drive_a_controller_on_the_robot(world: World, fixed_base: bool) -> None:
    params = controller_params(world.model, V_D, DIRECTION, fixed_base=fixed_base)
    joints = MANIPULATOR_JOINTS if fixed_base else JOINTS
    kinematics = MujocoKinematics(robot_model(), GRASP_SITE, joints)
    controller = WholeBodyController(params, kinematics)
    first = N_BASE if fixed_base else 0
    m = world.measure()
    controller.reset(m.q[first:], m.wrench_sensor)
    tau_ff = world.gravity_torque(m.q)
    out = controller.step(world.control_dt_s, m.q[first:], m.qdot[first:], m.wrench_sensor, tau_ff)
    assert out.tau_arm.shape == (8,) and np.all(np.isfinite(out.tau_arm))  # lift and arm
    assert out.qdot_base.shape == ((0,) if fixed_base else (3,))
    assert np.all(np.abs(out.tau_arm) <= params.joint_pd.torque_max + 1e-9)


def test_a_model_without_the_robot_raises() -> None:
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body name='box'><freejoint/><geom size='0.1'/></body>"
        "</worldbody></mujoco>"
    )
    with pytest.raises(ParameterError, match="base_x"):
        controller_params(model, V_D, DIRECTION)
    with pytest.raises(ParameterError, match="base_x"):
        controller_params(model, V_D, DIRECTION, fixed_base=True)


def test_the_identifier_corrects_for_the_grasp_s_compliance() -> None:
    """The library's identifier, with the compliance of the grasp it is given (the robot's
    gripper, as the tool): the defaults otherwise."""
    params = identifier_params(GraspParams(stiffness_n_m=2.0e4))
    assert params.grasp_compliance_m_n == pytest.approx(5e-5)
    defaults = ArticulationIdentifierParams()
    for name in ("point_spacing_m", "capacity", "min_points", "min_radius_m", "max_radius_m"):
        assert getattr(params, name) == getattr(defaults, name)
    assert identifier_params(GraspParams()).grasp_compliance_m_n == pytest.approx(1e-4)
