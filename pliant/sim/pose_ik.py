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
    clip_all = bool(free_arm.all())  # (every caller's case) clip in place, no np.where
    # The loop's invariants, and what it writes, made once: the same values as made anew
    # each iteration, so the same iterates to the bit. The active set's thresholds:
    held_lower = (lower + 1e-9).tolist()
    held_upper = (upper - 1e-9).tolist()
    weights = free.astype(float)  # ``* free`` casts the mask to these 0.0 and 1.0
    quat_target, quat, local = np.empty(4), np.empty(4), np.empty(3)
    mujoco.mju_mat2Quat(quat_target, R_target.ravel())
    error = np.empty(6)  # (position, rotation vector), world, as rotation_error gives it
    error_p, error_r = error[:3], error[3:]
    pull = np.zeros(q.shape)  # the null-space pull; its base entries stay zero
    # The Jacobian of the free joints, column-major like MujocoKinematics.evaluate's: the
    # BLAS products below (and so their last bits) depend on the layout.
    J = np.empty((6, len(q)), order="F")
    if base_line is not None:
        along_x, along_y = base_line.tolist()
    half = iterations // 2
    q = q.copy()
    for iteration in range(iterations):
        p, R, jacobian = kinematics.posed(q)
        mujoco.mju_mat2Quat(quat, R.ravel())
        mujoco.mju_subQuat(local, quat_target, quat)  # rotation_error(R_target, R)
        np.subtract(p_target, p, out=error_p)
        error_r[...] = R @ local
        # |x| as sqrt(x·x): what np.linalg.norm computes for a vector, without its overhead
        residual = (math.sqrt(error_p.dot(error_p)), math.sqrt(error_r.dot(error_r)))
        if residual[0] < 1e-6 and residual[1] < 1e-5:
            break
        np.multiply(jacobian, weights, out=J)  # fixed joints zeroed
        if base_line is not None:  # base x, y as one coordinate along the line
            J[:, 0] = J[:, 0] * along_x + J[:, 1] * along_y
            J[:, 1] = 0.0
        qa = q[N_BASE:]
        gradient = (J.T @ error)[N_BASE:].tolist()
        held = [
            N_BASE + i
            for i, (x, g, low, high) in enumerate(
                zip(qa.tolist(), gradient, held_lower, held_upper, strict=True)
            )
            if (x <= low and g < 0.0) or (x >= high and g > 0.0)
        ]
        if held:  # joints on a bound, pushed further out: they leave the step
            J[:, held] = 0.0
        JJt = J @ J.T + _POSE_DAMPING
        step = J.T @ np.linalg.solve(JJt, error)
        if iteration < half:
            np.subtract(arm_goal, qa, out=pull[N_BASE:])
            pulled = pull * weights
            step += 0.05 * (pulled - J.T @ np.linalg.solve(JJt, J @ pulled))
        if base_line is not None:
            step[:2] = step[0] * base_line
        q += step
        if clip_all:
            qa.clip(lower, upper, out=qa)
        else:
            q[N_BASE:] = np.where(free_arm, np.clip(qa, lower, upper), qa)
    return q, residual
