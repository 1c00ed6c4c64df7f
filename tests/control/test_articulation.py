"""Tests of pliant.control.articulation: a circle or a line fitted to a path (fit_path, EPC), and
both fitted with their uncertainty and weighed against each other (fit_models)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control.articulation import (
    Circle,
    Line,
    _log_curvature_evidence,
    fit_models,
    fit_path,
    log_i0e,
)
from pliant.errors import ParameterError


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


# --------------------------------------------------------------- fit_models: fits and evidence

MIN_NOISE_M = 3e-4
RADII = (0.1, 2.5)  # the revolute prior's radius range [m]


def _frame(tilt: float, turn: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An orthonormal (u, w, axis): the axis tilted from z by ``tilt`` towards a direction
    turned ``turn`` about z."""
    axis = np.array(
        [math.sin(tilt) * math.cos(turn), math.sin(tilt) * math.sin(turn), math.cos(tilt)]
    )
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u), axis


def noisy_arc(
    rng: np.random.Generator,
    radius: float,
    arc_rad: float,
    n: int,
    noise_m: float,
    centre: np.ndarray,
    frame: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> np.ndarray:
    """``n`` points on an arc of ``arc_rad`` of the circle (centre, radius, frame's axis),
    counter-clockwise about the axis, with isotropic Gaussian noise of ``noise_m`` [m]."""
    u, w, _ = frame
    th = np.linspace(0.0, arc_rad, n)
    points = centre + radius * (np.outer(np.cos(th), u) + np.outer(np.sin(th), w))
    return points + rng.normal(0.0, noise_m, points.shape)


def noisy_line(
    rng: np.random.Generator, length_m: float, n: int, noise_m: float, direction: np.ndarray
) -> np.ndarray:
    points = np.outer(np.linspace(0.0, length_m, n), direction) + np.array([0.7, -0.1, 0.9])
    return points + rng.normal(0.0, noise_m, points.shape)


def revolute_probability(log_b: float) -> float:
    return 1.0 / (1.0 + math.exp(-max(-700.0, min(700.0, log_b))))


def lines_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(min(1.0, abs(float(a @ b)))))


@settings(max_examples=60, deadline=None)
@given(
    radius=st.floats(0.15, 1.5),
    arc_rad=st.floats(0.35, 1.6),
    n=st.integers(20, 64),
    noise_m=st.floats(1e-4, 1e-3),
    tilt=st.floats(0.0, math.pi),
    turn=st.floats(0.0, 2.0 * math.pi),
    seed=st.integers(0, 2**16),
)
def test_a_noisy_arc_gives_its_circle_and_is_revolute(
    radius, arc_rad, n, noise_m, tilt, turn, seed
):
    """Arcs of 20–90° of doors of 0.15–1.5 m in any plane, noise up to 1 mm: the radius, the
    axis and the centre within 4 of their standard deviations; revolute beyond doubt."""
    rng = np.random.default_rng(seed)
    frame = _frame(tilt, turn)
    centre = np.array([0.8, -0.2, 1.0])
    models = fit_models(
        noisy_arc(rng, radius, arc_rad, n, noise_m, centre, frame), MIN_NOISE_M, *RADII
    )
    circle = models.circle
    assert circle is not None
    assert abs(circle.radius_m - radius) < 4.0 * circle.radius_std_m + 1e-4
    axis_error = math.acos(min(1.0, float(circle.axis @ frame[2])))  # oriented: counter-clockwise
    assert axis_error < 4.0 * circle.axis_std_rad + 1e-4
    assert np.linalg.norm(circle.centre_m - centre) < 4.0 * circle.centre_std_m + 1e-4
    assert revolute_probability(models.log_bayes_factor) > 0.99


@settings(max_examples=60, deadline=None)
@given(
    length_m=st.floats(0.25, 0.6),
    n=st.integers(20, 64),
    noise_m=st.floats(1e-4, 1e-3),
    tilt=st.floats(0.0, math.pi),
    turn=st.floats(0.0, 2.0 * math.pi),
    seed=st.integers(0, 2**16),
)
def test_a_noisy_line_gives_its_direction_and_is_prismatic(length_m, n, noise_m, tilt, turn, seed):
    """Drawers of 25–60 cm travel in any direction, noise up to 1 mm: the direction within
    1.5° and 4 σ; prismatic beyond doubt (the path is long enough to exclude the largest
    door's curvature, 1 / 2.5 m, by far)."""
    rng = np.random.default_rng(seed)
    direction = _frame(tilt, turn)[2]
    models = fit_models(noisy_line(rng, length_m, n, noise_m, direction), MIN_NOISE_M, *RADII)
    error = math.acos(min(1.0, float(models.line.direction @ direction)))  # oriented
    assert math.degrees(error) < 1.5
    assert error < 4.0 * models.line.direction_std_rad
    assert revolute_probability(models.log_bayes_factor) < 0.05


@pytest.mark.parametrize(("radius", "arc_deg"), [(0.25, 80.0), (0.4, 80.0), (0.9, 80.0)])
def test_a_door_opened_with_1_mm_noise_is_found_within_millimetres(radius, arc_deg):
    """A door as the benchmark has them, opened to 80°, its handle's path at 5 mm spacing with
    1 mm noise: the radius within 5 mm and the axis within 1.5° (fixed seed)."""
    rng = np.random.default_rng(11)
    n = int(radius * math.radians(arc_deg) / 0.005)
    frame = _frame(0.2, 0.5)
    arc = noisy_arc(rng, radius, math.radians(arc_deg), n, 1e-3, np.zeros(3), frame)
    circle = fit_models(arc, MIN_NOISE_M, *RADII).circle
    assert abs(circle.radius_m - radius) < 0.005
    assert math.degrees(math.acos(float(circle.axis @ frame[2]))) < 1.5


def test_the_standard_deviations_are_those_of_the_errors():
    """Over 400 noisy arcs (fixed seed), the radius and axis errors divided by their stated
    standard deviations have an RMS near 1: the uncertainties are neither hopeful nor
    timid (for noise above the floor)."""
    rng = np.random.default_rng(7)
    frame = _frame(0.3, 1.0)
    z_radius, z_axis, z_direction = [], [], []
    for _ in range(400):
        circle = fit_models(
            noisy_arc(rng, 0.4, 0.6, 30, 1e-3, np.zeros(3), frame), MIN_NOISE_M, *RADII
        ).circle
        z_radius.append((circle.radius_m - 0.4) / circle.radius_std_m)
        # two components: the RMS angle of a 2-D error is √2 per-component σ
        z_axis.append(math.acos(min(1.0, float(circle.axis @ frame[2]))) / circle.axis_std_rad)
        line = fit_models(noisy_line(rng, 0.3, 30, 1e-3, frame[2]), MIN_NOISE_M, *RADII).line
        z_direction.append(
            math.acos(min(1.0, float(line.direction @ frame[2]))) / line.direction_std_rad
        )
    for z in (z_radius, z_axis, z_direction):
        assert 0.8 < math.sqrt(np.mean(np.square(z))) < 1.25


@pytest.mark.parametrize("shape", ["arc", "line"])
def test_a_path_too_short_to_show_curvature_is_undecided(shape):
    """1.5 cm of a 0.5 m door or of a drawer, 1 mm noise: neither type is favoured (the Occam
    factor of the curvature cancels its fit), where BIC would call it a line."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        if shape == "arc":
            points = noisy_arc(rng, 0.5, 0.03, 8, 1e-3, np.zeros(3), _frame(0.0, 0.0))
        else:
            points = noisy_line(rng, 0.015, 8, 1e-3, np.array([-1.0, 0.0, 0.0]))
        probability = revolute_probability(fit_models(points, MIN_NOISE_M, *RADII).log_bayes_factor)
        assert 0.25 < probability < 0.75


def test_a_drawer_that_bends_by_a_millimetre_is_prismatic():
    """A 40 cm path with a 1 mm sagitta (a 20 m circle, far beyond any hinged furniture's) and
    little noise: the circle fits far better than the line, yet the prior makes it a slide,
    and the evidence grows as the bend gets to a door's."""
    th = np.linspace(-0.01, 0.01, 40)
    bent = np.column_stack((20.0 * np.sin(th), 20.0 * (1.0 - np.cos(th)), np.zeros_like(th)))
    models = fit_models(bent, 1e-4, *RADII)
    assert models.circle is not None and models.circle.radius_m == pytest.approx(20.0, rel=1e-3)
    assert models.log_bayes_factor < -50.0
    door = np.column_stack(
        (0.5 * np.sin(10 * th), 0.5 * (1.0 - np.cos(10 * th)), np.zeros_like(th))
    )
    assert fit_models(door, 1e-4, *RADII).log_bayes_factor > 50.0


def test_collinear_points_have_no_circle():
    line = np.outer(np.arange(10.0) * 0.01, [0.0, -0.6, 0.8])
    models = fit_models(line, MIN_NOISE_M, *RADII)
    assert models.circle is None
    assert models.curvature_m_inv == pytest.approx(0.0, abs=1e-9)
    assert models.log_bayes_factor < 0.0
    np.testing.assert_allclose(models.line.direction, [0.0, -0.6, 0.8], atol=1e-12)
    assert models.line.noise_m == MIN_NOISE_M  # exact points: the floor


def test_axis_and_direction_follow_the_newest_motion():
    rng = np.random.default_rng(0)
    arc = noisy_arc(rng, 0.4, 0.8, 20, 1e-4, np.zeros(3), _frame(0.0, 0.0))
    forward, backward = (
        fit_models(arc, MIN_NOISE_M, *RADII),
        fit_models(arc[::-1], MIN_NOISE_M, *RADII),
    )
    np.testing.assert_allclose(forward.circle.axis, [0.0, 0.0, 1.0], atol=1e-2)
    np.testing.assert_allclose(backward.circle.axis, -forward.circle.axis, atol=1e-12)
    np.testing.assert_allclose(backward.line.direction, -forward.line.direction, atol=1e-12)
    # back over the last two points: the newest motion is what counts
    retraced = np.vstack((arc, arc[-2::-1][:3]))
    np.testing.assert_allclose(
        fit_models(retraced, MIN_NOISE_M, *RADII).circle.axis, backward.circle.axis, atol=1e-2
    )


def test_log_i0e_matches_numpy():
    x = np.concatenate((np.linspace(0.0, 10.0, 101), np.geomspace(10.0, 700.0, 50)))
    expected = np.log(np.i0(x)) - x
    np.testing.assert_allclose(log_i0e(x), expected, atol=3e-7)
    big = np.array([1e3, 1e6, 1e12])
    asymptotic = -0.5 * np.log(2.0 * math.pi * big) + np.log1p(1 / (8 * big) + 9 / (128 * big**2))
    np.testing.assert_allclose(log_i0e(big), asymptotic, atol=3e-7)


def test_curvature_evidence_in_its_limits():
    """Far too uncertain a curvature: the prior average of a flat likelihood, 0. A sharp one
    inside the prior range: the Laplace value 2 ln(σ_κ / κ̂) − ln ln(high / low) (the
    posterior's area 2π σ_κ² over the prior's density at κ̂). Outside: far below both."""
    low, high = 0.4, 10.0
    assert _log_curvature_evidence(0.0, 1e6, low, high) == pytest.approx(0.0, abs=1e-6)
    sharp = 2.0 * math.log(1e-3 / 2.0) - math.log(math.log(high / low))
    assert _log_curvature_evidence(2.0, 1e-3, low, high) == pytest.approx(sharp, abs=1e-3)
    assert _log_curvature_evidence(0.05, 1e-3, low, high) < -1e4


@pytest.mark.parametrize(
    "points",
    [np.zeros((3, 3)), np.zeros((6, 2)), np.zeros(12), np.full((6, 3), np.nan)],
    ids=["three points", "2-D", "flat", "NaN"],
)
def test_fit_models_refuses_what_it_cannot_fit(points):
    with pytest.raises(ParameterError, match="points"):
        fit_models(points, MIN_NOISE_M, *RADII)
