"""Parameters of the whole-body differential IK (:class:`pliant.control.ik.WholeBodyIK`):
joint limits, weights, damping, null-space gains and the collision dampers, each validated.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from pliant.control import checks
from pliant.control.checks import ArrayLike
from pliant.control.limits import CollisionAvoidanceParams
from pliant.errors import ParameterError


def _limit_vector(name: str, value: ArrayLike, infinity: float) -> np.ndarray:
    """A non-empty vector of position limits; ``infinity`` (±inf) marks an unlimited joint."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a vector of real numbers") from None
    if array.ndim != 1 or array.shape[0] == 0:
        raise ParameterError(f"{name} must have shape (n,) with n >= 1, got shape {array.shape}")
    if np.any(np.isnan(array) | (np.isinf(array) & (array != infinity))):
        raise ParameterError(f"{name} must be finite or {infinity}, got {array.tolist()}")
    return checks.frozen(array)


@dataclass(frozen=True, eq=False)
class WholeBodyIKParams:
    """Limits, weights, damping and null-space gains of :class:`WholeBodyIK`.

    Joint order and units follow ``docs/conventions.md``: the first ``n_base`` entries are the
    base's ``(x, y, yaw)`` in [m, m, rad] (velocities [m/s, m/s, rad/s]), then the arm joints in
    [rad] ([rad/s]). Vectors of length n accept a scalar (broadcast), except the limits, whose
    length defines n.

    Attributes:
        q_lower: lower position limits, shape (n,) [m or rad]; ``-inf`` for an unlimited joint.
        q_upper: upper position limits, shape (n,), each > ``q_lower``; ``+inf`` for unlimited.
        qdot_max: per-joint speed limits, shape (n,), > 0 [m/s or rad/s].
        q_comfort_arm: comfortable arm posture, shape (n − n_base,), within the limits [rad].
        n_base: number of base joints, 0 (fixed arm) or 3 (omnidirectional base).
        base_speed_max_m_s: limit on the base's planar speed ``|(ẋ, ẏ)|`` [m/s] (n_base = 3).
        base_yaw_rate_max_rad_s: limit on the base's ``|ψ̇|`` [rad/s] (n_base = 3).
        joint_weights: W, shape (n,), > 0: a larger weight makes that joint move less (raise the
            base's weights to let the arm do more of the motion).
        damping: λ₀ > 0, the constant damping, in units of the singular values of
            ``J W^(-1/2)``; it also keeps the solve defined when all joints are saturated.
        damping_max: λ_max ≥ 0, the extra damping reached at a singularity.
        singular_value_threshold: ε > 0, the proxy σ̃ below which the extra damping starts.
        posture_gain_1_s: k_posture ≥ 0 of the arm's pull towards ``q_comfort_arm`` [1/s].
        limit_margin_rad: width of the band inside each limit where the repulsion acts, scalar
            or shape (n,), ≥ 0 and below half of each joint's range [rad; m for base x, y].
        limit_gain_1_s: k_limit ≥ 0 of the repulsion from the limits [1/s].
        hand_in_base_m: where the base keeps the hand, (x, y) in the base frame [m], at least
            5 cm from the base centre (e.g. the hand's place in the comfortable posture); None
            for no base follow. Needs n_base = 3.
        base_follow_gain_1_s: k_b ≥ 0 of the base's pull towards the pose that puts the hand
            there [1/s] (module docstring, step 1).
        collision: the self-collision velocity damper (:mod:`pliant.control.limits`), or None
            for none; it needs the robot's distances at each solve.
        obstacles: the velocity damper that keeps the base and the arm from what their sensors
            see (:class:`pliant.control.limits.BaseProximity`, :class:`~pliant.control.limits.
            ArmProximity`, turned into distances by the caller), or None for none. Its own
            distances: a box-shaped base turning near a corner needs a wider margin than a limb.
        arm_obstacles: a damper of its own for the arm's rows (:class:`~pliant.control.limits.
            ArmProximity`), or None to keep the arm at the distances of ``obstacles``: a link's
            nearest point is exact, so a limb reaching into a cupboard may pass closer to its
            frame than a box-shaped base turning by a corner. Needs ``obstacles``.
    """

    q_lower: ArrayLike
    q_upper: ArrayLike
    qdot_max: ArrayLike
    q_comfort_arm: ArrayLike
    n_base: int = 3
    base_speed_max_m_s: float = 0.5
    base_yaw_rate_max_rad_s: float = 1.0
    joint_weights: ArrayLike = 1.0
    damping: float = 1e-4
    damping_max: float = 0.05
    singular_value_threshold: float = 0.05
    posture_gain_1_s: float = 1.0
    limit_margin_rad: ArrayLike = 0.1
    limit_gain_1_s: float = 2.0
    hand_in_base_m: ArrayLike | None = None
    base_follow_gain_1_s: float = 1.0
    collision: CollisionAvoidanceParams | None = None
    obstacles: CollisionAvoidanceParams | None = None
    arm_obstacles: CollisionAvoidanceParams | None = None
    n_joints: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n_base = self.n_base
        is_int = isinstance(n_base, numbers.Integral) and not isinstance(n_base, bool)
        if not is_int or n_base not in (0, 3):
            raise ParameterError(f"n_base must be 0 or 3, got {n_base!r}")
        n_base = int(n_base)
        lower = _limit_vector("q_lower", self.q_lower, -math.inf)
        n = lower.shape[0]
        if n <= n_base:
            raise ParameterError(f"q_lower must have more than n_base = {n_base} entries, got {n}")
        upper = _limit_vector("q_upper", self.q_upper, math.inf)
        if upper.shape != (n,):
            raise ParameterError(f"q_upper must have shape ({n},), got shape {upper.shape}")
        if np.any(lower >= upper):
            raise ParameterError(
                f"q_upper must be > q_lower in every entry, got {lower.tolist()} and "
                f"{upper.tolist()}"
            )
        comfort = checks.vector("q_comfort_arm", self.q_comfort_arm, n - n_base)
        if np.any(comfort < lower[n_base:]) or np.any(comfort > upper[n_base:]):
            raise ParameterError(
                f"q_comfort_arm must be within [q_lower, q_upper] of the arm joints, got "
                f"{comfort.tolist()}"
            )
        margin = checks.non_negative_vector("limit_margin_rad", self.limit_margin_rad, n)
        if np.any(2.0 * margin >= upper - lower):
            raise ParameterError(
                f"limit_margin_rad must be < half of each joint's range "
                f"{((upper - lower) / 2.0).tolist()}, got {margin.tolist()}"
            )
        hand_in_base = None
        if self.hand_in_base_m is not None:
            if n_base != 3:
                raise ParameterError("hand_in_base_m needs a mobile base (n_base = 3)")
            hand_in_base = checks.vector("hand_in_base_m", self.hand_in_base_m, 2)
            if float(np.hypot(*hand_in_base)) < 0.05:
                raise ParameterError(
                    f"hand_in_base_m must be at least 0.05 m from the base centre, got "
                    f"{hand_in_base.tolist()}"
                )
        for name in ("collision", "obstacles", "arm_obstacles"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, CollisionAvoidanceParams):
                raise ParameterError(
                    f"{name} must be CollisionAvoidanceParams or None, got {value!r}"
                )
        if self.arm_obstacles is not None and self.obstacles is None:
            raise ParameterError("arm_obstacles needs obstacles (the base's damper) as well")
        canonical = {
            "q_lower": lower,
            "q_upper": upper,
            "qdot_max": checks.positive_vector("qdot_max", self.qdot_max, n),
            "q_comfort_arm": comfort,
            "n_base": n_base,
            "base_speed_max_m_s": checks.positive("base_speed_max_m_s", self.base_speed_max_m_s),
            "base_yaw_rate_max_rad_s": checks.positive(
                "base_yaw_rate_max_rad_s", self.base_yaw_rate_max_rad_s
            ),
            "joint_weights": checks.positive_vector("joint_weights", self.joint_weights, n),
            "damping": checks.positive("damping", self.damping),
            "damping_max": checks.non_negative("damping_max", self.damping_max),
            "singular_value_threshold": checks.positive(
                "singular_value_threshold", self.singular_value_threshold
            ),
            "posture_gain_1_s": checks.non_negative("posture_gain_1_s", self.posture_gain_1_s),
            "limit_margin_rad": margin,
            "limit_gain_1_s": checks.non_negative("limit_gain_1_s", self.limit_gain_1_s),
            "hand_in_base_m": hand_in_base,
            "base_follow_gain_1_s": checks.non_negative(
                "base_follow_gain_1_s", self.base_follow_gain_1_s
            ),
            "n_joints": n,
        }
        for name, value in canonical.items():
            object.__setattr__(self, name, value)
