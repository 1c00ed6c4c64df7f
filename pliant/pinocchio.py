"""Hand kinematics of any URDF (or Pinocchio model) for :mod:`pliant.control`, through Pinocchio.

Needs the optional extra ``pliant[pinocchio]`` (PyPI package ``pin``). :class:`PinocchioKinematics`
satisfies :class:`pliant.control.kinematics.Kinematics`, and with a collision
:class:`pinocchio.GeometryModel` (the URDF's ``<collision>`` elements) also
:class:`pliant.control.kinematics.CollisionKinematics`: it reports the signed distances of chosen
pairs of collision geometries and their Jacobians, through Pinocchio's collision module (coal),
for the self-collision damper of the whole-body IK (:mod:`pliant.control.limits`, Sec. II-D).

Configuration. Pinocchio stores some joints with more coordinates than degrees of freedom: a
continuous (unbounded revolute) joint as ``(cos θ, sin θ)``, a planar joint as
``(x, y, cos θ, sin θ)`` with its velocity ``(v_x, v_y, ω)`` in the moving frame. pliant's
``q`` (``docs/conventions.md``) has one plain coordinate per degree of freedom instead, in the
model's velocity order: ``θ`` for a continuous joint and ``(x, y, θ)`` for a planar one, whose
rates ``(ẋ, ẏ, θ̇)`` are taken in the planar joint's parent frame (the world, for a mobile base).
The adapter converts ``q`` and the Jacobian columns accordingly. Joints without such a plain
parametrisation (free flyer, spherical) are rejected.

Collision geometry. Pinocchio names the collision objects of a URDF link ``<link>_<k>``, ``k``
counting its ``<collision>`` elements from 0 (e.g. ``forearm_0``); URDF has no capsule, but a
cylinder listed in the link's ``<collision_checking><capsule name="..."/></collision_checking>``
is loaded as one. A pair's distance is coal's signed ``min_distance`` (< 0: penetration depth);
coal computes it in closed form for a sphere against a sphere, capsule, box or cylinder and
for two capsules, and with GJK (EPA in penetration) otherwise; the adapter runs GJK to 1e-9 m
instead of coal's 1e-6 m, so that the Jacobian rows match the distances (to about 1e-8
relative for boxes and capsules). Pairs with a cylinder stay coarser (about 1e-4 relative).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import numpy as np

from pliant.control.kinematics import Distances, HandKinematics
from pliant.errors import ParameterError

try:
    import pinocchio as pin
except ImportError as error:
    raise ImportError(
        "pliant.pinocchio needs Pinocchio; install it with: pip install 'pliant[pinocchio]'"
    ) from error

_UNBOUNDED_REVOLUTE = frozenset(
    {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}
)
_PLANAR = "JointModelPlanar"
_COMPOSITE = "JointModelComposite"
_GJK_TOLERANCE = 1e-9  # [m] of coal's iterative distances (its default, 1e-6, is too coarse
# for a Jacobian row to match finite differences of the distance; no measurable cost)

CollisionPairs = Sequence[tuple[str, str]] | Literal["all"]
"""Pairs of collision-geometry names, or ``"all"``: every pair of geometries on different joints
except those on a joint and its parent joint (links that touch by construction). With a planar
base the base's joint is the child of the world's (the universe), so world-fixed geometry
(a floor) is not paired with the base's; name such pairs explicitly if they matter."""


class PinocchioKinematics:
    """Pose and ``LOCAL_WORLD_ALIGNED`` Jacobian of a frame of a Pinocchio model.

    Given collision geometry, :meth:`distances` also reports the signed distances of collision
    pairs (the :class:`~pliant.control.kinematics.CollisionKinematics` protocol). The forward
    kinematics of the last ``q`` is kept, so :meth:`evaluate` and :meth:`distances` at the same
    ``q`` (bitwise equal) run it once; this assumes the model is not edited between calls.

    Args:
        model: the kinematic model; ``q`` has ``model.nv`` entries.
        frame_name: name of the frame (link, joint or operational frame) used as the hand.
        geometry_model: collision geometry of ``model`` (e.g. ``pin.buildGeomFromUrdf(model,
            path, pin.COLLISION)``), or None for none. It is copied: the caller's object is not
            changed.
        collision_pairs: the pairs :meth:`distances` checks, by geometry name (``(a, b)``: ``n``
            points from a to b); ``"all"`` (:data:`CollisionPairs`); or None for the pairs
            ``geometry_model`` already holds (e.g. all pairs minus those an SRDF disables, with
            ``pin.removeCollisionPairs``). Needs ``geometry_model``.
    """

    def __init__(
        self,
        model: pin.Model,
        frame_name: str,
        geometry_model: pin.GeometryModel | None = None,
        collision_pairs: CollisionPairs | None = None,
    ) -> None:
        if not model.existFrame(frame_name):
            raise ParameterError(f"frame_name must name a frame of the model, got {frame_name!r}")
        self._model = model
        self._data = model.createData()
        self._frame_id = model.getFrameId(frame_name)
        self._copy_src: list[int] = []  # indices in q copied unchanged ...
        self._copy_dst: list[int] = []  # ... to these indices of Pinocchio's configuration
        self._angle_src: list[int] = []  # indices in q of angles stored as ...
        self._angle_dst: list[int] = []  # ... (cos, sin) from these indices on
        self._planar: list[int] = []  # index in q of the x coordinate of each planar joint
        for joint in model.joints[1:]:  # joints[0] is the universe
            self._add_joint(joint, joint.idx_q, joint.idx_v)
        self._copy_src_a = np.array(self._copy_src, dtype=np.intp)
        self._copy_dst_a = np.array(self._copy_dst, dtype=np.intp)
        self._angle_src_a = np.array(self._angle_src, dtype=np.intp)
        self._cos_dst = np.array(self._angle_dst, dtype=np.intp)
        self._sin_dst = self._cos_dst + 1
        self._q_pin = pin.neutral(model)  # (nq,) reused buffer
        self._q_key: bytes | None = None  # q.tobytes() of the forward kinematics in _data
        self._placed = False  # the geometry placements are those of _q_key
        self._geometry_model: pin.GeometryModel | None = None
        self._geometry_data: pin.GeometryData | None = None
        self._pairs: tuple[tuple[int, int], ...] = ()  # parent joints (a, b) of each pair
        self._pair_names: tuple[tuple[str, str], ...] = ()
        if geometry_model is None:
            if collision_pairs is not None:
                raise ParameterError("collision_pairs needs a geometry_model, got None")
        else:
            self._set_collision(geometry_model, collision_pairs)

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        frame_name: str,
        *,
        planar_base: bool = False,
        collision_pairs: CollisionPairs | None = None,
    ) -> PinocchioKinematics:
        """Kinematics of a URDF file, with its collision geometry if pairs are asked for.

        Args:
            path: the URDF file.
            frame_name: the hand frame, e.g. a link name.
            planar_base: attach the URDF's root link to the world by a planar joint, making
                it a mobile base with ``q = (x, y, yaw, joints...)``; otherwise the root is
                fixed at the world origin.
            collision_pairs: pairs of collision-geometry names (module docstring: ``"link_0"``)
                or ``"all"`` (:data:`CollisionPairs`) to load the URDF's collision geometry and
                check these pairs in :meth:`distances`; None loads no geometry.
        """
        path = Path(path)
        if not path.is_file():
            raise ParameterError(f"path must be an existing URDF file, got {str(path)!r}")
        if planar_base:
            model = pin.buildModelFromUrdf(str(path), pin.JointModelPlanar())
        else:
            model = pin.buildModelFromUrdf(str(path))
        if collision_pairs is None:
            return cls(model, frame_name)
        geometry_model = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION)
        return cls(model, frame_name, geometry_model, collision_pairs)

    def _set_collision(
        self, geometry_model: pin.GeometryModel, collision_pairs: CollisionPairs | None
    ) -> None:
        if not isinstance(geometry_model, pin.GeometryModel):
            raise ParameterError(
                f"geometry_model must be a pinocchio.GeometryModel, got {geometry_model!r}"
            )
        objects = geometry_model.geometryObjects
        njoints = self._model.njoints
        for geometry in objects:
            if geometry.parentJoint >= njoints:
                raise ParameterError(
                    f"geometry_model must belong to the model: geometry {geometry.name!r} "
                    f"hangs on joint {geometry.parentJoint}, the model has {njoints} joints"
                )
        geometry_model = geometry_model.copy()  # shares the shapes, not the pairs
        objects = geometry_model.geometryObjects
        parents = self._model.parents
        if isinstance(collision_pairs, str):
            if collision_pairs != "all":
                raise ParameterError(
                    f'collision_pairs must be pairs of geometry names, "all" or None, got '
                    f"{collision_pairs!r}"
                )
            geometry_model.addAllCollisionPairs()  # skips pairs on the same joint
            # indices first: the pairs are views into the vector that the removals shift
            indices = [(pair.first, pair.second) for pair in geometry_model.collisionPairs]
            for a, b in indices:
                joint_a, joint_b = objects[a].parentJoint, objects[b].parentJoint
                if parents[joint_a] == joint_b or parents[joint_b] == joint_a:
                    geometry_model.removeCollisionPair(pin.CollisionPair(a, b))
        elif collision_pairs is not None:
            try:
                requested = list(collision_pairs)
            except TypeError:
                raise ParameterError(
                    f'collision_pairs must be pairs of geometry names, "all" or None, got '
                    f"{collision_pairs!r}"
                ) from None
            geometry_model.removeAllCollisionPairs()
            for pair in requested:
                ids = self._pair_ids(geometry_model, pair)
                if geometry_model.existCollisionPair(pin.CollisionPair(*ids)):
                    raise ParameterError(f"collision_pairs must not repeat a pair, got {pair!r}")
                geometry_model.addCollisionPair(pin.CollisionPair(*ids))
        pairs, names = [], []
        for pair in geometry_model.collisionPairs:  # (a, b) in the order given
            a, b = objects[pair.first], objects[pair.second]
            pairs.append((int(a.parentJoint), int(b.parentJoint)))
            names.append((a.name, b.name))
        self._geometry_model = geometry_model
        self._geometry_data = pin.GeometryData(geometry_model)
        for request in self._geometry_data.distanceRequests:
            request.gjk_tolerance = _GJK_TOLERANCE
        self._pairs = tuple(pairs)
        self._pair_names = tuple(names)

    @staticmethod
    def _pair_ids(geometry_model: pin.GeometryModel, pair: tuple[str, str]) -> tuple[int, int]:
        """Geometry indices of a pair of names; raises ParameterError naming the pair."""
        if (
            isinstance(pair, str)
            or len(pair) != 2
            or not all(
                isinstance(name, str) and geometry_model.existGeometryName(name) for name in pair
            )
        ):
            raise ParameterError(
                f"collision_pairs must be pairs of collision-geometry names of the model "
                f"(e.g. 'link_0'), got {pair!r}"
            )
        a, b = (geometry_model.getGeometryId(name) for name in pair)
        objects = geometry_model.geometryObjects
        if objects[a].parentJoint == objects[b].parentJoint:
            raise ParameterError(
                f"collision_pairs must pair geometries on different joints (a pair on one joint "
                f"never moves), got {pair!r}"
            )
        return int(a), int(b)

    def _add_joint(self, joint: pin.JointModel, idx_q: int, idx_v: int) -> None:
        kind = joint.shortname()
        if kind == _COMPOSITE:
            parts = joint.extract().joints
            q0, v0 = parts[0].idx_q, parts[0].idx_v
            for part in parts:
                self._add_joint(part, idx_q + part.idx_q - q0, idx_v + part.idx_v - v0)
        elif kind in _UNBOUNDED_REVOLUTE:
            self._angle_src.append(idx_v)
            self._angle_dst.append(idx_q)
        elif kind == _PLANAR:
            self._copy_src += [idx_v, idx_v + 1]
            self._copy_dst += [idx_q, idx_q + 1]
            self._angle_src.append(idx_v + 2)
            self._angle_dst.append(idx_q + 2)
            self._planar.append(idx_v)
        elif joint.nq == joint.nv:
            self._copy_src += range(idx_v, idx_v + joint.nv)
            self._copy_dst += range(idx_q, idx_q + joint.nq)
        else:
            raise ParameterError(
                f"model joints must have one coordinate per degree of freedom (revolute, "
                f"prismatic, continuous, planar, ...), got a {kind}"
            )

    @property
    def n_joints(self) -> int:
        """Size n of the configuration vector (the model's number of degrees of freedom)."""
        return int(self._model.nv)

    @property
    def collision_pairs(self) -> tuple[tuple[str, str], ...]:
        """The geometry-name pairs :meth:`distances` checks (empty without geometry)."""
        return self._pair_names

    def _forward(self, q: np.ndarray) -> np.ndarray:
        """Forward kinematics and joint Jacobians at ``q`` (n,) into the data, once per ``q``.

        Returns ``q`` as a float array (validated).
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_joints,):
            raise ParameterError(f"q must have shape ({self.n_joints},), got {q.shape}")
        key = q.tobytes()
        if key != self._q_key:
            q_pin = self._q_pin
            q_pin[self._copy_dst_a] = q[self._copy_src_a]
            angles = q[self._angle_src_a]
            q_pin[self._cos_dst] = np.cos(angles)
            q_pin[self._sin_dst] = np.sin(angles)
            # data.oMi and data.J (WORLD) of every joint, then the hand frame's placement
            pin.computeJointJacobians(self._model, self._data, q_pin)
            pin.updateFramePlacement(self._model, self._data, self._frame_id)
            self._q_key = key
            self._placed = False
        return q

    def _to_q_rates(self, J: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Columns of ``J`` (·, n) per Pinocchio velocity → per ``q̇``, in place; returns ``J``.

        A planar joint's ``(v_x, v_y)`` are in its moving frame: ``(v_x, v_y) = R(θ)ᵀ (ẋ, ẏ)``.
        """
        for i in self._planar:
            c, s = np.cos(q[i + 2]), np.sin(q[i + 2])
            J_vx, J_vy = J[..., i].copy(), J[..., i + 1].copy()
            J[..., i] = c * J_vx - s * J_vy
            J[..., i + 1] = s * J_vx + c * J_vy
        return J

    def evaluate(self, q: np.ndarray) -> HandKinematics:
        """Frame pose and Jacobian at ``q``.

        Args:
            q: (n,) joint coordinates [m or rad], one per degree of freedom (module docstring).

        Returns:
            The frame position [m] and orientation in world coordinates and the (6, n)
            Jacobian mapping ``q̇`` to the frame twist ``(v, ω)`` in world coordinates, ``v``
            being the velocity of the frame origin. All arrays are fresh copies.
        """
        q = self._forward(q)
        J = pin.getFrameJacobian(  # (6, n), a new array
            self._model, self._data, self._frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        placement = self._data.oMf[self._frame_id]
        return HandKinematics(
            p_world_hand=placement.translation.copy(),
            R_world_hand=placement.rotation.copy(),
            J_world=self._to_q_rates(J, q),
        )

    def distances(self, q: np.ndarray, max_distance_m: float) -> Distances:
        """The collision pairs closer than ``max_distance_m`` at ``q``, with their Jacobians.

        Each distance is coal's signed ``min_distance`` (< 0: penetration depth). Each Jacobian
        row is ``nᵀ (J_p(b) − J_p(a))`` at the pair's nearest points ``p_a``, ``p_b``, so that
        ``ḋ = J q̇``: ``n`` is coal's unit normal, with ``p_b − p_a = d n``, i.e. the direction
        from ``p_a`` to ``p_b`` when apart and the reverse in penetration (b's way out of a),
        defined also at contact; ``J_p`` is the ``LOCAL_WORLD_ALIGNED`` Jacobian of the
        geometry's parent joint shifted to the point, ``J_v + [p − o]ₓᵀ J_ω``. Shares the
        kinematics of :meth:`evaluate` at the same ``q``.

        Args:
            q: (n,) joint coordinates [m or rad] (module docstring).
            max_distance_m: query distance [m]; pairs at this distance or farther are left out.

        Returns:
            The m pairs closer than ``max_distance_m``, in the order of
            :attr:`collision_pairs`: distances (m,) [m], Jacobian rows (m, n) [m/s per unit of
            q̇, whose columns follow ``q`` as in :meth:`evaluate`] and names; fresh arrays.
            Empty (shapes (0,) and (0, n)) without collision geometry.
        """
        q = self._forward(q)
        model, data = self._model, self._data
        found_d, found_J, found_pairs = [], [], []
        if self._pairs:
            geometry_model, geometry_data = self._geometry_model, self._geometry_data
            if not self._placed:
                pin.updateGeometryPlacements(model, data, geometry_model, geometry_data)
                self._placed = True
            pin.computeDistances(geometry_model, geometry_data)
            results = geometry_data.distanceResults
            jacobians: dict[int, tuple[np.ndarray, list[float]]] = {}  # per joint, _point_row
            for index, (joint_a, joint_b) in enumerate(self._pairs):
                result = results[index]
                distance = result.min_distance
                if not distance < max_distance_m:
                    continue
                normal = result.normal.tolist()  # (3,) unit
                row = self._point_row(joint_b, result.getNearestPoint2(), normal, jacobians)
                row -= self._point_row(joint_a, result.getNearestPoint1(), normal, jacobians)
                found_d.append(distance)
                found_J.append(row)
                found_pairs.append(self._pair_names[index])
        J = np.array(found_J, dtype=float).reshape(len(found_d), self.n_joints)  # (m, n)
        return Distances(np.array(found_d, dtype=float), self._to_q_rates(J, q), tuple(found_pairs))

    def point_jacobian(self, q: np.ndarray, link: str, p_world: np.ndarray) -> np.ndarray:
        """The (3, n) Jacobian of the world point ``p_world`` (3,) [m] fixed to the frame
        ``link`` (a body of the model), at ``q`` (n,): ``J_v − [p − o]ₓ J_ω`` of the frame's
        parent joint (``LOCAL_WORLD_ALIGNED``); columns follow ``q`` as in :meth:`evaluate`."""
        q = self._forward(q)
        model = self._model
        if not model.existFrame(link):
            raise ParameterError(f"link must be a frame of the model, got {link!r}")
        joint = model.frames[model.getFrameId(link)].parentJoint
        if joint == 0:  # fixed to the universe
            return np.zeros((3, self.n_joints))
        J = pin.getJointJacobian(model, self._data, joint, pin.LOCAL_WORLD_ALIGNED)  # (6, nv)
        r = np.asarray(p_world, dtype=float) - self._data.oMi[joint].translation
        # v_p = v_o + ω × r = v_o − [r]ₓ ω
        skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        return self._to_q_rates(J[:3] - skew @ J[3:], q)

    def _point_row(
        self,
        joint: int,
        point: np.ndarray,
        normal: list[float],
        cache: dict[int, tuple[np.ndarray, list[float]]],
    ) -> np.ndarray:
        """``nᵀ J_p`` (nv,): the rate of ``point`` [m] (world) fixed to ``joint`` along ``n``.

        With the joint's ``LOCAL_WORLD_ALIGNED`` Jacobian ``(J_v, J_ω)`` and ``r = p − o``,
        ``v_p = v_o + ω × r``, so ``nᵀ v_p = (n, r × n) · (v_o, ω)``. ``cache`` keeps each
        joint's Jacobian and origin ``o`` for the call.
        """
        if joint == 0:  # the universe: fixed
            return np.zeros(self._model.nv)
        entry = cache.get(joint)
        if entry is None:
            J = pin.getJointJacobian(self._model, self._data, joint, pin.LOCAL_WORLD_ALIGNED)
            entry = (J, self._data.oMi[joint].translation.tolist())  # (6, nv), o (3,)
            cache[joint] = entry
        J, (o_x, o_y, o_z) = entry
        p_x, p_y, p_z = point.tolist()
        r_x, r_y, r_z = p_x - o_x, p_y - o_y, p_z - o_z
        n_x, n_y, n_z = normal
        # (n, r × n) on Python floats: np.cross costs more than the rest of the row
        weights = (
            n_x,
            n_y,
            n_z,
            r_y * n_z - r_z * n_y,
            r_z * n_x - r_x * n_z,
            r_x * n_y - r_y * n_x,
        )
        return np.array(weights).dot(J)
