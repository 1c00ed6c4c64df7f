"""The kinematics a controller needs, as a small protocol (injected, never owned).

:mod:`pliant.control` never computes a robot's kinematics itself: the caller passes an object
that satisfies :class:`Kinematics`. Adapters exist for MuJoCo (:class:`pliant.sim.kinematics.
MujocoKinematics`) and for any URDF through Pinocchio (:class:`pliant.pinocchio.
PinocchioKinematics`); a real robot can wrap its own model the same way.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np


class HandKinematics(NamedTuple):
    """The hand (grasp point) frame and its Jacobian at one configuration."""

    p_world_hand: np.ndarray  # (3,) position of the grasp point [m]
    R_world_hand: np.ndarray  # (3, 3) orientation of the hand
    J_world: np.ndarray  # (6, n) rows: linear velocity [m/s], angular velocity [rad/s], world


class Distances(NamedTuple):
    """The robot's collision pairs closer than a query distance, at one configuration.

    A pair is two collision geometries of the robot (arm and torso, hand and base, hand and
    floor, ...). Its distance is signed (< 0: penetration depth) and changes at ``ḋ = J q̇``,
    ``J = nᵀ (J_p(b) − J_p(a))`` with ``n`` the unit vector from the nearest point of ``a`` to
    that of ``b`` and ``J_p`` the world-frame point Jacobians (``docs/conventions.md``).
    """

    distance_m: np.ndarray  # (m,) signed distance of each pair [m]
    J: np.ndarray  # (m, n) rate of each distance per unit of q̇ [m/s per m/s or rad/s]
    pairs: tuple[tuple[str, str], ...]  # (m,) the pairs' geometry names, for diagnostics


@runtime_checkable
class Kinematics(Protocol):
    """Forward kinematics and Jacobian of the hand for a configuration ``q``.

    ``q`` has shape (n,) and follows the convention of ``docs/conventions.md``: for a mobile
    manipulator ``(x, y, yaw, q_arm...)``. The Jacobian maps ``q̇`` to the hand twist
    ``(v, ω)`` in world coordinates, ``v`` being the velocity of the grasp point.
    """

    @property
    def n_joints(self) -> int:
        """Size n of the configuration vector."""
        ...

    def evaluate(self, q: np.ndarray) -> HandKinematics:
        """Hand pose and Jacobian at ``q`` (shape (n,))."""
        ...


@runtime_checkable
class CollisionKinematics(Kinematics, Protocol):
    """:class:`Kinematics` that also knows the distances between the robot's own parts.

    Needed by the self-collision avoidance of the whole-body IK
    (:mod:`pliant.control.limits`, Sec. II-D); which pairs count is the adapter's choice (its
    robot model's collision geometry).
    """

    def distances(self, q: np.ndarray, max_distance_m: float) -> Distances:
        """The pairs closer than ``max_distance_m`` [m] at ``q`` (n,), with their Jacobians."""
        ...


@runtime_checkable
class PointKinematics(Kinematics, Protocol):
    """:class:`Kinematics` that also gives the velocity of any point of the robot's links.

    Needed to keep the arm from obstacles a sensor sees near it
    (:func:`pliant.control.limits.arm_obstacle_distances`).
    """

    def point_jacobian(self, q: np.ndarray, link: str, p_world: np.ndarray) -> np.ndarray:
        """The (3, n) Jacobian of the world point ``p_world`` (3,) [m], fixed to ``link``, at
        ``q`` (n,): its velocity [m/s] is ``J q̇``."""
        ...
