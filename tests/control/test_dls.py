"""Tests of the damped least-squares solves (``pliant/control/dls.py``) on random Jacobians."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control.dls import Damping, constrained_dls, damped_inverse, weighted_dls

TINY = Damping.of(1e-9, 0.0, 1e-12)  # practically undamped
N = 10


def _random(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (
        rng.normal(size=(6, N)),
        rng.uniform(0.1, 2.0, size=N),
        rng.normal(size=N),
        rng.normal(size=6),
    )


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_undamped_weighted_dls_realises_the_twist_with_the_least_weighted_change(seed):
    J, weight_inv, qdot_0, twist = _random(seed)
    qdot = weighted_dls(J, weight_inv, qdot_0, twist, TINY)
    np.testing.assert_allclose(J @ qdot, twist, atol=1e-8)
    W_inv = np.diag(weight_inv)
    expected = qdot_0 + W_inv @ J.T @ np.linalg.solve(J @ W_inv @ J.T, twist - J @ qdot_0)
    np.testing.assert_allclose(qdot, expected, atol=1e-8)


def test_a_zero_weight_keeps_the_joint_at_its_reference():
    J, weight_inv, qdot_0, twist = _random(1)
    weight_inv[4] = 0.0
    qdot = weighted_dls(J, weight_inv, qdot_0, twist, TINY)
    assert qdot[4] == qdot_0[4]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3))
def test_constrained_dls_meets_the_rows_and_then_the_task(seed, k):
    J, weight_inv, qdot_0, twist = _random(seed)
    rng = np.random.default_rng(seed + 1)
    C, c = rng.normal(size=(k, N)), rng.normal(size=k)
    qdot = constrained_dls(J, weight_inv, qdot_0, twist, C, c, TINY)
    np.testing.assert_allclose(C @ qdot, c, atol=1e-7)
    np.testing.assert_allclose(J @ qdot, twist, atol=1e-6)  # 10 joints: room for both


def test_damping_starts_below_the_threshold_and_grows_as_the_proxy_falls():
    damping = Damping.of(0.01, 0.1, 0.05)
    well = np.diag([1.0] * 6) + damping.damping_eye
    np.testing.assert_allclose(damped_inverse(well.copy(), damping), np.linalg.inv(well))
    near_singular = np.diag([1.0] * 5 + [1e-6]) + damping.damping_eye
    inverse = damped_inverse(near_singular.copy(), damping)
    sigma_sq = 1.0 / np.trace(np.linalg.inv(near_singular))
    extra = 0.1**2 * (1.0 - sigma_sq / 0.05**2)
    assert extra > 0.0
    np.testing.assert_allclose(inverse, np.linalg.inv(near_singular + extra * np.eye(6)))
    assert inverse[5, 5] == pytest.approx(1.0 / (1e-6 + 1e-4 + extra))
