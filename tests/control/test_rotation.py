"""Tests of the zero-stiffness rotational follower, eq. (4)."""

import numpy as np
import pytest

from pliant.control.rotation import RotationalFollower, RotationalFollowerParams


def test_steady_angular_velocity_is_moment_over_damping():
    follower = RotationalFollower(
        RotationalFollowerParams(inertia_kg_m2=0.05, damping_nm_s_rad=[1.0, 2.0, 4.0])
    )
    m = np.array([0.5, -0.5, 1.0])
    for _ in range(5000):
        omega = follower.step(1e-3, m)
    np.testing.assert_allclose(omega, m / np.array([1.0, 2.0, 4.0]), rtol=1e-6)


def test_follows_a_stiff_rotational_constraint_to_zero_moment():
    """The mechanism holds the hand at 0.3 rad about z through a stiff torsion spring.

    The follower has no stiffness, so the hand turns until the moment vanishes.
    """
    follower = RotationalFollower(RotationalFollowerParams())
    k_env, target, theta, dt = 50.0, np.array([0.0, 0.0, 0.3]), np.zeros(3), 1e-3
    moments = []
    for _ in range(8000):
        m = k_env * (target - theta)
        omega = follower.step(dt, m)
        theta = theta + dt * omega
        moments.append(np.linalg.norm(m))
    assert moments[0] == pytest.approx(15.0)
    assert moments[-1] < 1e-3
    np.testing.assert_allclose(theta, target, atol=1e-4)


def test_rejects_bad_parameters_and_dt():
    with pytest.raises(ValueError, match="inertia_kg_m2"):
        RotationalFollowerParams(inertia_kg_m2=0.0)
    with pytest.raises(ValueError, match="damping_nm_s_rad"):
        RotationalFollowerParams(damping_nm_s_rad=[1.0, -1.0, 1.0])
    follower = RotationalFollower(
        RotationalFollowerParams(inertia_kg_m2=0.01, damping_nm_s_rad=10.0)
    )
    with pytest.raises(ValueError, match="dt"):
        follower.step(0.01, np.zeros(3))  # dt · D/M = 10 > 2: unstable


def test_advance_on_floats_is_step():
    params = RotationalFollowerParams(inertia_kg_m2=0.05, damping_nm_s_rad=[1.0, 2.0, 4.0])
    array_form, float_form = RotationalFollower(params), RotationalFollower(params)
    for m in np.random.default_rng(0).normal(0.0, 1.0, (50, 3)):
        assert float_form.advance(1e-3, m.tolist()) == tuple(array_form.step(1e-3, m).tolist())


def test_step_takes_lists_and_names_a_wrong_shape():
    from pliant.errors import ParameterError

    a = RotationalFollower(RotationalFollowerParams())
    b = RotationalFollower(RotationalFollowerParams())
    for _ in range(10):
        np.testing.assert_array_equal(
            a.step(1e-3, np.array([0.1, -0.2, 0.3])), b.step(1e-3, [0.1, -0.2, 0.3])
        )
    with pytest.raises(ParameterError, match="m_world"):
        a.step(1e-3, np.zeros(4))
