"""pliant's Cartesian mode on a robot with its own controller: the same 7-DoF arm, driven by a
plain operational-space twist controller that stands in for "the robot's own controller".

pliant gives a hand twist each tick (``pliant.control.CartesianController``); the robot tracks
it. Here the robot's side is MuJoCo's: its Jacobian, mass matrix and bias forces make an
operational-space velocity controller (``τ = Jᵀ Λ K (ẋ_d − ẋ) + null-space posture + bias``),
and its F/T signal arrives already compensated, as the wrench on the hand in world
coordinates (``wrench_world``: pliant's conditioner is not used). No pliant IK, no Pinocchio.
Run::

    python examples/cartesian_arm.py            # one line per mechanism
    python examples/cartesian_arm.py --json     # one JSON object
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import arm7  # the arm, its scenes and the ground-truth judge

from pliant.control import CartesianController, CartesianParams, Status, defaults

D0 = np.array([-1.0, 0.0, -1.0])  # 45° off the true opening direction (−x), tilted down
STIFFNESS_1_S2 = 2500.0  # the robot's pose-tracking gain K_p [1/s²] (per unit of Λ)
DAMPING_1_S = 100.0  # its velocity gain K_d [1/s]: critically damped, 2 √K_p
POSTURE_GAIN_1_S2 = 25.0  # null-space pull to the ready posture [1/s²]
POSTURE_DAMPING_1_S = 10.0  # null-space joint damping [1/s]


class OperationalSpaceTwist:
    """The robot's own controller: joint torques that make the hand track a twist.

    The twist is integrated into a reference pose; the hand tracks it in operational space
    (Khatib 1987), ``ẍ = K_p (x_ref − x) + K_d (ẋ_d − ẋ)``, ``τ = Jᵀ Λ ẍ`` with
    ``Λ = (J M⁻¹ Jᵀ)⁻¹`` (damped), a posture task in the dynamically consistent null space, and
    MuJoCo's bias forces (gravity, Coriolis) compensated: a Cartesian velocity interface such
    as a real arm's, which holds its velocity under load.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self._model = model
        self._grasp = model.body("grasp").id
        self._J = np.zeros((6, model.nv))
        self._M = np.zeros((model.nv, model.nv))
        self._p_ref = data.xpos[self._grasp].copy()  # (3,) reference position [m]
        self._q_ref = data.xquat[self._grasp].copy()  # (4,) reference orientation

    def hand(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (3,) [m], orientation (3, 3) and twist (6,) (v, ω) of the hand, world."""
        J = self._J
        mujoco.mj_jacBody(self._model, data, J[:3], J[3:], self._grasp)
        twist = J[:, :7] @ data.qvel[:7]
        return data.xpos[self._grasp].copy(), data.xmat[self._grasp].reshape(3, 3), twist

    def torques(self, data: mujoco.MjData, twist_d: np.ndarray, dt: float) -> np.ndarray:
        """The arm's joint torques (7,) [N·m] to track ``twist_d`` (6,) [m/s, rad/s]."""
        self._p_ref += dt * twist_d[:3]
        mujoco.mju_quatIntegrate(self._q_ref, twist_d[3:] @ _to_body(self._q_ref), dt)
        error = np.zeros(6)  # (position, rotation vector) from the hand to the reference
        error[:3] = self._p_ref - data.xpos[self._grasp]
        q_conj, q_error = np.zeros(4), np.zeros(4)
        mujoco.mju_negQuat(q_conj, data.xquat[self._grasp])
        mujoco.mju_mulQuat(q_error, self._q_ref, q_conj)
        mujoco.mju_quat2Vel(error[3:], q_error, 1.0)
        mujoco.mj_fullM(self._model, data, self._M)
        M = self._M[:7, :7]
        J = self._J[:, :7]  # from hand(), this tick
        M_inv = np.linalg.inv(M)
        Lambda = np.linalg.inv(J @ M_inv @ J.T + 1e-4 * np.eye(6))
        qdot = data.qvel[:7]
        acceleration = STIFFNESS_1_S2 * error + DAMPING_1_S * (twist_d - J @ qdot)
        J_bar = M_inv @ J.T @ Lambda  # dynamically consistent inverse
        posture = M @ (
            POSTURE_GAIN_1_S2 * (arm7.Q_READY - data.qpos[:7]) - POSTURE_DAMPING_1_S * qdot
        )
        tau = J.T @ Lambda @ acceleration + (np.eye(7) - J.T @ J_bar.T) @ posture
        return np.clip(tau + data.qfrc_bias[:7], -arm7.TORQUE_MAX, arm7.TORQUE_MAX)


def _to_body(quat: np.ndarray) -> np.ndarray:
    """The (3, 3) matrix whose product from the left, ``ω @ R``, takes a world angular velocity
    into the frame of ``quat`` (``Rᵀ ω``)."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    return R.reshape(3, 3)


def open_mechanism(urdf_path: str, mechanism: arm7.Mechanism) -> arm7.Outcome:
    """One opening: reset with this run's d0, then 1 kHz ticks until opened or stopped."""
    world = arm7.World(urdf_path, mechanism, defaults.V_D_M_S)
    robot = OperationalSpaceTwist(world.model, world.data)
    cartesian = CartesianController(
        CartesianParams(defaults.operator(defaults.estimator(D0)), defaults.SUPERVISOR)
    )
    cartesian.reset(d0=D0)  # no tare: the robot's wrench is already compensated
    status = Status.RUNNING
    while True:
        p, R, twist = robot.hand(world.data)
        wrench = world.wrench  # the robot's compensated F/T signal: on the hand, world frame
        out = cartesian.step(
            arm7.DT,
            twist[:3],  # the hand's measured velocity
            p,
            R,
            wrench_world=np.concatenate((wrench.force_n, wrench.moment_nm)),
        )
        status = out.supervisor.status
        if status is not Status.RUNNING and not status.holds_compliant:
            break  # a safe stop: the twist is zero, hold still and end
        if world.step(robot.torques(world.data, out.twist, arm7.DT)):
            break
        if status is not Status.RUNNING:
            break  # a compliant stop: the last twist kept the hand compliant; end the run
    return world.outcome(status.value)


if __name__ == "__main__":
    raise SystemExit(arm7.main(None, __doc__.split("\n")[0], open_mechanism))
