"""Hand kinematics of a MuJoCo model for :mod:`pliant.control` (the :class:`Kinematics` protocol).

:class:`MujocoKinematics` evaluates the pose and Jacobian of a site (by default the grasp site)
for a configuration of selected 1-DoF joints (by default :data:`pliant.sim.robot.JOINTS`, i.e.
``q = (x, y, yaw, arm_1..arm_7)``) on its own :class:`mujoco.MjData`, so it never touches the
simulation's state. Joints not in the selection stay at the model's ``qpos0``.

It runs in the 1 kHz loop, so it keeps the last evaluation: the loop asks for the gravity
torque (:meth:`MujocoKinematics.gravity_torque`) and the controller for the hand kinematics at
the same measured ``q``, and one ``mj_kinematics`` serves both. Given collision pairs, it also
reports their distances and Jacobians (:meth:`MujocoKinematics.distances`, the
:class:`~pliant.control.kinematics.CollisionKinematics` protocol) from ``mj_geomDistance`` and
``mj_jac``, measuring only the pairs whose bounding spheres come that close (most pairs are far
apart, and a Python call per pair per tick is most of the cost).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from pliant.control import checks
from pliant.control.kinematics import Distances, HandKinematics
from pliant.errors import ParameterError
from pliant.sim.robot import GRASP_SITE, JOINTS

_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
_ONES_3 = checks.frozen(np.ones(3))


def contiguous_index(indices: Sequence[int] | np.ndarray) -> slice | np.ndarray:
    """``indices`` (non-empty) as a slice when they are consecutive and increasing (indexing
    with it gives a view, cheaper than fancy indexing), else as an index array."""
    indices = [int(i) for i in indices]
    first = indices[0]
    if indices == list(range(first, first + len(indices))):
        return slice(first, first + len(indices))
    return np.array(indices, dtype=np.intp)


SPHERE_SLACK_M = 1e-3
"""Slack of the bounding-sphere test of :class:`BoundingSpheres` [m]: far above the tolerance of
MuJoCo's iterative (GJK) distances (``opt.ccd_tolerance``, 1e-6), so that a pair the test
leaves out is one ``mj_geomDistance`` would have reported at the query distance."""


class BoundingSpheres:
    """A broad phase for ``mj_geomDistance`` on a fixed list of geom pairs: which pairs'
    bounding spheres (``geom_rbound``, about ``geom_xpos``) come within a distance.

    A pair left out is farther apart than that distance, so measuring only the pairs
    :meth:`within` gives is measuring all of them and dropping those at the query distance:
    one numpy pass instead of a Python call per pair. A pair of a plane of the world body (a
    floor: fixed, a half-space) and another geom is tested by that geom's bounding sphere
    against the half-space; a pair with any other plane (no bounding sphere) is always given.

    Args:
        model: the compiled model of the geoms.
        pairs: (geom a, geom b) ids.
    """

    def __init__(self, model: mujoco.MjModel, pairs: Sequence[tuple[int, int]]) -> None:
        ids = np.array(pairs, dtype=np.intp).reshape(-1, 2)
        self._first = ids[:, 0].copy()
        self._second = ids[:, 1].copy()
        plane = model.geom_type[ids] == mujoco.mjtGeom.mjGEOM_PLANE  # (P, 2)
        self._reach = np.where(plane.any(axis=1), np.inf, model.geom_rbound[ids].sum(axis=1))
        # Pairs of one fixed plane (the world body's: geom_pos and geom_quat are its pose)
        # and a geom, plane by plane: the plane's normal (3,), the pairs' indices (k,), their
        # other geoms (k,) and the height above the plane's origin at which the other geom's
        # bounding sphere touches it (k,) [m].
        fixed = plane & (model.geom_bodyid[ids] == 0)
        rows = np.flatnonzero(fixed.any(axis=1) & (plane.sum(axis=1) == 1))
        plane_geoms = np.where(fixed[rows, 0], ids[rows, 0], ids[rows, 1])
        others = np.where(fixed[rows, 0], ids[rows, 1], ids[rows, 0])
        self._planes = []
        rotation = np.empty(9)
        for geom in sorted(set(plane_geoms.tolist())):
            mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
            normal = rotation[2::3].copy()
            mine = plane_geoms == geom
            touch = float(normal @ model.geom_pos[geom]) + model.geom_rbound[others[mine]]
            self._planes.append((normal, rows[mine], others[mine], touch))
        self._distance_m = math.nan  # the last query distance, and its limits
        self._limit_sq = self._reach  # (P,) squared, of the centres' distance
        self._plane_limits = [touch for *_, touch in self._planes]  # (k,) of the heights

    def within(self, data: mujoco.MjData, distance_m: float) -> list[int]:
        """The indices of the pairs whose bounding spheres in ``data`` (after its kinematics)
        come within ``distance_m`` [m] (plus :data:`SPHERE_SLACK_M`), ascending."""
        if distance_m != self._distance_m:
            self._distance_m = distance_m
            self._limit_sq = np.square(self._reach + (distance_m + SPHERE_SLACK_M))
            slack = distance_m + SPHERE_SLACK_M
            self._plane_limits = [touch + slack for *_, touch in self._planes]
        centres = data.geom_xpos
        apart = centres.take(self._first, axis=0) - centres.take(self._second, axis=0)  # (P, 3)
        apart *= apart
        # squared centre distances as a product with (1, 1, 1): cheaper than einsum or sum()
        near = apart.dot(_ONES_3) < self._limit_sq
        for (normal, rows, others, _), limit in zip(self._planes, self._plane_limits, strict=True):
            # every geom's centre above the plane along its normal: one product
            near[rows] = centres.dot(normal).take(others) < limit
        return near.nonzero()[0].tolist()


class MujocoKinematics:
    """Pose and world-frame Jacobian of a site, through ``mj_kinematics`` and ``mj_jacSite``.

    The last evaluation is kept: calling :meth:`evaluate` again with a bitwise-equal ``q``
    returns the same (read-only) result without recomputing it. This assumes the model's
    kinematic tree is not edited between calls (MjModel fields such as ``body_pos``).

    Args:
        model: a compiled model containing the site and the joints.
        site: name of the site whose frame is the hand frame.
        joints: names of the hinge or slide joints whose positions make up ``q``, in order.
        collision_pairs: pairs of geom names whose distances :meth:`distances` reports (the
            robot's self-collision pairs, e.g. :data:`pliant.sim.robot.SELF_COLLISION_PAIRS`).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        site: str = GRASP_SITE,
        joints: Sequence[str] = JOINTS,
        collision_pairs: Sequence[tuple[str, str]] = (),
    ) -> None:
        self._model = model
        self._data = mujoco.MjData(model)
        self._site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self._site_id < 0:
            raise ParameterError(f"site must name a site of the model, got {site!r}")
        qpos_adr, dof_adr = [], []
        for name in joints:
            joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if joint_id < 0:
                raise ParameterError(f"joints must name joints of the model, got {name!r}")
            if model.jnt_type[joint_id] not in _ONE_DOF:
                raise ParameterError(f"joints must be hinge or slide joints, {name!r} is not")
            qpos_adr.append(int(model.jnt_qposadr[joint_id]))
            dof_adr.append(int(model.jnt_dofadr[joint_id]))
        if not qpos_adr:
            raise ParameterError("joints must name at least one joint")
        self._n = len(qpos_adr)
        self._qpos_index = contiguous_index(qpos_adr)  # where q goes in data.qpos
        self._dof_index = contiguous_index(dof_adr)  # the columns of q in a (·, nv) Jacobian
        self._all_dofs = dof_adr == list(range(model.nv))  # the Jacobian is already (6, n)
        # Views into the data (MjData buffers never move): q, and the site pose after
        # mj_kinematics.
        self._qpos = self._data.qpos
        self._site_xpos = self._data.site_xpos[self._site_id]  # (3,)
        self._site_R = self._data.site_xmat[self._site_id].reshape(3, 3)  # (3, 3)
        self._jac = np.zeros((6, model.nv))  # rows 0-2 jacp, 3-5 jacr; mj_jacSite output
        self._jacp = self._jac[:3]  # C-contiguous halves, as mj_jacSite needs
        self._jacr = self._jac[3:]
        self._qfrc = np.empty(model.nv)  # (nv,) mj_rne output
        pairs = []
        for pair in collision_pairs:
            ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) for name in pair]
            if len(pair) != 2 or min(ids) < 0:
                raise ParameterError(
                    f"collision_pairs must be pairs of geom names of the model, got {pair!r}"
                )
            pairs.append((*ids, *(int(model.geom_bodyid[i]) for i in ids)))
        self._pairs = tuple(pairs)  # (geom a, geom b, body a, body b)
        self._broad_phase = BoundingSpheres(model, [pair[:2] for pair in pairs])
        # What distances() gives when no pair is near (the usual case): built once, read-only.
        self._none_near = Distances(
            checks.frozen(np.zeros(0)), checks.frozen(np.zeros((0, self._n))), ()
        )
        self._pair_names = tuple(tuple(pair) for pair in collision_pairs)
        self._fromto = np.empty(6)  # mj_geomDistance's nearest points (a, then b)
        self._points = (self._fromto[:3], self._fromto[3:])  # views of the two
        self._jac_a = np.empty((3, model.nv))  # mj_jac outputs
        self._jac_b = np.empty((3, model.nv))
        self._q_key: bytes | None = None  # q.tobytes() of the last evaluation
        self._last: HandKinematics | None = None

    @property
    def n_joints(self) -> int:
        """Size n of the configuration vector."""
        return self._n

    def evaluate(self, q: np.ndarray) -> HandKinematics:
        """Site pose and Jacobian at ``q``.

        Args:
            q: (n,) joint positions [m or rad] in the order of ``joints``.

        Returns:
            The site position [m] and orientation in world coordinates and the (6, n) Jacobian
            mapping ``q̇`` to the site twist ``(v, ω)`` in world coordinates, ``v`` being the
            velocity of the site origin. The arrays are read-only and fresh for each new ``q``
            (a repeated ``q`` returns the previous ones).
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self._n,):
            raise ParameterError(f"q must have shape ({self._n},), got {q.shape}")
        key = q.tobytes()
        if key == self._q_key:
            return self._last
        model, data = self._model, self._data
        self._qpos[self._qpos_index] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, self._jacp, self._jacr, self._site_id)
        # (6, n) in column-major order, the layout fancy indexing of columns gives: the BLAS
        # products downstream (and so their last bits) depend on it.
        jac = self._jac
        J = jac.copy(order="F") if self._all_dofs else jac[:, self._dof_index].copy(order="F")
        p = self._site_xpos.copy()
        R = self._site_R.copy()
        p.setflags(write=False)
        R.setflags(write=False)
        J.setflags(write=False)
        self._last = HandKinematics(p, R, J)
        self._q_key = key
        return self._last

    def posed(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`evaluate` for a loop over many configurations (the set-up's pose IK): the
        site position (3,), orientation (3, 3) and Jacobian (6, n) at ``q`` (n,) as views of
        this object's buffers (the Jacobian not necessarily contiguous), valid until its next
        call; no copies, nothing kept for a repeated ``q``."""
        model, data = self._model, self._data
        self._qpos[self._qpos_index] = q
        self._q_key = None  # the data no longer hold the last evaluation's q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, self._jacp, self._jacr, self._site_id)
        jac = self._jac if self._all_dofs else self._jac[:, self._dof_index]
        return self._site_xpos, self._site_R, jac

    @property
    def collision_pairs(self) -> tuple[tuple[str, str], ...]:
        """The geom-name pairs :meth:`distances` checks."""
        return self._pair_names

    def distances(self, q: np.ndarray, max_distance_m: float) -> Distances:
        """The collision pairs closer than ``max_distance_m`` [m] at ``q`` (n,).

        Distances are MuJoCo's signed geom distances (< 0: penetration); each Jacobian row is
        ``nᵀ (J_p(b) − J_p(a))`` at the two nearest points, ``n`` the unit vector from the
        nearest point of a to that of b (reversed in penetration, where MuJoCo's segment
        points the other way), so that ``ḋ = J q̇``. Shares the kinematics of :meth:`evaluate`
        at the same ``q``. Only the pairs whose bounding spheres come that close are measured
        (:class:`BoundingSpheres`).
        """
        self.evaluate(q)
        model, data, fromto = self._model, self._data, self._fromto
        point_a, point_b = self._points
        jac_a, jac_b = self._jac_a, self._jac_b
        found_d, found_J, found_pairs = [], [], []
        for index in self._broad_phase.within(data, max_distance_m):
            geom_a, geom_b, body_a, body_b = self._pairs[index]
            distance = mujoco.mj_geomDistance(model, data, geom_a, geom_b, max_distance_m, fromto)
            if distance >= max_distance_m:
                continue
            segment = point_b - point_a  # (3,) nearest point of a to that of b
            length = math.sqrt(segment.dot(segment))
            if length < 1e-12:  # touching: no direction to move apart along
                continue
            normal = segment * (math.copysign(1.0, distance) / length)
            mujoco.mj_jac(model, data, jac_a, None, point_a, body_a)
            mujoco.mj_jac(model, data, jac_b, None, point_b, body_b)
            row = normal.dot(np.subtract(jac_b, jac_a, out=jac_b))  # (nv,)
            found_d.append(distance)
            found_J.append(row if self._all_dofs else row[self._dof_index])
            found_pairs.append(self._pair_names[index])
        if not found_d:
            return self._none_near
        return Distances(
            np.array(found_d, dtype=float),
            np.array(found_J, dtype=float).reshape(len(found_d), self._n),
            tuple(found_pairs),
        )

    def point_jacobian(self, q: np.ndarray, link: str, p_world: np.ndarray) -> np.ndarray:
        """The (3, n) Jacobian of the world point ``p_world`` (3,) [m] fixed to the body
        ``link``, at ``q`` (n,) (``mj_jac``); shares the kinematics of :meth:`evaluate`."""
        self.evaluate(q)
        try:
            body = self._model.body(link).id
        except KeyError:
            raise ParameterError(f"link must be a body of the robot model, got {link!r}") from None
        mujoco.mj_jac(self._model, self._data, self._jac_a, None, np.asarray(p_world, float), body)
        return self._jac_a.copy() if self._all_dofs else self._jac_a[:, self._dof_index]

    def gravity_torque(self, q: np.ndarray) -> np.ndarray:
        """Generalised gravity force on each joint of ``q`` at rest at ``q`` (n,) [N·m or N].

        The torques (forces on slide joints) that hold the model's weight, from ``mj_rne``
        without velocity or acceleration terms; joints not in the selection stay at ``qpos0``.
        Shares the kinematics of :meth:`evaluate` at the same ``q``.
        """
        self.evaluate(q)
        mujoco.mj_rne(self._model, self._data, 0, self._qfrc)
        return self._qfrc[self._dof_index].copy()
