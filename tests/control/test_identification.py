"""Tests of pliant.control.identification: the online articulation identifier.

Paths are fed tick by tick at 1 kHz, as the controller's hand positions would be: the record
stays bounded, the estimate recovers the geometry of noisy arcs and lines, its type confidence
is high on clear cases and near 0.5 on too little motion, and the grasp's compliance is taken
out of the path with the force.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control.identification import (
    ArticulationIdentifier,
    ArticulationIdentifierParams,
    ArticulationType,
)
from pliant.errors import ParameterError

DT = 1e-3


def door_path(radius: float, angle_rad: float, speed_m_s: float, axis_tilt: float = 0.0):
    """Handle positions (n, 3) of a door of ``radius`` about an axis tilted ``axis_tilt``
    from z (about x), opened by ``angle_rad`` at ``speed_m_s``, one per tick, and the axis."""
    axis = np.array([0.0, -math.sin(axis_tilt), math.cos(axis_tilt)])
    u = np.array([1.0, 0.0, 0.0])
    w = np.cross(axis, u)
    ticks = round(radius * angle_rad / speed_m_s / DT)
    th = np.linspace(0.0, angle_rad, ticks)
    centre = np.array([0.8, -0.2, 1.0])
    return centre + radius * (np.outer(np.cos(th), u) + np.outer(np.sin(th), w)), axis


def drawer_path(length_m: float, speed_m_s: float, direction=(-1.0, 0.1, 0.0)):
    d = np.array(direction) / np.linalg.norm(direction)
    ticks = round(length_m / speed_m_s / DT)
    return np.outer(np.linspace(0.0, length_m, ticks), d) + np.array([0.75, 0.0, 0.8]), d


def feed(identifier: ArticulationIdentifier, path: np.ndarray, noise_m: float, seed: int = 0):
    """Every position of ``path`` with i.i.d. noise of ``noise_m`` [m]; the last estimate."""
    noisy = path + np.random.default_rng(seed).normal(0.0, noise_m, path.shape)
    estimate = None
    for p in noisy:
        estimate = identifier.step(DT, p)
    return estimate


# ------------------------------------------------------------------------------ parameters


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"point_spacing_m": 0.0}, "point_spacing_m"),
        ({"point_spacing_m": math.inf}, "point_spacing_m"),
        ({"min_points": 3}, "min_points"),
        ({"min_points": 6.5}, "min_points"),
        ({"capacity": 11}, "capacity"),  # < 2 min_points
        ({"capacity": True}, "capacity"),
        ({"min_noise_m": 0.0}, "min_noise_m"),
        ({"min_radius_m": -0.1}, "min_radius_m"),
        ({"max_radius_m": 0.05}, "max_radius_m"),  # not above min_radius_m
        ({"max_radius_m": math.inf}, "max_radius_m"),
        ({"prior_revolute": 0.0}, "prior_revolute"),
        ({"prior_revolute": 1.0}, "prior_revolute"),
        ({"prior_revolute": math.nan}, "prior_revolute"),
        ({"grasp_compliance_m_n": -1e-4}, "grasp_compliance_m_n"),
    ],
)
def test_each_parameter_is_checked_by_name(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        ArticulationIdentifierParams(**kwargs)


def test_defaults_are_valid_and_build_an_identifier():
    params = ArticulationIdentifierParams()
    identifier = params.build()
    assert isinstance(identifier, ArticulationIdentifier) and identifier.params is params
    assert identifier.estimate is None and identifier.fits == 0
    assert identifier.points.shape == (0, 3)


# ------------------------------------------------------------------------------ the record


def test_the_record_stays_bounded_and_spans_the_whole_path():
    """3 m of line at 5 cm/s (60 000 ticks): never more than ``capacity`` points, the spacing
    doubling each time the record fills, the points still spanning the path from its start."""
    params = ArticulationIdentifierParams(capacity=16, min_points=6)
    identifier = params.build()
    path, _ = drawer_path(3.0, 0.05)
    largest = 0
    for p in path:
        identifier.step(DT, p)
        largest = max(largest, len(identifier.points))
    assert largest <= 16
    points = identifier.points
    assert np.linalg.norm(points[0] - path[0]) < 0.01  # the oldest point is the first piece's
    spacing = identifier.estimate.point_spacing_m
    assert np.linalg.norm(points[-1] - path[-1]) < spacing  # the newest, a piece behind
    assert 3.0 - spacing - 0.01 < identifier.estimate.path_length_m <= 3.0
    assert spacing == params.point_spacing_m * 2 ** round(math.log2(spacing / 0.005))
    assert spacing > 0.1  # doubled five times or more
    assert identifier.fits > 16


def test_a_point_is_the_time_weighted_mean_of_its_piece():
    """Positions held for uneven dt: the point is Σ p dt / Σ dt, not the plain mean."""
    identifier = ArticulationIdentifierParams(point_spacing_m=0.01).build()
    identifier.step(0.001, [0.0, 0.0, 0.0])  # the anchor
    identifier.step(0.003, [0.004, 0.0, 0.0])
    identifier.step(0.001, [0.011, 0.0, 0.0])  # 1.1 cm from the anchor: the piece ends
    (point,) = identifier.points
    np.testing.assert_allclose(point, [(0.003 * 0.004 + 0.001 * 0.011) / 0.005, 0.0, 0.0])


def test_no_estimate_before_min_points_and_one_refit_per_point_after():
    identifier = ArticulationIdentifierParams(min_points=6).build()
    path, _ = drawer_path(0.2, 0.05)
    for p in path:
        estimate = identifier.step(DT, p)
        n = len(identifier.points)
        assert (estimate is None) == (n < 6)
        assert identifier.fits == max(0, n - 5)
    identifier.reset()
    assert identifier.estimate is None and identifier.fits == 0 and len(identifier.points) == 0


@pytest.mark.parametrize(
    ("dt", "p", "message"),
    [
        (0.0, [0.0, 0.0, 0.0], "dt"),
        (-1e-3, [0.0, 0.0, 0.0], "dt"),
        (math.nan, [0.0, 0.0, 0.0], "dt"),
        (True, [0.0, 0.0, 0.0], "dt"),
        (1e-3, [0.0, 0.0], "p_world_hand"),
        (1e-3, [0.0, math.nan, 0.0], "p_world_hand"),
        (1e-3, "here", "p_world_hand"),
    ],
)
def test_a_bad_input_raises_and_changes_nothing(dt, p, message):
    identifier = ArticulationIdentifierParams().build()
    path, _ = drawer_path(0.1, 0.05)
    for q in path:
        identifier.step(DT, q)
    before = identifier.points.copy(), identifier.estimate, identifier.fits
    with pytest.raises(ParameterError, match=message):
        identifier.step(dt, p)
    np.testing.assert_array_equal(identifier.points, before[0])
    assert identifier.estimate is before[1] and identifier.fits == before[2]
    # and the next good ticks continue as if nothing had come
    reference = ArticulationIdentifierParams().build()
    more, _ = drawer_path(0.2, 0.05)
    for q in (*path, *more[len(path) :]):
        reference.step(DT, q)
    for q in more[len(path) :]:
        identifier.step(DT, q)
    np.testing.assert_array_equal(identifier.points, reference.points)
    assert identifier.estimate.log_bayes_factor == reference.estimate.log_bayes_factor


# -------------------------------------------------------------------------- identification


@settings(max_examples=25, deadline=None)
@given(
    radius=st.floats(0.25, 0.9),
    angle_deg=st.floats(40.0, 90.0),
    speed=st.floats(0.01, 0.05),
    tilt=st.floats(-math.pi / 2, math.pi / 2),
    noise=st.floats(0.0, 1e-3),
    seed=st.integers(0, 100),
)
def test_a_noisy_door_is_revolute_with_its_axis_and_radius(
    radius, angle_deg, speed, tilt, noise, seed
):
    """Doors of the benchmark's radii opened 40–90° at 1–5 cm/s about any axis through the
    horizontal, 0–1 mm noise per tick: revolute with confidence > 0.99, the axis within 1°
    and the radius within 5 mm, each within 4 of its standard deviations."""
    path, axis = door_path(radius, math.radians(angle_deg), speed, tilt)
    estimate = feed(ArticulationIdentifierParams().build(), path, noise, seed)
    assert estimate.type is ArticulationType.REVOLUTE
    assert estimate.type_confidence > 0.99
    circle = estimate.circle
    axis_error = math.acos(min(1.0, float(circle.axis @ axis)))  # oriented: the opening sense
    assert math.degrees(axis_error) < 1.0 and axis_error < 4.0 * circle.axis_std_rad
    assert abs(circle.radius_m - radius) < min(0.005, 4.0 * circle.radius_std_m)


@settings(max_examples=25, deadline=None)
@given(
    length=st.floats(0.15, 0.55),
    speed=st.floats(0.01, 0.05),
    direction=st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.3),
    noise=st.floats(0.0, 1e-3),
    seed=st.integers(0, 100),
)
def test_a_noisy_drawer_is_prismatic_with_its_direction(length, speed, direction, noise, seed):
    """Drawers of 15–55 cm in any direction: prismatic with confidence > 0.95, the direction
    within 0.5° and 4 σ."""
    path, d = drawer_path(length, speed, direction)
    estimate = feed(ArticulationIdentifierParams().build(), path, noise, seed)
    assert estimate.type is ArticulationType.PRISMATIC
    assert estimate.type_confidence > 0.95
    error = math.acos(min(1.0, float(estimate.line.direction @ d)))
    assert math.degrees(error) < 0.5 and error < 4.0 * estimate.line.direction_std_rad


@pytest.mark.parametrize("kind", ["door", "drawer"])
def test_tiny_motion_is_not_confidently_anything(kind):
    """3.5 cm of a 0.5 m door (4°) or of a drawer, 0.5 mm noise per tick: the first estimates
    say neither with more than 80 % (the confidence is earned by motion, not by the prior)."""
    for seed in range(5):
        if kind == "door":
            path, _ = door_path(0.5, 0.07, 0.03)
        else:
            path, _ = drawer_path(0.035, 0.03)
        estimate = feed(ArticulationIdentifierParams().build(), path, 5e-4, seed)
        assert estimate is not None
        assert estimate.type_confidence < 0.8


def test_confidence_grows_with_the_opening():
    """A 0.4 m door: undecided after 3°, revolute beyond doubt after 20° (the issue's
    criterion), and no refit in between swings to a confident prismatic."""
    path, _ = door_path(0.4, math.radians(20.0), 0.03)
    identifier = ArticulationIdentifierParams().build()
    noisy = path + np.random.default_rng(1).normal(0.0, 3e-4, path.shape)
    revolute = []
    for p in noisy:
        estimate = identifier.step(DT, p)
        if estimate is not None and (not revolute or revolute[-1][1] is not estimate):
            revolute.append((estimate.revolute_probability, estimate))
    probabilities = [p for p, _ in revolute]
    assert probabilities[0] < 0.8
    assert probabilities[-1] > 0.999
    assert min(probabilities) > 0.2


def test_the_grasp_compliance_is_taken_out_with_the_force():
    """A hand that a varying force (a latch breaking away, then the drawer's friction) holds
    off a drawer's handle through a 10⁴ N/m grasp: with the compliance the identifier sees the
    handle's path itself (the same points as fed the handle), without it a bent one."""
    handle, _ = drawer_path(0.3, 0.03, (-1.0, 0.0, 0.0))
    t = np.arange(len(handle)) * DT
    force = np.zeros_like(handle)  # on the hand: towards the handle, down as d0 pushed
    force[:, 2] = 25.0 * np.exp(-t / 2.0)
    force[:, 0] = 5.0
    hand = handle - 1e-4 * force
    corrected = ArticulationIdentifierParams(grasp_compliance_m_n=1e-4).build()
    plain = ArticulationIdentifierParams().build()
    exact = ArticulationIdentifierParams().build()
    for p_hand, f, p_handle in zip(hand, force, handle, strict=True):
        corrected.step(DT, p_hand, f)
        plain.step(DT, p_hand)
        exact.step(DT, p_handle)
    np.testing.assert_allclose(corrected.points, exact.points, atol=1e-12)
    assert corrected.estimate.type is ArticulationType.PRISMATIC
    bent = plain.estimate
    assert bent.log_bayes_factor > corrected.estimate.log_bayes_factor + 10.0
    with pytest.raises(ParameterError, match="f_world"):
        corrected.step(DT, hand[-1])
    with pytest.raises(ParameterError, match="f_world"):
        corrected.step(DT, hand[-1], [0.0, math.inf, 0.0])


def test_the_handle_of_the_last_step_is_the_corrected_hand() -> None:
    identifier = ArticulationIdentifierParams(grasp_compliance_m_n=1e-3).build()
    assert identifier.handle_m is None
    p, f = np.array([0.5, -0.2, 0.9]), np.array([10.0, 0.0, -4.0])
    identifier.step(1e-3, p, f)
    np.testing.assert_array_equal(identifier.handle_m, p + 1e-3 * f)
    identifier.reset()
    assert identifier.handle_m is None
