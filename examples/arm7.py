"""A fixed-base 7-DoF arm that is not pliant's robot, and MuJoCo scenes of it before a drawer or
a door: what the two examples (``whole_body_arm.py``, ``cartesian_arm.py``) share.

The arm is described by a URDF generated here (:func:`urdf`): a shoulder (yaw, pitch, roll),
an elbow (pitch), a wrist (roll, pitch, roll), 0.4 m upper arm, 0.35 m forearm, a 0.15 m hand
ending at the link ``grasp`` (the grasp point, x forward when the hand is level). Pinocchio
reads the URDF for the kinematics (``pliant.pinocchio``); MuJoCo reads the same file for the
physics (:func:`scene`), with the mechanism added in front of the hand at :data:`Q_READY` and
held by a compliant grasp (:class:`Grasp`), a 6-DoF spring between the hand and the handle.
What pliant sees is only what a real robot would give it: joint angles and velocities, the hand
pose from its own kinematics, and the F/T reading of the grasp (the wrench on the hand, sensor
= hand frame at the grasp point, massless tool). The ground truth (the mechanism's opening and
path tangent) is read from the model only to judge the run (:class:`Judge`).
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

Q_LOWER = np.radians([-170.0, -100.0, -170.0, -5.0, -170.0, -120.0, -170.0])  # (7,) [rad]
Q_UPPER = np.radians([170.0, 100.0, 170.0, 150.0, 170.0, 120.0, 170.0])  # (7,) [rad]
QDOT_MAX = np.full(7, 1.5)  # (7,) [rad/s]
# Upper arm 30° forward of vertical, forearm 120°, hand level: the grasp 0.65 m ahead, 0.47 m up;
# a little shoulder and wrist roll keep the wrist off its singularity (roll axes aligned).
Q_READY = np.radians([0.0, 30.0, 10.0, 90.0, -10.0, -30.0, 0.0])  # (7,) [rad]
P_GAIN = np.array([1500.0, 1500.0, 800.0, 800.0, 100.0, 100.0, 100.0])  # [N·m/rad]
D_GAIN = np.array([30.0, 30.0, 15.0, 15.0, 1.0, 1.0, 1.0])  # [N·m·s/rad]
TORQUE_MAX = np.array([150.0, 150.0, 80.0, 80.0, 20.0, 20.0, 20.0])  # [N·m]
DT = 1e-3  # control period and physics step [s]

# (name, parent offset xyz [m], axis, mass [kg], link length along z [m]) per joint
_CHAIN = (
    ("shoulder_yaw", (0.0, 0.0, 0.30), (0, 0, 1), 3.0, 0.0),
    ("shoulder_pitch", (0.0, 0.0, 0.0), (0, 1, 0), 2.0, 0.0),
    ("upper_roll", (0.0, 0.0, 0.0), (0, 0, 1), 2.5, 0.40),
    ("elbow", (0.0, 0.0, 0.40), (0, 1, 0), 1.5, 0.0),
    ("fore_roll", (0.0, 0.0, 0.0), (0, 0, 1), 1.5, 0.35),
    ("wrist", (0.0, 0.0, 0.35), (0, 1, 0), 0.8, 0.0),
    ("hand_roll", (0.0, 0.0, 0.0), (0, 0, 1), 0.6, 0.10),
)
HAND_LENGTH_M = 0.15  # wrist centre to the grasp point [m]


def urdf() -> str:
    """The arm as URDF text: links with inertia (capsule-like rods), revolute joints with
    limits, the grasp link fixed 0.15 m beyond the wrist; MuJoCo options in ``<mujoco>``."""
    lines = [
        '<robot name="arm7">',
        '<mujoco><compiler fusestatic="false" discardvisual="true"/></mujoco>',
        '<link name="base"><inertial><mass value="5"/><origin xyz="0 0 0.15"/>'
        '<inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>',
    ]
    parent = "base"
    for (name, offset, axis, mass, length), lower, upper in zip(
        _CHAIN, Q_LOWER, Q_UPPER, strict=True
    ):
        rod = max(length, 0.08)
        i_side = mass * (rod**2 / 12.0 + 0.05**2 / 4.0)
        i_axis = mass * 0.05**2 / 2.0
        lines.append(
            f'<link name="{name}_link"><inertial><mass value="{mass}"/>'
            f'<origin xyz="0 0 {length / 2.0}"/><inertia ixx="{i_side}" iyy="{i_side}" '
            f'izz="{i_axis}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        )
        lines.append(
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{name}_link"/><origin xyz="{" ".join(map(str, offset))}"/>'
            f'<axis xyz="{" ".join(map(str, axis))}"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="200" velocity="1.5"/>'
            '<dynamics damping="0.5"/></joint>'
        )
        parent = f"{name}_link"
    lines.append('<link name="grasp"/>')
    lines.append(
        f'<joint name="grasp_fixed" type="fixed"><parent link="{parent}"/><child link="grasp"/>'
        f'<origin xyz="0 0 {HAND_LENGTH_M}" rpy="0 {-math.pi / 2} 0"/></joint>'
    )
    lines.append("</robot>")
    return "\n".join(lines)


@dataclass(frozen=True)
class Mechanism:
    """A drawer or a door in front of the hand at :data:`Q_READY`.

    Attributes:
        kind: ``"drawer"`` (pulled towards the arm's base along world −x) or ``"door"`` (hinged
            on a vertical axis ``radius_m`` to the hand's left, swinging towards the arm).
        goal: the opening that counts as opened [m for the drawer, rad for the door].
        radius_m: the door's handle radius [m] (unused for the drawer).
        friction: Coulomb friction of the joint [N or N·m]: it holds the mechanism shut like a
            weak latch until the hand pulls harder.
    """

    kind: str
    goal: float
    radius_m: float = 0.4
    friction: float = 4.0


DRAWER = Mechanism("drawer", goal=0.2, friction=6.0)
DOOR = Mechanism("door", goal=math.radians(60.0), friction=2.0)
MECHANISMS = {"drawer": DRAWER, "door": DOOR}


def _quat(R: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.reshape(9))
    return quat


def hand_pose(model: mujoco.MjModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) [m] and orientation (3, 3) of the grasp link at ``q`` (7,)."""
    data = mujoco.MjData(model)
    data.qpos[:7] = q
    mujoco.mj_kinematics(model, data)
    grasp = model.body("grasp").id
    return data.xpos[grasp].copy(), data.xmat[grasp].reshape(3, 3).copy()


def scene(urdf_path: str, mechanism: Mechanism) -> mujoco.MjModel:
    """The arm of ``urdf_path`` and ``mechanism``, whose handle (body ``handle``) is placed at the
    hand at :data:`Q_READY`, oriented as the hand; joint ``mechanism`` is its opening."""
    spec = mujoco.MjSpec.from_file(urdf_path)
    spec.option.timestep = DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for joint in spec.joints:
        joint.armature = 0.05  # the drives' rotor inertia [kg·m²]
    p0, R0 = hand_pose(spec.compile(), Q_READY)
    world = spec.worldbody
    if mechanism.kind == "drawer":
        body = world.add_body(name="handle", pos=p0, quat=_quat(R0))
        body.add_joint(
            name="mechanism",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=R0.T @ np.array([-1.0, 0.0, 0.0]),  # world −x, in the handle's frame
            range=[0.0, 0.35],
            frictionloss=mechanism.friction,
            damping=2.0,
        )
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.2, 0.25, 0.1],
            pos=R0.T @ [0.2, 0, 0],
            mass=1.5,
            contype=0,
            conaffinity=0,
        )
    else:
        hinge = p0 + np.array([0.0, mechanism.radius_m, 0.0])
        leaf = world.add_body(name="leaf", pos=hinge)
        leaf.add_joint(
            name="mechanism",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 0.0, -1.0],  # opening swings the handle towards the arm
            range=[0.0, 1.6],
            frictionloss=mechanism.friction,
            damping=0.5,
        )
        leaf.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.01, mechanism.radius_m / 2 + 0.05, 0.3],
            pos=[0.02, -mechanism.radius_m / 2, 0.0],
            mass=2.0,
            contype=0,
            conaffinity=0,
        )
        handle = leaf.add_body(name="handle", pos=[0.0, -mechanism.radius_m, 0.0], quat=_quat(R0))
        handle.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01], mass=0.05, contype=0, conaffinity=0
        )
    return spec.compile()


class GraspWrench(NamedTuple):
    """The compliant grasp's wrench on the hand, world frame, at the grasp point."""

    force_n: np.ndarray  # (3,) [N]
    moment_nm: np.ndarray  # (3,) [N·m]


class Grasp:
    """A 6-DoF spring-damper between the grasp link and the handle (fingers and handle give).

    Args:
        model: the scene (:func:`scene`).
        stiffness_n_m, damping_n_s_m: translational spring [N/m] and damper [N·s/m].
        stiffness_nm_rad, damping_nm_s_rad: rotational spring [N·m/rad] and damper.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        stiffness_n_m: float = 1e4,
        damping_n_s_m: float = 50.0,
        stiffness_nm_rad: float = 30.0,
        damping_nm_s_rad: float = 0.5,
    ) -> None:
        self._model = model
        self._hand = model.body("grasp").id
        self._handle = model.body("handle").id
        self._gains = (stiffness_n_m, damping_n_s_m, stiffness_nm_rad, damping_nm_s_rad)
        self._velocity = np.zeros(6)

    def apply(self, data: mujoco.MjData) -> GraspWrench:
        """The spring's wrench on the hand now, applied to both bodies (``qfrc_applied``, which
        the caller zeroes or fills with the joint torques before)."""
        k, d, k_r, d_r = self._gains
        hand, handle = self._hand, self._handle
        p_hand, p_handle = data.xpos[hand], data.xpos[handle]
        v_hand, v_handle = np.zeros(6), np.zeros(6)  # (ω, v) at the body origins, world
        mujoco.mj_objectVelocity(self._model, data, mujoco.mjtObj.mjOBJ_BODY, hand, v_hand, 0)
        mujoco.mj_objectVelocity(self._model, data, mujoco.mjtObj.mjOBJ_BODY, handle, v_handle, 0)
        error = np.zeros(3)  # rotation vector from the hand's to the handle's orientation
        q_hand, q_handle, q_error = data.xquat[hand], data.xquat[handle], np.zeros(4)
        q_conj = np.zeros(4)
        mujoco.mju_negQuat(q_conj, q_hand)
        mujoco.mju_mulQuat(q_error, q_handle, q_conj)
        mujoco.mju_quat2Vel(error, q_error, 1.0)
        force = -k * (p_hand - p_handle) - d * (v_hand[3:] - v_handle[3:])
        moment = k_r * error - d_r * (v_hand[:3] - v_handle[:3])
        mujoco.mj_applyFT(self._model, data, force, moment, p_hand, hand, data.qfrc_applied)
        arm = np.cross(p_hand - p_handle, force)  # the reaction, moved to the handle's origin
        mujoco.mj_applyFT(
            self._model, data, -force, -moment - arm, p_handle, handle, data.qfrc_applied
        )
        return GraspWrench(force, moment)


def sensor_reading(wrench: GraspWrench, R_world_hand: np.ndarray) -> np.ndarray:
    """The raw F/T reading (6,) of a sensor at the grasp point, aligned with the hand, massless
    tool: the contact wrench in sensor (= hand) coordinates (``docs/conventions.md``)."""
    return np.concatenate((R_world_hand.T @ wrench.force_n, R_world_hand.T @ wrench.moment_nm))


def tangent(mechanism: Mechanism, opening: float) -> np.ndarray:
    """The true path tangent (3,) of the handle at ``opening`` (ground truth, for judging)."""
    if mechanism.kind == "drawer":
        return np.array([-1.0, 0.0, 0.0])
    return np.array([-math.cos(opening), math.sin(opening), 0.0])


class Outcome(NamedTuple):
    """How one opening went, from ground truth."""

    opened: bool
    opening: float  # final opening [m or rad]
    status: str  # the supervisor's last status
    time_s: float  # simulated time [s]
    peak_force_n: float  # max ‖f‖ of the grasp over the run [N]
    persistent_f_perp_n: float  # mean f⊥ (across the true tangent) over the last quarter [N]


class Judge:
    """Records the grasp force against the true tangent and says whether the mechanism opened."""

    def __init__(self, mechanism: Mechanism) -> None:
        self._mechanism = mechanism
        self._f_perp: list[float] = []
        self._moving: list[bool] = []
        self.peak_force_n = 0.0

    def record(self, opening: float, force_n: np.ndarray) -> None:
        t = tangent(self._mechanism, opening)
        self._f_perp.append(float(np.linalg.norm(force_n - (force_n @ t) * t)))
        self._moving.append(opening > 0.02 * self._mechanism.goal)
        self.peak_force_n = max(self.peak_force_n, float(np.linalg.norm(force_n)))

    def outcome(self, opening: float, status: str, time_s: float) -> Outcome:
        moving = [f for f, m in zip(self._f_perp, self._moving, strict=True) if m] or [math.nan]
        last_quarter = moving[len(moving) * 3 // 4 :]
        return Outcome(
            opening >= self._mechanism.goal,
            opening,
            status,
            time_s,
            self.peak_force_n,
            float(np.mean(last_quarter)),
        )


class World:
    """The arm and one mechanism in MuJoCo, stepped by an example at :data:`DT`; what the
    controller may read (joints, the grasp's wrench) and the judge's ground truth.

    Args:
        urdf_path: the arm's URDF (:func:`urdf`).
        mechanism: what it opens.
        v_d_m_s: the attractor speed [m/s]: the run ends after twice the goal's path at it,
            plus 10 s.
    """

    def __init__(self, urdf_path: str, mechanism: Mechanism, v_d_m_s: float) -> None:
        self.mechanism = mechanism
        self.model = scene(urdf_path, mechanism)
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:7] = Q_READY
        mujoco.mj_forward(self.model, self.data)
        self._grasp = Grasp(self.model)
        self._judge = Judge(mechanism)
        self.wrench = self._grasp.apply(self.data)  # the grasp's wrench on the hand now
        path_m = mechanism.goal * (mechanism.radius_m if mechanism.kind == "door" else 1.0)
        self._time_limit_s = 2.0 * path_m / v_d_m_s + 10.0

    @property
    def opening(self) -> float:
        """The mechanism's opening [m or rad] (ground truth)."""
        return float(self.data.qpos[7])

    def step(self, tau_arm: np.ndarray) -> bool:
        """Apply the arm's joint torques (7,) [N·m] for one step; True once the mechanism is
        open or the time is up."""
        data = self.data
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[:7] = tau_arm
        self.wrench = self._grasp.apply(data)
        mujoco.mj_step(self.model, data)
        self._judge.record(self.opening, self.wrench.force_n)
        return self.opening >= self.mechanism.goal or data.time >= self._time_limit_s

    def outcome(self, status: str) -> Outcome:
        """How the run went, with the controller's last status."""
        return self._judge.outcome(self.opening, status, float(self.data.time))


def main(
    argv: list[str] | None, description: str, open_mechanism: Callable[[str, Mechanism], Outcome]
) -> int:
    """An example's command line: open each of :data:`MECHANISMS` with ``open_mechanism(urdf
    path, mechanism)``, print a line each (or one JSON object with ``--json``); exit 0 when
    every one opened."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        path = str(Path(folder) / "arm7.urdf")
        Path(path).write_text(urdf())
        outcomes = {name: open_mechanism(path, m) for name, m in MECHANISMS.items()}
    if args.json:
        print(json.dumps({name: o._asdict() for name, o in outcomes.items()}))
    else:
        for name, o in outcomes.items():
            print(
                f"{name}: {'opened' if o.opened else 'NOT opened'} ({o.status}) in "
                f"{o.time_s:.1f} s, peak |f| {o.peak_force_n:.1f} N, persistent f_perp "
                f"{o.persistent_f_perp_n:.2f} N"
            )
    return 0 if all(o.opened for o in outcomes.values()) else 1
