"""Tests of pliant.control.cartesian: the Cartesian mode on a numpy drawer, its reset (d0, tare),
its two wrench inputs, its stops and its input checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pliant.control
from pliant.control import defaults
from pliant.control.cartesian import CartesianController, CartesianParams
from pliant.control.estimator import DirectionEstimate, DirectionEstimatorParams
from pliant.control.strategies import (
    FixedDirectionParams,
    ForceAdaptiveDirectionParams,
    PathFitDirectionParams,
)
from pliant.control.supervisor import Status, SupervisorParams
from pliant.control.wrench import WrenchConditioner
from pliant.errors import ParameterError

DT = 1e-3  # [s]
AXIS = np.array([-1.0, 0.0, 0.0])  # the drawer opens towards the robot
D0 = np.array([-1.0, 0.0, -1.0]) / math.sqrt(2.0)  # 45° off, downward
R = np.eye(3)


def controller(
    supervisor: SupervisorParams = defaults.SUPERVISOR,
    direction: pliant.control.DirectionSourceParams | None = None,
) -> CartesianController:
    direction = defaults.estimator(D0) if direction is None else direction
    return CartesianController(CartesianParams(defaults.operator(direction), supervisor))


def still_inputs() -> dict[str, object]:
    """The keyword arguments of one step with the hand still and no contact."""
    return {
        "dt": DT,
        "v_world_hand": np.zeros(3),
        "p_world_hand": np.zeros(3),
        "R_world_hand": R,
        "wrench_sensor": np.zeros(6),
        "input_age_s": 0.0,
    }


def open_drawer(
    cartesian: CartesianController, seconds: float, world_wrench: bool, breakaway_n: float = 20.0
) -> tuple[list[float], list[float], list[Status]]:
    """The ideal hand of a robot that tracks the twist exactly, holding a numpy drawer (a latch,
    then free sliding with 2 N friction) through a 2·10⁴ N/m grasp. Returns per tick the
    opening [m], the force across the axis [N] and the status."""
    p, s, s_dot, latched = np.zeros(3), 0.0, 0.0, True
    v = np.zeros(3)
    openings, f_perps, statuses = [], [], []
    conditioner = WrenchConditioner(cartesian.params.operator.conditioning)
    for _ in range(round(seconds / DT)):
        f_hand = -2e4 * (p - s * AXIS)  # the environment on the hand
        reading = np.concatenate((f_hand, np.zeros(3)))  # massless sensor, hand-aligned
        if world_wrench:
            out = cartesian.step(DT, v, p, wrench_world=conditioner.step(DT, reading, R))
        else:
            out = cartesian.step(DT, v, p, R, wrench_sensor=reading)
        v = out.twist[:3].copy()
        p = p + DT * v
        pull = float(-f_hand @ AXIS)
        latched = latched and pull <= breakaway_n
        if not latched:
            s_dot += DT * (pull - 2.0 * np.sign(s_dot)) / 2.0
            s += DT * s_dot
        openings.append(s)
        f_perps.append(float(np.linalg.norm(f_hand - (f_hand @ AXIS) * AXIS)))
        statuses.append(out.supervisor.status)
    return openings, f_perps, statuses


def test_the_cartesian_mode_opens_a_latched_drawer_with_projection():
    cartesian = controller()
    cartesian.reset()
    openings, f_perps, statuses = open_drawer(cartesian, 8.0, world_wrench=False)
    assert openings[-1] > 0.15  # 8 s at up to 3 cm/s, after break-away
    assert max(f_perps[-1000:]) < 1.0  # eq. (3): no persistent force across the path
    assert set(statuses) == {Status.RUNNING}


def test_a_conditioned_world_wrench_gives_the_same_twists_as_the_raw_reading():
    """Issue 12, friction 1: step takes an already conditioned world wrench."""
    raw, world = controller(), controller()
    for cartesian in (raw, world):
        cartesian.reset()
    a = open_drawer(raw, 3.0, world_wrench=False)
    b = open_drawer(world, 3.0, world_wrench=True)
    assert a == b  # bit for bit


def test_a_goal_is_a_compliant_stop_the_attractor_halted_the_twist_still_yielding():
    cartesian = controller(SupervisorParams(path_length_goal_m=0.05))
    cartesian.reset()
    openings, _, statuses = open_drawer(cartesian, 6.0, world_wrench=False)
    assert Status.GOAL_REACHED in statuses and statuses[-1] is Status.GOAL_REACHED
    assert Status.GOAL_REACHED.holds_compliant and cartesian.operator.halted
    # compliant: the hand settles where the contact force vanishes, it no longer pushes on
    out = cartesian.step(DT, np.zeros(3), np.zeros(3), R, wrench_sensor=[0.0, 0, 0, 0, 0, 0])
    assert out.operator is not None and out.supervisor.status is Status.GOAL_REACHED
    assert openings[-1] < openings[-1000] + 0.02


@pytest.mark.parametrize(
    "direction",
    [
        defaults.estimator([1.0, 0.0, 0.0]),
        DirectionEstimatorParams.paper(0.5, [1.0, 0.0, 0.0]),
        FixedDirectionParams(0.5, [1.0, 0.0, 0.0]),
        PathFitDirectionParams(0.5, [1.0, 0.0, 0.0]),
        ForceAdaptiveDirectionParams(0.5, [1.0, 0.0, 0.0]),
    ],
    ids=["gated", "paper", "fixed", "epc", "adaptive"],
)
@settings(max_examples=20, deadline=None)
@given(
    d0=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: math.hypot(*v) > 0.1)
)
def test_reset_d0_reaches_every_direction_source(direction, d0):
    """Issue 12, friction 2: reset(d0) per trial, no new operator."""
    cartesian = controller(direction=direction)
    cartesian.reset(d0=d0)
    out = cartesian.step(DT, np.zeros(3), np.zeros(3), R, wrench_sensor=np.zeros(6))
    expected = np.array(d0) / np.linalg.norm(d0)
    np.testing.assert_allclose(out.operator.direction, expected, atol=1e-12)
    np.testing.assert_allclose(out.twist[:3], defaults.V_D_M_S * expected, atol=1e-12)
    cartesian.reset()  # back to the parameters' own d0
    out = cartesian.step(DT, np.zeros(3), np.zeros(3), R, wrench_sensor=np.zeros(6))
    np.testing.assert_allclose(out.operator.direction, [1.0, 0.0, 0.0])


def test_tare_is_subtracted_at_its_pose_and_needs_the_pose():
    cartesian = controller()
    bias = [1.0, -2.0, 3.0, 0.1, 0.2, -0.3]
    with pytest.raises(ParameterError, match="R_world_hand"):
        cartesian.reset(tare=bias)
    cartesian.reset(d0=AXIS, tare=bias, R_world_hand=R)
    out = cartesian.step(DT, np.zeros(3), np.zeros(3), R, wrench_sensor=bias)
    np.testing.assert_array_equal(out.operator.wrench, np.zeros(6))
    with pytest.raises(ParameterError, match="wrench_sensor at reset"):
        cartesian.reset(tare=[1e4, 0, 0, 0, 0, 0], R_world_hand=R)  # beyond the sensor range


def test_the_sensor_frame_is_rotated_into_the_world_through_the_hand():
    R_hand_sensor = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90° about z
    params = CartesianParams(
        defaults.operator(
            defaults.estimator(D0),
            conditioning=pliant.control.WrenchConditioningParams(cutoff_hz=None),
        ),
        R_hand_sensor=R_hand_sensor,
    )
    cartesian = CartesianController(params)
    cartesian.reset()
    out = cartesian.step(DT, np.zeros(3), np.zeros(3), R, wrench_sensor=[5.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(out.operator.wrench[:3], [0.0, 5.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    ("name", "change", "reason"),
    [
        ("dt", {"dt": 0.0}, "dt must be in"),
        ("dt", {"dt": 0.05}, "dt must be in"),
        ("dt", {"dt": math.nan}, "dt must be in"),
        ("v", {"v_world_hand": [math.nan, 0.0, 0.0]}, "non-finite"),
        ("p", {"p_world_hand": [0.0, math.inf, 0.0]}, "non-finite"),
        ("R", {"R_world_hand": np.full((3, 3), math.nan)}, "non-finite"),
        ("wrench", {"wrench_sensor": [math.nan, 0, 0, 0, 0, 0]}, "non-finite"),
        ("range", {"wrench_sensor": [500.0, 0, 0, 0, 0, 0]}, "outside the sensor's range"),
        ("speed", {"v_world_hand": [20.0, 0.0, 0.0]}, "hand velocity reading 20 m/s on axis 0"),
        ("age", {"input_age_s": 0.5}, "input age"),
    ],
)
def test_invalid_inputs_stop_safely_with_a_zero_twist(name, change, reason):
    cartesian = controller()
    cartesian.reset()
    inputs = still_inputs() | change
    out = cartesian.step(**inputs)
    np.testing.assert_array_equal(out.twist, np.zeros(6))
    assert out.supervisor.status in (Status.INVALID_INPUT, Status.STALE_INPUT)
    assert reason in out.supervisor.reason
    # latched: a valid tick after it stays stopped, the twist zero
    out = cartesian.step(DT, np.zeros(3), np.zeros(3), R, wrench_sensor=np.zeros(6))
    assert not out.supervisor.status.holds_compliant and not out.twist.any()


class _NaNDirection:
    """A broken direction source: its direction is NaN."""

    def reset(self, d0=None) -> None:
        pass

    def step(self, dt, v_world_hand, p_world_hand=None, f_world=None) -> DirectionEstimate:
        return DirectionEstimate(np.full(3, math.nan), np.zeros(3), True)


class _NaNDirectionParams:
    def build(self) -> pliant.control.DirectionSource:
        return _NaNDirection()


def test_a_non_finite_twist_is_not_sent():
    cartesian = controller(direction=_NaNDirectionParams())
    cartesian.reset()
    out = cartesian.step(DT, np.zeros(3), np.zeros(3), R, wrench_sensor=np.zeros(6))
    assert out.supervisor.status is Status.INVALID_OUTPUT
    assert "twist" in out.supervisor.reason
    np.testing.assert_array_equal(out.twist, np.zeros(6))


def test_lists_and_tuples_are_taken_as_vectors():
    """Issue 12, friction 8: a list is a vector, never an AttributeError."""
    a, b = controller(), controller()
    a.reset(d0=[1, 0, 0])
    b.reset(d0=(1, 0, 0))
    for _ in range(50):
        x = a.step(DT, np.array([0.01, 0.0, 0.0]), np.zeros(3), R, wrench_sensor=np.ones(6))
        y = b.step(1e-3, [0.01, 0, 0], (0, 0, 0), R.tolist(), wrench_sensor=[1] * 6)
        np.testing.assert_array_equal(x.twist, y.twist)
    z = controller()
    z.reset()
    out = z.step(DT, [0.0] * 3, [0.0] * 3, wrench_world=(1.0, 0, 0, 0, 0, 0))
    assert out.supervisor.status is Status.RUNNING


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"v_world_hand": np.zeros(4)}, r"v_world_hand must be a vector of shape \(3,\) \[m/s\]"),
        ({"p_world_hand": [[0.0, 0.0, 0.0]]}, r"p_world_hand must be a vector of shape \(3,\)"),
        ({"R_world_hand": np.eye(4)}, r"R_world_hand must be an array of shape \(3, 3\)"),
        ({"wrench_sensor": np.zeros(5)}, r"wrench_sensor must be a vector of shape \(6,\)"),
        ({"wrench_sensor": "six"}, "wrench_sensor must be a vector"),
        ({"dt": "1 ms"}, r"dt must be a number \[s\]"),
        ({"dt": None}, "dt must be a number"),
        ({"input_age_s": [0.0]}, "input_age_s must be a number"),
        ({"wrench_world": np.zeros(6)}, "exactly one of wrench_sensor and wrench_world"),
        ({"wrench_sensor": None}, "exactly one of wrench_sensor and wrench_world"),
        ({"R_world_hand": None}, "R_world_hand must be given with wrench_sensor"),
    ],
)
def test_wrong_shapes_raise_parameter_error_before_any_state_changes(change, match):
    cartesian = controller()
    cartesian.reset()
    inputs = still_inputs() | change
    with pytest.raises(ParameterError, match=match):
        cartesian.step(**inputs)
    assert cartesian.supervisor.state.status is Status.RUNNING
    assert cartesian.supervisor.path_length_m == 0.0


def test_rejects_bad_parameters():
    with pytest.raises(ParameterError, match="operator must be a OperatorParams"):
        CartesianParams(operator=None)
    with pytest.raises(ParameterError, match="supervisor must be a SupervisorParams"):
        CartesianParams(defaults.operator(defaults.estimator(D0)), supervisor={})
    with pytest.raises(ParameterError, match="R_hand_sensor"):
        CartesianParams(defaults.operator(defaults.estimator(D0)), R_hand_sensor=2 * np.eye(3))
    with pytest.raises(ParameterError, match="max_dt_s must be below"):
        CartesianParams(defaults.operator(defaults.estimator(D0)), SupervisorParams(max_dt_s=0.1))
    with pytest.raises(ParameterError, match="params must be a CartesianParams"):
        CartesianController(defaults.operator(defaults.estimator(D0)))
    with pytest.raises(ParameterError, match="d0"):
        controller().reset(d0=[0.0, 0.0, 0.0])


def test_the_whole_body_controller_is_the_cartesian_mode_plus_ik():
    """Issue 12, item 1: one copy of the wiring; WholeBodyController holds a Cartesian mode."""
    assert {"CartesianController", "CartesianParams", "CartesianOutput"} <= set(
        pliant.control.__all__
    )
    from tests.control.test_controller import PARAMS, ROBOT

    whole_body = pliant.control.WholeBodyController(PARAMS, ROBOT)
    assert isinstance(whole_body.cartesian, CartesianController)
    assert whole_body.operator is whole_body.cartesian.operator
    assert whole_body.supervisor is whole_body.cartesian.supervisor


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_dt_arrives_each_tick_whatever_the_nominal_period(seed):
    """Issue 12, friction 7: nominal_dt_s sizes a buffer only; each tick's own dt (here
    0.2–10 ms at random, against a nominal 1 ms) weights the SMA, so a steady hand velocity
    is measured as it is and the attractor runs at v_d."""
    rng = np.random.default_rng(seed)
    estimator = DirectionEstimatorParams.paper(0.5, [1.0, 0.0, 0.0], nominal_dt_s=1e-3)
    cartesian = controller(direction=estimator)
    cartesian.reset()
    v = np.array([0.0, 0.02, 0.0])
    for _ in range(300):
        dt = float(rng.uniform(2e-4, 1e-2))
        out = cartesian.step(dt, v, np.zeros(3), R, wrench_sensor=np.zeros(6))
        assert out.supervisor.status is Status.RUNNING
    np.testing.assert_allclose(out.operator.v_filtered, v, atol=1e-12)
    np.testing.assert_allclose(out.operator.direction, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(out.twist[:3], defaults.V_D_M_S * out.operator.direction)


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(["v_world_hand", "p_world_hand", "R_world_hand", "wrench_sensor"]),
    index=st.integers(0, 8),
    bad=st.sampled_from([math.nan, math.inf, -math.inf]),
    ticks=st.integers(0, 30),
)
def test_a_non_finite_input_at_any_tick_is_a_safe_stop_never_a_nan_twist(name, index, bad, ticks):
    """Issue 12, item 3: NaN or inf in any entry of any input stops safely: zero twist."""
    cartesian = controller()
    cartesian.reset()
    for _ in range(ticks):
        out = cartesian.step(**still_inputs())
        assert out.supervisor.status is Status.RUNNING
    inputs = still_inputs()
    value = np.array(inputs[name], dtype=float)  # a copy
    value.flat[index % value.size] = bad
    out = cartesian.step(**(inputs | {name: value}))
    assert out.supervisor.status is Status.INVALID_INPUT
    assert "non-finite" in out.supervisor.reason
    np.testing.assert_array_equal(out.twist, np.zeros(6))
