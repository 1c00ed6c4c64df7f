"""Where the robot stands at the start of a trial, and the arm posed on the handle.

Reaching and grasping are out of scope (as in the paper): a trial starts with the hand already
on the handle. :func:`stance` finds that start from a mechanism's handle pose and a
:class:`Placement`: first a nominal stance in front of the handle (whole-body pose IK with the
heading fixed), then the placement's offsets, then an arm-only pose IK back onto the handle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pliant.control import checks
from pliant.errors import PliantError
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.robot import GRASP_SITE, JOINTS, Q_READY, RobotIndices

N_BASE = 3
N_ARM = len(JOINTS) - N_BASE  # the manipulator: lift and arm

NOMINAL_REACH_M = 0.76
"""Distance from the base centre to the handle, along the approach, of a nominal placement [m]:
that of the hand in the ready posture :data:`pliant.sim.robot.Q_READY`."""

PLACEMENT_MARGIN_RAD = 0.05
"""Joint-limit margin kept by the set-up pose [rad]."""

PLACEMENT_ATTEMPTS = 8
"""Initial guesses tried by the set-up IK: the ready posture, then seeded random ones."""


class PlacementError(PliantError):
    """The robot cannot be posed on the handle at the requested placement."""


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


def rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector (world frame) that turns ``R`` into ``R_target`` [rad], shape (3,)."""
    q_target, q = np.empty(4), np.empty(4)
    mujoco.mju_mat2Quat(q_target, R_target.ravel())
    mujoco.mju_mat2Quat(q, R.ravel())
    local = np.empty(3)
    mujoco.mju_subQuat(local, q_target, q)  # q * quat(local) = q_target, local in R's frame
    return R @ local


def stance(model: mujoco.MjModel, handle_site: int, placement: Placement) -> np.ndarray:
    """Base pose from the placement, arm posed on the handle by IK; returns q (11,).

    The nominal stance faces the handle's approach axis and is found by whole-body IK with
    the base heading fixed: base (x, y) and arm move so that the hand is on the handle with
    the arm as close as possible to the ready posture. The placement offsets then move the
    base, and an arm-only IK re-poses the hand on the handle.

    Args:
        model: the compiled world (robot and mechanism), in its initial (closed) state.
        handle_site: id of the handle site, the grasp target.
        placement: the offsets from the nominal stance.

    Raises:
        PlacementError: the hand cannot be posed on the handle from there.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    p_handle = data.site_xpos[handle_site].copy()
    R_handle = data.site_xmat[handle_site].reshape(3, 3).copy()
    approach = R_handle[:2, 0]
    if np.linalg.norm(approach) < 0.5:
        raise PlacementError("the handle's approach axis is too steep to stand in front of")
    yaw0 = math.atan2(approach[1], approach[0])
    heading = np.array([math.cos(yaw0), math.sin(yaw0)])
    left = np.array([-heading[1], heading[0]])
    robot = RobotIndices.from_model(model)
    limits = (
        robot.q_lower[N_BASE:] + PLACEMENT_MARGIN_RAD,
        robot.q_upper[N_BASE:] - PLACEMENT_MARGIN_RAD,
    )
    kinematics = MujocoKinematics(model, GRASP_SITE, JOINTS)
    target = (p_handle, R_handle)
    q = np.r_[p_handle[:2] - NOMINAL_REACH_M * heading, yaw0, Q_READY]
    whole_body = np.r_[True, True, False, [True] * N_ARM]
    q, residual = pose_hand(kinematics, q, target, whole_body, limits, pull_to=Q_READY)
    if residual[0] > 1e-3:
        raise PlacementError(f"no nominal stance reaches the handle at {p_handle.round(3)}")
    q[:2] += placement.forward_m * heading + placement.lateral_m * left
    q[2] += placement.yaw_rad
    arm_only = np.r_[[False] * N_BASE, [True] * N_ARM]
    nominal_arm = q[N_BASE:].copy()
    rng = np.random.default_rng(0)
    best = (math.inf, math.inf)
    for attempt in range(PLACEMENT_ATTEMPTS):
        q[N_BASE:] = nominal_arm if attempt == 0 else rng.uniform(*limits)
        q, residual = pose_hand(kinematics, q, target, arm_only, limits, pull_to=None)
        if residual[0] < 1e-5 and residual[1] < 1e-4:
            return q
        best = min(best, residual)
    raise PlacementError(
        f"cannot pose the arm on the handle from placement {placement}: residual "
        f"{best[0] * 1e3:.1f} mm, {math.degrees(best[1]):.1f}° after {PLACEMENT_ATTEMPTS} "
        "attempts"
    )


def pose_hand(
    kinematics: MujocoKinematics,
    q: np.ndarray,
    target: tuple[np.ndarray, np.ndarray],
    free: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray],
    pull_to: np.ndarray | None,
    iterations: int = 400,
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
        error = np.r_[p_target - hand.p_world_hand, rotation_error(R_target, hand.R_world_hand)]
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
        q[N_BASE:] = np.where(free_arm, np.clip(q[N_BASE:], lower, upper), q[N_BASE:])
    return q, residual
