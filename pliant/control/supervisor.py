"""Supervisor: decides each tick whether the operation may go on, and if not, why it stopped.

Checks, in order of precedence: invalid inputs (NaN/inf), stale inputs, the force and moment
limits, the path-length goal, and stall (the hand still while the force is high and no longer
rising: the controller is blocked, e.g. by the robot's own limits). A stop latches until
:meth:`Supervisor.reset`.

A hand that is still while the force keeps rising is not stalled: that is the attractor loading
a latch (eq. 1: the force grows as the attractor advances while the hand is held), and with d0
off by θ a latch of F needs a force of about F / cos θ along d0 (80 N for 40 N at 60°). A locked
mechanism or an end stop ends at the force limit instead.

What a stop means is up to the caller; :class:`pliant.control.controller.WholeBodyController`
holds the hand compliant (attractor halted, admittance still yielding) for a force limit, goal or
stall, and commands zero joint velocity for invalid or stale inputs, when the admittance itself
cannot be trusted.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pliant.control import checks


class Status(enum.Enum):
    """Why the supervisor let the operation run or stopped it."""

    RUNNING = "running"
    INVALID_INPUT = "invalid_input"
    STALE_INPUT = "stale_input"
    FORCE_LIMIT = "force_limit"
    TORQUE_LIMIT = "torque_limit"
    GOAL_REACHED = "goal_reached"
    STALLED = "stalled"

    @property
    def holds_compliant(self) -> bool:
        """Whether the stop keeps the admittance running (the inputs are still valid)."""
        return self in _COMPLIANT_STOPS  # a set built once: read every tick


_COMPLIANT_STOPS = frozenset(
    (Status.FORCE_LIMIT, Status.TORQUE_LIMIT, Status.GOAL_REACHED, Status.STALLED)
)


@dataclass(frozen=True, eq=False)
class SupervisorParams:
    """Limits and goals of one operation.

    Attributes:
        force_limit_n: stop when the contact force norm exceeds this [N], > 0.
        torque_limit_nm: stop when the contact moment norm exceeds this [N·m], > 0.
        stall_speed_m_s: the hand counts as still below this filtered speed [m/s], > 0.
        stall_force_n: a still hand counts as stalled only while the force exceeds this [N],
            ≥ 0.
        stall_force_rise_n: ... and only while the force rises by less than this within
            ``stall_time_s`` [N], ≥ 0: a force still rising is a latch being loaded.
        stall_time_s: how long the hand must be stalled before stopping [s], > 0.
        path_length_goal_m: stop once the hand has travelled this far along its filtered
            path [m]; None means no goal.
        max_input_age_s: inputs older than this are stale [s], > 0.
    """

    force_limit_n: float = 80.0
    torque_limit_nm: float = 10.0
    stall_speed_m_s: float = 0.002
    stall_force_n: float = 45.0
    stall_force_rise_n: float = 2.0
    stall_time_s: float = 2.0
    path_length_goal_m: float | None = None
    max_input_age_s: float = 0.005

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "force_limit_n", checks.positive("force_limit_n", self.force_limit_n)
        )
        object.__setattr__(
            self, "torque_limit_nm", checks.positive("torque_limit_nm", self.torque_limit_nm)
        )
        object.__setattr__(
            self, "stall_speed_m_s", checks.positive("stall_speed_m_s", self.stall_speed_m_s)
        )
        object.__setattr__(
            self, "stall_force_n", checks.non_negative("stall_force_n", self.stall_force_n)
        )
        object.__setattr__(
            self,
            "stall_force_rise_n",
            checks.non_negative("stall_force_rise_n", self.stall_force_rise_n),
        )
        object.__setattr__(self, "stall_time_s", checks.positive("stall_time_s", self.stall_time_s))
        if self.path_length_goal_m is not None:
            object.__setattr__(
                self,
                "path_length_goal_m",
                checks.positive("path_length_goal_m", self.path_length_goal_m),
            )
        object.__setattr__(
            self, "max_input_age_s", checks.positive("max_input_age_s", self.max_input_age_s)
        )


class SupervisorState(NamedTuple):
    """The verdict of one tick."""

    status: Status
    reason: str  # human-readable, empty while running
    path_length_m: float  # hand path travelled so far (filtered velocity integrated) [m]


class Supervisor:
    """Per-tick safety and goal checks; a stop latches until :meth:`reset`."""

    def __init__(self, params: SupervisorParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Back to running, path length and stall timer at zero."""
        self.path_length_m = 0.0
        self._stall_time_s = 0.0
        self._stall_force_n = 0.0  # the force when the current stall window began [N]
        self._state = SupervisorState(Status.RUNNING, "", 0.0)

    @property
    def state(self) -> SupervisorState:
        """The latest verdict."""
        return self._state

    def _stop(self, status: Status, reason: str) -> SupervisorState:
        self._state = SupervisorState(status, reason, self.path_length_m)
        return self._state

    def check_inputs(self, dt: float, input_age_s: float, *signals: np.ndarray) -> SupervisorState:
        """First check of a tick, before any input reaches a filter: NaN/inf and staleness.

        Args:
            dt: timestep in [s].
            input_age_s: age of the oldest input used this tick [s].
            signals: the raw inputs of the tick (joint positions, velocities, F/T reading...).
        """
        if self._state.status is not Status.RUNNING:
            return self._state
        total = dt + input_age_s
        for signal in signals:  # a NaN or inf anywhere makes the sum non-finite
            total += sum(signal.tolist())
        if not math.isfinite(total):
            return self._stop(Status.INVALID_INPUT, "non-finite input (NaN or inf)")
        if dt <= 0.0:
            return self._stop(Status.INVALID_INPUT, f"dt must be > 0 s, got {dt}")
        if input_age_s > self.params.max_input_age_s:
            return self._stop(
                Status.STALE_INPUT,
                f"input age {input_age_s * 1e3:.1f} ms exceeds "
                f"{self.params.max_input_age_s * 1e3:.1f} ms",
            )
        return self._state

    def step(self, dt: float, wrench: np.ndarray, v_hand_filtered: np.ndarray) -> SupervisorState:
        """Second check of a tick, on the conditioned signals: limits, goal, stall.

        Args:
            dt: timestep in [s], > 0 (checked by :meth:`check_inputs`).
            wrench: conditioned contact wrench on the hand (f [N], m [N·m]), shape (6,).
            v_hand_filtered: filtered hand velocity [m/s], shape (3,) (the estimator's SMA).
        """
        if self._state.status is not Status.RUNNING:
            return self._state
        p = self.params
        fx, fy, fz, mx, my, mz = wrench.tolist()
        force = math.sqrt(fx * fx + fy * fy + fz * fz)
        if force > p.force_limit_n:
            return self._stop(
                Status.FORCE_LIMIT, f"contact force {force:.1f} N exceeds {p.force_limit_n:.1f} N"
            )
        moment = math.sqrt(mx * mx + my * my + mz * mz)
        if moment > p.torque_limit_nm:
            return self._stop(
                Status.TORQUE_LIMIT,
                f"contact moment {moment:.2f} N·m exceeds {p.torque_limit_nm:.2f} N·m",
            )
        vx, vy, vz = v_hand_filtered.tolist()
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        self.path_length_m += speed * dt
        if p.path_length_goal_m is not None and self.path_length_m >= p.path_length_goal_m:
            return self._stop(
                Status.GOAL_REACHED, f"path length {self.path_length_m:.3f} m reached"
            )
        if speed < p.stall_speed_m_s and force > p.stall_force_n:
            if self._stall_time_s == 0.0 or force > self._stall_force_n + p.stall_force_rise_n:
                self._stall_time_s = 0.0  # a new window (the force still rises: loading)
                self._stall_force_n = force
            self._stall_time_s += dt
            if self._stall_time_s >= p.stall_time_s:
                return self._stop(
                    Status.STALLED,
                    f"hand still (< {p.stall_speed_m_s * 1e3:.1f} mm/s) for "
                    f"{self._stall_time_s:.1f} s at {force:.1f} N, not rising",
                )
        else:
            self._stall_time_s = 0.0
        self._state = SupervisorState(Status.RUNNING, "", self.path_length_m)
        return self._state
