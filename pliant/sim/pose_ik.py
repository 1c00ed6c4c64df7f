"""The pose IK of the set-up: damped least squares that puts the hand on a pose, joints kept
inside their ranges (:func:`pose_hand`), and the rotation error it drives to zero.

Used by :mod:`pliant.sim.stance` to pose the robot on the handle and to follow the grasp
along the path to the goal. Set-up only: the controller's differential IK is
:class:`pliant.control.WholeBodyIK`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from pliant.control import checks
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.robot import N_BASE


def rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector (world frame) that turns ``R`` into ``R_target`` [rad], shape (3,)."""
    q_target, q = np.empty(4), np.empty(4)
    mujoco.mju_mat2Quat(q_target, R_target.ravel())
    mujoco.mju_mat2Quat(q, R.ravel())
    local = np.empty(3)
    mujoco.mju_subQuat(local, q_target, q)  # q * quat(local) = q_target, local in R's frame
    return R @ local


_POSE_DAMPING = checks.frozen(1e-4 * np.eye(6))  # λ² I of pose_hand's damped least squares
_BASE_ZEROS = checks.frozen(np.zeros(N_BASE))  # pose_hand's pull leaves the base alone


def pose_hand(
    kinematics: MujocoKinematics,
    q: np.ndarray,
    target: tuple[np.ndarray, np.ndarray],
    free: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray],
    pull_to: np.ndarray | None,
    iterations: int = 400,
    base_line: np.ndarray | None = None,
) -> tuple[np.ndarray, tuple[float, float]]:
    """Damped least-squares pose IK over the ``free`` joints, arm kept inside its ranges.

    Free arm joints are kept within ``limits``; joints on a bound leave the step (active set).
    For the first half of the iterations a null-space pull moves the arm towards ``pull_to``
    (default: the middle of its ranges); the second half converges on the pose alone.

    Args:
        kinematics: the hand of the world's model.
        q: initial configuration (11,).
        target: the hand pose to reach, (p (3,) [m], R (3, 3)).
        free: (11,) bool, the joints the IK may move.
        limits: the manipulator's (lower (8,), upper (8,)) bounds [m, rad].
        pull_to: the manipulator posture of the null-space pull (8,), or None.
        base_line: a horizontal unit vector (2,) along which alone the base may move (when
            base x and y are free), or None for anywhere.
        iterations: the IK's iterations.

    Returns:
        q (11,) and the residual (position [m], orientation [rad]).
    """
    p_target, R_target = target
    lower, upper = limits
    arm_goal = 0.5 * (lower + upper) if pull_to is None else pull_to
    free_arm = free[N_BASE:]  # (8,) a joint that is not free is never moved, even by the clip
    q = q.copy()
    for iteration in range(iterations):
        hand = kinematics.evaluate(q)
        error = np.concatenate(
            (p_target - hand.p_world_hand, rotation_error(R_target, hand.R_world_hand))
        )
        # |x| as sqrt(x·x): what np.linalg.norm computes for a vector, without its overhead
        residual = (math.sqrt(error[:3].dot(error[:3])), math.sqrt(error[3:].dot(error[3:])))
        if residual[0] < 1e-6 and residual[1] < 1e-5:
            break
        J = hand.J_world * free  # (6, 11), fixed joints zeroed
        if base_line is not None:  # base x, y as one coordinate along the line
            J[:, 0] = J[:, 0] * base_line[0] + J[:, 1] * base_line[1]
            J[:, 1] = 0.0
        qa = q[N_BASE:]
        gradient = J.T @ error
        J[:, N_BASE:][:, (qa <= lower + 1e-9) & (gradient[N_BASE:] < 0.0)] = 0.0
        J[:, N_BASE:][:, (qa >= upper - 1e-9) & (gradient[N_BASE:] > 0.0)] = 0.0
        JJt = J @ J.T + _POSE_DAMPING
        step = J.T @ np.linalg.solve(JJt, error)
        if iteration < iterations // 2:
            pull = np.concatenate((_BASE_ZEROS, arm_goal - qa)) * free
            step += 0.05 * (pull - J.T @ np.linalg.solve(JJt, J @ pull))
        if base_line is not None:
            step[:2] = step[0] * base_line
        q += step
        q[N_BASE:] = np.where(free_arm, np.clip(q[N_BASE:], lower, upper), q[N_BASE:])
    return q, residual
