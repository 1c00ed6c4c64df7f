"""The simulated world of a trial: the robot, one mechanism, the grasp, sensors and ground truth.

A :class:`World` is built from a mechanism spec and a :class:`Placement`. It starts with the
handle already grasped (reaching and grasping are out of scope, as in the paper), steps the
physics at the control rate, and offers two strictly separate views:

- :meth:`World.measure` -- what the controller may see: quantised encoders with
  finite-difference velocities and a noisy, biased F/T reading (Sec. III-A);
- :meth:`World.truth` -- what only the evaluation may see: the mechanism's state and the true
  tangent of its handle path, the true interaction wrench, collisions.

The grasp (:class:`GraspParams`) is a compliant six-axis spring-damper between the gripper's
grasp site and the handle site, standing for the rubber-lined fingers of Sec. III-A. It is
applied as a Cartesian wrench on both bodies (``xfrc_applied``), so the F/T sensor measures it
like a real contact, and it releases for good when its force or moment exceeds a threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from pliant.control import checks
from pliant.errors import ParameterError, PliantError
from pliant.sim.kinematics import MujocoKinematics, contiguous_index
from pliant.sim.mechanisms import (
    LatchController,
    Mechanism,
    MechanismNames,
    MechanismState,
    add_mechanism,
    mechanism_state,
)
from pliant.sim.robot import (
    BASE_BODY,
    GRASP_SITE,
    GRIPPER_BODY,
    JOINTS,
    Q_ARM_READY,
    TORSO_BODY,
    UPPER_ARM_BODY,
    RobotIndices,
    load_robot_spec,
    robot_model,
)
from pliant.sim.sensors import (
    REVOLUTE_RESOLUTION_RAD,
    EncoderReading,
    Encoders,
    ForceTorqueNoise,
    ForceTorqueSensor,
)

N_BASE = 3
N_ARM = len(JOINTS) - N_BASE

ENCODER_GEAR_RATIO = 100.0
"""Motor revolutions per joint revolution seen by the encoders. The paper's arm reads 4096-count
MR encoders (Sec. III-A) without saying where they sit; on a harmonic-drive arm like it they sit
on the motor, so one count is 2π/(4096·100) rad at the joint. ``encoder_gear_ratio=1`` models
joint-side encoders instead (one count = 2π/4096 rad, 0.9 mm at the hand); see
``docs/controller.md`` for what that does to the direction estimate."""

BASE_LINEAR_RESOLUTION_M = 1e-5
"""Resolution of the base odometry in x and y [m] (wheel encoders through the kinematics)."""

NOMINAL_REACH_M = 0.76
"""Distance from the base centre to the handle, along the approach, of a nominal placement [m]:
that of the hand in the ready posture :data:`pliant.sim.robot.Q_ARM_READY`."""


PLACEMENT_MARGIN_RAD = 0.05
"""Joint-limit margin kept by the set-up pose [rad]."""

PLACEMENT_ATTEMPTS = 8
"""Initial guesses tried by the set-up IK: the ready posture, then seeded random ones."""


class PlacementError(PliantError):
    """The robot cannot be posed on the handle at the requested placement."""


@dataclass(frozen=True, eq=False)
class GraspParams:
    """The compliant grasp: a spring-damper between the grasp site and the handle site.

    Attributes:
        stiffness_n_m: translational stiffness [N/m], > 0 (rubber-lined fingers: ~10⁴).
        damping_n_s_m: translational damping [N·s/m], >= 0.
        rot_stiffness_nm_rad: rotational stiffness [N·m/rad], > 0.
        rot_damping_nm_s_rad: rotational damping [N·m·s/rad], >= 0.
        release_force_n: the grasp is lost when its force exceeds this [N], > 0.
        release_torque_nm: the grasp is lost when its moment exceeds this [N·m], > 0.
    """

    stiffness_n_m: float = 1.0e4
    damping_n_s_m: float = 60.0
    rot_stiffness_nm_rad: float = 30.0
    rot_damping_nm_s_rad: float = 0.3
    release_force_n: float = 100.0
    release_torque_nm: float = 15.0

    def __post_init__(self) -> None:
        for name in (
            "stiffness_n_m",
            "rot_stiffness_nm_rad",
            "release_force_n",
            "release_torque_nm",
        ):
            object.__setattr__(self, name, checks.positive(name, getattr(self, name)))
        for name in ("damping_n_s_m", "rot_damping_nm_s_rad"):
            object.__setattr__(self, name, checks.non_negative(name, getattr(self, name)))


@dataclass(frozen=True, eq=False)
class Placement:
    """Where the robot stands, relative to the nominal stance in front of the handle.

    The nominal stance faces the handle's approach axis (its x axis projected on the floor) at
    :data:`NOMINAL_REACH_M` from the handle. The offsets are in that nominal base frame.

    Attributes:
        forward_m: offset towards the device [m], in [-0.3, 0.3].
        lateral_m: offset to the robot's left [m], in [-0.3, 0.3].
        yaw_rad: extra heading [rad], in [-π/4, π/4].
    """

    forward_m: float = 0.0
    lateral_m: float = 0.0
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "forward_m", checks.real("forward_m", self.forward_m, -0.3, 0.3))
        object.__setattr__(self, "lateral_m", checks.real("lateral_m", self.lateral_m, -0.3, 0.3))
        lim = math.pi / 4
        object.__setattr__(self, "yaw_rad", checks.real("yaw_rad", self.yaw_rad, -lim, lim))


class Measurement(NamedTuple):
    """What the controller may read in one tick."""

    q: np.ndarray  # (10,) quantised joint positions (x, y, yaw, arm) [m, rad]
    qdot: np.ndarray  # (10,) finite-difference joint velocities [m/s, rad/s]
    wrench_sensor: np.ndarray  # (6,) raw F/T reading, sensor frame, docs/conventions.md sign


class GroundTruth(NamedTuple):
    """What only the evaluation may read."""

    mechanism: MechanismState
    wrench_world: np.ndarray  # (6,) grasp wrench on the hand (f, m at the grasp point), world
    grasp_held: bool
    collisions: tuple[tuple[str, str], ...]  # geom pairs in contact, robot vs anything but grasp
    q: np.ndarray  # (10,) exact robot configuration


_SITE = mujoco.mjtObj.mjOBJ_SITE

SELF_CLEARANCE_CAP_M = 0.10
"""The largest distance :meth:`World.self_clearance_m` reports [m] (beyond it, it says this)."""


class _Scratch:
    """Buffers reused by the per-step grasp computation (outputs of MuJoCo's C helpers)."""

    def __init__(self) -> None:
        self.v_grasp = np.empty(6)  # (ω, v) of the grasp site, world
        self.v_handle = np.empty(6)  # (ω, v) of the handle site, world
        self.quat_grasp = np.empty(4)
        self.quat_handle = np.empty(4)
        self.rot_local = np.empty(3)
        self.raw = np.empty(6)
        self.fromto = np.empty(6)  # mj_geomDistance's witness points


class _Views:
    """Rows and slices of one MjData's arrays that the per-step code reads and writes.

    MjData buffers never move, so these numpy views stay valid for the life of the data; they
    save the attribute look-up and indexing that each access would otherwise cost.
    """

    def __init__(self, data: mujoco.MjData, world: World) -> None:
        robot = world.robot
        self.qpos_robot = data.qpos[contiguous_index(robot.qpos_adr)]  # (10,) q of the robot
        self.ctrl_arm = contiguous_index(robot.arm_actuator_ids)  # index of the arm motors in ctrl
        self.ctrl_base = contiguous_index(robot.base_actuator_ids)  # ... of the base servos
        force, torque = robot.ft_force_adr, robot.ft_torque_adr
        self.ft = contiguous_index([force, force + 1, force + 2, torque, torque + 1, torque + 2])
        self.p_grasp = data.site_xpos[world._grasp_site]  # (3,)
        self.p_handle = data.site_xpos[world._handle_site]  # (3,)
        self.R_grasp = data.site_xmat[world._grasp_site]  # (9,) row-major
        self.R_handle = data.site_xmat[world._handle_site]  # (9,)
        self.com_gripper = data.xipos[world._gripper]  # (3,) centre of mass of the gripper
        self.com_moving = data.xipos[world._moving]  # (3,) ... of the mechanism's moving part
        self.xfrc_gripper = data.xfrc_applied[world._gripper]  # (6,) (f, m) at the com
        self.xfrc_moving = data.xfrc_applied[world._moving]  # (6,)


def _cross(
    a: tuple[float, float, float] | list[float], b: tuple[float, float, float] | list[float]
) -> tuple[float, float, float]:
    """a × b on Python floats (the arithmetic of ``mju_cross``, without a C call per use)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


def _rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector (world frame) that turns ``R`` into ``R_target`` [rad], shape (3,)."""
    q_target, q = np.empty(4), np.empty(4)
    mujoco.mju_mat2Quat(q_target, R_target.ravel())
    mujoco.mju_mat2Quat(q, R.ravel())
    local = np.empty(3)
    mujoco.mju_subQuat(local, q_target, q)  # q * quat(local) = q_target, local in R's frame
    return R @ local


class World:
    """The robot, one mechanism and the grasp, stepped at the control period.

    Args:
        mechanism: the device to operate.
        placement: where the robot stands relative to the nominal stance.
        grasp: the compliant grasp.
        noise: F/T sensor noise and bias.
        seed: seed of the sensor noise and bias.
        control_dt_s: the control period [s], an integer multiple of the 1 ms physics step.
        encoder_gear_ratio: motor revolutions per joint revolution behind the 4096-count
            encoders of the arm (1 = joint-side encoders), >= 1.

    Attributes:
        handle_push_n: an extra force on the handle, world frame (3,) [N], for scripted pushes
            and tests (zero in a trial).
    """

    def __init__(
        self,
        mechanism: Mechanism,
        placement: Placement | None = None,
        grasp: GraspParams | None = None,
        noise: ForceTorqueNoise | None = None,
        seed: int = 0,
        control_dt_s: float = 1e-3,
        encoder_gear_ratio: float = ENCODER_GEAR_RATIO,
    ) -> None:
        self.mechanism = mechanism
        self.placement = placement if placement is not None else Placement()
        self.grasp = grasp if grasp is not None else GraspParams()
        self.noise = noise if noise is not None else ForceTorqueNoise()
        self.seed = seed
        spec = load_robot_spec()
        self.names: MechanismNames = add_mechanism(spec, mechanism)
        # The fingers meet the moving part only at the grasp, which the spring models.
        spec.add_exclude(bodyname1=GRIPPER_BODY, bodyname2=self.names.moving_body)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        timestep = float(self.model.opt.timestep)
        substeps = round(checks.positive("control_dt_s", control_dt_s, 0.1) / timestep)
        if substeps < 1 or abs(substeps * timestep - control_dt_s) > 1e-9:
            raise ParameterError(
                f"control_dt_s must be a multiple of the physics step {timestep} s, "
                f"got {control_dt_s}"
            )
        self.control_dt_s = control_dt_s
        self._substeps = substeps
        self.robot = RobotIndices.from_model(self.model)
        self.latch = LatchController(self.model, mechanism, self.names)
        self._grasp_site = self.robot.grasp_site_id
        self._handle_site = self.model.site(self.names.handle_site).id
        self._gripper = self.robot.gripper_body_id
        self._moving = self.model.body(self.names.moving_body).id
        self._robot_bodies = self._subtree(self.model.body(BASE_BODY).id)
        self._self_pairs = self._arm_body_pairs()
        self._base_act = self.model.actuator_actadr[self.robot.base_actuator_ids]  # (3,)
        self._scratch = _Scratch()
        self._views = _Views(self.data, self)
        self._gravity_model = robot_model()
        self._gravity_data = mujoco.MjData(self._gravity_model)
        gravity_indices = RobotIndices.from_model(self._gravity_model)
        self._gravity_qpos = contiguous_index(gravity_indices.qpos_adr)  # q in the gravity data
        self._gravity_arm_dofs = contiguous_index(gravity_indices.dof_adr[N_BASE:])
        self._gravity_out = np.empty(self._gravity_model.nv)  # (nv,) mj_rne output
        gear = checks.real("encoder_gear_ratio", encoder_gear_ratio, 1.0, 1e4)
        resolution = np.r_[[BASE_LINEAR_RESOLUTION_M] * 2, [REVOLUTE_RESOLUTION_RAD / gear] * 8]
        self.encoders = Encoders(resolution)
        self.q_start = self._place()
        self.reset()

    # ---------------------------------------------------------------------------- set-up

    def _subtree(self, root: int) -> frozenset[int]:
        parents = self.model.body_parentid
        bodies = {root}
        for body in range(root + 1, self.model.nbody):
            if parents[body] in bodies:
                bodies.add(body)
        return frozenset(bodies)

    def _arm_body_pairs(self) -> tuple[tuple[int, int], ...]:
        """(arm geom, base or torso geom) collision-geom pairs, for :meth:`self_clearance_m`."""
        model = self.model
        arm = self._subtree(model.body(UPPER_ARM_BODY).id)
        body = {model.body(BASE_BODY).id, model.body(TORSO_BODY).id}
        colliding = [
            g for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]
        ]
        arm_geoms = [g for g in colliding if model.geom_bodyid[g] in arm]
        body_geoms = [g for g in colliding if model.geom_bodyid[g] in body]
        return tuple((a, b) for a in arm_geoms for b in body_geoms)

    def _place(self) -> np.ndarray:
        """Base pose from the placement, arm posed on the handle by IK; returns q (10,).

        The nominal stance faces the handle's approach axis and is found by whole-body IK with
        the base heading fixed: base (x, y) and arm move so that the hand is on the handle with
        the arm as close as possible to the ready posture. The placement offsets then move the
        base, and an arm-only IK re-poses the hand on the handle.
        """
        data = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, data)
        p_handle = data.site_xpos[self._handle_site].copy()
        R_handle = data.site_xmat[self._handle_site].reshape(3, 3).copy()
        approach = R_handle[:2, 0]
        if np.linalg.norm(approach) < 0.5:
            raise PlacementError("the handle's approach axis is too steep to stand in front of")
        yaw0 = math.atan2(approach[1], approach[0])
        heading = np.array([math.cos(yaw0), math.sin(yaw0)])
        left = np.array([-heading[1], heading[0]])
        kinematics = MujocoKinematics(self.model, GRASP_SITE, JOINTS)
        target = (p_handle, R_handle)
        q = np.r_[p_handle[:2] - NOMINAL_REACH_M * heading, yaw0, Q_ARM_READY]
        whole_body = np.r_[True, True, False, [True] * N_ARM]
        q, residual = self._pose_hand(kinematics, q, target, whole_body, pull_to=Q_ARM_READY)
        if residual[0] > 1e-3:
            raise PlacementError(f"no nominal stance reaches the handle at {p_handle.round(3)}")
        p = self.placement
        q[:2] += p.forward_m * heading + p.lateral_m * left
        q[2] += p.yaw_rad
        arm_only = np.r_[[False] * N_BASE, [True] * N_ARM]
        nominal_arm = q[N_BASE:].copy()
        rng = np.random.default_rng(0)
        best = (math.inf, math.inf)
        for attempt in range(PLACEMENT_ATTEMPTS):
            q[N_BASE:] = nominal_arm if attempt == 0 else rng.uniform(self._lower, self._upper)
            q, residual = self._pose_hand(kinematics, q, target, arm_only, pull_to=None)
            if residual[0] < 1e-5 and residual[1] < 1e-4:
                return q
            best = min(best, residual)
        raise PlacementError(
            f"cannot pose the arm on the handle from placement {self.placement}: residual "
            f"{best[0] * 1e3:.1f} mm, {math.degrees(best[1]):.1f}° after {PLACEMENT_ATTEMPTS} "
            "attempts"
        )

    @property
    def _lower(self) -> np.ndarray:
        return self.robot.q_lower[N_BASE:] + PLACEMENT_MARGIN_RAD

    @property
    def _upper(self) -> np.ndarray:
        return self.robot.q_upper[N_BASE:] - PLACEMENT_MARGIN_RAD

    def _pose_hand(
        self,
        kinematics: MujocoKinematics,
        q: np.ndarray,
        target: tuple[np.ndarray, np.ndarray],
        free: np.ndarray,
        pull_to: np.ndarray | None,
        iterations: int = 400,
    ) -> tuple[np.ndarray, tuple[float, float]]:
        """Damped least-squares pose IK over the ``free`` joints, arm kept inside its ranges.

        Joints on a bound leave the step (active set). For the first half of the iterations a
        null-space pull moves the arm towards ``pull_to`` (default: the middle of its ranges);
        the second half converges on the pose alone. Returns q and the residual (m, rad).
        """
        p_target, R_target = target
        lower, upper = self._lower, self._upper
        arm_goal = 0.5 * (lower + upper) if pull_to is None else pull_to
        q = q.copy()
        for iteration in range(iterations):
            hand = kinematics.evaluate(q)
            error = np.r_[
                p_target - hand.p_world_hand, _rotation_error(R_target, hand.R_world_hand)
            ]
            residual = (float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:])))
            if residual[0] < 1e-6 and residual[1] < 1e-5:
                break
            J = hand.J_world * free  # (6, 10), fixed joints zeroed
            qa = q[N_BASE:]
            gradient = J.T @ error
            J[:, N_BASE:][:, (qa <= lower + 1e-9) & (gradient[N_BASE:] < 0.0)] = 0.0
            J[:, N_BASE:][:, (qa >= upper - 1e-9) & (gradient[N_BASE:] > 0.0)] = 0.0
            JJt = J @ J.T + 1e-4 * np.eye(6)
            step = J.T @ np.linalg.solve(JJt, error)
            if iteration < iterations // 2:
                pull = np.r_[np.zeros(N_BASE), arm_goal - qa] * free
                step += 0.05 * (pull - J.T @ np.linalg.solve(JJt, J @ pull))
            q += step
            q[N_BASE:] = np.clip(q[N_BASE:], lower, upper)
        return q, residual

    def reset(self) -> None:
        """Back to the start: mechanism closed, arm on the handle, grasp held, at rest, no
        push on the handle, the F/T noise generator re-seeded."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.robot.qpos_adr] = self.q_start
        # The base servos hold the pose they integrate their velocity command into.
        self.data.act[self._base_act] = self.q_start[:N_BASE]
        # At rest means in equilibrium: the motors already hold the arm's weight, so the first
        # F/T reading (the one a controller tares with) is that of a robot at rest.
        self.data.ctrl[self.robot.arm_actuator_ids] = self.gravity_torque(self.q_start)
        self.latch.update(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self.grasp_held = True
        self._grasp_wrench = np.zeros(6)
        self.handle_push_n = np.zeros(3)
        self._ft = ForceTorqueSensor(self.noise, self.seed)
        self.encoders.reset(self.q_start)

    # ---------------------------------------------------------------------------- stepping

    @property
    def grasp_wrench(self) -> np.ndarray:
        """Ground truth: the grasp wrench on the hand (f, m at the grasp point), world, (6,).

        Read-only view, valid until the next :meth:`step`; for evaluation only.
        """
        return self._grasp_wrench

    @property
    def time_s(self) -> float:
        """Simulated time since reset [s]."""
        return float(self.data.time)

    @property
    def robot_qpos(self) -> np.ndarray:
        """Ground truth: the robot's exact configuration q (10,), a live view into
        ``data.qpos`` (do not write it); for evaluation only, cheaper than :meth:`truth`."""
        return self._views.qpos_robot

    def gravity_torque(self, q: np.ndarray) -> np.ndarray:
        """Arm torques that hold the robot's own weight at configuration ``q`` (10,) [N·m].

        Computed on the robot's own model (not the world's), as a real robot's controller
        would from its measured joint angles; shape (7,).
        """
        model, data = self._gravity_model, self._gravity_data
        data.qpos[self._gravity_qpos] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_rne(model, data, 0, self._gravity_out)
        return self._gravity_out[self._gravity_arm_dofs].copy()

    def step(self, tau_arm: np.ndarray, qdot_base: np.ndarray) -> None:
        """Advance one control period.

        Args:
            tau_arm: arm motor torques, shape (7,) [N·m] (clipped by the motors' limits).
            qdot_base: base velocity command (ẋ, ẏ, ψ̇) in the world frame, shape (3,)
                [m/s, rad/s] (clipped by the base's limits).
        """
        model, data, views = self.model, self.data, self._views
        ctrl = data.ctrl
        ctrl[views.ctrl_arm] = tau_arm
        ctrl[views.ctrl_base] = qdot_base
        for _ in range(self._substeps):
            self.latch.update(model, data)
            mujoco.mj_step1(model, data)  # positions and velocities of this instant
            self._apply_external_wrenches()
            mujoco.mj_step2(model, data)

    def release_grasp(self) -> None:
        """Let go of the handle (for scripted pushes and tests; a trial never calls it)."""
        self.grasp_held = False
        self._grasp_wrench = np.zeros(6)

    def _apply_external_wrenches(self) -> None:
        """The grasp spring on gripper and handle, plus :attr:`handle_push_n` on the handle.

        ``xfrc_applied`` acts at a body's centre of mass, so each wrench is moved there from
        its site (m_com = m + (p_site − p_com) × f). Runs every physics step: MuJoCo's C
        helpers for the site velocities and the rotation error, Python floats for the
        3-vector arithmetic (several times cheaper than numpy calls on 3-vectors). The
        wrenches are computed with the same operations in the same order as the vector form
        ``k (p_handle − p_grasp) + c Δv``, ``(p_site − p_com) × f``, so to the same bits.
        """
        views = self._views
        hx, hy, hz = views.p_handle.tolist()
        cx, cy, cz = views.com_moving.tolist()
        lever = (hx - cx, hy - cy, hz - cz)  # handle site relative to the moving part's com
        push = np.asarray(self.handle_push_n, dtype=float).tolist()
        push_moment = _cross(lever, push)
        if self.grasp_held:
            wrench = self._grasp_spring(hx, hy, hz)
            if wrench is not None:
                fx, fy, fz, mx, my, mz = wrench
                force = (fx, fy, fz)
                gx, gy, gz = views.p_grasp.tolist()
                kx, ky, kz = views.com_gripper.tolist()
                ax, ay, az = _cross((gx - kx, gy - ky, gz - kz), force)
                views.xfrc_gripper[:] = (fx, fy, fz, mx + ax, my + ay, mz + az)
                bx, by, bz = _cross(lever, force)
                px, py, pz = push
                qx, qy, qz = push_moment
                views.xfrc_moving[:] = (
                    px - fx,
                    py - fy,
                    pz - fz,
                    qx - (mx + bx),
                    qy - (my + by),
                    qz - (mz + bz),
                )
                return
        views.xfrc_gripper[:] = 0.0
        views.xfrc_moving[:3] = push
        views.xfrc_moving[3:] = push_moment

    def _grasp_spring(
        self, hx: float, hy: float, hz: float
    ) -> tuple[float, float, float, float, float, float] | None:
        """The grasp wrench on the hand (f, m at the grasp point), world, for the handle at
        (hx, hy, hz); None (and the grasp released for good) past a release threshold."""
        g, b, views = self.grasp, self._scratch, self._views
        model, data = self.model, self.data
        mujoco.mj_objectVelocity(model, data, _SITE, self._grasp_site, b.v_grasp, 0)
        mujoco.mj_objectVelocity(model, data, _SITE, self._handle_site, b.v_handle, 0)
        mujoco.mju_mat2Quat(b.quat_grasp, views.R_grasp)
        mujoco.mju_mat2Quat(b.quat_handle, views.R_handle)
        mujoco.mju_subQuat(b.rot_local, b.quat_handle, b.quat_grasp)  # in the grasp frame
        # (ω, v) of the handle relative to the grasp site
        hwx, hwy, hwz, hvx, hvy, hvz = b.v_handle.tolist()
        gwx, gwy, gwz, gvx, gvy, gvz = b.v_grasp.tolist()
        gx, gy, gz = views.p_grasp.tolist()
        # The rotation error in world coordinates: R_world_grasp · rot_local.
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = views.R_grasp.tolist()
        lx, ly, lz = b.rot_local.tolist()
        rx = r0 * lx + r1 * ly + r2 * lz
        ry = r3 * lx + r4 * ly + r5 * lz
        rz = r6 * lx + r7 * ly + r8 * lz
        k, c = g.stiffness_n_m, g.damping_n_s_m
        kr, cr = g.rot_stiffness_nm_rad, g.rot_damping_nm_s_rad
        fx = k * (hx - gx) + c * (hvx - gvx)
        fy = k * (hy - gy) + c * (hvy - gvy)
        fz = k * (hz - gz) + c * (hvz - gvz)
        mx = kr * rx + cr * (hwx - gwx)
        my = kr * ry + cr * (hwy - gwy)
        mz = kr * rz + cr * (hwz - gwz)
        if (
            fx * fx + fy * fy + fz * fz > g.release_force_n**2
            or mx * mx + my * my + mz * mz > g.release_torque_nm**2
        ):
            self.release_grasp()
            return None
        self._grasp_wrench = np.array((fx, fy, fz, mx, my, mz))
        return fx, fy, fz, mx, my, mz

    # ---------------------------------------------------------------------------- views

    def measure(self) -> Measurement:
        """Sample the robot's sensors (call once per control period, after :meth:`step`)."""
        views = self._views
        reading: EncoderReading = self.encoders.read(self.control_dt_s, views.qpos_robot)
        # MuJoCo reports the arm's wrench on the gripper; a raw reading is the gripper's on
        # the sensor (docs/conventions.md): the opposite sign.
        raw = np.negative(self.data.sensordata[views.ft], out=self._scratch.raw)
        wrench = self._ft.read(raw)
        return Measurement(reading.q, reading.qdot, wrench)

    def truth(self) -> GroundTruth:
        """Ground truth for evaluation only; never feed it to the controller."""
        return GroundTruth(
            mechanism=mechanism_state(self.model, self.data, self.names),
            wrench_world=self._grasp_wrench.copy(),
            grasp_held=self.grasp_held,
            collisions=self.collisions(),
            q=self.data.qpos[self.robot.qpos_adr].copy(),
        )

    def self_clearance_m(self) -> float:
        """Ground truth: the smallest distance between the arm (upper arm to gripper) and the
        robot's base or torso [m], at most :data:`SELF_CLEARANCE_CAP_M` (≤ 0 in contact).

        The whole-body IK does not avoid self-collision (the paper has no such term), so a
        trial that starts with the elbow a few millimetres from the torso can touch it in the
        first tenth of a second; :func:`pliant.experiments.suites.reachable` asks for more.
        """
        model, data = self.model, self.data
        fromto = self._scratch.fromto
        clearance = SELF_CLEARANCE_CAP_M
        for arm_geom, body_geom in self._self_pairs:
            distance = mujoco.mj_geomDistance(model, data, arm_geom, body_geom, clearance, fromto)
            clearance = min(clearance, distance)
        return clearance

    def collisions(self) -> tuple[tuple[str, str], ...]:
        """Geom pairs in contact where the robot touches itself or anything else."""
        model, data, robot = self.model, self.data, self._robot_bodies
        if not data.ncon:  # the usual case, checked every tick
            return ()
        pairs = []
        for i in range(data.ncon):
            contact = data.contact[i]
            b1, b2 = model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]
            if b1 in robot or b2 in robot:
                pairs.append((model.geom(contact.geom1).name, model.geom(contact.geom2).name))
        return tuple(pairs)

    def sensor_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact F/T sensor pose (p (3,), R (3, 3)) in the world, for tests and tools."""
        site = self.robot.ft_site_id
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()
