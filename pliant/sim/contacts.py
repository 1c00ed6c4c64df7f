"""Ground truth about the robot's contacts: what it touches, and how close its arm is to its body.

Used by the world at every tick (a contact ends a trial as ``collision``) and by the stance
search (a start that touches something, or starts with the arm too close to the body, is
refused). Evaluation only: the controller keeps its distances from its own robot model
(:meth:`pliant.sim.kinematics.MujocoKinematics.distances`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from pliant.sim.robot import BASE_BODY, TORSO_BODY, UPPER_ARM_BODY

SELF_CLEARANCE_CAP_M = 0.10
"""The largest distance :meth:`RobotContacts.self_clearance_m` reports [m] (beyond, this)."""


def subtree(model: mujoco.MjModel, root: int) -> frozenset[int]:
    """The bodies of ``model`` at or below ``root`` (ids)."""
    parents = model.body_parentid
    bodies = {root}
    for body in range(root + 1, model.nbody):
        if parents[body] in bodies:
            bodies.add(body)
    return frozenset(bodies)


class RobotContacts:
    """The robot's bodies and its arm-to-body geom pairs in a compiled world.

    Args:
        model: a compiled model holding the robot (and anything else).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self.robot_bodies = subtree(model, model.body(BASE_BODY).id)
        arm = subtree(model, model.body(UPPER_ARM_BODY).id)
        body = {model.body(BASE_BODY).id, model.body(TORSO_BODY).id}
        colliding = [
            g for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]
        ]
        self._colliding = tuple(colliding)
        arm_geoms = [g for g in colliding if model.geom_bodyid[g] in arm]
        self._body_geoms = tuple(g for g in colliding if model.geom_bodyid[g] in body)
        self._robot_geoms = tuple(g for g in colliding if model.geom_bodyid[g] in self.robot_bodies)
        # (arm geom, base or torso geom) pairs
        self._self_pairs = tuple((a, b) for a in arm_geoms for b in self._body_geoms)
        self._fromto = np.empty(6)  # mj_geomDistance's nearest points

    def contacts(
        self, data: mujoco.MjData, itself: bool = False, ignored: frozenset[int] = frozenset()
    ) -> tuple[tuple[str, str], ...]:
        """Geom pairs in contact (``data.contact``) where the robot touches itself or anything
        (``itself``: only where it touches itself), except the bodies ``ignored`` (ids)."""
        model, robot = self._model, self.robot_bodies
        if not data.ncon:  # the usual case, checked every tick
            return ()
        pairs = []
        for i in range(data.ncon):
            contact = data.contact[i]
            b1, b2 = model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]
            if b1 in ignored or b2 in ignored:
                continue
            if (b1 in robot and b2 in robot) if itself else (b1 in robot or b2 in robot):
                pairs.append((model.geom(contact.geom1).name, model.geom(contact.geom2).name))
        return tuple(pairs)

    def clearance_m(
        self,
        data: mujoco.MjData,
        bodies: frozenset[int],
        cap_m: float,
        body_only: bool = False,
        geoms: tuple[int, ...] | None = None,
    ) -> float:
        """The smallest distance between the robot (``body_only``: its base, column and torso,
        not the arm; ``geoms``: these robot geoms (ids) alone) and the geoms of ``bodies``
        (ids) in ``data`` [m], at most ``cap_m`` (≤ 0 in contact)."""
        model, fromto = self._model, self._fromto
        robot = self._body_geoms if body_only else self._robot_geoms
        if geoms is not None:
            robot = geoms
        other = [g for g in self._colliding if model.geom_bodyid[g] in bodies]
        clearance = cap_m
        for a in robot:
            for b in other:
                clearance = min(
                    clearance, mujoco.mj_geomDistance(model, data, a, b, clearance, fromto)
                )
        return clearance

    def self_clearance_m(self, data: mujoco.MjData) -> float:
        """The smallest distance between the arm (upper arm to gripper) and the robot's base,
        column or torso in ``data`` [m], at most :data:`SELF_CLEARANCE_CAP_M` (≤ 0 in contact).
        """
        model, fromto = self._model, self._fromto
        clearance = SELF_CLEARANCE_CAP_M
        for arm_geom, body_geom in self._self_pairs:
            distance = mujoco.mj_geomDistance(model, data, arm_geom, body_geom, clearance, fromto)
            clearance = min(clearance, distance)
        return clearance
