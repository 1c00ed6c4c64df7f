"""Tests of the supervisor: limits, goal, stall, invalid and stale inputs, latching."""

import math
import re

import numpy as np
import pytest

from pliant.control.supervisor import Status, Supervisor, SupervisorParams

STILL = np.zeros(3)
MOVING = np.array([0.02, 0.0, 0.0])
Q, QDOT, TAU = np.zeros(10), np.zeros(10), np.zeros(7)  # joint inputs of a robot at rest


def check(sup, w, *, dt=1e-3, age=0.0, q=Q, qdot=QDOT, tau=TAU):
    """``sup.check_inputs`` on a tick's raw inputs (by default a robot at rest)."""
    return sup.check_inputs(dt, age, w, q, qdot, tau)


def wrench(f=(0.0, 0.0, 0.0), m=(0.0, 0.0, 0.0)):
    return np.array([*f, *m], dtype=float)


def run(sup, seconds, w, v, dt=1e-3):
    state = sup.state
    for _ in range(round(seconds / dt)):
        check(sup, w, dt=dt)
        state = sup.step(dt, w, v)
    return state


def test_runs_while_nothing_is_wrong():
    sup = Supervisor(SupervisorParams())
    state = run(sup, 1.0, wrench((10.0, 0.0, 0.0)), MOVING)
    assert state.status is Status.RUNNING
    assert state.reason == ""
    assert state.path_length_m == pytest.approx(0.02, rel=1e-6)


def test_force_and_torque_limits_stop_and_latch():
    sup = Supervisor(SupervisorParams(force_limit_n=50.0))
    state = sup.step(1e-3, wrench((30.0, 40.0, 1.0)), MOVING)
    assert state.status is Status.FORCE_LIMIT
    assert "50.0 N" in state.reason
    assert state.status.holds_compliant
    # Latched: a harmless tick afterwards does not clear it.
    assert sup.step(1e-3, wrench(), MOVING).status is Status.FORCE_LIMIT
    sup.reset()
    assert sup.step(1e-3, wrench(), MOVING).status is Status.RUNNING
    sup = Supervisor(SupervisorParams(torque_limit_nm=2.0))
    assert sup.step(1e-3, wrench(m=(0.0, 0.0, 2.5)), MOVING).status is Status.TORQUE_LIMIT


def test_goal_reached_after_path_length():
    sup = Supervisor(SupervisorParams(path_length_goal_m=0.05))
    assert run(sup, 2.4, wrench(), MOVING).status is Status.RUNNING
    state = run(sup, 0.2, wrench(), MOVING)
    assert state.status is Status.GOAL_REACHED
    assert state.path_length_m == pytest.approx(0.05, abs=1e-4)


def test_stall_needs_stillness_and_force_for_the_set_time():
    params = SupervisorParams(
        stall_force_n=30.0,
        stall_time_s=1.0,
        stall_speed_m_s=0.002,
        max_force_step_n=None,  # the force below steps from 20 to 40 N between calls
    )
    # Still but with a small force (a latch being loaded): not a stall.
    sup = Supervisor(params)
    assert run(sup, 3.0, wrench((20.0, 0.0, 0.0)), STILL).status is Status.RUNNING
    # Moving under a large force: not a stall.
    assert run(sup, 3.0, wrench((40.0, 0.0, 0.0)), MOVING).status is Status.RUNNING
    # Still under a large force: stall after 1 s, not before.
    assert run(sup, 0.9, wrench((40.0, 0.0, 0.0)), STILL).status is Status.RUNNING
    state = run(sup, 0.2, wrench((40.0, 0.0, 0.0)), STILL)
    assert state.status is Status.STALLED
    assert "still" in state.reason


def test_a_still_hand_under_a_rising_force_is_loading_a_latch_not_stalled():
    params = SupervisorParams(stall_force_n=30.0, stall_time_s=1.0, stall_force_rise_n=2.0)
    sup = Supervisor(params)
    # The attractor loading a held latch: 40 N rising at K·v_d = 3 N/s for 10 s.
    for k in range(10_000):
        state = sup.step(1e-3, wrench((40.0 + 3e-3 * k, 0.0, 0.0)), STILL)
        assert state.status is Status.RUNNING
    # The force levels off (here at 70 N): a stall within the 1 s window (which began at the
    # last 2 N of rise).
    assert run(sup, 1.0, wrench((70.0, 0.0, 0.0)), STILL).status is Status.STALLED


def test_a_force_rising_slower_than_the_threshold_still_stalls():
    params = SupervisorParams(stall_force_n=30.0, stall_time_s=1.0, stall_force_rise_n=2.0)
    sup = Supervisor(params)
    statuses = [
        sup.step(1e-3, wrench((40.0 + 1e-3 * k, 0.0, 0.0)), STILL).status for k in range(1100)
    ]
    assert statuses[900] is Status.RUNNING  # 1 N/s: under 2 N within the 1 s window
    assert statuses[-1] is Status.STALLED


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("where", ["wrench", "q", "qdot", "tau_ff", "age"])
def test_non_finite_inputs_stop_without_holding_compliant(bad, where):
    signals = {"wrench": wrench(), "q": Q.copy(), "qdot": QDOT.copy(), "tau": TAU.copy()}
    age = bad if where == "age" else 0.0
    if where != "age":
        signals["tau" if where == "tau_ff" else where][2] = bad
    sup = Supervisor(SupervisorParams())
    w = signals.pop("wrench")
    state = check(sup, w, **signals, age=age)
    assert state.status is Status.INVALID_INPUT
    assert "non-finite" in state.reason
    assert not state.status.holds_compliant
    # Latched: the second check of the tick keeps the verdict.
    assert sup.step(1e-3, wrench(), MOVING).status is Status.INVALID_INPUT


@pytest.mark.parametrize("dt", [math.nan, math.inf, -math.inf, 0.0])
def test_a_non_finite_or_zero_dt_is_invalid_input(dt):
    state = check(Supervisor(SupervisorParams()), wrench(), dt=dt)
    assert state.status is Status.INVALID_INPUT
    assert state.reason.startswith("dt must be")


def test_stale_inputs_stop():
    sup = Supervisor(SupervisorParams(max_input_age_s=0.005))
    assert check(sup, wrench(), age=0.004).status is Status.RUNNING
    state = check(sup, wrench(), age=0.02)
    assert state.status is Status.STALE_INPUT
    assert "20.0 ms" in state.reason


def test_rejects_bad_parameters():
    for name, value in (
        ("force_limit_n", 0.0),
        ("torque_limit_nm", -1.0),
        ("stall_speed_m_s", 0.0),
        ("stall_force_n", -1.0),
        ("stall_force_rise_n", -0.1),
        ("stall_time_s", math.nan),
        ("path_length_goal_m", 0.0),
        ("max_input_age_s", 0.0),
        ("max_dt_s", 0.0),
        ("max_dt_s", math.inf),
        ("force_range_n", -400.0),
        ("torque_range_nm", math.nan),
        ("max_force_step_n", 0.0),
        ("max_torque_step_nm", -1.0),
        ("max_repeated_readings", 0),
        ("max_repeated_readings", 2.5),
        ("joint_speed_range", 0.0),
    ):
        with pytest.raises(ValueError, match=f"^{name} "):
            SupervisorParams(**{name: value})


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"force_range_n": 50.0}, "force_range_n must exceed force_limit_n (80 N)"),
        ({"torque_range_nm": 10.0}, "torque_range_nm must exceed torque_limit_nm (10 N·m)"),
        ({"force_limit_n": 500.0}, "force_range_n must exceed force_limit_n (500 N)"),
    ],
)
def test_a_limit_beyond_the_sensors_range_is_refused(kwargs, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        SupervisorParams(**kwargs)
    SupervisorParams(**{**kwargs, "force_range_n": None, "torque_range_nm": None})  # unchecked


# --- the raw F/T reading: range, jumps, repetition (issue 14, defect 1) ----------------------


@pytest.mark.parametrize("axis, limit", [(0, 400.0), (2, -400.0), (3, 40.0), (5, -40.0)])
def test_a_reading_beyond_the_sensors_range_on_any_axis_is_invalid(axis, limit):
    at_range = np.zeros(6)
    at_range[axis] = limit
    assert check(Supervisor(SupervisorParams()), at_range).status is Status.RUNNING
    beyond = at_range.copy()
    beyond[axis] = math.nextafter(limit, 2.0 * limit)
    state = check(Supervisor(SupervisorParams()), beyond)
    assert state.status is Status.INVALID_INPUT
    assert "outside the sensor's range" in state.reason
    assert not state.status.holds_compliant
    off = SupervisorParams(force_range_n=None, torque_range_nm=None)
    assert check(Supervisor(off), 1e6 * beyond).status is Status.RUNNING


@pytest.mark.parametrize("axis, step", [(1, 50.0), (4, 5.0)])
def test_a_jump_beyond_the_step_limit_in_one_sample_is_invalid(axis, step):
    def jump(size: float) -> Status:
        sup = Supervisor(SupervisorParams())
        base = wrench((12.0, -3.0, 20.0), (0.5, 0.2, -1.0))
        check(sup, base)
        moved = base.copy()
        moved[axis] -= size
        return check(sup, moved)

    assert jump(step).status is Status.RUNNING  # at the limit: a sample a sensor can give
    state = jump(math.nextafter(step, 2.0 * step))
    assert state.status is Status.INVALID_INPUT
    assert "jumped by" in state.reason and "in one sample" in state.reason


def test_the_first_reading_after_reset_is_compared_with_the_tare_reading():
    tare = wrench((1.0, 2.0, -12.0), (0.1, 0.0, 0.2))
    sup = Supervisor(SupervisorParams())
    sup.reset(tare)
    assert check(sup, tare + wrench((60.0, 0.0, 0.0))).status is Status.INVALID_INPUT
    sup.reset()  # no tare reading: the first sample is checked against the range only
    assert check(sup, tare + wrench((60.0, 0.0, 0.0))).status is Status.RUNNING


@pytest.mark.parametrize("bad", [wrench((401.0, 0.0, 0.0)), wrench(m=(0.0, 0.0, 1e9))])
def test_reset_refuses_a_tare_reading_outside_the_sensors_range(bad):
    with pytest.raises(ValueError, match=r"^wrench_sensor at reset: F/T"):
        Supervisor(SupervisorParams()).reset(bad)


def test_a_reading_repeated_too_often_is_a_frozen_stream():
    sup = Supervisor(SupervisorParams(max_repeated_readings=3))
    frozen = wrench((3.0, -1.0, 12.0))
    statuses = [check(sup, frozen).status for _ in range(5)]
    assert statuses[:4] == [Status.RUNNING] * 4  # the first reading and 3 repeats
    assert statuses[4] is Status.INVALID_INPUT
    assert "unchanged for 4 samples (at most 3): a frozen sensor stream" in sup.state.reason
    # Any change of any axis restarts the count.
    sup = Supervisor(SupervisorParams(max_repeated_readings=3))
    for k in range(20):
        reading = frozen.copy()
        reading[5] += 1e-12 * (k // 3)  # each value three times in a row
        assert check(sup, reading).status is Status.RUNNING
    # Off by default: a noise-free reading may repeat.
    sup = Supervisor(SupervisorParams())
    assert run(sup, 1.0, frozen, MOVING).status is Status.RUNNING


@pytest.mark.parametrize("joint", [0, 4, 9])
def test_a_joint_velocity_no_joint_reaches_is_an_encoder_fault(joint):
    """An encoder glitch of 0.2 rad reads as 200 rad/s for one tick: refused before the joint
    PD turns it into a torque jerk (in the simulated trials the fastest reading is 1.9)."""
    qdot = QDOT.copy()
    qdot[joint] = -10.0
    assert check(Supervisor(SupervisorParams()), wrench(), qdot=qdot).status is Status.RUNNING
    qdot[joint] = -200.0
    state = check(Supervisor(SupervisorParams()), wrench(), qdot=qdot)
    assert state.status is Status.INVALID_INPUT
    assert state.reason == (
        f"joint velocity reading 200 on joint {joint}, beyond ±10 (rad/s or m/s): an encoder fault"
    )
    off = SupervisorParams(joint_speed_range=None)
    assert check(Supervisor(off), wrench(), qdot=qdot).status is Status.RUNNING


# --- dt and input age (issue 14, defect 3) ---------------------------------------------------


@pytest.mark.parametrize("dt", [0.0, -1e-3, 0.0100001, 0.1, 1e300, math.inf, math.nan])
def test_a_dt_outside_0_to_max_dt_s_is_invalid_input(dt):
    state = check(Supervisor(SupervisorParams()), wrench(), dt=dt)
    assert state.status is Status.INVALID_INPUT
    assert state.reason.startswith("dt must be in (0, 10 ms], got ")
    assert check(Supervisor(SupervisorParams()), wrench(), dt=0.01).status is Status.RUNNING


def test_a_negative_input_age_is_invalid_input():
    state = check(Supervisor(SupervisorParams()), wrench(), age=-5.0)
    assert state.status is Status.INVALID_INPUT
    assert state.reason == "input age must be >= 0 s, got -5 s"
    assert check(Supervisor(SupervisorParams()), wrench()).status is Status.RUNNING


# --- escalation and outputs ------------------------------------------------------------------


@pytest.mark.parametrize(
    "dt, age, reading, status",
    [
        (1e-3, 0.0, wrench((math.nan, 0.0, 0.0)), Status.INVALID_INPUT),
        (0.5, 0.0, wrench(), Status.INVALID_INPUT),
        (1e-3, 0.0, wrench((1e5, 0.0, 0.0)), Status.INVALID_INPUT),
        (1e-3, 0.02, wrench(), Status.STALE_INPUT),
    ],
)
def test_an_invalid_input_during_a_compliant_stop_escalates_it(dt, age, reading, status):
    """A force limit keeps the admittance yielding; what it would yield to must still be a
    valid reading. The compliant stop becomes a safe stop and the reason keeps both."""
    sup = Supervisor(SupervisorParams())
    assert sup.step(1e-3, wrench((90.0, 0.0, 0.0)), STILL).status is Status.FORCE_LIMIT
    valid = check(sup, wrench())
    assert valid.status is Status.FORCE_LIMIT  # a valid input keeps the compliant stop
    state = check(sup, reading, dt=dt, age=age)
    assert state.status is status
    assert state.reason.endswith("(during force_limit: contact force 90.0 N exceeds 80.0 N)")
    # A safe stop is final: later inputs, valid or not, keep it.
    assert check(sup, wrench((math.nan, 0.0, 0.0))) == state
    assert check(sup, wrench()) == state


def test_non_finite_commands_are_an_invalid_output():
    sup = Supervisor(SupervisorParams())
    twist, qdot, tau = np.zeros(6), np.zeros(10), np.zeros(7)
    assert sup.check_outputs(twist, qdot, tau).status is Status.RUNNING
    bad_tau = tau.copy()
    bad_tau[3] = math.nan
    state = sup.check_outputs(twist, qdot, bad_tau)
    assert state.status is Status.INVALID_OUTPUT
    assert state.reason == "non-finite command (tau): not sent"
    assert not state.status.holds_compliant
    assert sup.check_outputs(twist, qdot, tau) == state  # latched
    sup = Supervisor(SupervisorParams())
    huge = np.full(6, 1e308)  # finite, but no command: their sum overflows
    assert "a sum beyond 1e308" in sup.check_outputs(huge, qdot, tau).reason
    # During a compliant stop the commands still flow, and are still checked.
    sup = Supervisor(SupervisorParams())
    sup.step(1e-3, wrench((90.0, 0.0, 0.0)), STILL)
    assert sup.check_outputs(twist, qdot, tau).status is Status.FORCE_LIMIT
    assert sup.check_outputs(np.full(6, math.inf), qdot, tau).status is Status.INVALID_OUTPUT
