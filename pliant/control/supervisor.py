"""Supervisor: decides each tick whether the operation may go on, and if not, why it stopped.

Checks, in order of precedence: invalid inputs (a dt outside (0, ``max_dt_s``], NaN/inf, a
negative input age, a joint velocity no joint reaches, an F/T reading outside the sensor's range,
one that jumps further in one sample than the robot's contact forces do, or one repeated unchanged
for too long), stale inputs, the force
and moment limits, the path-length goal, and stall (the hand still while the force is high and no
longer rising: the controller is blocked, e.g. by the robot's own limits); last, the tick's
commands must be finite (invalid output). A stop latches until :meth:`Supervisor.reset`; an
invalid input or output during a compliant stop (force limit, goal, stall) escalates it to the
invalid-input or invalid-output stop.

A hand that is still while the force keeps rising is not stalled: that is the attractor loading
a latch (eq. 1: the force grows as the attractor advances while the hand is held), and with d0
off by θ a latch of F needs a force of about F / cos θ along d0 (80 N for 40 N at 60°). A locked
mechanism or an end stop ends at the force limit instead.

**A reading the sensor cannot give is not a force.** An F/T sample beyond the sensor's range, or
one that changes by more than a contact force can change in one sample, is refused before it
reaches the conditioning's filter, the admittance or the limits: yielded to, one sample of 10⁵ N
moves the admittance's hand by Δṗ = f dt / M = 20 m/s (``docs/controller.md`` §7, the fault
model).

What a stop means is up to the caller; :class:`pliant.control.controller.WholeBodyController`
holds the hand compliant (attractor halted, admittance still yielding) for a force limit, goal or
stall, and commands zero joint velocity for invalid or stale inputs and invalid outputs, when the
admittance itself cannot be trusted.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pliant.control import checks, paths
from pliant.errors import ParameterError


class Status(enum.Enum):
    """Why the supervisor let the operation run or stopped it."""

    RUNNING = "running"
    INVALID_INPUT = "invalid_input"
    STALE_INPUT = "stale_input"
    INVALID_OUTPUT = "invalid_output"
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
    """Limits and goals of one operation, and what counts as a valid input.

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
        max_dt_s: the longest tick [s], > 0: a ``dt`` beyond it (the loop missed its deadlines,
            the commands of the last tick ran unchecked that long) is invalid input, as
            ``dt ≤ 0`` is. Default 10 ms, ten periods of the 1 kHz loop; it must stay below the
            admittance's and force-follow's stability bounds (checked by
            :class:`~pliant.control.controller.ControllerParams`).
        force_range_n: the F/T sensor's measuring range per force axis [N], > force_limit_n;
            a raw reading beyond ± this on any axis is invalid input. None: not checked.
            Default 400 N, a JR3- or ATI-class wrist sensor (the simulated one reads at most
            19 N in the paper's trials).
        torque_range_nm: the same for the moment axes [N·m], > torque_limit_nm; default 40 N·m.
        max_force_step_n: the largest change of a raw force axis from one reading to the next
            [N], > 0; a larger jump is invalid input. None: not checked. Default 50 N: in the
            simulated trials at 1 kHz the reading jumps by up to 15 N (the robot's own jerks,
            as a velocity-damper row switches on), a true contact force cannot do much more,
            and a jump the filter and the admittance would absorb (a 50 N sample moves the
            hand by f dt / D = 0.3 mm) need not stop the robot.
        max_torque_step_nm: the same for the moment axes [N·m], > 0; default 5 N·m (the trials
            jump by up to 0.8 N·m).
        max_repeated_readings: an F/T reading repeated unchanged (all six axes, bit for bit)
            more than this many times in a row is a frozen sensor stream, invalid input; an
            integer ≥ 1, or None (default): not checked. A real sensor's noise never repeats
            six axes exactly; a noise-free reading (a test, a simulator without noise) does.
        joint_speed_range: a measured joint velocity beyond ± this on any joint is invalid
            input [rad/s; m/s for the base's x, y and a prismatic joint], > 0, or None: not
            checked. Default 10: no joint of a mobile manipulator moves that fast (the trials
            measure at most 1.9); an encoder glitch of 0.2 rad reads as 200 rad/s for a tick.
            In the Cartesian mode it bounds each axis of the hand's velocity [m/s].
    """

    force_limit_n: float = 80.0
    torque_limit_nm: float = 10.0
    stall_speed_m_s: float = 0.002
    stall_force_n: float = 45.0
    stall_force_rise_n: float = 2.0
    stall_time_s: float = 2.0
    path_length_goal_m: float | None = None
    max_input_age_s: float = 0.005
    max_dt_s: float = 0.01
    force_range_n: float | None = 400.0
    torque_range_nm: float | None = 40.0
    max_force_step_n: float | None = 50.0
    max_torque_step_nm: float | None = 5.0
    max_repeated_readings: int | None = None
    joint_speed_range: float | None = 10.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in (
            "force_limit_n",
            "torque_limit_nm",
            "stall_speed_m_s",
            "stall_time_s",
            "max_input_age_s",
            "max_dt_s",
        ):
            set_(self, name, checks.positive(name, getattr(self, name)))
        for name in ("stall_force_n", "stall_force_rise_n"):
            set_(self, name, checks.non_negative(name, getattr(self, name)))
        for name in (
            "path_length_goal_m",
            "force_range_n",
            "torque_range_nm",
            "max_force_step_n",
            "max_torque_step_nm",
            "joint_speed_range",
        ):
            if getattr(self, name) is not None:
                set_(self, name, checks.positive(name, getattr(self, name)))
        if self.max_repeated_readings is not None:
            repeats = checks.positive_int("max_repeated_readings", self.max_repeated_readings)
            set_(self, "max_repeated_readings", repeats)
        for sensor_range, limit, unit in (
            ("force_range_n", "force_limit_n", "N"),
            ("torque_range_nm", "torque_limit_nm", "N·m"),
        ):
            value = getattr(self, sensor_range)
            if value is not None and value <= getattr(self, limit):
                raise ParameterError(
                    f"{sensor_range} must exceed {limit} ({getattr(self, limit):g} {unit}): "
                    f"a limit beyond the sensor's range is never seen, got {value:g} {unit}"
                )


class SupervisorState(NamedTuple):
    """The verdict of one tick."""

    status: Status
    reason: str  # human-readable, empty while running
    path_length_m: float  # hand path travelled so far (filtered velocity integrated) [m]


class Supervisor:
    """Per-tick safety and goal checks; a stop latches until :meth:`reset`.

    Args:
        params: limits, goal, stall and input checks.
        compiled: test the inputs and the outputs of a tick with the numba kernels
            :func:`pliant.control.check_kernels.inputs_pass` and :func:`~pliant.control.
            check_kernels.outputs_pass` (True; a tick they do not pass goes through the
            reference, for its verdict and message), as the reference (False), or as
            ``PLIANT_KERNELS`` says (None; :mod:`pliant.control.paths`).
    """

    def __init__(self, params: SupervisorParams, compiled: bool | None = None) -> None:
        self.params = params
        self._kernels = paths.check_kernels() if paths.chosen(compiled) else None
        inf = math.inf  # a check that is off compares with inf: no branch per tick
        self._force_range = inf if params.force_range_n is None else params.force_range_n
        self._torque_range = inf if params.torque_range_nm is None else params.torque_range_nm
        self._force_step = inf if params.max_force_step_n is None else params.max_force_step_n
        self._torque_step = inf if params.max_torque_step_nm is None else params.max_torque_step_nm
        repeats = params.max_repeated_readings
        self._max_repeats = inf if repeats is None else repeats
        speed = params.joint_speed_range
        self._joint_speed = inf if speed is None else speed
        self._limits = np.array(  # the compiled input check's (check_kernels.inputs_pass)
            (
                params.max_dt_s,
                self._joint_speed,
                self._force_range,
                self._torque_range,
                self._force_step,
                self._torque_step,
                self._max_repeats,
                params.max_input_age_s,
            ),
            dtype=float,
        )
        self._last = np.zeros(8)  # ... and its state: the last reading, if any, its repeats
        self.reset()

    @property
    def compiled(self) -> bool:
        """Whether the input and output checks run the kernels of
        :mod:`pliant.control.check_kernels`."""
        return self._kernels is not None

    def reset(self, wrench_sensor: np.ndarray | None = None) -> None:
        """Back to running, path length and stall timer at zero.

        Args:
            wrench_sensor: the raw F/T reading the next one is compared with (the reading the
                sensor was tared with), shape (6,) [N, N·m]; None: the next reading is checked
                against the sensor's range only.

        Raises:
            ParameterError: ``wrench_sensor`` is not 6 finite numbers within the sensor's range
                (a tare with it would read every later sample off by that much).
        """
        last = None
        if wrench_sensor is not None:
            last = checks.vector("wrench_sensor", wrench_sensor, 6).tolist()
            fault = self._out_of_range(last)
            if fault:
                raise ParameterError(f"wrench_sensor at reset: {fault}")
        self._goal_m = self.params.path_length_goal_m  # this operation's goal [m] or None
        self.path_length_m = 0.0
        self._stall_time_s = 0.0
        self._stall_force_n = 0.0  # the force when the current stall window began [N]
        self._last_reading: list[float] | None = last  # (6,) the previous raw F/T reading
        self._repeats = 0  # how many times in a row it came unchanged
        self._state = SupervisorState(Status.RUNNING, "", 0.0)
        self._store_last()

    def _store_last(self) -> None:
        """The compiled path's copy of the last reading and its repeats, from the reference's
        (after a reset, or a tick the reference checked)."""
        last = self._last_reading
        self._last[:6] = 0.0 if last is None else last
        self._last[6:] = (last is not None, self._repeats)
        self._reference_ran = False

    def restart(self, path_length_goal_m: float | None = None) -> None:
        """Back to running for a new operation of the same run (e.g. closing after opening,
        :meth:`pliant.control.cartesian.CartesianController.reverse`): path length and stall
        timer at zero; the last raw F/T reading is kept, so the next one is still checked for
        a jump against it.

        Args:
            path_length_goal_m: the new operation's path-length goal [m], > 0, or None (the
                default): none, the operation ends at a stop its caller finds
                (:meth:`end_reached`). :meth:`reset` restores ``params.path_length_goal_m``.
        """
        if path_length_goal_m is not None:
            path_length_goal_m = checks.positive("path_length_goal_m", path_length_goal_m)
        self._goal_m = path_length_goal_m
        self.path_length_m = 0.0
        self._stall_time_s = 0.0
        self._stall_force_n = 0.0
        self._state = SupervisorState(Status.RUNNING, "", 0.0)

    def end_reached(self, reason: str) -> SupervisorState:
        """Stop at the operation's end found by the caller (a closing's end stop): the
        compliant stop ``goal_reached`` with ``reason``; a stop already latched is kept."""
        if self._state.status is not Status.RUNNING:
            return self._state
        return self._stop(Status.GOAL_REACHED, reason)

    @property
    def state(self) -> SupervisorState:
        """The latest verdict."""
        return self._state

    def _stop(self, status: Status, reason: str) -> SupervisorState:
        previous = self._state
        if previous.status is not Status.RUNNING:  # a compliant stop escalated
            reason = f"{reason} (during {previous.status.value}: {previous.reason})"
        self._state = SupervisorState(status, reason, self.path_length_m)
        return self._state

    def _out_of_range(
        self, reading: list[float], speeds: Sequence[float] = (), hand: bool = False
    ) -> str:
        """Why a raw F/T reading (6 floats) or a velocity reading (of the joints, or of the
        hand with ``hand``) is outside what the sensors can give; "" if neither is."""
        speed = max(map(abs, speeds), default=0.0)
        if speed > self._joint_speed:
            index = next(i for i, value in enumerate(speeds) if abs(value) == speed)
            if hand:
                return (
                    f"hand velocity reading {speed:.3g} m/s on axis {index}, beyond "
                    f"±{self._joint_speed:g} m/s: a fault of the robot's state estimate"
                )
            return (
                f"joint velocity reading {speed:.3g} on joint {index}, beyond "
                f"±{self._joint_speed:g} (rad/s or m/s): an encoder fault"
            )
        force = max(map(abs, reading[:3]))
        if force > self._force_range:
            return (
                f"F/T force reading {force:.3g} N on a sensor axis, outside the sensor's range "
                f"±{self._force_range:g} N"
            )
        moment = max(map(abs, reading[3:]))
        if moment > self._torque_range:
            return (
                f"F/T moment reading {moment:.3g} N·m on a sensor axis, outside the sensor's "
                f"range ±{self._torque_range:g} N·m"
            )
        return ""

    def check_inputs(
        self,
        dt: float,
        input_age_s: float,
        wrench_sensor: np.ndarray,
        q: np.ndarray,
        qdot: np.ndarray,
        tau_ff: np.ndarray,
        hand: bool = False,
    ) -> SupervisorState:
        """First check of a tick, before any input reaches a filter: invalid and stale inputs.

        Runs while the operation runs and during a compliant stop (which an invalid input
        escalates); after any other stop it only returns that stop.

        Args:
            dt: timestep in [s]; valid in (0, ``max_dt_s``].
            input_age_s: age of the oldest input used this tick [s]; valid ≥ 0.
            wrench_sensor: the raw F/T reading, sensor frame, shape (6,) [N, N·m]: checked
                for range, jumps and repetition.
            q: measured joint positions, shape (n,) [m, rad] (checked to be finite).
            qdot: measured joint velocities, shape (n,) [m/s, rad/s]: checked for range.
            tau_ff: the feed-forward torques, shape (n_arm,) [N·m] (checked to be finite).
            hand: the Cartesian mode (:class:`~pliant.control.cartesian.CartesianController`):
                ``q`` and ``tau_ff`` hold the hand's pose, ``qdot`` its linear velocity
                [m/s], checked against ``joint_speed_range`` and so named in the reason.
        """
        status = self._state.status
        if status is not Status.RUNNING and status not in _COMPLIANT_STOPS:
            return self._state
        if self._kernels is not None:
            last = self._last
            if self._reference_ran:  # the reference's state is the newer
                self._store_last()
            if self._kernels.inputs_pass(
                dt, input_age_s, wrench_sensor, q, qdot, tau_ff, self._limits, last
            ):
                return self._state
            # Not passed: the reference's verdict and message, on the same state.
            self._last_reading = last[:6].tolist() if last[6] else None
            self._repeats = int(last[7])
            self._reference_ran = True
        p = self.params
        if not 0.0 < dt <= p.max_dt_s:  # NaN and inf too
            return self._stop(
                Status.INVALID_INPUT,
                f"dt must be in (0, {p.max_dt_s * 1e3:g} ms], got {dt * 1e3:g} ms",
            )
        reading = wrench_sensor.tolist()
        speeds = qdot.tolist()
        # A NaN or inf anywhere makes the sum non-finite.
        total = input_age_s + sum(reading) + sum(speeds) + sum(q.tolist()) + sum(tau_ff.tolist())
        if not math.isfinite(total):
            return self._stop(Status.INVALID_INPUT, "non-finite input (NaN or inf)")
        if input_age_s < 0.0:
            return self._stop(
                Status.INVALID_INPUT, f"input age must be >= 0 s, got {input_age_s:g} s"
            )
        # Range and jump tests as chained comparisons (an unchecked bound is inf): the usual
        # tick passes them all at the cost of a few comparisons; a message only on failure.
        js, fr, mr = self._joint_speed, self._force_range, self._torque_range
        fx, fy, fz, mx, my, mz = reading
        if not (
            max(speeds) <= js
            and min(speeds) >= -js
            and -fr <= fx <= fr
            and -fr <= fy <= fr
            and -fr <= fz <= fr
            and -mr <= mx <= mr
            and -mr <= my <= mr
            and -mr <= mz <= mr
        ):
            return self._stop(Status.INVALID_INPUT, self._out_of_range(reading, speeds, hand))
        last = self._last_reading
        self._last_reading = reading
        if last is not None:
            if reading == last:
                self._repeats += 1
                if self._repeats > self._max_repeats:
                    return self._stop(
                        Status.INVALID_INPUT,
                        f"F/T reading unchanged for {self._repeats} samples (at most "
                        f"{p.max_repeated_readings}): a frozen sensor stream",
                    )
            else:
                self._repeats = 0
                fs, ms = self._force_step, self._torque_step
                lfx, lfy, lfz, lmx, lmy, lmz = last
                if not (
                    abs(fx - lfx) <= fs
                    and abs(fy - lfy) <= fs
                    and abs(fz - lfz) <= fs
                    and abs(mx - lmx) <= ms
                    and abs(my - lmy) <= ms
                    and abs(mz - lmz) <= ms
                ):
                    return self._stop(Status.INVALID_INPUT, self._jumped(reading, last))
        if input_age_s > p.max_input_age_s:
            return self._stop(
                Status.STALE_INPUT,
                f"input age {input_age_s * 1e3:.1f} ms exceeds {p.max_input_age_s * 1e3:.1f} ms",
            )
        return self._state

    def _jumped(self, reading: list[float], last: list[float]) -> str:
        """Why a raw F/T reading cannot follow ``last`` (it jumps too far on an axis)."""
        force = max(abs(a - b) for a, b in zip(reading[:3], last[:3], strict=True))
        if force > self._force_step:
            return (
                f"F/T force reading jumped by {force:.3g} N in one sample (at most "
                f"{self._force_step:g} N): a sensor fault or a contact lost under load"
            )
        moment = max(abs(a - b) for a, b in zip(reading[3:], last[3:], strict=True))
        return (
            f"F/T moment reading jumped by {moment:.3g} N·m in one sample (at most "
            f"{self._torque_step:g} N·m): a sensor fault or a contact lost under load"
        )

    def check_outputs(
        self, twist: np.ndarray, qdot_d: np.ndarray, tau: np.ndarray
    ) -> SupervisorState:
        """Last check of a tick: every command finite before it leaves the controller.

        Args:
            twist: the desired hand twist (6,) [m/s, rad/s].
            qdot_d: the joint velocities of the IK (n,), base commands included.
            tau: the joint torques (n_arm,) [N·m].
        """
        status = self._state.status
        if status is not Status.RUNNING and status not in _COMPLIANT_STOPS:
            return self._state
        if self._kernels is not None:
            if self._kernels.outputs_pass(twist, qdot_d, tau):
                return self._state
        elif math.isfinite(sum(twist.tolist()) + sum(qdot_d.tolist()) + sum(tau.tolist())):
            return self._state
        bad = [
            name
            for name, command in (("twist", twist), ("qdot_d", qdot_d), ("tau", tau))
            if not np.isfinite(command).all()
        ]
        return self._stop(
            Status.INVALID_OUTPUT,
            f"non-finite command ({', '.join(bad) or 'a sum beyond 1e308'}): not sent",
        )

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
        if self._goal_m is not None and self.path_length_m >= self._goal_m:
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
