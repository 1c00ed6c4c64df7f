"""Tests of the whole-body IK on the numpy mobile manipulator of ``serial_chain.py``."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.control.ik import IKSolution, WholeBodyIK, WholeBodyIKParams
from pliant.control.kinematics import Distances, Kinematics
from pliant.control.limits import CollisionAvoidanceLimit, CollisionAvoidanceParams
from pliant.errors import ParameterError
from tests.control.serial_chain import (
    ARM_COMFORT,
    ARM_LOWER,
    ARM_UPPER,
    HAND_M,
    P_BASE_SHOULDER,
    SerialChain,
    rotation,
)

ROBOT = SerialChain()
ARM = SerialChain(n_base=0)
PARAMS = WholeBodyIKParams(ROBOT.q_lower(), ROBOT.q_upper(), ROBOT.qdot_max(), ARM_COMFORT)
ARM_PARAMS = WholeBodyIKParams(ARM.q_lower(), ARM.q_upper(), ARM.qdot_max(), ARM_COMFORT, n_base=0)
UNLIMITED = dataclasses.replace(
    PARAMS, qdot_max=1e9, base_speed_max_m_s=1e9, base_yaw_rate_max_rad_s=1e9
)
Q_COMFORT = np.concatenate([[0.3, -0.2, 0.4], ARM_COMFORT])
DT = 1e-3

arm_offsets = arrays(np.float64, 7, elements=st.floats(-0.4, 0.4))
base_poses = arrays(np.float64, 3, elements=st.floats(-3.0, 3.0))


def twists(linear_m_s: float, angular_rad_s: float) -> st.SearchStrategy[np.ndarray]:
    """Twists with every linear entry within ±linear_m_s and angular within ±angular_rad_s."""
    return st.tuples(
        arrays(np.float64, 3, elements=st.floats(-linear_m_s, linear_m_s)),
        arrays(np.float64, 3, elements=st.floats(-angular_rad_s, angular_rad_s)),
    ).map(np.concatenate)


def near_comfort(base: np.ndarray, offset: np.ndarray) -> np.ndarray:
    return np.concatenate([base, np.clip(ARM_COMFORT + offset, ARM_LOWER, ARM_UPPER)])


def rotation_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of R (3, 3), angle below π."""
    angle = math.acos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))
    axis_sin = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    if angle < 1e-12:
        return axis_sin
    return axis_sin * (angle / math.sin(angle))


def integrate(params, robot, q, twist, duration_s, dt=DT):
    """Euler-integrate the IK's q̇ for a constant twist; returns the final q."""
    q = q.copy()
    ik = WholeBodyIK(params)
    for _ in range(round(duration_s / dt)):
        q = q + ik.solve(robot.evaluate(q), q, twist, dt).qdot * dt
    return q


# --- the test kinematics itself -------------------------------------------------------------


def test_chain_is_a_kinematics_with_the_documented_zero_pose():
    assert isinstance(ROBOT, Kinematics)
    assert ROBOT.n_joints == 10 and ARM.n_joints == 7
    kin = ROBOT.evaluate(np.zeros(10))
    reach = 0.3 + 0.3 + HAND_M
    np.testing.assert_allclose(
        kin.p_world_hand, P_BASE_SHOULDER + np.array([reach, 0.0, 0.0]), atol=1e-15
    )
    np.testing.assert_allclose(kin.R_world_hand, np.eye(3), atol=1e-15)
    # The base moves the whole arm rigidly.
    moved = ROBOT.evaluate(np.concatenate([[1.0, 2.0, math.pi / 2], np.zeros(7)]))
    np.testing.assert_allclose(moved.p_world_hand, [1.0, 2.0 + 0.2 + reach, 1.0], atol=1e-12)


@given(base_poses, arrays(np.float64, 7, elements=st.floats(-2.5, 2.5)))
def test_chain_jacobian_matches_finite_differences(base, arm):
    q = np.concatenate([base, arm])
    kin = ROBOT.evaluate(q)
    h = 1e-6
    numeric = np.zeros((6, 10))
    for i in range(10):
        step = np.zeros(10)
        step[i] = h
        plus, minus = ROBOT.evaluate(q + step), ROBOT.evaluate(q - step)
        numeric[:3, i] = (plus.p_world_hand - minus.p_world_hand) / (2.0 * h)
        numeric[3:, i] = rotation_log(plus.R_world_hand @ minus.R_world_hand.T) / (2.0 * h)
    np.testing.assert_allclose(kin.J_world, numeric, atol=1e-7)
    np.testing.assert_allclose(kin.R_world_hand @ kin.R_world_hand.T, np.eye(3), atol=1e-12)


# --- tracking --------------------------------------------------------------------------------


@given(base_poses, arm_offsets, twists(0.1, 0.3))
def test_tracks_a_feasible_twist(base, offset, twist):
    q = near_comfort(base, offset)
    kin = ROBOT.evaluate(q)
    sol = WholeBodyIK(PARAMS).solve(kin, q, twist, DT)
    assert isinstance(sol, IKSolution)
    assert sol.qdot.shape == (10,) and sol.saturated.shape == (10,)
    assert sol.scale == 1.0 and not sol.saturated.any()
    np.testing.assert_allclose(sol.twist_error, kin.J_world @ sol.qdot - twist, atol=1e-15)
    assert np.linalg.norm(sol.twist_error) < 1e-5


@pytest.mark.parametrize("twist_scale", [0.5, -0.5])
def test_closed_loop_moves_the_hand_as_commanded(twist_scale):
    twist = twist_scale * np.array([0.1, -0.06, 0.04, 0.2, -0.1, 0.3])
    q0 = near_comfort(np.array([0.3, -0.2, 0.4]), np.full(7, 0.2))
    start = ROBOT.evaluate(q0)
    end = ROBOT.evaluate(integrate(PARAMS, ROBOT, q0, twist, 1.0))
    np.testing.assert_allclose(end.p_world_hand, start.p_world_hand + twist[:3], atol=1e-4)
    expected_R = rotation(twist[3:] / np.linalg.norm(twist[3:]), np.linalg.norm(twist[3:]))
    rotation_error = rotation_log(end.R_world_hand @ (expected_R @ start.R_world_hand).T)
    assert np.linalg.norm(rotation_error) < 1e-4


def test_the_base_takes_the_reach_the_stretched_arm_lacks():
    # Arm stretched forward: alone it cannot move the hand along +x; the base can.
    q = np.concatenate([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    twist = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    whole = WholeBodyIK(PARAMS).solve(ROBOT.evaluate(q), q, twist, DT)
    assert np.linalg.norm(whole.twist_error) < 1e-4
    assert whole.qdot[0] > 0.05
    arm_only = WholeBodyIK(ARM_PARAMS).solve(ARM.evaluate(q[3:]), q[3:], twist, DT)
    assert np.linalg.norm(arm_only.twist_error) > 0.05


@given(arm_offsets, twists(0.1, 0.3))
def test_base_weights_trade_base_motion_for_arm_motion(offset, twist):
    q = near_comfort(np.zeros(3), offset)
    kin = ROBOT.evaluate(q)
    heavy, light = (
        dataclasses.replace(UNLIMITED, joint_weights=[w, w, w] + [1.0] * 7, posture_gain_1_s=0.0)
        for w in (100.0, 0.01)
    )
    base_heavy = np.linalg.norm(WholeBodyIK(heavy).solve(kin, q, twist, DT).qdot[:3])
    base_light = np.linalg.norm(WholeBodyIK(light).solve(kin, q, twist, DT).qdot[:3])
    assert base_heavy <= base_light + 1e-12


# --- null space ------------------------------------------------------------------------------


@given(base_poses, arm_offsets.filter(lambda d: np.linalg.norm(d) > 0.05))
def test_posture_motion_leaves_the_hand_still_and_moves_the_base(base, offset):
    q = near_comfort(base, offset)
    kin = ROBOT.evaluate(q)
    sol = WholeBodyIK(PARAMS).solve(kin, q, np.zeros(6), DT)
    # The constant damping λ₀ leaks λ₀²/σ² of the null-space motion into the hand: ≤ 1e-5.
    assert np.linalg.norm(kin.J_world @ sol.qdot) < 1e-5 * np.linalg.norm(sol.qdot)
    assert np.linalg.norm(sol.qdot[:3]) > 1e-3
    # The arm heads towards its comfortable posture.
    assert (q[3:] - ARM_COMFORT) @ sol.qdot[3:] < 0.0


@pytest.mark.parametrize(
    ("offset", "remaining"),
    [
        # Shoulder yaw only: the base can turn about the shoulder and take it all.
        (np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 0.35),
        # In general the fixed hand height and tilt leave part of the offset.
        (np.array([0.4, -0.3, 0.3, 0.4, -0.3, 0.3, 0.4]), 0.6),
    ],
)
def test_posture_converges_in_closed_loop_with_the_hand_fixed(offset, remaining):
    q0 = near_comfort(np.array([0.3, -0.2, 0.4]), offset)
    start = ROBOT.evaluate(q0)
    q = integrate(PARAMS, ROBOT, q0, np.zeros(6), 3.0)
    end = ROBOT.evaluate(q)
    assert np.linalg.norm(end.p_world_hand - start.p_world_hand) < 1e-4
    assert np.linalg.norm(rotation_log(end.R_world_hand @ start.R_world_hand.T)) < 1e-4
    assert np.linalg.norm(q[:3] - q0[:3]) > 0.2  # the base moved
    assert np.linalg.norm(q[3:] - ARM_COMFORT) < remaining * np.linalg.norm(q0[3:] - ARM_COMFORT)


def test_a_large_posture_error_does_not_slow_the_task():
    q = Q_COMFORT.copy()
    q[3] = 2.5  # shoulder yaw 2.5 rad from comfort: k_posture (q_comfort − q) = −2.5 rad/s
    kin = ROBOT.evaluate(q)
    twist = np.array([0.1, 0.05, 0.0, 0.0, 0.0, 0.2])
    sol = WholeBodyIK(PARAMS).solve(kin, q, twist, DT)
    assert sol.scale == 1.0
    assert np.linalg.norm(sol.twist_error) < 1e-6
    assert sol.qdot[3] < 0.0


@pytest.mark.parametrize(("joint", "side"), [(4, "lower"), (6, "upper"), (8, "upper")])
def test_joints_inside_the_margin_band_are_pushed_away_in_the_null_space(joint, side):
    params = dataclasses.replace(PARAMS, posture_gain_1_s=0.0)
    q = Q_COMFORT.copy()
    limit = params.q_lower[joint] if side == "lower" else params.q_upper[joint]
    q[joint] = limit + (0.05 if side == "lower" else -0.05)  # half-way into the 0.1 band
    kin = ROBOT.evaluate(q)
    sol = WholeBodyIK(params).solve(kin, q, np.zeros(6), DT)
    away = 1.0 if side == "lower" else -1.0
    assert away * sol.qdot[joint] > 0.01
    assert np.linalg.norm(kin.J_world @ sol.qdot) < 1e-6
    # Outside every band and at comfort, the null-space reference is zero.
    rest = WholeBodyIK(params).solve(ROBOT.evaluate(Q_COMFORT), Q_COMFORT, np.zeros(6), DT)
    np.testing.assert_allclose(rest.qdot, 0.0, atol=1e-15)


# --- limits ----------------------------------------------------------------------------------


def _joint_near_limits(lower: float, upper: float) -> st.SearchStrategy[float]:
    depth = st.floats(0.0, 2e-3)
    return st.one_of(
        st.just(lower),
        st.just(upper),
        depth.map(lambda d: lower + d),
        depth.map(lambda d: upper - d),
        st.floats(lower, upper),
    )


arms_near_limits = st.tuples(
    *(_joint_near_limits(lo, hi) for lo, hi in zip(ARM_LOWER, ARM_UPPER, strict=True))
).map(np.array)


@settings(max_examples=300)
@given(base_poses, arms_near_limits, twists(1.0, 3.0), st.floats(1e-4, 2e-2))
def test_position_and_velocity_limits_are_never_exceeded(base, arm, twist, dt):
    q = np.concatenate([base, arm])
    sol = WholeBodyIK(PARAMS).solve(ROBOT.evaluate(q), q, twist, dt)
    assert np.all(np.isfinite(sol.qdot))
    q_next = q + sol.qdot * dt
    assert np.all(q_next[3:] >= ARM_LOWER - 1e-12) and np.all(q_next[3:] <= ARM_UPPER + 1e-12)
    assert np.all(np.abs(sol.qdot) <= PARAMS.qdot_max * (1.0 + 1e-12))
    assert math.hypot(sol.qdot[0], sol.qdot[1]) <= PARAMS.base_speed_max_m_s * (1.0 + 1e-12)
    assert abs(sol.qdot[2]) <= PARAMS.base_yaw_rate_max_rad_s * (1.0 + 1e-12)
    assert 0.0 < sol.scale <= 1.0


@pytest.mark.parametrize("joint", range(3, 10))
@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_a_joint_at_its_limit_is_held_and_the_others_keep_tracking(joint, side):
    params = dataclasses.replace(UNLIMITED, posture_gain_1_s=0.0, limit_gain_1_s=0.0)
    q = Q_COMFORT.copy()
    q[joint] = params.q_upper[joint] if side > 0 else params.q_lower[joint]
    kin = ROBOT.evaluate(q)
    twist = side * 0.2 * kin.J_world[:, joint]  # what this joint alone would do, into its limit
    unlimited = dataclasses.replace(params, q_lower=np.full(10, -10.0), q_upper=np.full(10, 10.0))
    free = WholeBodyIK(unlimited).solve(kin, q, twist, DT)
    assert side * free.qdot[joint] > 0.0  # unconstrained, it would cross the limit
    sol = WholeBodyIK(params).solve(kin, q, twist, DT)
    assert sol.saturated[joint] and sol.saturated.sum() == 1
    assert sol.qdot[joint] == 0.0
    assert np.linalg.norm(sol.twist_error) < 1e-4 * np.linalg.norm(twist)


def test_a_joint_outside_its_range_returns_at_most_at_full_speed():
    q = Q_COMFORT.copy()
    q[6] = ARM_UPPER[3] + 0.5  # elbow far above its limit
    sol = WholeBodyIK(PARAMS).solve(ROBOT.evaluate(q), q, np.zeros(6), DT)
    assert sol.saturated[6]
    assert -PARAMS.qdot_max[6] * (1.0 + 1e-12) <= sol.qdot[6] < 0.0


@given(base_poses, arm_offsets, twists(2.0, 6.0))
def test_velocity_limits_scale_the_solution_keeping_its_direction(base, offset, twist):
    q = near_comfort(base, offset)
    kin = ROBOT.evaluate(q)
    unscaled = WholeBodyIK(UNLIMITED).solve(kin, q, twist, DT)
    sol = WholeBodyIK(PARAMS).solve(kin, q, twist, DT)
    assert not sol.saturated.any() and not unscaled.saturated.any()
    np.testing.assert_allclose(sol.qdot, sol.scale * unscaled.qdot, rtol=1e-12, atol=1e-15)
    ratios = np.abs(sol.qdot) / PARAMS.qdot_max
    base_ratios = [
        math.hypot(sol.qdot[0], sol.qdot[1]) / PARAMS.base_speed_max_m_s,
        abs(sol.qdot[2]) / PARAMS.base_yaw_rate_max_rad_s,
    ]
    worst = max(ratios.max(), *base_ratios)
    assert worst <= 1.0 + 1e-12
    if sol.scale < 1.0:
        assert worst == pytest.approx(1.0, rel=1e-12)  # the binding limit is met exactly
    else:
        assert worst <= 1.0


def test_a_large_twist_is_slowed_down_not_bent():
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    twist = np.array([3.0, -2.0, 1.0, 0.0, 0.0, 0.0])
    sol = WholeBodyIK(PARAMS).solve(kin, q, twist, DT)
    assert sol.scale < 0.2
    achieved = kin.J_world @ sol.qdot
    np.testing.assert_allclose(achieved, sol.scale * twist, atol=1e-5 * np.linalg.norm(twist))


# --- singularity -----------------------------------------------------------------------------


def test_output_stays_bounded_when_the_arm_stretches():
    params = dataclasses.replace(ARM_PARAMS, qdot_max=1e9, posture_gain_1_s=0.0, limit_gain_1_s=0.0)
    undamped = dataclasses.replace(params, damping_max=0.0, damping=1e-9)
    twist = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])  # along the arm: lost at the singularity
    speeds, undamped_speeds = [], []
    for elbow in [-1.0, -0.3, -0.1, -0.03, -0.01, -1e-3, -1e-5, 0.0]:
        q = np.array([0.0, 0.0, 0.0, elbow, 0.0, 0.0, 0.0])
        kin = ARM.evaluate(q)
        sol = WholeBodyIK(params).solve(kin, q, twist, DT)
        assert np.all(np.isfinite(sol.qdot))
        speeds.append(np.linalg.norm(sol.qdot))
        undamped_speeds.append(np.linalg.norm(WholeBodyIK(undamped).solve(kin, q, twist, DT).qdot))
    # With damping_max = singular_value_threshold = ε, the gain σ / (σ² + λ²) is at most 1/ε.
    assert params.damping_max == params.singular_value_threshold
    bound = np.linalg.norm(twist) / params.singular_value_threshold
    assert max(speeds) <= bound
    assert max(undamped_speeds) > 100.0 * max(speeds)  # without damping it blows up
    # Away from the singularity the damping does not change the solution noticeably.
    assert speeds[0] == pytest.approx(undamped_speeds[0], rel=1e-3)


def test_stretched_arm_with_velocity_limits_stays_within_them():
    q = np.zeros(7)
    twist = np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0])
    sol = WholeBodyIK(ARM_PARAMS).solve(ARM.evaluate(q), q, twist, DT)
    assert np.all(np.abs(sol.qdot) <= ARM_PARAMS.qdot_max * (1.0 + 1e-12))
    assert np.all(np.isfinite(sol.twist_error))


# --- parameters ------------------------------------------------------------------------------


def _with_entry(vector, index, value):
    vector = np.array(vector, dtype=float)
    vector[index] = value
    return vector


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("q_lower", 0.0),
        ("q_lower", _with_entry(ROBOT.q_lower(), 4, math.nan)),
        ("q_lower", _with_entry(ROBOT.q_lower(), 4, math.inf)),
        ("q_lower", np.zeros(3)),
        ("q_upper", np.ones(9)),
        ("q_upper", _with_entry(ROBOT.q_upper(), 5, -math.inf)),
        ("q_upper", _with_entry(ROBOT.q_upper(), 5, -2.0)),
        ("qdot_max", 0.0),
        ("qdot_max", np.ones(7)),
        ("q_comfort_arm", np.zeros(10)),
        ("q_comfort_arm", _with_entry(ARM_COMFORT, 3, 1.0)),
        ("n_base", 2),
        ("n_base", True),
        ("base_speed_max_m_s", 0.0),
        ("base_yaw_rate_max_rad_s", -1.0),
        ("joint_weights", 0.0),
        ("damping", 0.0),
        ("damping_max", -0.1),
        ("singular_value_threshold", math.nan),
        ("posture_gain_1_s", -1.0),
        ("limit_margin_rad", -0.1),
        ("limit_margin_rad", 1.5),
        ("limit_gain_1_s", math.inf),
    ],
)
def test_bad_params_raise_a_value_error_naming_them(name, value):
    with pytest.raises(ValueError, match=name) as error:
        dataclasses.replace(PARAMS, **{name: value})
    assert isinstance(error.value, ParameterError)


def test_params_are_frozen_and_read_only():
    with pytest.raises(dataclasses.FrozenInstanceError):
        PARAMS.damping = 0.1
    with pytest.raises(ValueError):
        PARAMS.q_lower[4] = 0.0
    assert PARAMS.n_joints == 10
    assert PARAMS.joint_weights.shape == (10,)


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.nan, math.inf])
def test_bad_dt_raises(dt):
    with pytest.raises(ValueError, match="dt"):
        WholeBodyIK(PARAMS).solve(ROBOT.evaluate(Q_COMFORT), Q_COMFORT, np.zeros(6), dt)


# --- platform control: base follow, collision damper (Sec. II-D) ------------------------------

COLLISION = CollisionAvoidanceParams(
    min_distance_m=0.01, detection_distance_m=0.05, approach_speed_m_s=0.1, repulsion_gain_1_s=2.0
)
ROWS_ONLY = dataclasses.replace(COLLISION, repulsion_gain_1_s=0.0)
ROW_SLOPE = 0.1 / (0.05 - 0.01)  # ξ / (d_i − d_s) [1/s]
NULL_ONLY = dataclasses.replace(PARAMS, posture_gain_1_s=0.0, limit_gain_1_s=0.0)
HAND_IN_BASE = np.array([0.70, -0.15])  # away from the comfort posture's (0.845, 0)


def fake_pairs(d, J) -> Distances:
    """Pairs ("a0", "b0"), ... at distances d (m,) [m] whose rates are J (m, n) q̇."""
    d = np.atleast_1d(np.asarray(d, dtype=float))
    J = np.atleast_2d(np.asarray(J, dtype=float))
    return Distances(d, J, tuple((f"a{i}", f"b{i}") for i in range(len(d))))


def unit_row(index: int, n: int = 10) -> np.ndarray:
    row = np.zeros(n)
    row[index] = 1.0
    return row


def hand_in_base(q: np.ndarray) -> np.ndarray:
    """(2,) the hand's (x, y) in the frame of the base at q [m]."""
    p = ROBOT.evaluate(q).p_world_hand[:2] - q[:2]
    c, s = math.cos(q[2]), math.sin(q[2])
    return np.array([c * p[0] + s * p[1], -s * p[0] + c * p[1]])


def test_without_follow_or_pairs_the_new_options_change_nothing():
    q = near_comfort(np.array([0.3, -0.2, 0.4]), np.full(7, 0.2))
    kin = ROBOT.evaluate(q)
    twist = np.array([0.05, -0.02, 0.01, 0.0, 0.1, 0.0])
    plain = WholeBodyIK(PARAMS).solve(kin, q, twist, DT)
    assert WholeBodyIK(PARAMS).detection_distance_m is None
    damper = WholeBodyIK(dataclasses.replace(PARAMS, collision=COLLISION))
    assert damper.detection_distance_m == 0.05
    far = damper.solve(kin, q, twist, DT, fake_pairs([0.05, 0.3], [unit_row(0), unit_row(5)]))
    np.testing.assert_array_equal(far.qdot, plain.qdot)  # pairs at or beyond d_i: no effect
    assert far.active_rows == 0 and plain.active_rows == 0
    none = damper.solve(kin, q, twist, DT, fake_pairs(np.zeros(0), np.zeros((0, 10))))
    np.testing.assert_array_equal(none.qdot, plain.qdot)


@settings(max_examples=150)
@given(
    base_poses,
    arm_offsets,
    arrays(np.float64, 2, elements=st.floats(-0.25, 0.25)),
    arrays(np.float64, 10, elements=st.floats(-1.0, 1.0)).filter(
        lambda row: np.linalg.norm(row) > 0.1
    ),
    st.floats(0.011, 0.049),
)
def test_base_follow_and_repulsion_never_move_the_hand(base, offset, shift, row, d):
    """Sec. II-D, "base motion must not move the hand": with a zero twist, the base follow and
    the collision repulsion act in the null space, J q̇ = 0, while the base moves."""
    q = near_comfort(base, offset)
    kin = ROBOT.evaluate(q)
    target = hand_in_base(q) + shift
    assume(np.hypot(*target) > 0.3 and np.linalg.norm(shift) > 0.05)  # the follow asks much
    # A pair the null space can separate (else an active row may make the hand yield, below).
    N = np.eye(10) - np.linalg.pinv(kin.J_world) @ kin.J_world  # (10, 10)
    assume(np.linalg.norm(N @ row) > 0.3 * np.linalg.norm(row))
    params = dataclasses.replace(NULL_ONLY, hand_in_base_m=target, collision=COLLISION)
    pairs = fake_pairs([d], [row])
    sol = WholeBodyIK(params).solve(kin, q, np.zeros(6), DT, pairs, base_heading_rad=q[2] + 0.3)
    assert np.linalg.norm(kin.J_world @ sol.qdot) < 1e-6
    assert np.linalg.norm(sol.qdot[:3]) > 1e-3  # the base moves
    assert not sol.saturated.any()


@settings(max_examples=150)
@given(
    base_poses,
    arm_offsets,
    arrays(np.float64, 10, elements=st.floats(-1.0, 1.0)).filter(
        lambda row: np.linalg.norm(row) > 0.1
    ),
    st.floats(0.01, 0.049),
)
def test_repulsion_alone_separates_the_pair_in_the_null_space(base, offset, row, d):
    q = near_comfort(base, offset)
    kin = ROBOT.evaluate(q)
    params = dataclasses.replace(NULL_ONLY, collision=COLLISION)
    pairs = fake_pairs([d], [row])
    sol = WholeBodyIK(params).solve(kin, q, np.zeros(6), DT, pairs)
    assert np.linalg.norm(kin.J_world @ sol.qdot) < 1e-6
    assert row @ sol.qdot >= -1e-9  # the pair never closes
    assert sol.active_rows == 0  # d ≥ d_s: the push alone keeps the row
    # q̇ is the repulsion, clipped to ±q̇_max/2, projected into the null space (W = I).
    push = CollisionAvoidanceLimit(COLLISION).repulsion(pairs)
    half = 0.5 * params.qdot_max
    N = np.eye(10) - np.linalg.pinv(kin.J_world) @ kin.J_world  # (10, 10)
    np.testing.assert_allclose(sol.qdot, N @ np.clip(push, -half, half), atol=1e-6)
    if np.all(np.abs(push) < half):  # unclipped: ḋ = k_r (d_i − d) |N row|² / |row|²
        free = np.linalg.norm(N @ row) ** 2 / np.linalg.norm(row) ** 2
        assert row @ sol.qdot == pytest.approx(2.0 * (0.05 - d) * free, rel=1e-4, abs=1e-9)


@pytest.mark.parametrize(("posture_gain", "remaining"), [(0.0, 0.1), (1.0, 0.5)])
def test_base_follow_brings_the_hand_to_its_place_in_the_base_frame(posture_gain, remaining):
    """Zero twist: the base drives towards the pose with the hand at ``hand_in_base_m``; the arm
    keeps the hand where it is. With the posture pull the two settle on a compromise."""
    params = dataclasses.replace(
        PARAMS,
        joint_weights=[20.0] * 3 + [1.0] * 7,  # as the controller's: the arm takes the task
        hand_in_base_m=HAND_IN_BASE,
        base_follow_gain_1_s=2.0,
        posture_gain_1_s=posture_gain,
    )
    q0 = Q_COMFORT.copy()
    start = ROBOT.evaluate(q0)
    error_0 = np.linalg.norm(hand_in_base(q0) - HAND_IN_BASE)
    assert error_0 > 0.2
    q = integrate(params, ROBOT, q0, np.zeros(6), 3.0, dt=2e-3)
    end = ROBOT.evaluate(q)
    assert np.linalg.norm(end.p_world_hand - start.p_world_hand) < 1e-3  # the hand stays put
    assert np.linalg.norm(rotation_log(end.R_world_hand @ start.R_world_hand.T)) < 1e-3
    assert np.linalg.norm(hand_in_base(q) - HAND_IN_BASE) < remaining * error_0  # base went there
    assert np.linalg.norm(q[:2] - q0[:2]) > 0.05
    # Without the follow, at comfort, nothing moves.
    rest = integrate(dataclasses.replace(params, hand_in_base_m=None), ROBOT, q0, np.zeros(6), 0.1)
    np.testing.assert_allclose(rest, q0, atol=1e-12)


def test_base_follow_turns_the_base_to_the_heading_it_keeps():
    """Only a heading error: the base turns towards ``base_heading_rad`` about the hand, which
    stays put; without a heading the follow does not turn it."""
    q = Q_COMFORT.copy()
    params = dataclasses.replace(NULL_ONLY, hand_in_base_m=hand_in_base(q))
    kin = ROBOT.evaluate(q)
    ik = WholeBodyIK(params)
    for error, sign in ((0.3, 1.0), (-0.3, -1.0), (math.tau - 0.3, -1.0)):  # wrapped to ±π
        sol = ik.solve(kin, q, np.zeros(6), DT, base_heading_rad=q[2] + error)
        assert sign * sol.qdot[2] > 0.05
        assert np.linalg.norm(kin.J_world @ sol.qdot) < 1e-6
    held = ik.solve(kin, q, np.zeros(6), DT, base_heading_rad=q[2])
    free = ik.solve(kin, q, np.zeros(6), DT)
    np.testing.assert_allclose(held.qdot, free.qdot, atol=1e-12)
    assert abs(free.qdot[2]) < 1e-9  # at its place, no heading: nothing turns the base


# --- inequality rows (self-collision damper) -------------------------------------------------


def _rows_params(**changes) -> WholeBodyIKParams:
    return dataclasses.replace(NULL_ONLY, collision=ROWS_ONLY, **changes)


ROW_TWIST = np.array([-0.1, 0.05, 0.02, 0.1, 0.0, -0.1])


def test_a_violated_row_is_met_and_the_task_kept():
    """A pair whose distance is the base's x: the base may back off at most ξ(d − d_s)/(d_i − d_s);
    the arm takes over the rest of the twist."""
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    ik = WholeBodyIK(_rows_params())
    row = unit_row(0)
    free = ik.solve(kin, q, ROW_TWIST, DT, fake_pairs([0.2], [row]))
    h = ROW_SLOPE * (0.02 - 0.01)  # 0.025 m/s at d = 2 cm
    assert -free.qdot[0] > h + 0.01  # unconstrained, the base backs off faster than allowed
    assert free.active_rows == 0
    # The binding pair between a far pair (no row) and a slack near one (a row, not enforced).
    pairs = fake_pairs([0.3, 0.045, 0.02], [-row, unit_row(1), row])
    sol = ik.solve(kin, q, ROW_TWIST, DT, pairs)
    assert sol.active_rows == 1
    assert -row @ sol.qdot <= h + 1e-9  # G q̇ ≤ h
    assert -row @ sol.qdot == pytest.approx(h, abs=1e-9)  # held on the row, not beyond
    assert np.linalg.norm(sol.twist_error) < 1e-6  # the arm does the rest
    assert sol.scale == 1.0 and not sol.saturated.any()
    assert -sol.qdot[1] <= ROW_SLOPE * (0.045 - 0.01)  # the slack row holds too


def test_active_rows_counts_the_rows_enforced():
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    ik = WholeBodyIK(_rows_params())
    # Base x and base y may not decrease at all (d = d_s), a third pair only far off.
    pairs = fake_pairs([0.01, 0.01, 0.3], [unit_row(0), unit_row(1), -unit_row(0)])
    twist = np.array([-0.1, -0.1, 0.0, 0.0, 0.0, 0.0])
    sol = ik.solve(kin, q, twist, DT, pairs)
    assert sol.active_rows == 2
    assert sol.qdot[0] >= -1e-9 and sol.qdot[1] >= -1e-9
    assert np.linalg.norm(sol.twist_error) < 1e-6
    one = ik.solve(kin, q, np.array([-0.1, 0.3, 0.0, 0.0, 0.0, 0.0]), DT, pairs)
    assert one.active_rows == 1 and one.qdot[0] >= -1e-9 and one.qdot[1] > 0.0
    assert np.linalg.norm(one.twist_error) < 1e-6


def test_a_row_below_the_safety_distance_pushes_the_pair_apart():
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    sol = WholeBodyIK(_rows_params()).solve(
        kin, q, np.zeros(6), DT, fake_pairs([0.005], [unit_row(0)])
    )
    assert sol.active_rows == 1
    assert sol.qdot[0] == pytest.approx(ROW_SLOPE * 0.005, abs=1e-9)  # separates at −h
    assert np.linalg.norm(sol.twist_error) < 1e-6


def test_a_pair_too_close_keeps_separating_at_the_scaled_speed():
    """The speed limits come first (module docstring, step 5): a pair below d_s (h < 0) still
    moves apart after the velocity scaling, at −h times the scale."""
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    fast = np.array([-3.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    sol = WholeBodyIK(_rows_params()).solve(kin, q, fast, DT, fake_pairs([0.005], [unit_row(0)]))
    assert sol.scale < 1.0
    assert sol.qdot[0] > 0.0  # apart, not towards
    assert sol.qdot[0] == pytest.approx(sol.scale * ROW_SLOPE * (0.01 - 0.005), rel=1e-6)


@pytest.mark.parametrize(("joint", "side"), [(4, -1.0), (6, 1.0), (8, 1.0)])
def test_rows_and_a_joint_at_its_limit_together(joint, side):
    params = _rows_params(qdot_max=1e9, base_speed_max_m_s=1e9, base_yaw_rate_max_rad_s=1e9)
    q = Q_COMFORT.copy()
    q[joint] = params.q_upper[joint] if side > 0 else params.q_lower[joint]
    kin = ROBOT.evaluate(q)
    twist = side * 0.2 * kin.J_world[:, joint] + np.array([-0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    ik = WholeBodyIK(params)
    row = unit_row(0)
    free = ik.solve(kin, q, twist, DT, fake_pairs([0.3], [row]))
    assert free.saturated[joint]  # the joint limit alone acts
    assert -free.qdot[0] > 1e-3  # and the base backs off
    sol = ik.solve(kin, q, twist, DT, fake_pairs([0.01], [row]))  # d = d_s: no backing off
    assert sol.saturated[joint] and sol.qdot[joint] == 0.0
    assert sol.active_rows == 1
    assert sol.qdot[0] >= -1e-8  # (the held joint costs the row solve some accuracy)
    q_next = q + sol.qdot * DT
    assert np.all(q_next[3:] >= ARM_LOWER - 1e-12) and np.all(q_next[3:] <= ARM_UPPER + 1e-12)
    assert np.linalg.norm(sol.twist_error) < 1e-4 * np.linalg.norm(twist)


def test_a_row_against_the_task_makes_the_task_yield_never_the_row():
    """A pair whose distance grows with the hand's x: the hand may approach at most at h."""
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    row = kin.J_world[0].copy()  # ḋ = v_x of the hand
    h = ROW_SLOPE * (0.02 - 0.01)
    sol = WholeBodyIK(_rows_params()).solve(kin, q, ROW_TWIST, DT, fake_pairs([0.02], [row]))
    assert sol.active_rows == 1
    assert -row @ sol.qdot <= h + 1e-8  # the row holds (to 3e-9 here: μ of the row solve)
    assert sol.twist_error[0] == pytest.approx(-h - ROW_TWIST[0], abs=1e-6)  # v_x = −h, not −0.1
    # The other directions are still tracked (within the singularity damping, see below).
    assert np.linalg.norm(sol.twist_error[1:]) < 0.01 * np.linalg.norm(ROW_TWIST)


def test_a_row_against_the_task_takes_only_its_own_direction():
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    row = kin.J_world[0].copy()
    sol = WholeBodyIK(_rows_params()).solve(kin, q, ROW_TWIST, DT, fake_pairs([0.02], [row]))
    assert np.linalg.norm(sol.twist_error[1:]) < 1e-4 * np.linalg.norm(ROW_TWIST)


@given(base_poses, arm_offsets, twists(0.3, 0.5), st.floats(-0.01, 0.049))
def test_a_random_row_always_holds(base, offset, twist, d):
    q = near_comfort(base, offset)
    kin = ROBOT.evaluate(q)
    row = np.sin(np.arange(10.0) + base[0])  # a dense row, different per example
    params = dataclasses.replace(PARAMS, collision=COLLISION)
    sol = WholeBodyIK(params).solve(kin, q, twist, DT, fake_pairs([d], [row]))
    assert np.all(np.isfinite(sol.qdot))
    if sol.scale == 1.0 or d >= 0.01:  # (scaling breaks h < 0 rows: the xfail above)
        assert -row @ sol.qdot <= ROW_SLOPE * (d - 0.01) + 1e-9


def test_arm_obstacles_keep_their_own_distance_and_default_to_the_bases():
    """The same reading 1.5 cm off: inside the base damper's 4 cm it pushes the pair apart,
    outside the arm damper's 1 cm it only slows the approach to that damper's bound."""
    base = dataclasses.replace(ROWS_ONLY, min_distance_m=0.04, detection_distance_m=0.08)
    q = Q_COMFORT
    kin = ROBOT.evaluate(q)
    reading = fake_pairs([0.015], [unit_row(0)])
    twist = np.array([-0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    shared = WholeBodyIK(dataclasses.replace(NULL_ONLY, obstacles=base))
    own = WholeBodyIK(dataclasses.replace(NULL_ONLY, obstacles=base, arm_obstacles=ROWS_ONLY))
    as_base = shared.solve(kin, q, twist, DT, obstacles=reading)
    as_arm = own.solve(kin, q, twist, DT, arm_obstacles=reading)
    assert as_base.active_rows == as_arm.active_rows == 1
    base_slope = base.approach_speed_m_s / (base.detection_distance_m - base.min_distance_m)
    assert as_base.qdot[0] == pytest.approx(base_slope * (0.04 - 0.015), abs=1e-9)  # apart
    assert -as_arm.qdot[0] == pytest.approx(ROW_SLOPE * (0.015 - 0.01), abs=1e-9)  # slowed
    ignored = shared.solve(kin, q, twist, DT, arm_obstacles=reading)  # no arm damper of its own
    assert ignored.active_rows == 0
    with pytest.raises(ParameterError, match="arm_obstacles needs obstacles"):
        dataclasses.replace(NULL_ONLY, arm_obstacles=ROWS_ONLY)
    with pytest.raises(ParameterError, match="arm_obstacles"):
        dataclasses.replace(NULL_ONLY, obstacles=base, arm_obstacles=0.02)


def test_solve_needs_the_distances_when_there_is_a_damper():
    ik = WholeBodyIK(dataclasses.replace(PARAMS, collision=COLLISION))
    with pytest.raises(ParameterError, match="distances"):
        ik.solve(ROBOT.evaluate(Q_COMFORT), Q_COMFORT, np.zeros(6), DT)
    # Without a damper, distances are ignored.
    sol = WholeBodyIK(PARAMS).solve(
        ROBOT.evaluate(Q_COMFORT), Q_COMFORT, np.zeros(6), DT, fake_pairs([0.0], [unit_row(0)])
    )
    assert sol.active_rows == 0


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"hand_in_base_m": (0.03, 0.03)}, "hand_in_base_m"),  # 4.2 cm from the centre
        ({"hand_in_base_m": (0.0, 0.0)}, "hand_in_base_m"),
        ({"hand_in_base_m": (0.7, 0.0, 0.0)}, "hand_in_base_m"),
        ({"hand_in_base_m": (math.nan, 0.0)}, "hand_in_base_m"),
        ({"hand_in_base_m": (0.7, 0.0), "base_follow_gain_1_s": -1.0}, "base_follow_gain_1_s"),
        ({"collision": 0.05}, "collision"),
        ({"collision": {"min_distance_m": 0.01}}, "collision"),
    ],
)
def test_bad_platform_params_raise_naming_them(changes, name):
    with pytest.raises(ParameterError, match=name):
        dataclasses.replace(PARAMS, **changes)


def test_hand_in_base_needs_a_mobile_base():
    with pytest.raises(ParameterError, match=r"hand_in_base_m.*n_base = 3"):
        dataclasses.replace(ARM_PARAMS, hand_in_base_m=(0.7, 0.0))
    ok = dataclasses.replace(PARAMS, hand_in_base_m=[0.05, 0.0], collision=COLLISION)
    np.testing.assert_array_equal(ok.hand_in_base_m, [0.05, 0.0])
    assert not ok.hand_in_base_m.flags.writeable
    assert ok.collision is COLLISION
