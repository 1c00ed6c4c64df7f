"""Tests of the whole tick (Fig. 2) on the numpy mobile manipulator of ``serial_chain.py``.

No MuJoCo here: the kinematics is :class:`SerialChain`, the F/T reading is synthesised from a
contact wrench, the tool's weight and a sensor bias, and the closed loop is a kinematic toy
(the joints follow the commanded q̇ exactly) against a virtual drawer rail.
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.closing import ClosingParams
from pliant.control.controller import ControllerParams, ControlOutput, WholeBodyController
from pliant.control.estimator import DirectionEstimatorParams
from pliant.control.ik import WholeBodyIKParams
from pliant.control.joint_pd import JointPD, JointPDParams
from pliant.control.kinematics import PointKinematics
from pliant.control.limits import ArmProximity, BaseProximity, CollisionAvoidanceParams
from pliant.control.operator import MechanismOperator, OperatorParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.control.supervisor import Status, SupervisorParams
from pliant.control.wrench import WrenchConditioningParams
from pliant.errors import ParameterError
from tests.control.serial_chain import ARM_COMFORT, ARM_LOWER, ARM_UPPER, SerialChain, rotation

ROBOT = SerialChain()
N, N_BASE, N_ARM = 10, 3, 7
DT = 1e-3  # [s]
V_D = 0.03  # [m/s]
# d0 45° off a horizontal pull towards the base (the setting of tests/control/test_operator.py).
Q0 = np.concatenate([[0.3, -0.2, 0.4], ARM_COMFORT])  # (10,) far from every limit
PULL = -np.array([math.cos(Q0[2]), math.sin(Q0[2]), 0.0])  # (3,) towards the base, horizontal
D0 = (PULL - np.array([0.0, 0.0, 1.0])) / math.sqrt(2.0)  # (3,) 45° off, downward

# The parameter set of pliant/experiments/params.py and methods.py ("gated"), with the
# simulated arm's motor limits and a tool like the simulated gripper's (values typed here: the
# real ones are read from the MuJoCo model, which this file does not import).
ARM_P_GAIN = (1500.0, 1500.0, 800.0, 800.0, 100.0, 100.0, 100.0)  # [N·m/rad]
ARM_D_GAIN = (30.0, 30.0, 15.0, 15.0, 1.0, 1.0, 1.0)  # [N·m·s/rad]
ARM_TORQUE_MAX = np.array([80.0, 80.0, 60.0, 50.0, 15.0, 15.0, 15.0])  # [N·m]
QDOT_MAX = np.r_[0.5, 0.5, 1.0, [1.5] * N_ARM]  # (10,) [m/s, m/s, rad/s, rad/s...]
TOOL = WrenchConditioningParams(
    tool_mass_kg=1.2,
    tool_com_sensor_m=(0.0, 0.01, 0.04),
    p_sensor_grasp_m=(0.0, 0.0, 0.12),
    force_deadband_n=0.5,
    torque_deadband_nm=0.05,
)
EXACT_TOOL = dataclasses.replace(TOOL, force_deadband_n=0.0, torque_deadband_nm=0.0)
BIAS = np.array([3.0, -1.5, 2.0, 0.2, -0.1, 0.05])  # (6,) sensor bias [N, N·m]
# For tests whose ticks teleport the robot or switch a contact on at once: their readings jump
# further in one sample than a sensor's could, which the default supervisor refuses.
UNCHECKED_STEPS = SupervisorParams(max_force_step_n=None, max_torque_step_nm=None)
# ... and no sensor range either: every finite reading goes through the whole tick.
UNCHECKED_READINGS = dataclasses.replace(UNCHECKED_STEPS, force_range_n=None, torque_range_nm=None)


def make_params(
    d0: np.ndarray = D0,
    conditioning: WrenchConditioningParams = TOOL,
    supervisor: SupervisorParams | None = None,
    R_hand_sensor: np.ndarray | None = None,
) -> ControllerParams:
    operator = OperatorParams(
        v_d_m_s=V_D,
        estimator=DirectionEstimatorParams(
            0.5, d0, min_speed_m_s=0.4 * V_D, min_displacement_m=0.01
        ),
        translation=TranslationalAdmittanceParams(
            mass_kg=5.0, damping_n_s_m=150.0, stiffness_n_m=300.0, project=True
        ),
        rotation=RotationalFollowerParams(inertia_kg_m2=0.05, damping_nm_s_rad=2.0),
        conditioning=conditioning,
    )
    ik = WholeBodyIKParams(
        q_lower=ROBOT.q_lower(),
        q_upper=ROBOT.q_upper(),
        qdot_max=QDOT_MAX,
        q_comfort_arm=ARM_COMFORT,
        base_speed_max_m_s=0.5,
        base_yaw_rate_max_rad_s=1.0,
        joint_weights=np.r_[[3.0] * N_BASE, [1.0] * N_ARM],
    )
    joint_pd = JointPDParams(
        p_gain=ARM_P_GAIN, d_gain=ARM_D_GAIN, torque_max=ARM_TORQUE_MAX, velocity_cutoff_hz=20.0
    )
    return ControllerParams(
        operator=operator,
        ik=ik,
        joint_pd=joint_pd,
        supervisor=supervisor if supervisor is not None else SupervisorParams(),
        **({} if R_hand_sensor is None else {"R_hand_sensor": R_hand_sensor}),
    )


PARAMS = make_params()


def reading(
    R_world_sensor: np.ndarray,
    f_world: np.ndarray | tuple = (0.0, 0.0, 0.0),
    m_world: np.ndarray | tuple = (0.0, 0.0, 0.0),
    tool: WrenchConditioningParams = TOOL,
    bias: np.ndarray = BIAS,
) -> np.ndarray:
    """The raw F/T reading (6,) of a contact wrench (f, m) on the hand (world, moment about the
    grasp point): tool side on the sensor, sensor frame, moment about the sensor origin."""
    R = R_world_sensor
    f_world, m_world = np.asarray(f_world, float), np.asarray(m_world, float)
    weight = tool.tool_mass_kg * tool.gravity_world_m_s2  # (3,) world [N]
    f_s = R.T @ (f_world + weight)
    m_s = (
        R.T @ m_world
        + np.cross(tool.p_sensor_grasp_m, R.T @ f_world)
        + np.cross(tool.tool_com_sensor_m, R.T @ weight)
    )
    return np.concatenate((f_s, m_s)) + bias


def started(params: ControllerParams = PARAMS, q: np.ndarray = Q0) -> WholeBodyController:
    """A controller reset at rest at ``q``, tared with the no-contact reading there."""
    ctrl = WholeBodyController(params, ROBOT)
    R_world_sensor = ROBOT.evaluate(q).R_world_hand @ params.R_hand_sensor
    ctrl.reset(q, reading(R_world_sensor, tool=params.operator.conditioning))
    return ctrl


def still_step(ctrl, f_world=(0.0, 0.0, 0.0), m_world=(0.0, 0.0, 0.0), q=Q0, **kwargs):
    """One tick with the robot at rest at ``q`` and the given contact wrench."""
    R = ROBOT.evaluate(q).R_world_hand
    raw = reading(R, f_world, m_world, tool=ctrl.params.operator.conditioning)
    return ctrl.step(DT, q, np.zeros(N), raw, np.zeros(N_ARM), **kwargs)


def angle_deg(u: np.ndarray, v: np.ndarray) -> float:
    cos = float(u @ v) / float(np.linalg.norm(u) * np.linalg.norm(v))
    return math.degrees(math.acos(min(1.0, max(-1.0, cos))))


# --- construction ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["operator", "ik", "joint_pd", "supervisor"])
@pytest.mark.parametrize("wrong", ["other block", None, 1.0])
def test_params_reject_a_block_of_the_wrong_type(name, wrong):
    # "other block": valid parameters of another block in this slot, the likely mistake.
    if wrong == "other block":
        wrong = PARAMS.supervisor if name == "joint_pd" else PARAMS.joint_pd
    with pytest.raises(ParameterError, match=f"^{name} must be a "):
        dataclasses.replace(PARAMS, **{name: wrong})


def test_params_reject_a_joint_pd_of_another_size():
    six = JointPDParams(p_gain=ARM_P_GAIN[:6], d_gain=ARM_D_GAIN[:6], torque_max=50.0)
    with pytest.raises(ParameterError, match=r"joint_pd must have 7 joints.*got 6"):
        dataclasses.replace(PARAMS, joint_pd=six)
    # A joint PD over all 10 joints (base included) is the other likely mistake.
    ten = JointPDParams(p_gain=[100.0] * N, d_gain=1.0, torque_max=50.0)
    with pytest.raises(ParameterError, match=r"joint_pd must have 7 joints.*got 10"):
        dataclasses.replace(PARAMS, joint_pd=ten)


@pytest.mark.parametrize(
    "R",
    [
        np.diag([1.0, 1.0, -1.0]),  # a reflection: orthonormal, det −1
        2.0 * np.eye(3),  # not orthonormal
        np.eye(3)[:2],  # wrong shape
        np.full((3, 3), np.nan),
    ],
    ids=["reflection", "scaled", "shape", "nan"],
)
def test_params_reject_a_sensor_mounting_that_is_not_a_rotation(R):
    with pytest.raises(ParameterError, match="R_hand_sensor"):
        dataclasses.replace(PARAMS, R_hand_sensor=R)


def test_params_store_the_sensor_mounting_as_a_read_only_copy():
    R = rotation(np.array([1.0, 0.0, 0.0]), 0.5)
    params = make_params(R_hand_sensor=R)
    R[0, 0] = 7.0
    assert params.R_hand_sensor[0, 0] == pytest.approx(1.0), "the params must own a copy"
    assert params.R_hand_sensor.dtype == np.float64
    assert not params.R_hand_sensor.flags.writeable
    np.testing.assert_array_equal(PARAMS.R_hand_sensor, np.eye(3))  # the default: aligned


def test_controller_rejects_kinematics_of_another_size():
    with pytest.raises(ParameterError, match=r"kinematics has 7 joints, params\.ik 10"):
        WholeBodyController(PARAMS, SerialChain(n_base=0))


# --- reset and tare -------------------------------------------------------------------------


def test_reset_takes_this_runs_d0():
    """Issue 12, friction 2: d0 per run at reset, not frozen into the parameters."""
    ctrl = WholeBodyController(PARAMS, ROBOT)
    R = ROBOT.evaluate(Q0).R_world_hand
    for d0 in ([0.0, 0.0, 1.0], [1.0, 1.0, 0.0]):
        ctrl.reset(Q0, reading(R, tool=PARAMS.operator.conditioning), d0=d0)
        out = still_step(ctrl)
        np.testing.assert_allclose(out.operator.direction, np.array(d0) / np.linalg.norm(d0))
    with pytest.raises(ParameterError, match="d0"):
        ctrl.reset(Q0, reading(R, tool=PARAMS.operator.conditioning), d0=[0.0, 0.0, 0.0])


def test_reverse_restarts_the_attractor_along_the_new_d0_capped_and_reset_ends_it():
    ctrl = started()
    for _ in range(5):
        still_step(ctrl)
    ctrl.reverse(-D0, ClosingParams(max_speed_m_s=0.5 * V_D))
    assert ctrl.cartesian.closing
    out = still_step(ctrl)
    assert out.supervisor.status is Status.RUNNING
    np.testing.assert_allclose(out.operator.direction, -D0, rtol=0.0, atol=1e-15)
    # no contact: the attractor's v_d along -d0, clipped to the cap
    np.testing.assert_allclose(out.operator.twist[:3], -0.5 * V_D * D0, atol=1e-12)
    ctrl.reset(Q0, reading(ROBOT.evaluate(Q0).R_world_hand, tool=PARAMS.operator.conditioning))
    assert not ctrl.cartesian.closing


def test_reset_tares_the_sensor_and_the_first_tick_follows_the_attractor():
    ctrl = started(make_params(conditioning=EXACT_TOOL))  # no deadband: the tare shows exactly
    out = still_step(ctrl)
    assert isinstance(out, ControlOutput)
    assert out.supervisor.status is Status.RUNNING, out.supervisor.reason
    np.testing.assert_allclose(
        out.operator.wrench, np.zeros(6), atol=1e-9, err_msg="a tared reading must read zero"
    )
    np.testing.assert_allclose(
        out.operator.twist,
        np.concatenate((V_D * D0, np.zeros(3))),
        atol=1e-12,
        err_msg="without contact the twist is the attractor's v_d d0",
    )
    np.testing.assert_allclose(out.operator.direction, D0, rtol=0.0, atol=1e-15)
    assert not out.operator.direction_trusted


def test_the_tare_holds_at_another_pose():
    """The tare stores bias, not the tool's weight: after the arm and base move, the same
    contact-free bias still reads zero (the weight is re-predicted at the new orientation)."""
    ctrl = started(make_params(conditioning=EXACT_TOOL, supervisor=UNCHECKED_STEPS))
    q = Q0 + np.r_[0.5, -0.3, 1.2, 0.4, -0.3, 0.8, 0.5, 1.0, -0.6, 0.9]
    R0, R = ROBOT.evaluate(Q0).R_world_hand, ROBOT.evaluate(q).R_world_hand
    assert angle_deg(R0[:, 2], R[:, 2]) > 30.0, "the test needs the sensor to tilt"
    out = still_step(ctrl, q=q)
    np.testing.assert_allclose(out.operator.wrench, np.zeros(6), atol=1e-9)


def test_without_the_tare_the_bias_reads_as_a_contact():
    # Contrast for the two tests above: reset with a zero reading keeps the bias in the output.
    ctrl = WholeBodyController(make_params(conditioning=EXACT_TOOL), ROBOT)
    ctrl.reset(Q0, np.zeros(6))
    out = still_step(ctrl)
    assert np.linalg.norm(out.operator.wrench[:3]) > 3.0


def test_a_rotated_sensor_mounting_gives_the_same_wrench_on_the_hand():
    R_hand_sensor = rotation(np.array([1.0, 0.0, 0.0]), math.pi / 2) @ rotation(
        np.array([0.0, 0.0, 1.0]), 0.3
    )
    aligned = started(make_params(conditioning=EXACT_TOOL))
    rotated = started(make_params(conditioning=EXACT_TOOL, R_hand_sensor=R_hand_sensor))
    f, m = np.array([4.0, -6.0, 3.0]), np.array([0.3, 0.2, -0.4])
    R_world_hand = ROBOT.evaluate(Q0).R_world_hand
    out_aligned = aligned.step(
        DT, Q0, np.zeros(N), reading(R_world_hand, f, m, EXACT_TOOL), np.zeros(N_ARM)
    )
    raw_rotated = reading(R_world_hand @ R_hand_sensor, f, m, EXACT_TOOL)
    out_rotated = rotated.step(DT, Q0, np.zeros(N), raw_rotated, np.zeros(N_ARM))
    expected = np.concatenate((f, m))
    np.testing.assert_allclose(out_aligned.operator.wrench, expected, atol=1e-9)
    np.testing.assert_allclose(
        out_rotated.operator.wrench,
        expected,
        atol=1e-9,
        err_msg="the reading of a rotated sensor must be rotated by R_world_hand R_hand_sensor",
    )


# --- one tick: data flow, IK consistency, torques --------------------------------------------


def test_a_tick_is_the_documented_composition_of_the_blocks():
    """The operator sees (raw F/T, R_world_hand, J[:3] q̇, p_world_hand); the joint PD tracks the
    IK's arm q̇ with the measured arm q, q̇ and the caller's feed-forward."""
    ctrl = started()
    operator, pd = MechanismOperator(PARAMS.operator), JointPD(PARAMS.joint_pd)
    R0 = ROBOT.evaluate(Q0).R_world_hand
    operator.conditioner.tare(reading(R0), R0)
    pd.reset(Q0[N_BASE:])
    rng = np.random.default_rng(3)
    q = Q0.copy()
    for _ in range(50):
        q = q + rng.uniform(-2e-3, 2e-3, N)
        qdot = rng.uniform(-0.1, 0.1, N)
        hand = ROBOT.evaluate(q)
        raw = reading(hand.R_world_hand, (6.0, -4.0, 2.0), (0.3, -0.1, 0.2))
        tau_ff = rng.uniform(-20.0, 20.0, N_ARM)
        out = ctrl.step(DT, q, qdot, raw, tau_ff)
        op = operator.step(DT, raw, hand.R_world_hand, hand.J_world[:3] @ qdot, hand.p_world_hand)
        tau = pd.step(DT, out.qdot_d[N_BASE:], q[N_BASE:], qdot[N_BASE:], tau_ff)
        assert out.supervisor.status is Status.RUNNING, out.supervisor.reason
        np.testing.assert_allclose(out.operator.twist, op.twist, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(out.operator.wrench, op.wrench, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(out.operator.v_filtered, op.v_filtered, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(out.tau_arm, tau, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(ctrl.joint_pd.q_d, pd.q_d, rtol=0.0, atol=1e-12)


def test_the_position_limits_apply_to_the_integrated_reference():
    """The arm lags its reference (measured wrist pitch q6 = 0.6 rad, reference at 1.4 − 1e-4
    rad, the upper limit 1.4): a moment that turns the wrist up saturates q6 on the reference,
    so the reference never crosses the limit (checked against the measured q, it would)."""
    q_start = Q0.copy()
    q_start[N_BASE + 5] = ARM_UPPER[5] - 1e-4
    ctrl = started(make_params(supervisor=UNCHECKED_STEPS), q=q_start)
    hand = ROBOT.evaluate(Q0)
    m = 5.0 * hand.J_world[3:, N_BASE + 5]  # (3,) about the wrist-pitch axis [N·m]
    for _ in range(200):
        out = ctrl.step(DT, Q0, np.zeros(N), reading(hand.R_world_hand, m_world=m), np.zeros(7))
        assert out.supervisor.status is Status.RUNNING, out.supervisor.reason
        q_d = ctrl.joint_pd.q_d
        assert np.all(q_d <= ARM_UPPER + 1e-12) and np.all(q_d >= ARM_LOWER - 1e-12), (
            f"the arm reference left its limits: {q_d}"
        )
    assert out.ik.saturated[N_BASE + 5], "q6 must be held at its bound"
    assert q_d[5] == pytest.approx(ARM_UPPER[5], abs=1e-9)


def test_joint_velocities_realise_the_operators_twist():
    ctrl = started()
    q, qdot = Q0.copy(), np.zeros(N)
    for k in range(200):  # a contact force and moment: the twist turns and moves the hand
        hand = ROBOT.evaluate(q)
        raw = reading(hand.R_world_hand, (8.0, -5.0, 3.0), (0.4, -0.3, 0.2))
        out = ctrl.step(DT, q, qdot, raw, np.zeros(N_ARM))
        twist, J = out.operator.twist, hand.J_world
        if k >= 20:
            assert min(np.linalg.norm(twist[:3]), np.linalg.norm(twist[3:])) > 0.01, (
                f"the test needs a twist with linear and angular parts, got {twist}"
            )
        assert out.ik.scale == 1.0 and not out.ik.saturated.any(), "far from every limit"
        np.testing.assert_allclose(J @ out.qdot_d - twist, out.ik.twist_error, atol=1e-15)
        assert np.linalg.norm(out.ik.twist_error) < 1e-6, (
            f"J q̇_d misses the twist by {out.ik.twist_error} (more than the IK's damping)"
        )
        np.testing.assert_array_equal(out.qdot_base, out.qdot_d[:N_BASE])
        assert out.tau_arm.shape == (N_ARM,)
        qdot = out.qdot_d
        q = q + DT * qdot


def test_torques_are_clipped_to_the_joint_pd_limits():
    ctrl = started()
    tau_ff = np.array([500.0, -500.0, 500.0, -500.0, 500.0, -500.0, 1.0])
    out = ctrl.step(DT, Q0, np.zeros(N), reading(ROBOT.evaluate(Q0).R_world_hand), tau_ff)
    assert out.supervisor.status is Status.RUNNING
    signs = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    np.testing.assert_array_equal(out.tau_arm[:6], signs * ARM_TORQUE_MAX[:6])
    # The unclipped joint: the PD's own term (the first tick's q_d − q = q̇_d dt) plus 1 N·m.
    assert abs(out.tau_arm[6] - 1.0) < 1.0, out.tau_arm


@given(
    base=arrays(np.float64, 3, elements=st.floats(-3.0, 3.0)),
    arm_offset=arrays(np.float64, N_ARM, elements=st.floats(-0.5, 0.5)),
    qdot=arrays(np.float64, N, elements=st.floats(-1.0, 1.0)),
    raw=arrays(np.float64, 6, elements=st.floats(-150.0, 150.0)),
    tau_ff=arrays(np.float64, N_ARM, elements=st.floats(-200.0, 200.0)),
    dt=st.floats(1e-4, 5e-3),
)
def test_any_finite_inputs_give_finite_commands_within_the_limits(
    base, arm_offset, qdot, raw, tau_ff, dt
):
    q = np.concatenate([base, np.clip(ARM_COMFORT + arm_offset, ARM_LOWER, ARM_UPPER)])
    ctrl = WholeBodyController(make_params(supervisor=UNCHECKED_READINGS), ROBOT)
    ctrl.reset(q, np.zeros(6))
    inputs = [a.copy() for a in (q, qdot, raw, tau_ff)]
    for _ in range(3):
        out = ctrl.step(dt, q, qdot, raw, tau_ff)
        status = out.supervisor.status
        assert status is Status.RUNNING or status.holds_compliant, out.supervisor.reason
        for name in ("tau_arm", "qdot_base", "qdot_d"):
            assert np.all(np.isfinite(getattr(out, name))), f"{name} = {getattr(out, name)}"
        assert out.tau_arm.shape == (N_ARM,) and out.qdot_d.shape == (N,)
        assert np.all(np.abs(out.tau_arm) <= ARM_TORQUE_MAX), out.tau_arm
        assert np.all(np.abs(out.qdot_d) <= QDOT_MAX * (1.0 + 1e-12)), out.qdot_d
        assert math.hypot(*out.qdot_base[:2]) <= 0.5 * (1.0 + 1e-12)
        np.testing.assert_array_equal(out.qdot_base, out.qdot_d[:N_BASE])
    for before, after in zip(inputs, (q, qdot, raw, tau_ff), strict=True):
        np.testing.assert_array_equal(after, before, err_msg="step must not modify its inputs")


def test_a_fixed_base_arm_has_no_base_command():
    arm = SerialChain(n_base=0)
    ik = WholeBodyIKParams(arm.q_lower(), arm.q_upper(), 1.5, ARM_COMFORT, n_base=0)
    params = dataclasses.replace(PARAMS, ik=ik)
    ctrl = WholeBodyController(params, arm)
    q = ARM_COMFORT.copy()
    ctrl.reset(q, reading(arm.evaluate(q).R_world_hand))
    hand = arm.evaluate(q)
    out = ctrl.step(DT, q, np.zeros(N_ARM), reading(hand.R_world_hand), np.zeros(N_ARM))
    assert out.supervisor.status is Status.RUNNING
    assert out.qdot_base.shape == (0,) and out.qdot_d.shape == (N_ARM,)
    np.testing.assert_allclose(hand.J_world @ out.qdot_d, out.operator.twist, atol=1e-6)


# --- invalid and stale inputs: zero velocity, no operator ------------------------------------


def _bad_inputs(which: str, index: int, value: float):
    q, qdot = Q0.copy(), np.zeros(N)
    raw, tau_ff = reading(ROBOT.evaluate(Q0).R_world_hand), np.full(N_ARM, 2.0)
    signal = {"q": q, "qdot": qdot, "wrench": raw, "tau_ff": tau_ff}[which]
    signal[index % signal.shape[0]] = value
    return q, qdot, raw, tau_ff


def assert_safe_stop(out: ControlOutput, status: Status) -> None:
    assert out.supervisor.status is status, out.supervisor
    assert out.supervisor.reason, "a stop must say why"
    assert not status.holds_compliant
    np.testing.assert_array_equal(out.qdot_base, np.zeros(N_BASE))
    np.testing.assert_array_equal(out.qdot_d, np.zeros(N))
    assert out.tau_arm.shape == (N_ARM,)
    assert np.all(np.isfinite(out.tau_arm)), f"tau_arm = {out.tau_arm}"
    assert out.operator is None and out.ik is None


@given(
    which=st.sampled_from(["q", "qdot", "wrench", "tau_ff"]),
    index=st.integers(0, N - 1),
    value=st.sampled_from([math.nan, math.inf, -math.inf]),
)
def test_non_finite_inputs_stop_with_zero_velocity(which, index, value):
    ctrl = started()
    out = ctrl.step(DT, *_bad_inputs(which, index, value))
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "non-finite" in out.supervisor.reason


@pytest.mark.parametrize("dt", [0.0, -1e-3])
def test_a_non_positive_dt_stops_with_zero_velocity(dt):
    ctrl = started()
    q, qdot, raw, tau_ff = _bad_inputs("q", 0, Q0[0])  # all valid
    out = ctrl.step(dt, q, qdot, raw, tau_ff)
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "dt" in out.supervisor.reason


def test_stale_inputs_stop_and_the_arm_holds_its_reference():
    max_age = PARAMS.supervisor.max_input_age_s
    ctrl = started()
    assert still_step(ctrl, input_age_s=max_age).supervisor.status is Status.RUNNING
    ctrl = started()
    # The arm measured 0.01 rad off its reference on every joint: the hold pulls it back.
    q = Q0 + np.r_[np.zeros(N_BASE), np.full(N_ARM, 0.01)]
    raw, tau_ff = reading(ROBOT.evaluate(q).R_world_hand), np.full(N_ARM, 2.0)
    out = ctrl.step(DT, q, np.zeros(N), raw, tau_ff, input_age_s=1.5 * max_age)
    assert_safe_stop(out, Status.STALE_INPUT)
    expected = np.clip(-0.01 * np.array(ARM_P_GAIN) + 2.0, -ARM_TORQUE_MAX, ARM_TORQUE_MAX)
    np.testing.assert_allclose(out.tau_arm, expected, rtol=1e-12)
    np.testing.assert_allclose(ctrl.joint_pd.q_d, Q0[N_BASE:], rtol=0.0, atol=0.0)


@pytest.mark.parametrize("stop", ["nan", "dt", "stale"])
def test_a_stop_latches_until_reset(stop):
    ctrl = started()
    bad = {"nan": {"q": np.r_[Q0[:5], np.nan, Q0[6:]]}, "dt": {"dt": 0.0}, "stale": {"age": 1.0}}
    args = {"dt": DT, "q": Q0, "age": 0.0} | bad[stop]
    raw = reading(ROBOT.evaluate(Q0).R_world_hand)
    first = ctrl.step(args["dt"], args["q"], np.zeros(N), raw, np.zeros(N_ARM), args["age"])
    assert not first.supervisor.status.holds_compliant
    for _ in range(5):  # valid inputs again: still stopped
        out = still_step(ctrl)
        assert_safe_stop(out, first.supervisor.status)
        assert out.supervisor.reason == first.supervisor.reason
    R0 = ROBOT.evaluate(Q0).R_world_hand
    ctrl.reset(Q0, reading(R0))
    out = still_step(ctrl)
    assert out.supervisor.status is Status.RUNNING
    np.testing.assert_allclose(out.operator.twist[:3], V_D * D0, atol=1e-12)
    assert np.linalg.norm(out.qdot_d) > 0.0


@pytest.mark.parametrize("fault", ["nan_q", "dt"])
def test_a_safe_stop_respects_the_torque_limits(fault):
    ctrl = started()
    q = Q0.copy()
    dt = DT
    if fault == "nan_q":
        q[N_BASE + 1] = np.nan
    else:
        dt = 0.0
    tau_ff = np.full(N_ARM, 500.0)
    out = ctrl.step(dt, q, np.zeros(N), reading(ROBOT.evaluate(Q0).R_world_hand), tau_ff)
    assert out.supervisor.status is Status.INVALID_INPUT
    assert np.all(np.abs(out.tau_arm) <= ARM_TORQUE_MAX), f"tau_arm = {out.tau_arm}"


# --- compliant stops: attractor halted, admittance still yielding ----------------------------


def test_force_limit_halts_the_attractor_and_the_hand_yields_to_the_force():
    ctrl = started(make_params(supervisor=UNCHECKED_STEPS))
    limit = PARAMS.supervisor.force_limit_n
    side = np.cross(D0, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)  # (3,) horizontal, across d0
    f = (limit + 20.0) * side
    out = still_step(ctrl, f)
    assert out.supervisor.status is Status.FORCE_LIMIT
    assert out.supervisor.status.holds_compliant
    assert f"{limit:.1f} N" in out.supervisor.reason
    assert ctrl.operator.halted, "a force-limit stop must halt the attractor"
    for _ in range(100):
        out = still_step(ctrl, f)
        assert out.supervisor.status is Status.FORCE_LIMIT
        assert out.operator is not None and out.ik is not None
    v = out.operator.twist[:3]
    # Halted: nothing along d0 (a running attractor would add v_d = 30 mm/s there); the
    # admittance yields along the force.
    assert abs(v @ D0) < 1e-9, f"twist along d0 {v @ D0} m/s: the attractor still runs"
    assert v @ side > 0.1, f"the hand must yield to the force, twist {v}"
    assert angle_deg(v, f) < 1e-6
    assert np.linalg.norm(out.qdot_d) > 0.0, "a compliant stop still moves the joints"
    # The stop latches: no force, still stopped, still halted; reset starts again.
    out = still_step(ctrl)
    assert out.supervisor.status is Status.FORCE_LIMIT and ctrl.operator.halted
    ctrl.reset(Q0, reading(ROBOT.evaluate(Q0).R_world_hand))
    out = still_step(ctrl)
    assert out.supervisor.status is Status.RUNNING and not ctrl.operator.halted
    np.testing.assert_allclose(out.operator.twist[:3], V_D * D0, atol=1e-12)


def test_torque_limit_holds_compliant_and_the_hand_turns_with_the_moment():
    ctrl = started(make_params(supervisor=UNCHECKED_STEPS))
    m = np.array([0.0, 0.0, PARAMS.supervisor.torque_limit_nm + 2.0])
    assert still_step(ctrl, m_world=m).supervisor.status is Status.TORQUE_LIMIT
    assert ctrl.operator.halted
    for _ in range(50):
        out = still_step(ctrl, m_world=m)
    omega = out.operator.twist[3:]
    assert omega[2] > 0.5 and np.allclose(omega[:2], 0.0, atol=1e-12), f"ω = {omega}"
    assert abs(out.operator.twist[:3] @ D0) < 1e-9


def test_goal_reached_halts_and_the_free_hand_comes_to_rest():
    ctrl = started(make_params(supervisor=SupervisorParams(path_length_goal_m=0.01)))
    q, qdot = Q0.copy(), np.zeros(N)
    statuses = []
    for _ in range(1500):
        hand = ROBOT.evaluate(q)
        out = ctrl.step(DT, q, qdot, reading(hand.R_world_hand), np.zeros(N_ARM))
        statuses.append(out.supervisor.status)
        qdot = out.qdot_d
        q = q + DT * qdot
    assert Status.GOAL_REACHED in statuses, "a free hand at 30 mm/s covers 10 mm in 1.5 s"
    first = statuses.index(Status.GOAL_REACHED)
    assert set(statuses[first:]) == {Status.GOAL_REACHED}, "the goal stop must latch"
    assert out.supervisor.path_length_m == pytest.approx(0.01, abs=1e-4)
    assert np.linalg.norm(out.operator.twist) < 1e-9, "no force, no attractor: the hand rests"
    assert np.linalg.norm(out.qdot_d[N_BASE:]) < 0.05


# --- the closed loop on a kinematic toy ------------------------------------------------------


def test_closed_loop_finds_a_drawer_rail_45_degrees_off_d0():
    """The joints follow q̇_d exactly; a stiff spring holds the hand on a horizontal line through
    its start (a frictionless drawer rail along PULL) and its force is what the sensor reads, with
    the tool's weight and the bias. d0 is 45° off the rail, pointing down."""
    k_rail = 2e4  # [N/m] grasp plus rail, across the rail
    ctrl = started()
    q, qdot = Q0.copy(), np.zeros(N)
    p0 = ROBOT.evaluate(Q0).p_world_hand
    seconds = 3.0
    f_max = 0.0
    for _ in range(round(seconds / DT)):
        hand = ROBOT.evaluate(q)
        e = hand.p_world_hand - p0
        f = -k_rail * (e - (e @ PULL) * PULL)  # (3,) the rail on the hand, across it
        f_max = max(f_max, float(np.linalg.norm(f)))
        out = ctrl.step(DT, q, qdot, reading(hand.R_world_hand, f), np.zeros(N_ARM))
        assert out.supervisor.status is Status.RUNNING, out.supervisor.reason
        qdot = out.qdot_d
        q = q + DT * qdot
    e = ROBOT.evaluate(q).p_world_hand - p0
    error = angle_deg(out.operator.direction, PULL)
    assert out.operator.direction_trusted
    assert error < 5.0, f"estimate {error:.2f}° off the rail after {seconds} s (d0: 45°)"
    along = float(e @ PULL)
    assert along > 0.6 * V_D * seconds, f"the hand moved only {along * 1e3:.1f} mm along the rail"
    across = float(np.linalg.norm(e - along * PULL))
    assert across < 1e-3, f"the hand left the rail by {across * 1e3:.2f} mm"
    assert 1.0 < f_max < PARAMS.supervisor.force_limit_n, f"peak rail force {f_max:.1f} N"


# --- the base's range sensing ----------------------------------------------------------------

OBSTACLES = CollisionAvoidanceParams(
    min_distance_m=0.04, detection_distance_m=0.12, approach_speed_m_s=0.1
)
HEADING = np.array([math.cos(Q0[2]), math.sin(Q0[2])])  # (2,) the base's heading at Q0
CHASSIS_FRONT = np.array([[0.3, 0.22], [0.3, 0.0], [0.3, -0.22]])  # (3, 2) base frame [m]
_R0 = np.array([[HEADING[0], -HEADING[1]], [HEADING[1], HEADING[0]]])  # (2, 2) base at Q0
WALL = Q0[:2] + _R0 @ CHASSIS_FRONT[1] + 0.10 * HEADING  # 10 cm ahead of the front, across


def _wall_proximity(q: np.ndarray) -> BaseProximity:
    """What a range sensor on the chassis' front reports of WALL, with the base at q."""
    c, s = math.cos(q[2]), math.sin(q[2])
    points = q[:2] + CHASSIS_FRONT @ np.array([[c, s], [-s, c]])  # (3, 2) world
    distance = (WALL - points) @ HEADING
    return BaseProximity(distance, CHASSIS_FRONT.copy(), np.tile(-HEADING, (3, 1)))


def _driven_at_the_wall(sense: bool, seconds: float = 4.0, dt: float = 2e-3):
    """The hand pulled forward at v_d (d0 along the heading), the base following it (the
    base follow of Sec. II-D), towards WALL; the joints follow q̇_d exactly. Returns the
    distances over time, the hand's travel and the most rows the IK enforced in a tick."""
    forward = np.r_[HEADING, 0.0]
    hand = ROBOT.evaluate(Q0)
    p = hand.p_world_hand[:2] - Q0[:2]
    in_base = np.array([HEADING @ p, HEADING[0] * p[1] - HEADING[1] * p[0]])
    params = make_params(d0=forward)
    ik = dataclasses.replace(
        params.ik, obstacles=OBSTACLES, hand_in_base_m=in_base, base_follow_gain_1_s=2.0
    )
    ctrl = started(dataclasses.replace(params, ik=ik))
    q, qdot = Q0.copy(), np.zeros(N)
    distances, rows = [], 0
    for _ in range(round(seconds / dt)):
        kin = ROBOT.evaluate(q)
        proximity = _wall_proximity(q) if sense else None
        out = ctrl.step(
            dt, q, qdot, reading(kin.R_world_hand), np.zeros(N_ARM), base_proximity=proximity
        )
        assert out.supervisor.status is Status.RUNNING, out.supervisor.reason
        rows = max(rows, out.ik.active_rows)
        qdot = out.qdot_d
        q = q + dt * qdot
        distances.append(float(_wall_proximity(q).distance_m.min()))
    travel = (ROBOT.evaluate(q).p_world_hand - hand.p_world_hand) @ forward
    return np.array(distances), float(travel), rows


def test_a_base_driven_at_a_wall_stops_at_the_dampers_distance():
    """Sensed, the wall holds the base at the damper's safety distance (4 cm) while the arm
    takes the hand on at v_d; unsensed, the same base drives into the wall."""
    distances, travel, rows = _driven_at_the_wall(sense=True)
    assert rows >= 1, "the wall's rows must have been enforced"
    assert distances.min() >= OBSTACLES.min_distance_m - 1e-4
    assert distances[-1] == pytest.approx(OBSTACLES.min_distance_m, abs=2e-3)
    assert distances[0] > OBSTACLES.detection_distance_m - 0.05  # it came from afar
    assert travel == pytest.approx(4.0 * V_D, abs=2e-3)  # the hand went on regardless
    blind, blind_travel, blind_rows = _driven_at_the_wall(sense=False)
    assert blind_rows == 0
    assert blind.min() < 0.0, "without the reading the base must reach the wall (the premise)"
    assert blind_travel == pytest.approx(travel, abs=2e-3)


def test_base_proximity_is_ignored_without_the_obstacle_damper():
    """Without params.ik.obstacles a reading changes nothing; with it, a wall 5 cm ahead slows
    the base's approach to the damper's bound in the very first tick."""
    near = BaseProximity(np.array([0.05]), np.array([[0.3, 0.0]]), -HEADING[None, :])
    forward = np.r_[HEADING, 0.0]
    params = make_params(d0=forward)
    plain, seen = started(params), started(params)
    a = still_step(plain)
    b = still_step(seen, base_proximity=near)
    np.testing.assert_array_equal(a.qdot_d, b.qdot_d)
    damped = dataclasses.replace(params, ik=dataclasses.replace(params.ik, obstacles=OBSTACLES))
    free = still_step(started(damped))
    held = still_step(started(damped), base_proximity=near)
    slope = OBSTACLES.approach_speed_m_s / (
        OBSTACLES.detection_distance_m - OBSTACLES.min_distance_m
    )
    bound = slope * (0.05 - OBSTACLES.min_distance_m)  # how fast it may close [m/s]
    closing = lambda out: float(HEADING @ out.qdot_d[:2])  # noqa: E731
    assert closing(free) > bound + 1e-3, "the test needs a base that would close faster"
    assert closing(held) == pytest.approx(bound, abs=1e-9)
    assert held.ik.active_rows == 1


def test_arm_proximity_needs_kinematics_with_point_jacobians():
    """An arm reading with the obstacle damper on, on kinematics that cannot give a link
    point's velocity, is refused by name (not silently ignored)."""
    assert not isinstance(ROBOT, PointKinematics)
    params = make_params()
    damped = dataclasses.replace(params, ik=dataclasses.replace(params.ik, obstacles=OBSTACLES))
    near = ArmProximity(
        np.array([0.05]), ("link4",), np.array([[0.5, 0.0, 1.0]]), np.array([[0.0, 0.0, 1.0]])
    )
    ctrl = started(damped)
    before = snapshot(ctrl)
    with pytest.raises(ParameterError, match="arm_proximity needs kinematics"):
        still_step(ctrl, arm_proximity=near)
    assert_same_state(before, snapshot(ctrl))  # refused before the tick advanced anything
    nothing_near = ArmProximity(np.zeros(0), (), np.zeros((0, 3)), np.zeros((0, 3)))
    still_step(started(damped), arm_proximity=nothing_near)  # an empty reading is fine


# --- a reading the sensor cannot give is not a force (issue 14, defects 1 and 2) -------------


def snapshot(ctrl: WholeBodyController) -> list:
    """Every piece of state a tick advances, for an equality test after it."""
    operator = ctrl.operator
    return [
        ctrl.joint_pd.q_d.copy(),
        ctrl.joint_pd.qdot_filtered.copy(),
        operator.translation.delta_p,
        operator.translation.delta_pdot,
        operator.rotation.omega,
        operator.conditioner.filter_state,
        operator.estimator.displacement_m,
        operator.estimator._sma.count,  # the SMA window has no other public state
        ctrl.supervisor.state,
    ]


def assert_same_state(a: list, b: list) -> None:
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray) or x is None:
            np.testing.assert_array_equal(x, y)
        else:
            assert x == y


def spiked(ctrl, spike, axis=0, f_world=(5.0, 0.0, 0.0)):
    """One tick at rest at Q0 under ``f_world`` whose raw reading has ``spike`` added on one
    sensor axis (0–2 force [N], 3–5 moment [N·m])."""
    R = ROBOT.evaluate(Q0).R_world_hand
    raw = reading(R, f_world, tool=ctrl.params.operator.conditioning)
    raw[axis] += spike
    return ctrl.step(DT, Q0, np.zeros(N), raw, np.zeros(N_ARM))


@pytest.mark.parametrize("spike_n", [1e3, 1e5, 1e9, -1e7])
def test_one_absurd_ft_sample_stops_the_robot_instead_of_moving_it(spike_n):
    """Issue 14, defect 1: one sample of 1e5 N read as a force limit, and the compliant stop
    then yielded to it: the admittance took Δṗ = f dt / M = 20 m/s and the simulated robot
    lurched 0.22 m and lost its grasp. A reading beyond the sensor's range is invalid input: a
    safe stop, before the reading reaches the filter or the admittance."""
    ctrl = started()
    for _ in range(20):
        assert still_step(ctrl, (5.0, 0.0, 0.0)).supervisor.status is Status.RUNNING
    before = snapshot(ctrl)
    out = spiked(ctrl, spike_n)
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "outside the sensor's range ±400 N" in out.supervisor.reason
    assert_same_state(before[2:8], snapshot(ctrl)[2:8])  # the operator never saw it
    for _ in range(100):  # the stop latches: the arm holds, the base stays
        assert_safe_stop(still_step(ctrl, (5.0, 0.0, 0.0)), Status.INVALID_INPUT)


@pytest.mark.parametrize(
    "axis, spike, needle",
    [
        (1, 60.0, "F/T force reading jumped by 60 N in one sample (at most 50 N)"),
        (2, -150.0, "F/T force reading jumped by 150 N"),
        (4, 6.0, "F/T moment reading jumped by 6 N·m in one sample (at most 5 N·m)"),
        (5, 41.0, "F/T moment reading 41 N·m on a sensor axis, outside the sensor's range"),
    ],
)
def test_a_reading_no_contact_force_could_give_is_invalid_input(axis, spike, needle):
    """Within the sensor's range but sudden: the robot's own jerks move the simulated reading
    by at most 15 N in one sample. Refused as a sensor fault."""
    ctrl = started()
    still_step(ctrl, (5.0, 0.0, 0.0))
    out = spiked(ctrl, spike, axis)
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert needle in out.supervisor.reason, out.supervisor.reason


def test_an_encoder_glitch_is_refused_before_the_joint_pd_acts_on_it():
    """0.2 rad off for one sample reads as 200 rad/s: a safe stop holding the reference, not
    a saturated torque towards the glitched angle."""
    ctrl = started()
    still_step(ctrl)
    q_d = ctrl.joint_pd.q_d.copy()
    inputs = _valid_inputs()
    inputs["q"][N_BASE + 3] += 0.2
    inputs["qdot"][N_BASE + 3] = 0.2 / DT
    inputs["tau_ff"][:] = 2.0
    filtered = ctrl.joint_pd.qdot_filtered.copy()
    out = ctrl.step(DT, **inputs)
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "joint velocity reading 200 on joint 6" in out.supervisor.reason
    np.testing.assert_array_equal(ctrl.joint_pd.q_d, q_d)
    # Not held against the glitch: the feed-forward alone, the PD's filter untouched.
    np.testing.assert_array_equal(out.tau_arm, inputs["tau_ff"])
    np.testing.assert_array_equal(ctrl.joint_pd.qdot_filtered, filtered)
    out = still_step(ctrl)  # the next, valid reading: held by the PD again
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert np.abs(out.tau_arm).max() < 1.0


def test_a_spike_during_a_force_limit_stop_is_not_yielded_to():
    """The defect's second half: a compliant stop keeps the admittance yielding; a reading the
    sensor cannot give during it escalates to the safe stop, naming both."""
    ctrl = started()
    side = np.cross(D0, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    force = 0.0
    while True:  # a force rising at 5 N per tick, as the sensor can follow
        force += 5.0
        out = still_step(ctrl, force * side)
        if out.supervisor.status is not Status.RUNNING:
            break
    assert out.supervisor.status is Status.FORCE_LIMIT
    out = spiked(ctrl, 1e5, f_world=force * side)
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "outside the sensor's range" in out.supervisor.reason
    assert "during force_limit: contact force" in out.supervisor.reason


@pytest.mark.parametrize("magnitude", [1e155, 1e200, 1e300])
def test_a_huge_finite_reading_never_gives_a_non_finite_command(magnitude):
    """Issue 14, defect 2: a finite reading of 1e155 N or more overflowed to NaN inside the
    conditioning (the norm of its deadband), ``force > limit`` was False for NaN, and tau_arm,
    qdot_base and qdot_d came back NaN. Now the sensor's range refuses it; with no range
    configured, the check of every command catches the NaN."""
    out = spiked(started(), magnitude, f_world=(0.0, 0.0, 0.0))
    assert_safe_stop(out, Status.INVALID_INPUT)
    unchecked = started(make_params(supervisor=UNCHECKED_READINGS))
    out = spiked(unchecked, magnitude, f_world=(0.0, 0.0, 0.0))
    assert_safe_stop(out, Status.INVALID_OUTPUT)
    assert "non-finite command (twist, qdot_d, tau)" in out.supervisor.reason
    np.testing.assert_array_equal(unchecked.joint_pd.q_d, Q0[N_BASE:])  # not NaN: held at q
    assert_safe_stop(still_step(unchecked), Status.INVALID_OUTPUT)  # latched


class NaNJacobianAt(SerialChain):
    """SerialChain whose Jacobian is NaN at one configuration: a user's kinematics bug."""

    def __init__(self, q_bad: np.ndarray) -> None:
        super().__init__()
        self.q_bad = q_bad

    def evaluate(self, q):
        hand = super().evaluate(q)
        if np.array_equal(q, self.q_bad):
            return hand._replace(J_world=np.full_like(hand.J_world, np.nan))
        return hand


def test_a_non_finite_command_from_the_kinematics_is_never_sent():
    q_bad = Q0 + 1e-3
    ctrl = WholeBodyController(PARAMS, NaNJacobianAt(q_bad))
    ctrl.reset(Q0, reading(ROBOT.evaluate(Q0).R_world_hand))
    assert still_step(ctrl).supervisor.status is Status.RUNNING
    out = still_step(ctrl, q=q_bad)
    assert_safe_stop(out, Status.INVALID_OUTPUT)
    assert "qdot_d" in out.supervisor.reason and "tau" in out.supervisor.reason
    np.testing.assert_array_equal(ctrl.joint_pd.q_d, q_bad[N_BASE:])
    for _ in range(10):
        assert_safe_stop(still_step(ctrl), Status.INVALID_OUTPUT)


def test_a_safe_stop_sends_finite_torques_even_from_absurd_finite_joint_readings():
    """Stale inputs whose (finite) joint readings overflow the PD's hold: P (q_d − q) = +inf,
    D (0 − q̇) = −inf, their sum NaN; the stop sends the clipped feed-forward instead. (With
    the joint-speed check off: it would refuse q̇ = 1e308 first.)"""
    ctrl = started(make_params(supervisor=SupervisorParams(joint_speed_range=None)))
    q, qdot = Q0.copy(), np.zeros(N)
    q[N_BASE], qdot[N_BASE] = -1e306, 1e308
    raw = reading(ROBOT.evaluate(Q0).R_world_hand)
    tau_ff = np.full(N_ARM, 2.0)
    with np.errstate(over="ignore", invalid="ignore"):  # the overflow is the premise
        out = ctrl.step(DT, q, qdot, raw, tau_ff, input_age_s=1.0)
    assert_safe_stop(out, Status.STALE_INPUT)
    np.testing.assert_array_equal(out.tau_arm, tau_ff)


# --- inputs of the wrong shape or value (issue 14, defect 3) ---------------------------------


def _valid_inputs() -> dict:
    return {
        "q": Q0.copy(),
        "qdot": np.zeros(N),
        "wrench_sensor": reading(ROBOT.evaluate(Q0).R_world_hand),
        "tau_ff": np.zeros(N_ARM),
    }


@pytest.mark.parametrize(
    "name, value, message",
    [
        ("wrench_sensor", np.zeros(5), r"wrench_sensor must be a vector of shape \(6,\) "),
        ("wrench_sensor", np.zeros((6, 1)), r"wrench_sensor .* \[N, N·m\], got shape \(6, 1\)"),
        ("wrench_sensor", [0.0] * 5, r"wrench_sensor .* got shape \(5,\)"),
        ("wrench_sensor", "abcdef", r"wrench_sensor .* got str 'abcdef'"),
        ("qdot", np.zeros(9), r"qdot must be a vector of shape \(10,\) \[m/s, rad/s\], got"),
        ("qdot", ["fast"] * N, r"qdot must be a vector .* got list \['fast'"),
        ("tau_ff", np.zeros(6), r"tau_ff must be a vector of shape \(7,\) \[N·m\], got shape"),
        ("q", np.zeros(9), r"q must be a vector of shape \(10,\) \[m, rad\], got shape \(9,\)"),
        ("q", 0.0, r"q must be .* got shape \(\)"),
    ],
)
def test_a_wrong_shape_names_the_argument_and_advances_nothing(name, value, message):
    """Issue 14, defect 3: wrench (5,) gave an unpacking ValueError, (6, 1) a TypeError, a list
    an AttributeError, qdot (9,) a matmul error, tau_ff (6,) a broadcast error. Now a
    ParameterError naming the argument and its shape, raised before any state changes: the
    next valid tick is the one a fresh controller gives."""
    ctrl, fresh = started(), started()
    still_step(ctrl)
    still_step(fresh)
    before = snapshot(ctrl)
    with pytest.raises(ParameterError, match=f"^{message}"):
        ctrl.step(DT, **(_valid_inputs() | {name: value}))
    assert_same_state(before, snapshot(ctrl))
    a, b = still_step(ctrl), still_step(fresh)
    for field in ("tau_arm", "qdot_d"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


@pytest.mark.parametrize(
    ("name", "value"),
    [("dt", None), ("dt", "0.001"), ("dt", True), ("input_age_s", None), ("input_age_s", [0.0])],
)
def test_a_dt_or_input_age_that_is_not_a_number_names_itself_and_advances_nothing(name, value):
    """A None, a string, a bool or a list for dt or input_age_s gave a raw TypeError from the
    comparisons inside the supervisor; now a ParameterError naming it, before any state
    changes. An int or a numpy scalar is a number."""
    ctrl = started()
    still_step(ctrl)
    before = snapshot(ctrl)
    inputs = _valid_inputs()
    args = {"dt": DT, "input_age_s": 0.0} | {name: value}
    with pytest.raises(ParameterError, match=f"^{name} must be a number"):
        ctrl.step(args.pop("dt"), **(inputs | args))
    assert_same_state(before, snapshot(ctrl))
    out = ctrl.step(np.float64(DT), **(inputs | {"input_age_s": 0}))
    assert out.supervisor.status is Status.RUNNING


def test_lists_and_tuples_are_taken_as_vectors():
    arrays_, lists = started(), started()
    for k in range(5):
        inputs = _valid_inputs()
        inputs["qdot"][N_BASE] = 0.01 * k
        a = arrays_.step(DT, **inputs)
        b = lists.step(
            DT,
            q=inputs["q"].tolist(),
            qdot=tuple(inputs["qdot"].tolist()),
            wrench_sensor=inputs["wrench_sensor"].tolist(),
            tau_ff=[int(x) for x in inputs["tau_ff"]],
        )
        assert b.supervisor.status is Status.RUNNING
        for field in ("tau_arm", "qdot_base", "qdot_d"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    R0 = ROBOT.evaluate(Q0).R_world_hand
    lists.reset(Q0.tolist(), tuple(reading(R0).tolist()))  # reset takes array-likes too
    with pytest.raises(ParameterError, match=r"^q must be a vector of shape \(10,\)"):
        lists.reset(Q0[:9], reading(R0))


@pytest.mark.parametrize("dt", [0.1, 1.0, 1e300, math.inf, 0.0, -1e-3])
def test_a_dt_out_of_range_stops_safely_before_any_state_advances(dt):
    """Issue 14, defect 3: dt = 0.1 s or inf raised a ParameterError from the admittance after
    the filter and the estimator had advanced, where dt <= 0 stopped. Every dt outside
    (0, max_dt_s] is now the same: invalid input, a safe stop, nothing advanced."""
    ctrl = started()
    still_step(ctrl, (5.0, 0.0, 0.0))
    before = snapshot(ctrl)
    out = ctrl.step(dt, **_valid_inputs())
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "dt" in out.supervisor.reason
    assert_same_state(before[:8], snapshot(ctrl)[:8])


def test_a_dt_up_to_max_dt_s_is_a_tick():
    max_dt = PARAMS.supervisor.max_dt_s
    assert max_dt == 0.01, "ten periods of the 1 kHz loop (docs/controller.md §7)"
    ctrl = started()
    out = ctrl.step(max_dt, **_valid_inputs())
    assert out.supervisor.status is Status.RUNNING, out.supervisor.reason
    out = ctrl.step(math.nextafter(max_dt, 1.0), **_valid_inputs())
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "dt must be in (0, 10 ms]" in out.supervisor.reason


def test_params_keep_max_dt_s_within_the_admittances_stable_step():
    bound = PARAMS.operator.translation.max_stable_dt_s
    with pytest.raises(ParameterError, match=r"^supervisor\.max_dt_s must be below the stable"):
        make_params(supervisor=SupervisorParams(max_dt_s=1.01 * bound))
    rotation = PARAMS.operator.rotation.max_stable_dt_s  # open bound: dt < 2 M_rot / D_rot
    assert rotation < bound
    with pytest.raises(ParameterError, match=r"operator\.rotation"):
        make_params(supervisor=SupervisorParams(max_dt_s=rotation))
    make_params(supervisor=SupervisorParams(max_dt_s=0.99 * rotation))


def test_a_negative_input_age_is_invalid_input():
    """Issue 14, defect 3: input_age_s = -5 was accepted."""
    ctrl = started()
    out = ctrl.step(DT, **_valid_inputs(), input_age_s=-5.0)
    assert_safe_stop(out, Status.INVALID_INPUT)
    assert "input age must be >= 0 s, got -5 s" in out.supervisor.reason


def test_reset_refuses_a_tare_reading_outside_the_sensors_range():
    """A tare with an absurd reading would read every later sample off by it."""
    ctrl = WholeBodyController(PARAMS, ROBOT)
    raw = reading(ROBOT.evaluate(Q0).R_world_hand)
    raw[2] = 1e5
    with pytest.raises(ParameterError, match=r"^wrench_sensor at reset: F/T force reading"):
        ctrl.reset(Q0, raw)
