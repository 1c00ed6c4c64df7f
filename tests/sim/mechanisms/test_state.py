"""Tests of pliant.sim.mechanisms.state.

mechanism_state: handle paths are circles about the hinge and lines along the slide.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from pliant.sim.mechanisms import (
    Prismatic,
    Revolute,
)
from tests.sim.mechanisms.helpers import (
    AXES,
    FEW,
    handle_path,
    prismatics,
    revolutes,
)


@pytest.mark.parametrize("case", sorted(AXES))
def test_revolute_handle_path_is_a_circle_about_the_axis(case: str) -> None:
    axis, normal = (np.array(v) for v in AXES[case])
    mech = Revolute(
        hinge_axis=axis,
        hinge_point_m=(0.8, 0.1, 1.2),
        handle_radius_m=0.37,
        opening_range_rad=2.5,
        front_normal=normal,
        leaf_axial_offset_m=0.1,
    )
    hinge = np.array([0.8, 0.1, 1.2])
    for q, state, R in handle_path(mech):
        radial = state.p_world_handle - hinge
        assert radial @ axis == pytest.approx(0.0, abs=1e-9)  # in the plane ⟂ axis
        assert np.linalg.norm(radial) == pytest.approx(0.37, abs=1e-9)
        tangent = np.cross(axis, radial) / 0.37  # the opening direction
        np.testing.assert_allclose(state.t_world_handle, tangent, atol=1e-9)
        assert state.q == pytest.approx(q) and state.arc_length_m == pytest.approx(0.37 * q)
        np.testing.assert_allclose(R[:, 2], np.sign(axis[2] + 1e-12) * axis, atol=1e-9)
        np.testing.assert_allclose(R[:, 0], -tangent, atol=1e-9)  # x stays normal to the leaf
    _, closed, R0 = next(handle_path(mech, 1))
    np.testing.assert_allclose(closed.t_world_handle, normal, atol=1e-9)  # opens outward
    np.testing.assert_allclose(R0[:, 0], -normal, atol=1e-9)  # x into the device front
    np.testing.assert_allclose(np.cross(R0[:, 2], R0[:, 0]), R0[:, 1], atol=1e-9)


@FEW
@given(mech=revolutes())
def test_random_revolute_handle_path_is_a_circle(mech: Revolute) -> None:
    for _, state, _ in handle_path(mech, 5):
        radial = state.p_world_handle - mech.hinge_point_m
        assert radial @ mech.hinge_axis == pytest.approx(0.0, abs=1e-9)
        assert np.linalg.norm(radial) == pytest.approx(mech.handle_radius_m, abs=1e-9)


@FEW
@given(mech=prismatics())
def test_prismatic_handle_path_is_a_line_along_the_axis(mech: Prismatic) -> None:
    for q, state, R in handle_path(mech, 5):
        expected = mech.handle_position_m + q * mech.axis
        np.testing.assert_allclose(state.p_world_handle, expected, atol=1e-9)
        np.testing.assert_allclose(state.t_world_handle, mech.axis, atol=1e-9)
        assert state.arc_length_m == pytest.approx(q)
        np.testing.assert_allclose(R[:, 0], -mech.axis, atol=1e-9)
        np.testing.assert_allclose(R[:, 2], mech.handle_bar_axis, atol=1e-9)
