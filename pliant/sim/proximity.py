"""The robot's proximity sensing in the simulated world: what a base laser scanner and an
arm depth camera would report of the furniture near the robot.

For the base, the nearest points between the chassis and torso outline and each furniture
geom, and the nearest furniture point to each footprint point of that outline
(:class:`pliant.control.limits.BaseProximity`); for the arm, between upper arm, elbow, forearm
and wrist and each static furniture geom (:class:`pliant.control.limits.ArmProximity`). Both are
scanned every :data:`PROXIMITY_PERIOD_S` and held in between, measuring only the pairs whose
bounding spheres come within range (:class:`pliant.sim.kinematics.BoundingSpheres`). They are
what the controller's obstacle damper reads (``docs/controller.md`` §5); the controller never
sees the model.
"""

from __future__ import annotations

import itertools
import math
from operator import itemgetter

import mujoco
import numpy as np

from pliant.control.limits import ArmProximity, BaseProximity
from pliant.sim.kinematics import BoundingSpheres
from pliant.sim.mechanisms import MechanismNames
from pliant.sim.robot import N_BASE

PROXIMITY_RANGE_M = 0.25
"""Range of the base's proximity sensing (a laser scanner at the chassis, sonars on the torso):
furniture closer than this to the chassis or torso outline is reported [m]."""

ARM_PROXIMITY_LINKS = ("upper_arm", "elbow", "forearm", "wrist")
"""The arm's collision geoms the arm's proximity sensing watches (a depth camera or a proximity
skin): the hand, at the handle by design, is left out."""

ARM_PROXIMITY_RANGE_M = 0.15
"""Furniture (the static carcass and plinth; not the moving part the hand holds) closer than
this to one of :data:`ARM_PROXIMITY_LINKS` is reported [m]."""

PROXIMITY_PERIOD_S = 0.02
"""Scan period of the proximity sensing [s] (50 Hz, a laser scanner's rate)."""

PROXIMITY_OUTLINE = ("chassis", "torso")
"""The robot's collision geoms whose outline the proximity sensing measures from: a scanner's
obstacle points, with the robot's footprint, give the nearest point of the outline to each
obstacle (footprint points alone would miss a cabinet's corner between them)."""

FOOTPRINT_PREFIX = "probe_"
"""Name prefix of the footprint points of ``robot.xml`` (corners and edge middles of the
chassis and torso outline): from each, the nearest furniture point is reported too, so that a
face parallel to a panel is held at both ends (the outline's one nearest point jumps from end
to end as the base turns, and the base crept in between)."""


class ProximitySensor:
    """The proximity sensing of one world.

    Args:
        model: the compiled world (robot and one mechanism).
        names: the mechanism's element names (its static and moving bodies are the furniture).
    """

    def __init__(self, model: mujoco.MjModel, names: MechanismNames) -> None:
        self.model = model
        self.names = names
        outline = tuple(model.geom(name).id for name in PROXIMITY_OUTLINE)
        furniture = self._furniture_geoms()
        footprint = tuple(
            g for g in range(model.ngeom) if model.geom(g).name.startswith(FOOTPRINT_PREFIX)
        )
        # (robot geom, furniture geom) pairs, robot geom by robot geom, and their broad phases
        self._outline_pairs = tuple((g, f) for g in outline for f in furniture)
        self._footprint_pairs = tuple((g, f) for g in footprint for f in furniture)
        self._arm_pairs = self._arm_furniture_pairs()  # (arm geom, its body's name, furniture)
        self._outline_near = BoundingSpheres(model, self._outline_pairs)
        self._footprint_near = BoundingSpheres(model, self._footprint_pairs)
        self._arm_near = BoundingSpheres(model, [(g, f) for g, _, f in self._arm_pairs])
        self._fromto = np.empty(6)  # mj_geomDistance's nearest points
        self._last: tuple[BaseProximity, ArmProximity] | None = None  # held between scans
        self._next_scan_s = 0.0
        self._data: mujoco.MjData | None = None
        self._base_pose: list[float] = [0.0, 0.0, 0.0]

    def reset(self) -> None:
        """Forget the last scan: the next :meth:`read` scans."""
        self._last = None
        self._next_scan_s = 0.0

    def read(
        self, data: mujoco.MjData, base_pose: np.ndarray
    ) -> tuple[BaseProximity, ArmProximity]:
        """The readings at ``data.time``: a fresh scan every :data:`PROXIMITY_PERIOD_S`, the
        last one in between. ``base_pose`` is the base's (x, y, yaw) [m, rad] (the frame of
        the base readings' points)."""
        if self._last is None or data.time >= self._next_scan_s - 1e-9:
            self._next_scan_s = data.time + PROXIMITY_PERIOD_S
            self._data, self._base_pose = data, base_pose[:N_BASE].tolist()
            self._last = (self._base_proximity(), self._arm_proximity())
        return self._last

    def _arm_furniture_pairs(self) -> tuple[tuple[int, str, int], ...]:
        """(arm geom, its body's name, a static furniture geom it watches), arm geom by arm
        geom."""
        model = self.model
        static = model.body(self.names.static_body).id
        furniture = tuple(
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == static and model.geom_contype[g]
        )
        out = []
        for name in ARM_PROXIMITY_LINKS:
            geom = model.geom(name).id
            link = model.body(model.geom_bodyid[geom]).name
            out.extend((geom, link, furniture_geom) for furniture_geom in furniture)
        return tuple(out)

    def _furniture_geoms(self) -> tuple[int, ...]:
        """The colliding geoms of the mechanism's static and moving bodies."""
        model = self.model
        furniture = {
            model.body(self.names.static_body).id,
            model.body(self.names.moving_body).id,
        }
        return tuple(
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] in furniture and model.geom_contype[g]
        )

    def _arm_proximity(self) -> ArmProximity:
        """Furniture near the arm: for each of :data:`ARM_PROXIMITY_LINKS` and each static
        furniture geom within :data:`ARM_PROXIMITY_RANGE_M` of it, their nearest points."""
        model, data, fromto = self.model, self._data, self._fromto
        distances, links, points, directions = [], [], [], []
        for index in self._arm_near.within(data, ARM_PROXIMITY_RANGE_M):
            geom, link, furniture_geom = self._arm_pairs[index]
            distance = mujoco.mj_geomDistance(
                model, data, geom, furniture_geom, ARM_PROXIMITY_RANGE_M, fromto
            )
            if distance >= ARM_PROXIMITY_RANGE_M:
                continue
            segment = fromto[:3] - fromto[3:]  # from the furniture to the arm
            length = float(np.sqrt(segment.dot(segment)))
            if length < 1e-12:
                continue
            distances.append(distance)
            links.append(link)
            points.append(fromto[:3].copy())
            directions.append(segment * (math.copysign(1.0, distance) / length))
        return ArmProximity(
            np.array(distances, dtype=float),
            tuple(links),
            np.array(points, dtype=float).reshape(-1, 3),
            np.array(directions, dtype=float).reshape(-1, 3),
        )

    def _base_proximity(self) -> BaseProximity:
        """Furniture near the chassis and torso outline: for each outline geom
        (:data:`PROXIMITY_OUTLINE`) and each furniture geom within :data:`PROXIMITY_RANGE_M`
        of it, their nearest points; for each footprint point, the nearest furniture point
        within that range."""
        model, data, fromto = self.model, self._data, self._fromto
        x, y, yaw = self._base_pose
        c, s = math.cos(yaw), math.sin(yaw)
        found = []
        for index in self._outline_near.within(data, PROXIMITY_RANGE_M):
            outline, furniture_geom = self._outline_pairs[index]
            nearest = mujoco.mj_geomDistance(
                model, data, outline, furniture_geom, PROXIMITY_RANGE_M, fromto
            )
            if nearest < PROXIMITY_RANGE_M:
                found.append(self._reading(nearest, fromto.tolist(), x, y, c, s))
        near = [
            self._footprint_pairs[i] for i in self._footprint_near.within(data, PROXIMITY_RANGE_M)
        ]
        for point, pairs in itertools.groupby(near, key=itemgetter(0)):
            nearest, points = PROXIMITY_RANGE_M, None
            for _, furniture_geom in pairs:
                distance = mujoco.mj_geomDistance(
                    model, data, point, furniture_geom, nearest, fromto
                )
                if distance < nearest:
                    nearest, points = distance, fromto.tolist()
            if points is not None:
                found.append(self._reading(nearest, points, x, y, c, s))
        rows = np.array([r for r in found if r is not None], dtype=float).reshape(-1, 5)
        return BaseProximity(rows[:, 0], rows[:, 1:3], rows[:, 3:5])

    @staticmethod
    def _reading(
        distance: float, fromto: list[float], x: float, y: float, c: float, s: float
    ) -> tuple[float, float, float, float, float] | None:
        """One proximity reading from MuJoCo's nearest points (robot's first, then the
        furniture's): (distance, robot point in the base frame (x, y), unit horizontal direction
        from the obstacle to the robot (x, y)); None for an obstacle right above or below."""
        rx, ry, _, ox, oy, _ = fromto
        sign = 1.0 if distance >= 0.0 else -1.0  # MuJoCo's segment flips in penetration
        dx, dy = sign * (rx - ox), sign * (ry - oy)
        horizontal = math.hypot(dx, dy)
        if horizontal < 1e-9:
            return None  # not in the scan's plane
        px, py = rx - x, ry - y
        return (distance, c * px + s * py, -s * px + c * py, dx / horizontal, dy / horizontal)
