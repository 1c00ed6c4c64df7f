"""Tests of the supervisor: limits, goal, stall, invalid and stale inputs, latching."""

import math

import numpy as np
import pytest

from pliant.control.supervisor import Status, Supervisor, SupervisorParams

STILL = np.zeros(3)
MOVING = np.array([0.02, 0.0, 0.0])


def wrench(f=(0.0, 0.0, 0.0), m=(0.0, 0.0, 0.0)):
    return np.array([*f, *m], dtype=float)


def run(sup, seconds, w, v, dt=1e-3):
    state = sup.state
    for _ in range(round(seconds / dt)):
        sup.check_inputs(dt, 0.0, w, v)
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
    params = SupervisorParams(stall_force_n=30.0, stall_time_s=1.0, stall_speed_m_s=0.002)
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
def test_non_finite_inputs_stop_without_holding_compliant(bad):
    for signals in ((wrench((bad, 0.0, 0.0)), MOVING), (wrench(), np.array([0.0, bad, 0.0]))):
        sup = Supervisor(SupervisorParams())
        state = sup.check_inputs(1e-3, 0.0, *signals)
        assert state.status is Status.INVALID_INPUT
        assert "non-finite" in state.reason
        assert not state.status.holds_compliant
        # Latched: the second check of the tick keeps the verdict.
        assert sup.step(1e-3, wrench(), MOVING).status is Status.INVALID_INPUT
    sup = Supervisor(SupervisorParams())
    assert sup.check_inputs(bad, 0.0, wrench()).status is Status.INVALID_INPUT
    assert Supervisor(SupervisorParams()).check_inputs(0.0, 0.0).status is Status.INVALID_INPUT


def test_stale_inputs_stop():
    sup = Supervisor(SupervisorParams(max_input_age_s=0.005))
    assert sup.check_inputs(1e-3, 0.004, wrench(), MOVING).status is Status.RUNNING
    state = sup.check_inputs(1e-3, 0.02, wrench(), MOVING)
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
    ):
        with pytest.raises(ValueError, match=name):
            SupervisorParams(**{name: value})
