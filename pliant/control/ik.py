"""Whole-body differential inverse kinematics: hand twist → base and arm joint velocities.

Sec. II-B turns the compliant twist ``ẋ_d`` into joint velocities ``q̇_d`` "using instantaneous
inverse kinematics"; Sec. II-D asks that platform motion never moves the hand in the world. Both
are met by one weighted damped least-squares solve over the whole configuration
``q = (x, y, yaw, q_arm...)`` (``docs/conventions.md``), with the base and arm redundancy used
in the null space of the hand task.

Per tick, with ``J = J_world`` (6, n), ``W = diag(joint_weights)``:

1. **Null-space reference** ``q̇₀``: ``k_posture (q_comfort − q_arm)`` on the arm joints plus a
   repulsion ``k_limit · (depth inside the margin band)`` on every joint closer than
   ``limit_margin_rad`` to a position limit, clipped to ``±q̇_max / 2`` so that a large posture
   error alone cannot use up the speed budget of step 5 (and slow the task down). With
   ``hand_in_base_m`` (the platform control of Sec. II-D), the base's entries pull the base
   towards the pose that puts the hand at that place of the base frame with the base at a
   given heading (the one that faced the hand at the start, :meth:`WholeBodyIK.
   facing_heading_rad`), ``k_b`` times the error: the base keeps the
   arm's reach as the hand travels, and the arm, projected into the task's null space, keeps
   the hand where it is. The heading is held rather than turned to face the hand: every base
   pose on the circle about the hand that faces it keeps the hand at ``hand_in_base_m``, and
   on that circle the other null-space terms would drift the base round the hand.
2. **Weighted damped least squares** with the null space folded in (one 6×6 inverse)::

       J⁺ = W⁻¹Jᵀ (J W⁻¹ Jᵀ + λ² I)⁻¹,   q̇ = q̇₀ + J⁺ (ẋ − J q̇₀)

   which equals ``J⁺ ẋ + (I − J⁺J) q̇₀``: the posture and limit motion is projected into the
   (W-weighted) null space of the task, so the base moves to let the arm return to comfort while
   the hand stays still.
3. **Damping** ``λ² = λ₀² + λ_max² (1 − σ̃²/ε²)`` when ``σ̃ < ε``, else ``λ₀²``. The proxy
   ``σ̃² = 1 / tr((J W⁻¹ Jᵀ + λ₀² I)⁻¹)`` comes free with the inverse and brackets the smallest
   squared singular value: ``(σ_min² + λ₀²)/6 ≤ σ̃² ≤ σ_min² + λ₀²``, tight near a singularity
   where one term dominates the trace. A second inverse is needed only when ``σ̃ < ε``.
4. **Position limits, never crossed**: a joint whose ``q̇`` would leave
   ``[(q_lower − q)/dt, (q_upper − q)/dt]`` is held at that bound (also within ``±q̇_max``) and
   the task is re-solved by the free joints (its column gets zero weight), in the style of the
   saturation in the null space of Flacco et al. 2012. **Inequality rows** ``G q̇ ≤ h`` (the
   self-collision velocity damper of :mod:`pliant.control.limits`, when the robot's distances
   are given) are handled the same way: a violated row becomes an equality ``C q̇ = c`` solved
   first, and the task in its null space,

       y = q̇₀ + W⁻¹Cᵀ M⁻¹ (c − C q̇₀),   M = C W⁻¹ Cᵀ + μ I,
       P = W⁻¹Jᵀ − W⁻¹Cᵀ M⁻¹ C W⁻¹ Jᵀ,   q̇ = y + P (J P + λ² I)⁻¹ (ẋ − J y),

   so the hand yields only what the limit takes (the admittance then sees the resistance, as
   from any constraint); there the damping of step 3 is applied per eigen-direction of
   ``J P``, since a row that takes a task direction leaves it singular in that direction only.
   Each pass adds at least one joint or row, so at most n + m passes (usually none: the fast
   path is steps 1–3 alone).
5. **Velocity limits, direction kept**: if any ``|q̇_i| > q̇_max,i``, the base's planar speed
   ``|(ẋ, ẏ)|`` exceeds ``base_speed_max_m_s`` or its ``|ψ̇|`` exceeds
   ``base_yaw_rate_max_rad_s``, the whole ``q̇`` is scaled by one factor in (0, 1], so the hand
   keeps moving along the commanded direction, only slower. Scaling keeps the position bounds
   (their box contains 0 when ``q`` is within limits) and every row with ``h ≥ 0``; a row with
   ``h < 0`` (a pair closer than the damper's safety distance) keeps moving apart, but at the
   scaled speed: the speed limits are the hardware's and come first.

The repulsion of :meth:`pliant.control.limits.CollisionAvoidanceLimit.repulsion` is added to
``q̇₀`` before its clip. :class:`WholeBodyIK` holds the per-robot tables the tick uses; the
inputs ``q``, ``twist`` and ``J`` are not validated per tick (cost); ``dt`` is.
"""

from __future__ import annotations

import math
import os
from typing import NamedTuple

import numpy as np

from pliant.control import checks
from pliant.control.dls import Damping, constrained_dls, weighted_dls
from pliant.control.ik_params import WholeBodyIKParams
from pliant.control.kinematics import Distances, HandKinematics
from pliant.control.limits import (
    CollisionAvoidanceLimit,
    Constraint,
    merge_constraints,
)
from pliant.errors import ParameterError

KERNELS_ENV = "PLIANT_KERNELS"
"""The environment variable that picks the path of a :class:`WholeBodyIK` built without
``compiled``: ``numba`` (the kernels of :mod:`pliant.control.kernels`; extra ``pliant[fast]``)
or ``numpy`` (the default, also when unset)."""
_UNLIMITED = 1e300  # stand-in band edge of an unlimited joint [rad or m]
_ROW_TOLERANCE = 1e-9  # a row counts as violated beyond this [m/s]


def compiled_by_default() -> bool:
    """Whether :envvar:`PLIANT_KERNELS` (:data:`KERNELS_ENV`) selects the compiled path.

    Raises:
        ParameterError: a value other than ``numba`` or ``numpy`` (or empty).
    """
    value = os.environ.get(KERNELS_ENV, "").strip().lower()
    if value not in ("", "numpy", "numba"):
        raise ParameterError(f"{KERNELS_ENV} must be numba or numpy, got {value!r}")
    return value == "numba"


class IKSolution(NamedTuple):
    """Joint velocities for one tick and how the limits shaped them."""

    qdot: np.ndarray  # (n,) joint velocities [m/s, m/s, rad/s for the base; rad/s for the arm]
    scale: float  # uniform factor in (0, 1] applied for the velocity limits (1: none active)
    saturated: np.ndarray  # (n,) bool, joints held at a position-limit bound this tick
    twist_error: np.ndarray  # (6,) J q̇ − twist [m/s, rad/s], world frame
    active_rows: int  # inequality rows (self-collision) enforced as equalities this tick


class WholeBodyIK:
    """The whole-body IK of Sec. II-B and II-D (module docstring): params and per-robot tables.

    Args:
        params: limits, weights, damping, null-space gains and the collision damper.
        compiled: run the tick's numeric core as the numba kernels of
            :mod:`pliant.control.kernels` (True; needs numba, extra ``pliant[fast]``) or as the
            numpy reference (False); None: as :data:`KERNELS_ENV` says (numpy when unset).
            Both give the same ``q̇`` to rounding (tests/control/test_kernels.py).
    """

    def __init__(self, params: WholeBodyIKParams, compiled: bool | None = None) -> None:
        if not isinstance(params, WholeBodyIKParams):
            raise ParameterError(f"params must be WholeBodyIKParams, got {params!r}")
        if compiled is None:
            compiled = compiled_by_default()
        checks.flag("compiled", compiled)
        self.params = params
        n = params.n_joints
        lower, upper, qdot_max = params.q_lower, params.q_upper, params.qdot_max
        margin = params.limit_margin_rad
        comfort_full = np.zeros(n)
        comfort_full[params.n_base :] = params.q_comfort_arm
        posture_gains = np.full(n, params.posture_gain_1_s)
        posture_gains[: params.n_base] = 0.0
        columns = (
            lower,
            upper,
            np.maximum(lower + margin, -_UNLIMITED),
            np.minimum(upper - margin, _UNLIMITED),
            comfort_full,
            np.full(n, params.limit_gain_1_s),
            posture_gains,
            -0.5 * qdot_max,
            0.5 * qdot_max,
        )
        # Per joint, the floats of steps 1, 4 and 5: q_lower, q_upper, the band edges
        # q_lower + margin and q_upper − margin (±1e300 for an unlimited joint: finite, so that
        # 0·∞ cannot make a NaN), q_comfort (0 on the base), k_limit, k_posture (0 on the base),
        # −q̇_max / 2 and q̇_max / 2 (the clip of q̇₀).
        self._joint_table = tuple(zip(*(column.tolist() for column in columns), strict=True))
        self._weight_inv = checks.frozen(1.0 / params.joint_weights)  # (n,) diagonal of W⁻¹
        self._qdot_max_inv_list = tuple((1.0 / qdot_max).tolist())  # (n,) 1 / q̇_max
        self._none_saturated = checks.frozen(np.zeros(n), dtype=bool)  # (n,) all False
        self._damping = Damping.of(
            params.damping, params.damping_max, params.singular_value_threshold
        )
        self._null_clip = (-0.5 * qdot_max, 0.5 * qdot_max)  # (n,) each, the clip of q̇₀
        follow = params.hand_in_base_m
        # (x_b, y_b, k_b) of the base follow, or None
        self._follow = (
            None
            if follow is None or params.base_follow_gain_1_s == 0.0
            else (*follow.tolist(), params.base_follow_gain_1_s)
        )
        self.collision = (
            None if params.collision is None else CollisionAvoidanceLimit(params.collision)
        )
        self.obstacles = (
            None if params.obstacles is None else CollisionAvoidanceLimit(params.obstacles)
        )
        self.arm_obstacles = (
            None if params.arm_obstacles is None else CollisionAvoidanceLimit(params.arm_obstacles)
        )
        self._kernels = None
        if compiled:
            try:  # imports numba: only when chosen
                from pliant.control.kernels import CompiledTick
            except ImportError as error:
                raise ParameterError(
                    f"the compiled IK needs numba ({error}): pip install 'pliant[fast]', or "
                    f"compiled=False ({KERNELS_ENV}=numpy)"
                ) from error

            table = np.column_stack((*columns, 1.0 / qdot_max))  # (n, 10) the columns, 1/q̇_max
            self._kernels = CompiledTick(table, self._weight_inv, self._damping, self._follow)

    @property
    def compiled(self) -> bool:
        """Whether the tick runs the numba kernels (:mod:`pliant.control.kernels`)."""
        return self._kernels is not None

    @property
    def detection_distance_m(self) -> float | None:
        """The distance within which the solve needs the robot's pairs [m]; None: no damper."""
        return None if self.collision is None else self.collision.params.detection_distance_m

    def solve(
        self,
        kin: HandKinematics,
        q: np.ndarray,
        twist: np.ndarray,
        dt: float,
        distances: Distances | None = None,
        obstacles: Distances | None = None,
        base_heading_rad: float | None = None,
        arm_obstacles: Distances | None = None,
    ) -> IKSolution:
        """Joint velocities that realise the hand ``twist`` within all limits (Sec. II-B, II-D).

        Args:
            kin: the hand kinematics evaluated at ``q`` (``J_world`` (6, n); ``p_world_hand``
                for the base follow).
            q: configuration (x, y, yaw, q_arm...), shape (n,) [m, m, rad, rad...].
            twist: desired hand twist (v, ω), world frame, shape (6,) [m/s, rad/s].
            dt: timestep in [s], > 0: the step over which ``q + q̇ dt`` must stay within limits.
            distances: the robot's collision pairs within :attr:`detection_distance_m` (needed
                when ``params.collision`` is set; ignored otherwise).
            obstacles: the distances of what the sensors see near the base
                (:func:`pliant.control.limits.base_obstacle_distances`; used when
                ``params.obstacles`` is set; None: nothing near), and near the arm too when
                ``params.arm_obstacles`` is None.
            base_heading_rad: the yaw the base follow keeps [rad] (e.g. the base's at the
                start); None: the current yaw (the follow does not turn the base).
            arm_obstacles: the distances of what the sensors see near the arm
                (:func:`~pliant.control.limits.arm_obstacle_distances`), kept by
                ``params.arm_obstacles`` (None: nothing near, or pass them in ``obstacles``).

        Returns:
            ``q̇`` (n,) with ``q_lower ≤ q + q̇ dt ≤ q_upper`` (when ``q`` is within limits; a
            joint outside is driven back at up to ``q̇_max``), every speed limit met, the
            velocity scale, the joints held at a position bound, ``J q̇ − twist`` and the number
            of collision rows that had to be enforced.
        """
        if not 0.0 < dt < math.inf:
            raise ParameterError(f"dt must be a finite timestep > 0 s, got {dt!r}")
        params = self.params
        J = kin.J_world  # (6, n)
        rows: Constraint | None = None
        repulsion = None
        if self.collision is not None:
            if distances is None:
                raise ParameterError(
                    "distances are required by the collision damper (params.collision)"
                )
            if len(distances.distance_m):  # no pair near: neither rows nor repulsion
                rows = self.collision.constraint(distances)
                repulsion = self.collision.repulsion(distances)
        for limit, near in ((self.obstacles, obstacles), (self.arm_obstacles, arm_obstacles)):
            if limit is not None and near is not None and len(near.distance_m):
                rows = merge_constraints(rows, limit.constraint(near))
                pushed = limit.repulsion(near)
                if pushed is not None:
                    repulsion = pushed if repulsion is None else repulsion + pushed
        free_tick = self._free_tick if self._kernels is None else self._kernels.free_tick
        qdot_0, qdot, crossing, ratio = free_tick(kin, q, twist, dt, repulsion, base_heading_rad)
        violated = None if rows is None else rows.G.dot(qdot) > rows.h + _ROW_TOLERANCE
        active_rows = 0
        if crossing or (violated is not None and violated.any()):
            # (2, n) the q̇ that reaches q_lower / q_upper in dt
            bounds = np.array((params.q_lower - q, params.q_upper - q)) * (1.0 / dt)
            saturated = (qdot < bounds[0]) | (qdot > bounds[1])  # (n,)
            qdot, active_rows = self._saturate(
                J, twist, qdot_0, qdot, bounds, saturated, rows, violated
            )
            inv_max = self._qdot_max_inv_list
            ratio = max(abs(v) * w for v, w in zip(qdot.tolist(), inv_max, strict=True))
        else:
            saturated = self._none_saturated
        # Step 5: one scale for every velocity limit.
        if params.n_base:
            vx, vy, yaw_rate = qdot[:3].tolist()
            ratio = max(
                ratio,
                math.hypot(vx, vy) / params.base_speed_max_m_s,
                abs(yaw_rate) / params.base_yaw_rate_max_rad_s,
            )
        scale = 1.0
        if ratio > 1.0:
            scale = 1.0 / ratio
            qdot *= scale
        return IKSolution(qdot, scale, saturated, J.dot(qdot) - twist, active_rows)

    def _free_tick(
        self,
        kin: HandKinematics,
        q: np.ndarray,
        twist: np.ndarray,
        dt: float,
        repulsion: np.ndarray | None,
        heading: float | None,
    ) -> tuple[np.ndarray, np.ndarray, bool, float]:
        """Steps 1–3 and the step-4 check, the numpy reference of :func:`pliant.control.kernels.
        free_tick`: ``q̇₀`` (n,), ``q̇`` (n,), whether a joint leaves its position limits within
        ``dt``, and the step-5 ratio ``max |q̇_i| / q̇_max,i`` (of the joints before the first
        that does).
        """
        # Step 1 on Python floats, cheaper than a dozen numpy calls for n ≈ 10. The comparisons
        # are those of np.maximum / np.minimum (a tie gives the second operand, NaN propagates).
        q_list = q.tolist()
        qdot_0_list = []
        for q_i, joint in zip(q_list, self._joint_table, strict=True):
            _, _, band_low, band_high, comfort, k_limit, k_posture, null_min, null_max = joint
            # Repulsion: > 0 below the lower band edge, < 0 above the upper one (bands do not
            # overlap), k_limit (band edge − q); then k_posture (q_comfort − q).
            up = (band_low - q_i) * k_limit
            if up <= 0.0:
                up = 0.0
            down = (band_high - q_i) * k_limit
            v = (up if up < down else down) + (comfort - q_i) * k_posture
            if v <= null_min:
                v = null_min
            elif v >= null_max:
                v = null_max
            qdot_0_list.append(v)
        if self._follow is not None:
            self._base_follow(kin, q_list, qdot_0_list, heading)
        qdot_0 = np.array(qdot_0_list)  # (n,)
        if repulsion is not None:
            qdot_0 = np.clip(qdot_0 + repulsion, *self._null_clip)
        qdot = weighted_dls(kin.J_world, self._weight_inv, qdot_0, twist, self._damping)
        # Step 4 check and step 5 ratio in one pass on Python floats: does any joint leave
        # [q_lower, q_upper] within dt, and max |q̇_i| / q̇_max,i.
        ratio = -math.inf
        limits = zip(qdot.tolist(), q_list, self._joint_table, self._qdot_max_inv_list, strict=True)
        for v, q_i, joint, inv_max in limits:
            step = v * dt
            if step < joint[0] - q_i or step > joint[1] - q_i:  # beyond q_lower − q, q_upper − q
                return qdot_0, qdot, True, ratio
            r = abs(v) * inv_max
            if r > ratio or ratio == -math.inf:  # the first value, then max()'s rule
                ratio = r
        return qdot_0, qdot, False, ratio

    def facing_heading_rad(self, q: np.ndarray, p_world_hand: np.ndarray) -> float | None:
        """The base yaw at which the base at ``q`` (n,) sees the hand at ``p_world_hand`` (3,)
        [m] in the direction of ``hand_in_base_m`` [rad]; None without a base follow.

        The heading for :meth:`solve`'s ``base_heading_rad`` at the start of a run: the base
        turns to face the hand as in its comfort posture, then keeps that heading.
        """
        if self._follow is None:
            return None
        hx, hy, _ = self._follow
        bearing = math.atan2(float(p_world_hand[1] - q[1]), float(p_world_hand[0] - q[0]))
        return math.remainder(bearing - math.atan2(hy, hx), math.tau)

    def _base_follow(
        self, kin: HandKinematics, q: list[float], qdot_0: list[float], heading: float | None
    ) -> None:
        """Step 1, platform control: add the base's follow rates to ``q̇₀``, in place.

        The base moves towards the pose that puts the hand at ``hand_in_base_m`` (position
        ``p_hand − R(ψ) h``, yaw ``heading``; None: the current yaw) at ``k_b`` times the error,
        within the clip of ``q̇₀``; projected into the null space, the arm compensates, so the
        hand does not move and the arm keeps its reach.
        """
        hx, hy, gain = self._follow
        x, y, yaw = q[:3]
        px, py = kin.p_world_hand[:2].tolist()
        c, s = math.cos(yaw), math.sin(yaw)
        heading_error = 0.0
        if heading is not None:
            heading_error = math.remainder(heading - yaw, math.tau)  # wrapped to [−π, π]
        rates = (
            gain * (px - c * hx + s * hy - x),
            gain * (py - s * hx - c * hy - y),
            gain * heading_error,
        )
        for i, (rate, joint) in enumerate(zip(rates, self._joint_table, strict=False)):
            qdot_0[i] = min(max(qdot_0[i] + rate, joint[7]), joint[8])

    def _saturate(
        self,
        J: np.ndarray,
        twist: np.ndarray,
        qdot_0: np.ndarray,
        qdot: np.ndarray,
        bounds: np.ndarray,
        saturated: np.ndarray,
        rows: Constraint | None,
        violated: np.ndarray | None,
    ) -> tuple[np.ndarray, int]:
        """Step 4: hold violating joints at their bound, enforce violated rows, re-solve.

        ``bounds`` (2, n) are the position bounds on q̇; ``saturated`` (n,) enters as the first
        violators and is updated in place; ``violated`` (m,) are the first violated rows of
        ``rows``. Returns q̇ and the number of rows enforced.
        """
        lower = bounds[0]
        upper = bounds[1]
        weight_inv = self._weight_inv.copy()  # (n,)
        preset = qdot_0.copy()  # (n,) q̇₀ on free joints, the held value on saturated ones
        # A held joint takes the bound it crossed, within ±q̇_max (clipping to [lower, upper] then
        # to ±q̇_max is clipping to this box; a joint outside its range returns at ≤ q̇_max).
        qdot_max = self.params.qdot_max
        held = np.minimum(np.maximum(bounds, -qdot_max), qdot_max)  # (2, n)
        held_min = held[0]
        held_max = held[1]
        new = saturated.copy()
        active = None if violated is None else violated.copy()  # (m,) rows held as equalities
        # Each pass saturates at least one more joint or row, so the last pass at the latest
        # breaks.
        for _ in range(qdot.shape[0] + (0 if active is None else active.shape[0])):
            np.copyto(preset, np.minimum(np.maximum(qdot, held_min), held_max), where=new)
            np.copyto(weight_inv, 0.0, where=new)
            if active is not None and active.any():
                qdot = constrained_dls(
                    J, weight_inv, preset, twist, rows.G[active], rows.h[active], self._damping
                )
            elif self._kernels is not None:
                qdot = self._kernels.weighted_dls(J, weight_inv, preset, twist)
            else:
                qdot = weighted_dls(J, weight_inv, preset, twist, self._damping)
            new = (qdot < lower) | (qdot > upper)
            new &= ~saturated
            new_rows = None
            if active is not None:
                new_rows = rows.G.dot(qdot) > rows.h + _ROW_TOLERANCE
                new_rows &= ~active
            if not np.count_nonzero(new) and (new_rows is None or not new_rows.any()):
                break
            saturated |= new
            if new_rows is not None:
                active |= new_rows
        return qdot, 0 if active is None else int(np.count_nonzero(active))
