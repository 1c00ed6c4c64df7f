"""The simulated world of a trial: the robot, one mechanism, the grasp, sensors and ground truth.

A :class:`World` is built from a mechanism spec and a :class:`~pliant.sim.stance.Placement`. It
starts with the handle already grasped (reaching and grasping are out of scope, as in the
paper), steps the physics at the control rate, and offers two strictly separate views:

- :meth:`World.measure` -- what the controller may see: quantised encoders with
  finite-difference velocities and a noisy, biased F/T reading (Sec. III-A);
- :meth:`World.truth` -- what only the evaluation may see: the mechanism's state and the true
  tangent of its handle path, the true interaction wrench, collisions.

The grasp (:mod:`pliant.sim.grasp`) is a compliant six-axis spring-damper between the gripper's
grasp site and the handle site, standing for the rubber-lined fingers of Sec. III-A. It is
applied as a Cartesian wrench on both bodies (``xfrc_applied``), so the F/T sensor measures it
like a real contact, and it releases for good when its force or moment exceeds a threshold. The
start (:mod:`pliant.sim.stance`) has the hand already on the handle.
"""

from __future__ import annotations

import copy
import dataclasses
from collections import OrderedDict
from collections.abc import Callable, Sequence
from typing import NamedTuple, TypeVar

import mujoco
import numpy as np

from pliant.control import checks
from pliant.control.limits import ArmProximity, BaseProximity
from pliant.errors import ParameterError
from pliant.sim.contacts import RobotContacts
from pliant.sim.grasp import GraspParams, GraspSpring
from pliant.sim.kinematics import MujocoKinematics, contiguous_index
from pliant.sim.mechanisms import (
    FURNITURE_CONAFFINITY,
    FURNITURE_CONTYPE,
    LatchController,
    Mechanism,
    MechanismGauge,
    MechanismNames,
    MechanismState,
    Revolute,
    add_mechanism,
    describe_mechanism,
    goal,
)
from pliant.sim.proximity import ProximitySensor
from pliant.sim.robot import (
    GRASP_SITE,
    GRIPPER_BODY,
    JOINTS,
    N_BASE,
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
from pliant.sim.stance import Placement, PlacementError, Stance, stance
from pliant.sim.stance import start_failure as stance_failure

ENCODER_GEAR_RATIO = 100.0
"""Motor revolutions per joint revolution seen by the encoders. The paper's arm reads 4096-count
MR encoders (Sec. III-A) without saying where they sit; on a harmonic-drive arm like it they sit
on the motor, so one count is 2π/(4096·100) rad at the joint. ``encoder_gear_ratio=1`` models
joint-side encoders instead (one count = 2π/4096 rad, 0.9 mm at the hand); see
``docs/controller.md`` for what that does to the direction estimate."""

LIFT_RESOLUTION_M = 1e-5
"""Resolution of the torso lift's encoder [m] (a ball-screw motor encoder)."""

BASE_LINEAR_RESOLUTION_M = 1e-5
"""Resolution of the base odometry in x and y [m] (wheel encoders through the kinematics)."""


def standing_side(mechanism: Mechanism) -> np.ndarray:
    """Horizontal unit vector (3,) from the handle towards where the robot stands.

    In front of the device: along its front normal, or, for a front that faces up or down
    (a lid), on the handle's side of the hinge.
    """
    side = mechanism.front_normal * np.array([1.0, 1.0, 0.0])
    if np.linalg.norm(side) < 0.5 and isinstance(mechanism, Revolute):
        side = mechanism.handle_direction * np.array([1.0, 1.0, 0.0])
    norm = float(np.linalg.norm(side))
    if norm < 0.5:
        raise PlacementError(
            "approach", "the device's front faces up or down and it has no hinge to stand by"
        )
    return side / norm


class Obstacle(NamedTuple):
    """A static box in the world (a crate, a wall), part of the furniture: the proximity
    sensing sees it, the robot touching it is a collision."""

    center_m: tuple[float, float, float]  # world frame [m]
    half_size_m: tuple[float, float, float]  # half extents along the world axes [m], > 0


class Measurement(NamedTuple):
    """What the controller may read in one tick."""

    q: np.ndarray  # (11,) quantised joint positions (x, y, yaw, lift, arm) [m, rad]
    qdot: np.ndarray  # (11,) finite-difference joint velocities [m/s, rad/s]
    wrench_sensor: np.ndarray  # (6,) raw F/T reading, sensor frame, docs/conventions.md sign
    base_proximity: BaseProximity  # obstacles within PROXIMITY_RANGE_M of the base and torso
    arm_proximity: ArmProximity  # furniture within ARM_PROXIMITY_RANGE_M of the arm's links


class GroundTruth(NamedTuple):
    """What only the evaluation may read."""

    mechanism: MechanismState
    wrench_world: np.ndarray  # (6,) grasp wrench on the hand (f, m at the grasp point), world
    grasp_held: bool
    collisions: tuple[tuple[str, str], ...]  # geom pairs in contact, robot vs anything but grasp
    q: np.ndarray  # (11,) exact robot configuration


class _Views:
    """Rows and slices of one MjData's arrays that the per-step code reads and writes.

    MjData buffers never move, so these numpy views stay valid for the life of the data; they
    save the attribute look-up and indexing that each access would otherwise cost.
    """

    def __init__(self, data: mujoco.MjData, world: World) -> None:
        robot = world.robot
        self.qpos_robot = data.qpos[contiguous_index(robot.qpos_adr)]  # (11,) q of the robot
        self.ctrl_arm = contiguous_index(robot.manipulator_actuator_ids)  # lift and arm motors
        self.ctrl_base = contiguous_index(robot.base_actuator_ids)  # ... of the base servos
        force, torque = robot.ft_force_adr, robot.ft_torque_adr
        self.ft = contiguous_index([force, force + 1, force + 2, torque, torque + 1, torque + 2])
        self.p_grasp = data.site_xpos[world._grasp_site]  # (3,)
        self.p_handle = data.site_xpos[world._handle_site]  # (3,)
        self.com_gripper = data.xipos[world._gripper]  # (3,) centre of mass of the gripper
        self.com_moving = data.xipos[world._moving]  # (3,) ... of the mechanism's moving part
        self.xfrc_gripper = data.xfrc_applied[world._gripper]  # (6,) (f, m) at the com
        self.xfrc_moving = data.xfrc_applied[world._moving]  # (6,)
        self.raw = np.empty(6)  # the F/T reading before the sensor model
        self.fromto = np.empty(6)  # mj_geomDistance's witness points


def _cross(
    a: tuple[float, float, float] | list[float], b: tuple[float, float, float] | list[float]
) -> tuple[float, float, float]:
    """a × b on Python floats (the arithmetic of ``mju_cross``, without a C call per use)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


def _checked(obstacle: Obstacle) -> Obstacle:
    return Obstacle(
        tuple(checks.vector("obstacle center_m", obstacle.center_m, 3).tolist()),
        tuple(checks.positive_vector("obstacle half_size_m", obstacle.half_size_m, 3).tolist()),
    )


MODEL_CACHE_SIZE = 8
"""Compiled worlds a process keeps (by mechanism and obstacles): a benchmark builds the same
world once per method, one after the other; compiling costs ~25 ms, copying ~1 ms."""

STANCE_CACHE_SIZE = 4096
"""Starts a process keeps (by mechanism, obstacles, placement and approach): each method's
trial of a suite trial needs the same start, a benchmark's worker builds several of them;
finding a start costs 0.1–3 s, keeping it a few hundred bytes."""

_MODELS: OrderedDict[str, tuple[mujoco.MjModel, MechanismNames]] = OrderedDict()
_STANCES: OrderedDict[str, Stance] = OrderedDict()

_Value = TypeVar("_Value")


def _remembered(
    cache: OrderedDict[str, _Value], key: str, make: Callable[[], _Value], size: int
) -> _Value:
    """``cache[key]``, made by ``make()`` when missing; the cache keeps the ``size`` most
    recently used. Only for values that are a function of the key alone: a remembered value
    is the one ``make()`` would give again, so remembering changes no result."""
    value = cache.pop(key, None)
    if value is None:
        value = make()
    cache[key] = value
    while len(cache) > size:
        cache.popitem(last=False)
    return value


def _compile(
    mechanism: Mechanism, obstacles: tuple[Obstacle, ...]
) -> tuple[mujoco.MjModel, MechanismNames]:
    """The robot's scene with ``mechanism`` and ``obstacles`` added, compiled, and the
    mechanism's element names (never handed out: each :class:`World` copies the model)."""
    spec = load_robot_spec()
    names = add_mechanism(spec, mechanism)
    static = spec.body(names.static_body)  # at the world origin, unrotated
    for i, obstacle in enumerate(obstacles):
        static.add_geom(
            name=f"obstacle{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=obstacle.half_size_m,
            pos=obstacle.center_m,
            rgba=(0.55, 0.45, 0.35, 1.0),
            contype=FURNITURE_CONTYPE,
            conaffinity=FURNITURE_CONAFFINITY,
        )
    # The fingers meet the moving part only at the grasp, which the spring models.
    spec.add_exclude(bodyname1=GRIPPER_BODY, bodyname2=names.moving_body)
    return spec.compile(), names


def start_failure(
    mechanism: Mechanism,
    placement: Placement | None = None,
    approach: str = "auto",
    obstacles: Sequence[Obstacle] = (),
) -> PlacementError | None:
    """The PlacementError a :class:`World` of these would raise (no valid start), or None
    when it would find a start: without choosing the start (:func:`pliant.sim.stance.
    start_failure`), a fraction of the cost of building the World. The arguments are the
    World's."""
    obstacles = tuple(_checked(obstacle) for obstacle in obstacles)
    key = repr((describe_mechanism(mechanism), obstacles))
    model, names = _remembered(
        _MODELS, key, lambda: _compile(mechanism, obstacles), MODEL_CACHE_SIZE
    )
    model = copy.copy(model)  # the search reads it: a copy keeps the remembered one pristine
    try:
        side = standing_side(mechanism)
    except PlacementError as error:
        return error
    where = placement if placement is not None else Placement()
    return stance_failure(model, model.site(names.handle_site).id, where, side, approach)


class World:
    """The robot, one mechanism and the grasp, stepped at the control period.

    A process compiles the world of a mechanism and obstacles once and finds the start of a
    placement and approach once (:data:`MODEL_CACHE_SIZE`, :data:`STANCE_CACHE_SIZE`): a World
    built again from the same arguments gets its own copy of the same model and start, to the
    bit, in milliseconds.

    Args:
        mechanism: the device to operate.
        placement: where the robot stands relative to the nominal stance.
        grasp: the compliant grasp.
        noise: F/T sensor noise and bias.
        seed: seed of the sensor noise and bias.
        control_dt_s: the control period [s], an integer multiple of the 1 ms physics step.
        encoder_gear_ratio: motor revolutions per joint revolution behind the 4096-count
            encoders of the arm (1 = joint-side encoders), >= 1.
        approach: how the hand comes to the handle (:data:`pliant.sim.approaches.APPROACHES`,
            or ``auto``: the first that gives a valid start).
        obstacles: static boxes besides the mechanism (none by default).

    Raises:
        PlacementError: no valid start (the error names the constraint that failed).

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
        approach: str = "auto",
        obstacles: Sequence[Obstacle] = (),
    ) -> None:
        self.mechanism = mechanism
        self.placement = placement if placement is not None else Placement()
        self.grasp = grasp if grasp is not None else GraspParams()
        self.noise = noise if noise is not None else ForceTorqueNoise()
        self.seed = seed
        self.obstacles = tuple(_checked(obstacle) for obstacle in obstacles)
        key = repr((describe_mechanism(mechanism), self.obstacles))
        model, self.names = _remembered(
            _MODELS, key, lambda: _compile(mechanism, self.obstacles), MODEL_CACHE_SIZE
        )
        self.model: mujoco.MjModel = copy.copy(model)  # a deep copy: this world's own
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
        joint = self.model.joint(self.names.joint)
        self._joint, self._joint_qpos = int(joint.id), int(joint.qposadr[0])
        self._joint_range = self.model.jnt_range[self._joint].copy()  # (2,) the end stops
        self._gripper = self.robot.gripper_body_id
        self._moving = self.model.body(self.names.moving_body).id
        self._contacts = RobotContacts(self.model)
        self._gauge = MechanismGauge(self.model, self.names)
        self._proximity = ProximitySensor(self.model, self.names)
        self._base_act = self.model.actuator_actadr[self.robot.base_actuator_ids]  # (3,)
        self._views = _Views(self.data, self)
        self._spring = GraspSpring(
            self.grasp, self.model, self.data, self._grasp_site, self._handle_site
        )
        # The robot's own model, as a real robot's controller holds it (gravity feed-forward).
        self._robot_kinematics = MujocoKinematics(robot_model(), GRASP_SITE, JOINTS)
        gear = checks.real("encoder_gear_ratio", encoder_gear_ratio, 1.0, 1e4)
        joint = REVOLUTE_RESOLUTION_RAD / gear
        resolution = np.r_[[BASE_LINEAR_RESOLUTION_M] * 2, joint, LIFT_RESOLUTION_M, [joint] * 7]
        self.encoders = Encoders(resolution)
        goal_joint = (int(self.model.joint(self.names.joint).qposadr[0]), goal(mechanism))
        where = self.placement
        found = _remembered(
            _STANCES,
            repr((key, where.forward_m, where.lateral_m, where.yaw_rad, approach)),
            lambda: stance(
                self.model,
                self._handle_site,
                self.placement,
                standing_side(mechanism),
                approach,
                goal_joint,
            ),
            STANCE_CACHE_SIZE,
        )
        self.stance = Stance(found.q.copy(), found.approach, found.R_handle_grasp.copy())
        self.q_start = self.stance.q
        self._spring.hold(self.stance.R_handle_grasp)
        self.reset()

    # ---------------------------------------------------------------------------- set-up

    def reset(self) -> None:
        """Back to the start: mechanism closed, arm on the handle, grasp held, at rest, no
        push on the handle, the F/T noise generator re-seeded."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.robot.qpos_adr] = self.q_start
        # The base servos hold the pose they integrate their velocity command into.
        self.data.act[self._base_act] = self.q_start[:N_BASE]
        # At rest means in equilibrium: the motors already hold the arm's weight, so the first
        # F/T reading (the one a controller tares with) is that of a robot at rest.
        self.data.ctrl[self.robot.manipulator_actuator_ids] = self.gravity_torque(self.q_start)
        self.latch.update(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self.grasp_held = True
        self.model.jnt_range[self._joint] = self._joint_range  # unlocked (lock_mechanism)
        self._spring.params = self.grasp  # the grip's own strength (weaken_grasp)
        self._proximity.reset()
        self._spring.reset()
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
        """Ground truth: the robot's exact configuration q (11,), a live view into
        ``data.qpos`` (do not write it); for evaluation only, cheaper than :meth:`truth`."""
        return self._views.qpos_robot

    def gravity_torque(self, q: np.ndarray) -> np.ndarray:
        """Lift force [N] and arm torques [N·m] that hold the robot's weight at ``q`` (11,).

        Computed on the robot's own model (not the world's), as a real robot's controller
        would from its measured joint angles; shape (8,).
        """
        return self._robot_kinematics.gravity_torque(q)[N_BASE:]

    def step(self, tau_arm: np.ndarray, qdot_base: np.ndarray) -> None:
        """Advance one control period.

        Args:
            tau_arm: lift force and arm torques, shape (8,) [N, N·m] (clipped by the motors'
                limits).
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

    def lock_mechanism(self) -> None:
        """Jam the mechanism where it is: from now on it moves neither way (a fault to inject,
        such as a drawer that catches half-way; :meth:`reset` frees it)."""
        q = float(self.data.qpos[self._joint_qpos])
        self.model.jnt_range[self._joint] = (q, q)

    def weaken_grasp(self, release_force_n: float) -> None:
        """The grip weakens: from now on the grasp is lost past ``release_force_n`` [N], > 0
        (a fault to inject, such as a greasy handle; :meth:`reset` restores the grip)."""
        self._spring.params = dataclasses.replace(self.grasp, release_force_n=release_force_n)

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
        wrench = self._spring.wrench(hx, hy, hz)
        if wrench is None:
            self.release_grasp()
            return None
        self._grasp_wrench = np.array(wrench)
        return wrench

    # ---------------------------------------------------------------------------- views

    def measure(self) -> Measurement:
        """Sample the robot's sensors (call once per control period, after :meth:`step`)."""
        views = self._views
        reading: EncoderReading = self.encoders.read(self.control_dt_s, views.qpos_robot)
        # MuJoCo reports the arm's wrench on the gripper; a raw reading is the gripper's on
        # the sensor (docs/conventions.md): the opposite sign.
        raw = np.negative(self.data.sensordata[views.ft], out=views.raw)
        wrench = self._ft.read(raw)
        base, arm = self._proximity.read(self.data, views.qpos_robot)
        return Measurement(reading.q, reading.qdot, wrench, base, arm)

    def truth(self) -> GroundTruth:
        """Ground truth for evaluation only; never feed it to the controller."""
        return GroundTruth(
            mechanism=self._gauge.state(self.data),
            wrench_world=self._grasp_wrench.copy(),
            grasp_held=self.grasp_held,
            collisions=self.collisions(),
            q=self._views.qpos_robot.copy(),
        )

    def self_clearance_m(self) -> float:
        """Ground truth: the smallest distance between the arm (upper arm to gripper) and the
        robot's base, column or torso [m], at most :data:`SELF_CLEARANCE_CAP_M` (≤ 0 in
        contact)."""
        return self._contacts.self_clearance_m(self.data)

    def collisions(self, itself: bool = False) -> tuple[tuple[str, str], ...]:
        """Geom pairs in contact where the robot touches itself or anything else (``itself``:
        only where it touches itself)."""
        return self._contacts.contacts(self.data, itself)

    def sensor_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact F/T sensor pose (p (3,), R (3, 3)) in the world, for tests and tools."""
        site = self.robot.ft_site_id
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()
