"""Tests of pliant.control.articulation: a circle or a line fitted to a path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control.articulation import Circle, Line, fit_path


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = float(a @ b) / float(np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def test_fit_path_circle_line_and_orientation() -> None:
    th = np.linspace(0.0, 0.3, 20)
    arc = np.column_stack((np.cos(th), np.sin(th), np.full_like(th, 2.0)))  # radius 1, axis z
    circle = fit_path(arc, 3.0)
    assert isinstance(circle, Circle)
    np.testing.assert_allclose(circle.centre, [0.0, 0.0, 2.0], atol=1e-9)
    np.testing.assert_allclose(circle.axis, [0.0, 0.0, 1.0], atol=1e-9)  # counter-clockwise
    reversed_circle = fit_path(arc[::-1], 3.0)
    assert isinstance(reversed_circle, Circle)
    np.testing.assert_allclose(reversed_circle.axis, [0.0, 0.0, -1.0], atol=1e-9)
    too_big = fit_path(arc, 0.5)  # radius above max_radius_m: a line along the chord
    assert isinstance(too_big, Line)
    assert angle_deg(too_big.direction, arc[-1] - arc[0]) < 1.0
    line = fit_path(np.outer(np.arange(10.0), [0.0, -0.6, 0.8]), 3.0)
    assert isinstance(line, Line)
    np.testing.assert_allclose(line.direction, [0.0, -0.6, 0.8], atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    radius=st.floats(0.2, 2.0),
    arc_rad=st.floats(0.1, 1.0),
    centre=st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array),
    tilt=st.floats(-1.0, 1.0),
)
def test_a_circle_is_recovered_in_any_plane(radius, arc_rad, centre, tilt) -> None:
    """Points on a circle of any centre and plane: the fit returns that centre and radius,
    its axis is the plane's normal oriented along the motion."""
    axis = np.array([0.0, math.sin(tilt), math.cos(tilt)])
    u = np.array([1.0, 0.0, 0.0])
    w = np.cross(axis, u)
    th = np.linspace(0.0, arc_rad, 25)
    points = centre + radius * (np.outer(np.cos(th), u) + np.outer(np.sin(th), w))
    model = fit_path(points, 3.0)
    assert isinstance(model, Circle)
    np.testing.assert_allclose(model.centre, centre, atol=1e-7)
    assert model.radius_m == pytest.approx(radius, rel=1e-7)
    np.testing.assert_allclose(model.axis, axis, atol=1e-7)
