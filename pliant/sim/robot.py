"""The pliant mobile manipulator in MuJoCo: names, loading and index bookkeeping.

The model (``assets/robot/robot.xml``, wrapped by ``scene.xml``) is an omnidirectional base with
a torso on a lift and a human-scale, torque-controlled 7-DoF right arm with a six-axis F/T sensor
and a two-finger gripper, after the platform of Sec. III-A (the lift is ours: most mobile
manipulators have one, and a handle near the floor needs it). Its configuration follows
``docs/conventions.md``: ``q = (x, y, yaw, lift, arm_1, ..., arm_7)``; the "manipulator" is the
torque-controlled part, lift and arm, the "base" the velocity-commanded one.

F/T sign convention (measured in ``tests/sim/test_robot.py``): the ``ft_force`` and
``ft_torque`` sensors report the wrench that the arm side (``link7``) exerts on the ``gripper``
body, in ``ft_sensor`` site coordinates, moment about the ``ft_sensor`` origin. At rest this is
minus the gripper's gravity minus the external wrench on the gripper, i.e. the negative of the
raw-reading convention of ``docs/conventions.md`` (tool side on sensor).
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from pliant.control import checks
from pliant.errors import ParameterError

ASSET_DIR = Path(__file__).parent / "assets" / "robot"
ROBOT_XML = ASSET_DIR / "robot.xml"  # the robot alone (also loadable by pinocchio)
SCENE_XML = ASSET_DIR / "scene.xml"  # robot + floor, light, timestep 1 ms, implicitfast

BASE_JOINTS: tuple[str, ...] = ("base_x", "base_y", "base_yaw")
LIFT_JOINT = "torso_lift"
ARM_JOINTS: tuple[str, ...] = tuple(f"arm_{i}" for i in range(1, 8))
MANIPULATOR_JOINTS: tuple[str, ...] = (LIFT_JOINT, *ARM_JOINTS)  # torque (force) controlled
JOINTS: tuple[str, ...] = BASE_JOINTS + MANIPULATOR_JOINTS  # the order of q
N_BASE = len(BASE_JOINTS)  # the base's entries of q: x, y, yaw
N_ARM = len(MANIPULATOR_JOINTS)  # the manipulator's: lift and arm

BASE_ACTUATORS: tuple[str, ...] = ("base_x_vel", "base_y_vel", "base_yaw_vel")  # take velocities
MANIPULATOR_ACTUATORS: tuple[str, ...] = (
    "torso_lift_motor",
    *(f"arm_{i}_motor" for i in range(1, 8)),
)  # force [N] for the lift, torque [N m] for the arm, gear 1

BASE_BODY = "base"
TORSO_BODY = "torso"
UPPER_ARM_BODY = "link3"  # the first arm body past the shoulder, with the upper-arm geom
GRIPPER_BODY = "gripper"  # the tool side of the F/T sensor
GRASP_SITE = "grasp"  # x: approach, y: finger closing direction, z: along the grasped bar
FT_SITE = "ft_sensor"  # at the mounting flange, same orientation as the grasp site
FLOOR_GEOM = "floor"  # of scene.xml

_BODY_GEOMS = ("chassis", "column", "torso")
_HAND_GEOMS = ("wrist", "ft_body", "palm", "finger_left", "finger_right")
SELF_COLLISION_PAIRS: tuple[tuple[str, str], ...] = (
    tuple(
        (arm, body)
        for arm in ("upper_arm", "elbow", "forearm", *_HAND_GEOMS)
        for body in _BODY_GEOMS
    )
    + tuple((hand, upper) for hand in _HAND_GEOMS for upper in ("shoulder", "upper_arm"))
    + tuple((part, FLOOR_GEOM) for part in ("elbow", *_HAND_GEOMS))
)
"""Collision-geom pairs the controller keeps apart (:class:`pliant.control.limits.
CollisionAvoidanceParams`): arm and hand against the base and torso, the hand against the
shoulder and upper arm, elbow and hand against the floor. Pairs that touch by construction
(a link and its parent) are left out, as MuJoCo's contact filter leaves them out."""

FT_FORCE_SENSOR = "ft_force"
FT_TORQUE_SENSOR = "ft_torque"


# Comfortable manipulator posture (lift [m], arm [rad]): lift at 0, elbow bent and down, hand
# 0.68 m in front of the base centre on its centre line, 0.90 m above the floor, approaching along
# +x with the grasp z axis vertical (a vertical bar). At least 0.3 rad from every arm limit.
Q_READY: np.ndarray = checks.frozen([0.0, -1.392, 0.188, -0.28, 1.835, -0.26, -0.215, -0.498])


def load_robot_spec() -> mujoco.MjSpec:
    """The scene (robot, floor, light, options) as an editable spec.

    Add mechanisms to it (``spec.worldbody.add_body(...)``) and call ``spec.compile()``.
    """
    return mujoco.MjSpec.from_file(str(SCENE_XML))


def robot_model() -> mujoco.MjModel:
    """The compiled scene with the robot alone: a model of its own (a deep copy of one
    compiled once per process; compiling costs ~20 ms, copying ~0.5 ms, and gives the same
    model, so every caller may edit its copy freely)."""
    return copy.copy(_compiled_robot_model())


@functools.cache
def _compiled_robot_model() -> mujoco.MjModel:
    """The scene compiled once per process (never handed out: :func:`robot_model` copies)."""
    return load_robot_spec().compile()


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, obj, name)
    if index < 0:
        kind = mujoco.mju_type2Str(obj)
        raise ParameterError(f"model has no {kind} named {name!r}")
    return index


@dataclass(frozen=True)
class RobotIndices:
    """Where the robot lives in a compiled model that may also hold other bodies and joints.

    Arrays are read-only and ordered like :data:`JOINTS` (n = 10), :data:`BASE_ACTUATORS` (3)
    or :data:`MANIPULATOR_ACTUATORS` (8).
    """

    qpos_adr: np.ndarray  # (11,) addresses in data.qpos of the joints of q
    dof_adr: np.ndarray  # (11,) addresses in data.qvel / qfrc_* of the same joints
    base_actuator_ids: np.ndarray  # (3,) indices in data.ctrl of the base velocity servos
    manipulator_actuator_ids: np.ndarray  # (8,) indices in data.ctrl of the lift and arm motors
    q_lower: np.ndarray  # (11,) lower joint limits [m, rad]; -inf for the base
    q_upper: np.ndarray  # (11,) upper joint limits [m, rad]; +inf for the base
    manipulator_force_limit: np.ndarray  # (8,) limits of the lift [N] and arm [N m] motors
    base_velocity_limit: np.ndarray  # (3,) limits of (ẋ, ẏ) [m/s] and ψ̇ [rad/s]
    grasp_site_id: int
    ft_site_id: int
    gripper_body_id: int
    ft_force_adr: int  # data.sensordata[ft_force_adr : ft_force_adr + 3] is the F/T force [N]
    ft_torque_adr: int  # data.sensordata[ft_torque_adr : ft_torque_adr + 3], moment [N m]

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> RobotIndices:
        """Look the robot's names up in ``model``; raises ParameterError if one is missing."""
        joint_ids = [_id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in JOINTS]
        base_ids = [_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in BASE_ACTUATORS]
        arm_ids = [_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in MANIPULATOR_ACTUATORS]
        limited = model.jnt_limited[joint_ids].astype(bool)
        ranges = model.jnt_range[joint_ids]  # (11, 2)
        lower = np.where(limited, ranges[:, 0], -np.inf)
        upper = np.where(limited, ranges[:, 1], np.inf)
        gear = model.actuator_gear[:, 0]
        ctrl_max = model.actuator_ctrlrange[:, 1]
        force_sensor = _id(model, mujoco.mjtObj.mjOBJ_SENSOR, FT_FORCE_SENSOR)
        torque_sensor = _id(model, mujoco.mjtObj.mjOBJ_SENSOR, FT_TORQUE_SENSOR)
        return cls(
            qpos_adr=checks.frozen(model.jnt_qposadr[joint_ids], dtype=np.intp),
            dof_adr=checks.frozen(model.jnt_dofadr[joint_ids], dtype=np.intp),
            base_actuator_ids=checks.frozen(base_ids, dtype=np.intp),
            manipulator_actuator_ids=checks.frozen(arm_ids, dtype=np.intp),
            q_lower=checks.frozen(lower),
            q_upper=checks.frozen(upper),
            manipulator_force_limit=checks.frozen(ctrl_max[arm_ids] * gear[arm_ids]),
            base_velocity_limit=checks.frozen(ctrl_max[base_ids]),
            grasp_site_id=_id(model, mujoco.mjtObj.mjOBJ_SITE, GRASP_SITE),
            ft_site_id=_id(model, mujoco.mjtObj.mjOBJ_SITE, FT_SITE),
            gripper_body_id=_id(model, mujoco.mjtObj.mjOBJ_BODY, GRIPPER_BODY),
            ft_force_adr=int(model.sensor_adr[force_sensor]),
            ft_torque_adr=int(model.sensor_adr[torque_sensor]),
        )


def tool_conditioning(model: mujoco.MjModel) -> tuple[float, np.ndarray, np.ndarray]:
    """The tool model a real robot would calibrate: what the F/T conditioning needs.

    Returns:
        The mass distal to the sensor [kg], its centre of mass in sensor coordinates (3,) [m],
        and the grasp point in sensor coordinates (3,) [m].
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    gripper = _id(model, mujoco.mjtObj.mjOBJ_BODY, GRIPPER_BODY)
    sensor = _id(model, mujoco.mjtObj.mjOBJ_SITE, FT_SITE)
    grasp = _id(model, mujoco.mjtObj.mjOBJ_SITE, GRASP_SITE)
    R = data.site_xmat[sensor].reshape(3, 3)
    origin = data.site_xpos[sensor]
    com = R.T @ (data.subtree_com[gripper] - origin)
    return float(model.body_subtreemass[gripper]), com, R.T @ (data.site_xpos[grasp] - origin)
