"""Tests of the self-collision velocity damper (``pliant/control/limits.py``) on hand-made pairs."""

import dataclasses
import math

import numpy as np
import pytest

from pliant.control.kinematics import Distances
from pliant.control.limits import (
    ArmProximity,
    BaseProximity,
    CollisionAvoidanceLimit,
    CollisionAvoidanceParams,
    Constraint,
    arm_obstacle_distances,
    base_obstacle_distances,
    merge_constraints,
    merge_distances,
)
from pliant.errors import ParameterError

PARAMS = CollisionAvoidanceParams(
    min_distance_m=0.01, detection_distance_m=0.05, approach_speed_m_s=0.1, repulsion_gain_1_s=2.0
)
SLOPE = 0.1 / (0.05 - 0.01)  # ξ / (d_i − d_s) [1/s]


def distances(d, J) -> Distances:
    """Pairs named ("a0", "b0"), ("a1", "b1"), ... with distances d (m,) and Jacobian J (m, n)."""
    d = np.array(d, dtype=float)
    return Distances(d, np.array(J, dtype=float), tuple((f"a{i}", f"b{i}") for i in range(len(d))))


# Five pairs on a 4-joint robot: beyond d_i, exactly at d_i (not "within"), inside the band,
# below d_s, in penetration.
D = distances(
    [0.20, 0.05, 0.03, 0.005, -0.02],
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.5, -1.0, 2.0, 0.0],
        [0.0, 0.0, 0.0, 3.0],
        [-1.0, 1.0, 0.0, 1.0],
    ],
)
NEAR = [2, 3, 4]


# --- parameters -------------------------------------------------------------------------------


def test_defaults_are_the_documented_values():
    params = CollisionAvoidanceParams()
    assert params.min_distance_m == 0.01
    assert params.detection_distance_m == 0.05
    assert params.approach_speed_m_s == 0.1
    assert params.repulsion_gain_1_s == 2.0


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("min_distance_m", -1e-3),
        ("min_distance_m", math.nan),
        ("min_distance_m", "near"),
        ("detection_distance_m", 0.0),
        ("detection_distance_m", math.inf),
        ("detection_distance_m", 0.01),  # = min_distance_m: must be strictly greater
        ("detection_distance_m", 0.005),
        ("approach_speed_m_s", 0.0),
        ("approach_speed_m_s", -0.1),
        ("repulsion_gain_1_s", -1.0),
        ("repulsion_gain_1_s", math.inf),
    ],
)
def test_bad_params_raise_a_value_error_naming_them(name, value):
    with pytest.raises(ValueError, match=name) as error:
        dataclasses.replace(PARAMS, **{name: value})
    assert isinstance(error.value, ParameterError)


def test_detection_must_exceed_a_raised_min_distance():
    with pytest.raises(ParameterError, match=r"detection_distance_m.*> min_distance_m"):
        CollisionAvoidanceParams(min_distance_m=0.06)  # above the default d_i = 0.05
    params = CollisionAvoidanceParams(min_distance_m=0.0, repulsion_gain_1_s=0.0)  # both allowed
    assert params.min_distance_m == 0.0 and params.repulsion_gain_1_s == 0.0


def test_params_are_frozen_floats():
    params = CollisionAvoidanceParams(min_distance_m=1, detection_distance_m=2)
    assert type(params.min_distance_m) is float and type(params.detection_distance_m) is float
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.min_distance_m = 0.5


# --- rows -------------------------------------------------------------------------------------


def test_rows_only_for_pairs_within_the_detection_distance():
    rows = CollisionAvoidanceLimit(PARAMS).constraint(D)
    assert isinstance(rows, Constraint)
    assert rows.G.shape == (3, 4) and rows.h.shape == (3,)
    np.testing.assert_array_equal(rows.G, -D.J[NEAR])  # G = −J_d, in the pairs' order


def test_row_bound_is_the_velocity_damper():
    rows = CollisionAvoidanceLimit(PARAMS).constraint(D)
    d = D.distance_m[NEAR]
    np.testing.assert_allclose(rows.h, SLOPE * (d - 0.01), rtol=1e-12)
    # By hand: 0.03 m → ξ/2 = 0.05 m/s; below d_s and in penetration the distance must grow.
    np.testing.assert_allclose(rows.h, [0.05, -0.0125, -0.075], rtol=1e-12)


@pytest.mark.parametrize(
    ("d", "h"),
    [
        (0.05 - 1e-12, 0.1),  # at d_i: the approach speed ξ (h ≈ ξ)
        (0.01, 0.0),  # at d_s: no approach
        (0.0, -0.025),  # contact: separate at ξ d_s / (d_i − d_s)
    ],
)
def test_row_bound_at_the_band_edges(d, h):
    rows = CollisionAvoidanceLimit(PARAMS).constraint(distances([d], [[0.0, 2.0]]))
    assert rows.h == pytest.approx([h], abs=1e-10)
    np.testing.assert_array_equal(rows.G, [[0.0, -2.0]])


def test_a_row_allows_exactly_the_approach_speed():
    """``G q̇ ≤ h`` is ``ḋ ≥ −ξ (d − d_s)/(d_i − d_s)``: the limiting motion sits on the row."""
    J = np.array([[0.3, -0.4, 1.2]])
    limit = CollisionAvoidanceLimit(PARAMS)
    rows = limit.constraint(distances([0.02], J))
    allowed = -SLOPE * (0.02 - 0.01)  # ḋ [m/s]
    qdot = J[0] * (allowed / (J[0] @ J[0]))  # a motion with ḋ = allowed
    assert rows.G @ qdot == pytest.approx(rows.h, abs=1e-15)
    assert np.all(rows.G @ (1.01 * qdot) > rows.h)  # approaching faster violates the row


def test_no_rows_when_no_pair_is_near():
    limit = CollisionAvoidanceLimit(PARAMS)
    assert limit.constraint(distances([0.2, 0.05], np.eye(2))) is None
    assert limit.constraint(distances([], np.zeros((0, 3)))) is None


def test_other_params_scale_the_bound():
    params = CollisionAvoidanceParams(
        min_distance_m=0.0, detection_distance_m=0.1, approach_speed_m_s=0.5
    )
    rows = CollisionAvoidanceLimit(params).constraint(distances([0.2, 0.08], np.eye(2)))
    np.testing.assert_allclose(rows.h, [0.5 * 0.08 / 0.1], rtol=1e-12)
    np.testing.assert_array_equal(rows.G, [[0.0, -1.0]])


# --- repulsion --------------------------------------------------------------------------------


def test_repulsion_of_one_pair_is_the_least_norm_motion_asking_the_rate():
    J = np.array([[0.3, -0.4, 1.2, 0.0]])
    r = CollisionAvoidanceLimit(PARAMS).repulsion(distances([0.02], J))
    rate = 2.0 * (0.05 - 0.02)  # k_r (d_i − d) [m/s]
    assert J[0] @ r == pytest.approx(rate, rel=1e-12)
    least_norm = np.linalg.lstsq(J, [rate], rcond=None)[0]
    np.testing.assert_allclose(r, least_norm, rtol=1e-12, atol=1e-15)


def test_repulsion_sums_the_near_pairs_least_norm_motions():
    limit = CollisionAvoidanceLimit(PARAMS)
    r = limit.repulsion(D)
    expected = np.zeros(4)
    for i in NEAR:
        row = D.J[i : i + 1]
        expected += np.linalg.lstsq(row, [2.0 * (0.05 - D.distance_m[i])], rcond=None)[0]
    np.testing.assert_allclose(r, expected, rtol=1e-12, atol=1e-15)
    # Far pairs ask nothing: adding or removing them does not change the repulsion.
    np.testing.assert_array_equal(limit.repulsion(distances(D.distance_m[NEAR], D.J[NEAR])), r)


def test_repulsion_of_orthogonal_pairs_asks_each_its_rate():
    J = np.array([[2.0, 0.0, 0.0], [0.0, 0.0, -0.5]])
    d = np.array([0.04, -0.01])
    r = CollisionAvoidanceLimit(PARAMS).repulsion(distances(d, J))
    np.testing.assert_allclose(J @ r, 2.0 * (0.05 - d), rtol=1e-12)  # deeper pairs, faster


def test_repulsion_ignores_a_pair_no_joint_can_move():
    J = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    r = CollisionAvoidanceLimit(PARAMS).repulsion(distances([0.02, 0.03], J))
    assert np.all(np.isfinite(r))
    np.testing.assert_allclose(r, [2.0 * 0.02, 0.0, 0.0], rtol=1e-12)


def test_no_repulsion_without_gain_or_near_pairs():
    assert CollisionAvoidanceLimit(PARAMS).repulsion(distances([0.06, 0.05], np.eye(2))) is None
    assert CollisionAvoidanceLimit(PARAMS).repulsion(distances([], np.zeros((0, 2)))) is None
    off = CollisionAvoidanceLimit(dataclasses.replace(PARAMS, repulsion_gain_1_s=0.0))
    assert off.repulsion(D) is None
    assert off.constraint(D) is not None  # the rows stay without the repulsion


# --- the base's obstacles ----------------------------------------------------------------------


def _wall_distance(q, point_base, wall_point, wall_normal):
    """Distance of the base-fixed ``point_base`` (2,) from the wall through ``wall_point`` with
    unit ``wall_normal`` (2,) pointing to the robot's side, with the base at q (x, y, yaw, ...)."""
    c, s = math.cos(q[2]), math.sin(q[2])
    p = q[:2] + np.array(
        [c * point_base[0] - s * point_base[1], s * point_base[0] + c * point_base[1]]
    )
    return float((p - wall_point) @ wall_normal)


def _proximity(q, points, walls):
    """The BaseProximity a range sensor reports: each point's distance and the wall's normal."""
    distances = [_wall_distance(q, p, w0, n) for p, (w0, n) in zip(points, walls, strict=True)]
    return BaseProximity(
        np.array(distances), np.array(points, dtype=float), np.array([n for _, n in walls])
    )


def _unit2(angle):
    return np.array([math.cos(angle), math.sin(angle)])


@pytest.mark.parametrize("seed", range(4))
def test_base_obstacle_rows_agree_with_finite_differences_of_a_wall_distance(seed):
    """Points on the chassis (its corners, its front) before walls in random directions, the base
    at a random pose: each row is ∂d/∂q, x and y and the turn, and zero for lift and arm."""
    rng = np.random.default_rng(seed)
    q = np.r_[rng.uniform(-2.0, 2.0, 2), rng.uniform(-math.pi, math.pi), rng.uniform(-1, 1, 8)]
    points = [(0.3, 0.22), (0.3, -0.22), (0.3, 0.0), (-0.3, 0.1)]
    walls = [(rng.uniform(-3.0, 3.0, 2), _unit2(rng.uniform(-math.pi, math.pi))) for _ in points]
    rows = base_obstacle_distances(_proximity(q, points, walls), q)
    assert isinstance(rows, Distances)
    assert rows.J.shape == (4, 11) and rows.distance_m.shape == (4,)
    assert rows.pairs == (("base", "obstacle"),) * 4
    np.testing.assert_array_equal(rows.J[:, 3:], 0.0)
    h = 1e-6
    for i, (point, (w0, n)) in enumerate(zip(points, walls, strict=True)):
        for j in range(3):
            step = np.zeros(11)
            step[j] = h
            fd = (
                _wall_distance(q + step, point, w0, n) - _wall_distance(q - step, point, w0, n)
            ) / (2 * h)
            assert rows.J[i, j] == pytest.approx(fd, abs=1e-8), (i, j)
    np.testing.assert_array_equal(rows.distance_m, _proximity(q, points, walls).distance_m)


def test_base_obstacle_rows_by_hand():
    """A wall 0.2 m ahead of the front-left corner (0.3, 0.22) of a base turned 90°: driving
    along the heading (+y in the world) closes it 1:1, along x not at all, and a left turn swings
    the corner back, away from the wall (the corner moves at ψ̇ ẑ × R p)."""
    q = np.array([1.0, 2.0, math.pi / 2, 0.1])
    # base-frame corner (0.3, 0.22) → world offset R p = (−0.22, 0.3); the wall ahead (+y) faces −y
    proximity = BaseProximity(np.array([0.2]), np.array([[0.3, 0.22]]), np.array([[0.0, -1.0]]))
    rows = base_obstacle_distances(proximity, q)
    # ẑ × (−0.22, 0.3) = (−0.3, −0.22): a left turn moves the corner back (−y), ḋ = +0.22 ψ̇
    np.testing.assert_allclose(rows.J, [[0.0, -1.0, 0.22, 0.0]], atol=1e-15)


def test_no_obstacles_give_no_rows():
    empty = BaseProximity(np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)))
    rows = base_obstacle_distances(empty, np.zeros(11))
    assert rows.distance_m.shape == (0,) and rows.J.shape == (0, 11) and rows.pairs == ()
    assert CollisionAvoidanceLimit(PARAMS).constraint(rows) is None


def test_a_near_wall_row_is_damped_like_any_pair():
    """The damper treats an obstacle row as a self-collision pair: 3 cm from the wall the base
    may approach it at ξ/2 along the wall's normal, and no faster."""
    q = np.array([0.0, 0.0, 0.0, 0.2])
    ahead = BaseProximity(np.array([0.03]), np.array([[0.3, 0.0]]), np.array([[-1.0, 0.0]]))
    rows = CollisionAvoidanceLimit(PARAMS).constraint(base_obstacle_distances(ahead, q))
    np.testing.assert_allclose(rows.G, [[1.0, 0.0, 0.0, 0.0]], atol=1e-15)  # −J: forward closes
    np.testing.assert_allclose(rows.h, [SLOPE * (0.03 - 0.01)], rtol=1e-12)
    assert rows.G @ [0.05, 0.0, 0.0, 0.0] == pytest.approx(rows.h[0])  # 5 cm/s: on the bound


def test_merge_constraints_stacks_the_rows_and_passes_none_through():
    a = Constraint(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), np.array([0.1, 0.2]))
    b = Constraint(np.array([[0.0, 0.0, -1.0]]), np.array([-0.05]))
    merged = merge_constraints(a, b)
    np.testing.assert_array_equal(merged.G, np.vstack((a.G, b.G)))
    np.testing.assert_array_equal(merged.h, [0.1, 0.2, -0.05])
    assert merge_constraints(a, None) is a and merge_constraints(None, b) is b
    assert merge_constraints(None, None) is None


# --- the arm's obstacles ---------------------------------------------------------------------


class _LinkPoints:
    """A PointKinematics stub: every point of link "a" moves with columns 0-2 of q̇ (a free
    translation), of link "b" with column 3 along x only."""

    n_joints = 4

    def evaluate(self, q):  # pragma: no cover - not used by arm_obstacle_distances
        raise AssertionError

    def point_jacobian(self, q, link, p_world):
        J = np.zeros((3, 4))
        if link == "a":
            J[:, :3] = np.eye(3)
        else:
            J[0, 3] = 1.0
        return J


def test_arm_obstacle_rows_are_the_direction_times_the_point_jacobian():
    proximity = ArmProximity(
        np.array([0.08, 0.03]),
        ("a", "b"),
        np.array([[0.5, 0.0, 1.0], [0.6, 0.2, 0.9]]),
        np.array([[0.0, 0.6, 0.8], [-1.0, 0.0, 0.0]]),
    )
    rows = arm_obstacle_distances(proximity, _LinkPoints(), np.zeros(4))
    np.testing.assert_array_equal(rows.distance_m, proximity.distance_m)
    np.testing.assert_allclose(rows.J, [[0.0, 0.6, 0.8, 0.0], [0.0, 0.0, 0.0, -1.0]])
    assert rows.pairs == (("a", "obstacle"), ("b", "obstacle"))


def test_merge_distances_stacks_the_rows_and_passes_none_through():
    one = distances([0.02], [[1.0, 0.0, 0.0, 0.0]])
    two = distances([0.03, 0.04], [[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    merged = merge_distances(one, two)
    np.testing.assert_array_equal(merged.distance_m, [0.02, 0.03, 0.04])
    np.testing.assert_array_equal(merged.J, np.vstack([one.J, two.J]))
    assert merged.pairs == one.pairs + two.pairs
    assert merge_distances(None, two) is two and merge_distances(one, None) is one
    assert merge_distances(None, None) is None
