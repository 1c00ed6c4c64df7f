"""The whole 1 kHz tick of Fig. 2: sensors in, joint torques and base velocities out.

One :meth:`WholeBodyController.step` runs, in this order (the one-way data flow of
``docs/controller.md``)::

    q, q̇, raw F/T ──► Supervisor.check_inputs          (NaN/inf, dt, F/T range and jumps,
                                                         stale)
    q               ──► Kinematics.evaluate             (hand pose, J_world: injected)
    J q̇            ──► hand velocity ─┐
    raw F/T, R      ──────────────────┴► CartesianController.advance:
                        MechanismOperator ──► twist ẋ_d   (eq. 1–4)
                        Supervisor.step                 (limits, goal, stall)
    q               ──► Kinematics.distances            (self-collision pairs: injected)
    ẋ_d             ──► WholeBodyIK ──► q̇_d (base + arm) (Sec. II-B, II-D)
    q̇_d (arm)      ──► JointPD ──► τ                   (Sec. II-B)
    ẋ_d, q̇_d, τ    ──► Supervisor.check_outputs         (every command finite)

The task-space part (operator and supervisor) is the Cartesian mode's
(:class:`~pliant.control.cartesian.CartesianController`, for robots that take a hand twist);
this controller adds the IK and the joint PD. The base joints are velocity-commanded (their
q̇_d goes to the base); the arm joints are torque-commanded through the joint PD with the
caller's feed-forward (gravity).

Inputs of the wrong shape raise :class:`~pliant.errors.ParameterError` naming the argument
before any state changes (lists and tuples are taken as vectors); inputs of the right shape but
invalid values (NaN, a dt out of (0, ``max_dt_s``], an F/T reading the sensor cannot give,
stale data) stop the controller safely (zero joint velocity, the arm held) with a status that
names the fault, as do commands that come out non-finite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from pliant.control import inputs, paths
from pliant.control.cartesian import CartesianController, CartesianParams
from pliant.control.checks import ArrayLike
from pliant.control.closing import ClosingParams
from pliant.control.ik import IKSolution, WholeBodyIK
from pliant.control.ik_params import WholeBodyIKParams
from pliant.control.joint_pd import JointPD, JointPDParams
from pliant.control.kinematics import CollisionKinematics, Kinematics, PointKinematics
from pliant.control.limits import (
    ArmProximity,
    BaseProximity,
    arm_obstacle_distances,
    base_obstacle_distances,
    merge_distances,
)
from pliant.control.operator import OperatorOutput, OperatorParams
from pliant.control.supervisor import Status, SupervisorParams, SupervisorState
from pliant.errors import ParameterError


@dataclass(frozen=True, eq=False)
class ControllerParams:
    """Everything one whole-body controller needs.

    Attributes:
        operator: the task-space method (conditioning, estimator, admittance, force-follow).
        ik: whole-body IK limits, weights and null-space gains (n joints, ``ik.n_base`` base).
        joint_pd: PD of the arm joints (n − n_base of them).
        supervisor: limits, goal and stall detection.
        R_hand_sensor: orientation of the F/T sensor frame in the hand frame, shape (3, 3).
        cartesian: the Cartesian mode's part of these (operator, supervisor, R_hand_sensor),
            derived.
    """

    operator: OperatorParams
    ik: WholeBodyIKParams
    joint_pd: JointPDParams
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)
    R_hand_sensor: ArrayLike = field(default_factory=lambda: np.eye(3))
    cartesian: CartesianParams = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # operator, supervisor, R_hand_sensor and the stable steps: checked as the Cartesian mode's
        cartesian = CartesianParams(self.operator, self.supervisor, self.R_hand_sensor)
        object.__setattr__(self, "cartesian", cartesian)
        object.__setattr__(self, "R_hand_sensor", cartesian.R_hand_sensor)
        for name, kind in (("ik", WholeBodyIKParams), ("joint_pd", JointPDParams)):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(f"{name} must be a {kind.__name__}")
        n_arm = self.ik.n_joints - self.ik.n_base
        if self.joint_pd.n_joints != n_arm:
            raise ParameterError(
                f"joint_pd must have {n_arm} joints (ik has {self.ik.n_joints} joints, "
                f"{self.ik.n_base} of them base), got {self.joint_pd.n_joints}"
            )


class ControlOutput(NamedTuple):
    """Commands and diagnostics of one tick."""

    tau_arm: np.ndarray  # (n_arm,) arm joint torques [N·m]
    qdot_base: np.ndarray  # (n_base,) base velocity command (ẋ, ẏ, ψ̇), world [m/s, rad/s]
    qdot_d: np.ndarray  # (n,) the IK's joint velocities
    operator: OperatorOutput | None  # None when the inputs were invalid
    supervisor: SupervisorState
    ik: IKSolution | None  # None when the inputs were invalid


class WholeBodyController:
    """The paper's controller on a mobile manipulator; kinematics injected, never owned.

    Args:
        params: all parameters.
        kinematics: hand pose and Jacobian of the robot (any :class:`Kinematics`).
        compiled: run the IK, the operator and the joint PD as numba kernels
            (:mod:`pliant.control.kernels`, :mod:`pliant.control.tick_kernels`; True), as the
            numpy reference (False), or as ``PLIANT_KERNELS`` says (None, numpy when unset;
            :mod:`pliant.control.paths`).
    """

    def __init__(
        self, params: ControllerParams, kinematics: Kinematics, compiled: bool | None = None
    ) -> None:
        if kinematics.n_joints != params.ik.n_joints:
            raise ParameterError(
                f"kinematics has {kinematics.n_joints} joints, params.ik {params.ik.n_joints}"
            )
        compiled = paths.chosen(compiled)
        self.ik = WholeBodyIK(params.ik, compiled)
        self._detection_m = self.ik.detection_distance_m
        if self._detection_m is not None and not isinstance(kinematics, CollisionKinematics):
            raise ParameterError(
                "kinematics must provide distances(q, max_distance_m) (CollisionKinematics) "
                "for the collision damper params.ik.collision"
            )
        self.params = params
        self.kinematics = kinematics
        # Checked once: isinstance against a runtime Protocol costs microseconds per tick.
        self._point_kinematics = isinstance(kinematics, PointKinematics)
        self.cartesian = CartesianController(params.cartesian, compiled)
        self.operator = self.cartesian.operator
        self.supervisor = self.cartesian.supervisor
        self.joint_pd = JointPD(params.joint_pd, compiled)
        self._n_base = params.ik.n_base
        self._n = params.ik.n_joints
        self._n_arm = self._n - self._n_base
        self._max_dt_s = params.supervisor.max_dt_s
        speed = params.supervisor.joint_speed_range
        self._joint_speed = math.inf if speed is None else speed
        self._base_heading_rad: float | None = None  # the yaw the base follow keeps (reset)

    def reset(self, q: ArrayLike, wrench_sensor: ArrayLike, d0: ArrayLike | None = None) -> None:
        """Start at rest at ``q`` (n,), taring the F/T sensor with ``wrench_sensor`` (6,).

        Call it with the hand at rest and no contact force expected other than the tool's
        weight (the tare keeps what the tool-gravity model does not explain as bias). With a
        base follow, the base turns to face the hand at ``q`` as in its comfort posture
        (:meth:`~pliant.control.ik.WholeBodyIK.facing_heading_rad`) and keeps that heading
        for the whole run. ``d0``: this run's initial direction (3,), world frame, non-zero;
        None for the direction source's own (:meth:`CartesianController.reset`).
        """
        q = inputs.vector("q", q, self._n, "m, rad")
        wrench_sensor = inputs.vector("wrench_sensor", wrench_sensor, 6, "N, N·m")
        hand = self.kinematics.evaluate(q)
        self.cartesian.reset(d0, wrench_sensor, hand.R_world_hand)
        self.joint_pd.reset(q[self._n_base :])
        self._base_heading_rad = self.ik.facing_heading_rad(q, hand.p_world_hand)

    def reverse(self, d0: ArrayLike, closing: ClosingParams | None = None) -> None:
        """Drive the mechanism back (to close it) with the same method:
        :meth:`CartesianController.reverse`. The joint PD's reference, the base heading and
        the sensor's tare are kept; call it with the hand settled."""
        self.cartesian.reverse(d0, closing)

    def step(
        self,
        dt: float,
        q: np.ndarray,
        qdot: np.ndarray,
        wrench_sensor: np.ndarray,
        tau_ff: np.ndarray,
        input_age_s: float = 0.0,
        base_proximity: BaseProximity | None = None,
        arm_proximity: ArmProximity | None = None,
    ) -> ControlOutput:
        """One control tick.

        Args:
            dt: time since the previous tick in [s]; outside (0, ``supervisor.max_dt_s``]
                it is invalid input (a safe stop).
            q: measured configuration, shape (n,) [m, rad].
            qdot: measured joint velocities, shape (n,) [m/s, rad/s].
            wrench_sensor: raw F/T reading, sensor frame, shape (6,) [N, N·m].
            tau_ff: arm feed-forward torques (gravity), shape (n_arm,) [N·m].
            input_age_s: age of the oldest input [s], ≥ 0 (for the staleness check).
            base_proximity: obstacles near the base, from its range sensor (kept at the
                distances of ``params.ik.obstacles``); None: none seen.
            arm_proximity: obstacles near the arm's links (kept at the distances of
                ``params.ik.arm_obstacles``, or of ``params.ik.obstacles`` when that is None;
                the kinematics must then be :class:`~pliant.control.kinematics.
                PointKinematics`); None: none seen.

        Returns:
            Arm torques, base velocities and the tick's diagnostics; all finite.

        Raises:
            ParameterError: an input of the wrong shape (or ``arm_proximity`` without point
                kinematics), before any state changes.
        """
        nb = self._n_base
        pd = self.joint_pd
        n = self._n
        # Types and shapes first, before any state changes; a float64 array of the shape costs
        # 3 tests, a float 1.
        if type(dt) is not float:
            dt = inputs.scalar("dt", dt, "s")
        if type(input_age_s) is not float:
            input_age_s = inputs.scalar("input_age_s", input_age_s, "s")
        # inputs.is_array, inline: four calls would cost a microsecond of the tick
        f64 = inputs.FLOAT64
        if type(q) is not np.ndarray or q.shape != (n,) or q.dtype != f64:
            q = inputs.vector("q", q, n, "m, rad")
        if type(qdot) is not np.ndarray or qdot.shape != (n,) or qdot.dtype != f64:
            qdot = inputs.vector("qdot", qdot, n, "m/s, rad/s")
        wrench = wrench_sensor
        if type(wrench) is not np.ndarray or wrench.shape != (6,) or wrench.dtype != f64:
            wrench = inputs.vector("wrench_sensor", wrench, 6, "N, N·m")
        n_arm = self._n_arm
        if type(tau_ff) is not np.ndarray or tau_ff.shape != (n_arm,) or tau_ff.dtype != f64:
            tau_ff = inputs.vector("tau_ff", tau_ff, n_arm, "N·m")
        if (
            not self._point_kinematics
            and arm_proximity is not None
            and self.ik.obstacles is not None
            and len(arm_proximity.distance_m)
        ):
            raise ParameterError(
                "arm_proximity needs kinematics with point_jacobian (PointKinematics)"
            )
        state = self.supervisor.check_inputs(dt, input_age_s, wrench, q, qdot, tau_ff)
        if state.status is not Status.RUNNING and not state.status.holds_compliant:
            return self._safe_stop(dt, q, qdot, tau_ff, state)
        hand = self.kinematics.evaluate(q)
        v_world_hand = hand.J_world[:3] @ qdot  # (3,) measured hand velocity
        op, state = self.cartesian.advance(
            dt, v_world_hand, hand.p_world_hand, hand.R_world_hand, wrench
        )
        q_ref = q.copy()
        q_ref[nb:] = pd.q_d  # the limits apply to the integrated reference
        distances = (
            None if self._detection_m is None else self.kinematics.distances(q, self._detection_m)
        )
        obstacles = near_arm = None
        if self.ik.obstacles is not None:
            if nb == 3 and base_proximity is not None and len(base_proximity.distance_m):
                obstacles = base_obstacle_distances(base_proximity, q_ref)
            if arm_proximity is not None and len(arm_proximity.distance_m):
                near_arm = arm_obstacle_distances(arm_proximity, self.kinematics, q)
                if self.ik.arm_obstacles is None:  # the arm at the base's distances
                    obstacles, near_arm = merge_distances(obstacles, near_arm), None
        ik = self.ik.solve(
            hand, q_ref, op.twist, dt, distances, obstacles, self._base_heading_rad, near_arm
        )
        tau = pd.step(dt, ik.qdot[nb:], q[nb:], qdot[nb:], tau_ff)
        state = self.supervisor.check_outputs(op.twist, ik.qdot, tau)
        if state.status is Status.INVALID_OUTPUT:  # nothing of this tick is sent
            pd.reset(q[nb:])  # the reference integrated a non-finite q̇_d: hold where it is
            return self._safe_stop(dt, q, qdot, tau_ff, state)
        return ControlOutput(tau, ik.qdot[:nb], ik.qdot, op, state, ik)

    def _safe_stop(
        self,
        dt: float,
        q: np.ndarray,
        qdot: np.ndarray,
        tau_ff: np.ndarray,
        state: SupervisorState,
    ) -> ControlOutput:
        """Zero joint velocity: hold the reference if the joint signals and dt are usable,
        else (or if the hold's torque is not finite) only the finite feed-forward. A joint
        velocity beyond the supervisor's ``joint_speed_range`` is not usable: held against, an
        encoder glitch of 0.2 rad would saturate the arm's torques for a tick and leave 200
        rad/s in the PD's velocity filter."""
        nb = self._n_base
        zero = np.zeros(self._n)
        joints_ok = (
            np.isfinite(q).all()
            and np.isfinite(tau_ff).all()
            and bool(np.abs(qdot).max(initial=0.0) <= self._joint_speed)  # False for NaN
        )
        if joints_ok and 0.0 < dt <= self._max_dt_s:
            tau = self.joint_pd.step(dt, zero[nb:], q[nb:], qdot[nb:], tau_ff)
            if math.isfinite(sum(tau.tolist())):
                return ControlOutput(tau, zero[:nb], zero, None, state, None)
        # nothing to hold against: only a finite feed-forward, within the limits
        limit = self.params.joint_pd.torque_max
        tau = np.clip(np.where(np.isfinite(tau_ff), tau_ff, 0.0), -limit, limit)
        return ControlOutput(tau, zero[:nb], zero, None, state, None)
