"""Tests of pliant.control.closing and the reversal of the controllers: open a numpy drawer, then
close it with the same method reversed; the end stop found from the force while the hand
stops, a catch near closed pushed through, the approach speed capped."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.control import ClosingParams, EndStopDetector, defaults
from pliant.control.cartesian import CartesianController, CartesianParams
from pliant.control.supervisor import Status, Supervisor, SupervisorParams
from pliant.errors import ParameterError

DT = 1e-3  # [s]
AXIS = np.array([-1.0, 0.0, 0.0])  # the drawer opens towards the robot
D0 = np.array([-1.0, 0.0, -1.0]) / math.sqrt(2.0)  # 45° off, downward
R = np.eye(3)
TRAVEL_M = 0.4
GRASP_N_M = 2e4


class Drawer:
    """A numpy drawer between end stops at 0 (closed) and TRAVEL_M, held by an ideal hand
    through a stiff grasp; friction 2 N, a catch of ``catch_n`` within 2 cm of closed and a
    force ``closing_n`` pulling it closed (a lid's weight)."""

    def __init__(self, catch_n: float = 0.0, closing_n: float = 0.0) -> None:
        self.p = np.zeros(3)  # the hand [m]
        self.v = np.zeros(3)
        self.s, self.s_dot = 0.0, 0.0
        self.catch_n, self.closing_n = catch_n, closing_n
        self.impact_m_s: float | None = None  # the drawer's speed as it reached closed
        self.direction: np.ndarray | None = None  # the controller's last d

    def run(self, cartesian: CartesianController, seconds: float) -> list[tuple]:
        """Per tick: (opening [m], |f| [N], status, twist along d [m/s])."""
        rows = []
        for _ in range(round(seconds / DT)):
            f_hand = -GRASP_N_M * (self.p - self.s * AXIS)
            reading = np.concatenate((f_hand, np.zeros(3)))
            out = cartesian.step(DT, self.v, self.p, R, wrench_sensor=reading)
            self.v = out.twist[:3].copy()
            self.p = self.p + DT * self.v
            pull = float(-f_hand @ AXIS) - self.closing_n
            resist = 2.0 + (self.catch_n if self.s < 0.02 else 0.0)
            if self.s_dot != 0.0 or abs(pull) > resist:
                sign = np.sign(self.s_dot) if self.s_dot != 0.0 else np.sign(pull)
                self.s_dot += DT * (pull - resist * sign) / 2.0
                self.s += DT * self.s_dot
            if self.s <= 0.0 and self.s_dot < 0.0:  # the closed end stop
                if self.impact_m_s is None:
                    self.impact_m_s = -self.s_dot
                self.s, self.s_dot = 0.0, 0.0
            if self.s >= TRAVEL_M:
                self.s, self.s_dot = TRAVEL_M, min(self.s_dot, 0.0)
            along = 0.0
            if out.operator is not None:
                self.direction = out.operator.direction
                along = float(out.twist[:3] @ self.direction)
            rows.append((self.s, float(np.linalg.norm(f_hand)), out.supervisor.status, along))
        return rows


def opened(drawer: Drawer) -> tuple[CartesianController, np.ndarray]:
    """The controller after opening ``drawer`` 15 cm (a path-length goal, a compliant stop)
    and its last direction estimate."""
    cartesian = CartesianController(
        CartesianParams(
            defaults.operator(defaults.estimator(D0)),
            SupervisorParams(path_length_goal_m=0.15),
        )
    )
    cartesian.reset()
    drawer.run(cartesian, 12.0)
    assert cartesian.supervisor.state.status is Status.GOAL_REACHED
    assert drawer.direction is not None
    return cartesian, drawer.direction


@pytest.mark.parametrize("catch_n", [0.0, 30.0], ids=["free", "30 N catch"])
def test_reversed_the_drawer_closes_and_stops_on_the_end_stop(catch_n):
    drawer = Drawer(catch_n=catch_n)
    cartesian, direction = opened(drawer)
    assert drawer.s > 0.12
    cartesian.reverse(-direction)
    assert cartesian.closing and cartesian.supervisor.state.status is Status.RUNNING
    rows = drawer.run(cartesian, 25.0)
    statuses = [row[2] for row in rows]
    assert statuses[-1] is Status.GOAL_REACHED
    assert cartesian.supervisor.state.reason.startswith("end stop")
    assert drawer.s == 0.0  # on the stop, through the catch
    stopped = statuses.index(Status.GOAL_REACHED)
    assert rows[stopped][0] == 0.0  # not before
    assert max(row[1] for row in rows) < defaults.SUPERVISOR.force_limit_n
    assert drawer.impact_m_s is not None and drawer.impact_m_s <= 0.05
    assert cartesian.operator.halted


def test_the_speed_along_d_is_capped_when_the_mechanism_pulls_the_hand():
    drawer = Drawer()
    cartesian, direction = opened(drawer)
    drawer.closing_n = 25.0  # the admittance alone would add 25 / 150 = 0.17 m/s
    cap = 0.02
    cartesian.reverse(-direction, ClosingParams(max_speed_m_s=cap))
    rows = drawer.run(cartesian, 30.0)
    assert max(row[3] for row in rows) <= cap + 1e-12
    assert drawer.impact_m_s is not None and drawer.impact_m_s <= cap + 1e-3
    assert rows[-1][2] is Status.GOAL_REACHED


def test_without_the_cap_the_pulled_drawer_hits_the_stop_at_v_d():
    """The cap is what keeps the approach at 2 cm/s above: without it the drawer meets the
    stop at about v_d (3 cm/s; the stiffness along d holds the pull at a lead f / K)."""
    drawer = Drawer()
    cartesian, direction = opened(drawer)
    drawer.closing_n = 25.0
    cartesian.reverse(-direction, ClosingParams(max_speed_m_s=0.5))
    drawer.run(cartesian, 15.0)
    assert drawer.impact_m_s is not None and drawer.impact_m_s > 0.025


def test_reset_ends_the_closing_mode():
    cartesian, direction = opened(Drawer())
    cartesian.reverse(-direction)
    cartesian.reset()
    assert not cartesian.closing


def test_reverse_checks_its_arguments_before_any_change():
    cartesian, _ = opened(Drawer())
    with pytest.raises(ParameterError, match="d0"):
        cartesian.reverse([0.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="closing"):
        cartesian.reverse([1.0, 0.0, 0.0], closing=3.0)  # type: ignore[arg-type]
    assert cartesian.supervisor.state.status is Status.GOAL_REACHED  # unchanged
    assert not cartesian.closing


def test_the_detector_needs_force_against_d_and_a_still_hand_for_its_time():
    detector = EndStopDetector(ClosingParams(force_n=45.0, speed_m_s=0.002, time_s=0.2))
    still, moving = (0.0, 0.001, 0.0), (0.0, 0.01, 0.0)
    assert not any(detector.step(DT, -50.0, moving) for _ in range(500))
    assert not any(detector.step(DT, 50.0, still) for _ in range(500))  # pulled along d
    assert not any(detector.step(DT, -40.0, still) for _ in range(500))  # below force_n
    hits = [detector.step(DT, -50.0, still) for _ in range(250)]
    assert hits.index(True) == 199  # 200 ticks of 1 ms
    detector.step(DT, -50.0, moving)
    assert detector.still_s == 0.0


@pytest.mark.parametrize(
    "name, value",
    [
        ("max_speed_m_s", 0.0),
        ("max_speed_m_s", 0.6),
        ("force_n", -1.0),
        ("speed_m_s", math.nan),
        ("time_s", 0.0),
    ],
)
def test_closing_params_are_validated(name, value):
    with pytest.raises(ParameterError, match=name):
        ClosingParams(**{name: value})


def test_supervisor_restart_runs_again_and_keeps_the_jump_check():
    supervisor = Supervisor(SupervisorParams(path_length_goal_m=0.01))
    reading = np.zeros(6)
    zero = np.zeros(3)
    supervisor.reset(reading)
    supervisor.step(DT, np.zeros(6), np.array([20.0, 0.0, 0.0]))
    assert supervisor.state.status is Status.GOAL_REACHED
    supervisor.restart()
    assert supervisor.state.status is Status.RUNNING and supervisor.path_length_m == 0.0
    jumped = np.array([60.0, 0, 0, 0, 0, 0])
    state = supervisor.check_inputs(DT, 0.0, jumped, zero, zero, zero)
    assert state.status is Status.INVALID_INPUT and "jumped" in state.reason
    assert supervisor.end_reached("end stop").status is Status.INVALID_INPUT  # kept


def test_supervisor_restart_takes_the_new_operation_s_goal_and_reset_restores_the_params():
    supervisor = Supervisor(SupervisorParams(path_length_goal_m=0.01))
    supervisor.restart(path_length_goal_m=0.05)
    fast = np.array([1.0, 0.0, 0.0])  # 1 mm a tick
    states = [supervisor.step(DT, np.zeros(6), fast).status for _ in range(60)]
    assert states.index(Status.GOAL_REACHED) == 49  # 5 cm, not the params' 1 cm
    supervisor.restart()  # no goal: runs on
    assert all(supervisor.step(DT, np.zeros(6), fast).status is Status.RUNNING for _ in range(60))
    supervisor.reset()
    states = [supervisor.step(DT, np.zeros(6), fast).status for _ in range(20)]
    assert states.index(Status.GOAL_REACHED) == 9
    with pytest.raises(ParameterError, match="path_length_goal_m"):
        supervisor.restart(path_length_goal_m=-1.0)
