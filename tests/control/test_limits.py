"""Tests of the self-collision velocity damper (``pliant/control/limits.py``) on hand-made pairs."""

import dataclasses
import math

import numpy as np
import pytest

from pliant.control.kinematics import Distances
from pliant.control.limits import (
    CollisionAvoidanceLimit,
    CollisionAvoidanceParams,
    Constraint,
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
