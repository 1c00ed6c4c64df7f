"""Inequality limits of the whole-body IK beyond the joint boxes: self-collision avoidance.

Sec. II-D: the platform control is "based on existing schemes for self collision and joint limit
avoidance" [Khatib 1986]. The joint-limit part is in :mod:`pliant.control.ik` (a repulsion in the
null space, and position bounds that are never crossed). This module adds the distances between
the robot's collision pairs, as the **velocity damper** of Faverjon and Tournassoud (ICRA 1987),
the scheme of mink's ``CollisionAvoidanceLimit``: for each pair closer than the detection
distance ``d_i``, its distance ``d`` may shrink at most at

    ḋ ≥ −ξ (d − d_s) / (d_i − d_s),

i.e. at the approach speed ``ξ`` at ``d_i``, at zero speed at the safety distance ``d_s``, and
it must grow again below ``d_s``. With ``ḋ = J_d q̇`` (:class:`pliant.control.kinematics.
Distances`) each pair is one row ``−J_d q̇ ≤ ξ (d − d_s) / (d_i − d_s)`` of
``G q̇ ≤ h`` (:class:`Constraint`), which the IK enforces with priority over the hand task. A
repulsion in the null space of the hand task (``repulsion_gain_1_s``) moves the robot, its base
above all, away from a pair before the row has to act, as Khatib's potential fields do.

The same damper keeps the base from driving into what is around it (the carcass in front of a
lid, the cabinet a drawer is pushed into): a base-mounted range sensor's nearest obstacle points
(:class:`BaseProximity`) become rows on the base joints (:func:`base_obstacle_distances`), and
the arm from the furniture it reaches past or into (a cupboard's side panel as a door swings
in): the obstacle points nearest to its links (:class:`ArmProximity`) become rows through the
links' point Jacobians (:func:`arm_obstacle_distances`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pliant.control import checks
from pliant.control.kinematics import Distances, PointKinematics
from pliant.errors import ParameterError


class BaseProximity(NamedTuple):
    """The obstacle points nearest to the base, as a base-mounted range sensor sees them.

    A laser scanner or sonar ring of a mobile base gives, for each obstacle near the robot, how
    far it is and in which direction. Here each entry is one obstacle, with the robot's point
    nearest to it (on the chassis or torso), so that the IK can keep the base away as it keeps
    the arm from the torso: :func:`base_obstacle_distances`.
    """

    distance_m: np.ndarray  # (m,) from the obstacle to the robot's nearest point [m]
    point_base_m: np.ndarray  # (m, 2) that point of the robot, base frame (x forward) [m]
    direction_world: np.ndarray  # (m, 2) unit, from the obstacle towards that point, world


class ArmProximity(NamedTuple):
    """The obstacle points nearest to the arm's links, as a sensor near the arm sees them.

    A depth camera or a proximity skin gives the obstacles near the arm; each entry is one
    obstacle with the link's point nearest to it, so that the IK can keep the arm away as it
    keeps the base away: :func:`arm_obstacle_distances`.
    """

    distance_m: np.ndarray  # (m,) from the obstacle to the link's nearest point [m]
    link: tuple[str, ...]  # (m,) the link that point is fixed to
    p_world_m: np.ndarray  # (m, 3) that point, world [m]
    direction_world: np.ndarray  # (m, 3) unit, from the obstacle towards that point, world


def arm_obstacle_distances(
    proximity: ArmProximity, kinematics: PointKinematics, q: np.ndarray
) -> Distances:
    """Obstacle distances as :class:`Distances` rows: the point ``p`` of a link moves at
    ``J_p(q) q̇``, so its distance from a static obstacle in the direction ``n`` changes at
    ``ḋ = nᵀ J_p q̇``."""
    m = proximity.distance_m.shape[0]
    J = np.zeros((m, q.shape[0]))
    for i, (link, point, normal) in enumerate(
        zip(proximity.link, proximity.p_world_m, proximity.direction_world, strict=True)
    ):
        J[i] = normal @ kinematics.point_jacobian(q, link, point)
    return Distances(proximity.distance_m, J, tuple((link, "obstacle") for link in proximity.link))


def merge_distances(first: Distances | None, second: Distances | None) -> Distances | None:
    """The rows of both (None for none)."""
    if first is None or second is None:
        return first if second is None else second
    return Distances(
        np.concatenate([first.distance_m, second.distance_m]),
        np.vstack([first.J, second.J]),
        first.pairs + second.pairs,
    )


def base_obstacle_distances(proximity: BaseProximity, q: np.ndarray) -> Distances:
    """Obstacle distances as :class:`Distances` rows on the base joints of ``q`` (x, y, yaw...).

    A point ``p`` fixed to the base moves at ``(ẋ, ẏ) + ψ̇ ẑ × R(ψ) p``; its distance from a
    static obstacle in the direction ``n`` changes at ``ḋ = nᵀ (ẋ, ẏ) + ψ̇ nᵀ (ẑ × R(ψ) p)``.
    The other joints do not move the base (columns of zeros).
    """
    n = q.shape[0]
    m = proximity.distance_m.shape[0]
    J = np.zeros((m, n))
    c, s = np.cos(q[2]), np.sin(q[2])
    px, py = proximity.point_base_m[:, 0], proximity.point_base_m[:, 1]
    nx, ny = proximity.direction_world[:, 0], proximity.direction_world[:, 1]
    J[:, 0] = nx
    J[:, 1] = ny
    # ẑ × (R p) = (−(s px + c py), c px − s py)
    J[:, 2] = -nx * (s * px + c * py) + ny * (c * px - s * py)
    return Distances(proximity.distance_m, J, (("base", "obstacle"),) * m)


class Constraint(NamedTuple):
    """Linear inequality rows on the joint velocities: ``G q̇ ≤ h``."""

    G: np.ndarray  # (m, n) [m/s per unit of q̇]
    h: np.ndarray  # (m,) [m/s]


def merge_constraints(a: Constraint | None, b: Constraint | None) -> Constraint | None:
    """The rows of both (either may be None)."""
    if a is None:
        return b
    if b is None:
        return a
    return Constraint(np.vstack((a.G, b.G)), np.concatenate((a.h, b.h)))


@dataclass(frozen=True, eq=False)
class CollisionAvoidanceParams:
    """The velocity damper on the robot's collision pairs (module docstring).

    Attributes:
        min_distance_m: safety distance d_s [m], >= 0: no pair comes closer (0 = contact).
            Default 1 cm: the tracking error of the joint loop, plus margin.
        detection_distance_m: influence distance d_i [m], > d_s: pairs farther apart are free.
            Default 5 cm: the upper arm hangs 5–9 cm in front of the torso in the comfortable
            posture, where nothing should act.
        approach_speed_m_s: ξ [m/s], > 0, the largest approach speed of a pair, at d_i.
            Default 0.1 m/s: twice the fastest v_d of the paper (Sec. III-C), so a hand task
            moving the arm towards the body is slowed only near the body.
        repulsion_gain_1_s: k_r [1/s], >= 0, of the null-space push away from a pair inside
            d_i: it asks ``ḋ = k_r (d_i − d)`` of the redundant joints (0 disables).
    """

    min_distance_m: float = 0.01
    detection_distance_m: float = 0.05
    approach_speed_m_s: float = 0.1
    repulsion_gain_1_s: float = 2.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "min_distance_m", checks.non_negative("min_distance_m", self.min_distance_m))
        detection = checks.positive("detection_distance_m", self.detection_distance_m)
        if detection <= self.min_distance_m:
            raise ParameterError(
                f"detection_distance_m must be > min_distance_m = {self.min_distance_m} m, "
                f"got {self.detection_distance_m!r}"
            )
        set_(self, "detection_distance_m", detection)
        set_(
            self,
            "approach_speed_m_s",
            checks.positive("approach_speed_m_s", self.approach_speed_m_s),
        )
        set_(
            self,
            "repulsion_gain_1_s",
            checks.non_negative("repulsion_gain_1_s", self.repulsion_gain_1_s),
        )


class CollisionAvoidanceLimit:
    """The rows and the null-space repulsion of :class:`CollisionAvoidanceParams`."""

    def __init__(self, params: CollisionAvoidanceParams) -> None:
        self.params = params
        self._slope = params.approach_speed_m_s / (
            params.detection_distance_m - params.min_distance_m
        )  # ξ / (d_i − d_s) [1/s]

    def constraint(self, distances: Distances) -> Constraint | None:
        """``−J_d q̇ ≤ ξ (d − d_s) / (d_i − d_s)`` for each pair closer than ``d_i``.

        Args:
            distances: the pairs' distances and their Jacobians at the current q.

        Returns:
            The rows, or None when no pair is within the detection distance.
        """
        near = distances.distance_m < self.params.detection_distance_m  # (m,)
        if not near.any():
            return None
        d = distances.distance_m[near]
        return Constraint(-distances.J[near], self._slope * (d - self.params.min_distance_m))

    def repulsion(self, distances: Distances) -> np.ndarray | None:
        """Joint velocities (n,) that push every pair inside ``d_i`` apart, or None.

        Each pair asks ``ḋ = k_r (d_i − d)``; the least-norm joint motion for it,
        ``J_dᵀ k_r (d_i − d) / |J_d|²``, is summed over the pairs. The IK adds the result to
        its null-space reference, so it never disturbs the hand.
        """
        gain = self.params.repulsion_gain_1_s
        d_i = self.params.detection_distance_m
        near = distances.distance_m < d_i
        if gain == 0.0 or not near.any():
            return None
        J = distances.J[near]  # (k, n)
        norm_sq = np.einsum("ij,ij->i", J, J)  # (k,)
        usable = norm_sq > 1e-12  # a pair no joint can move apart asks nothing
        rate = gain * (d_i - distances.distance_m[near][usable]) / norm_sq[usable]  # (k',)
        return rate @ J[usable]
