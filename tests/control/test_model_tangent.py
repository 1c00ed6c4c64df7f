"""Tests of pliant.control.model_tangent: the identified model's tangent steers once trusted,
the fallback otherwise (a latch, a fit that disagrees, a path that changes)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control import defaults
from pliant.control.estimator import DirectionEstimatorParams
from pliant.control.identification import ArticulationIdentifierParams, ArticulationType
from pliant.control.model_tangent import (
    ModelTangentDirection,
    ModelTangentDirectionParams,
    model_floats,
    tangent_at,
)
from pliant.errors import ParameterError
from tests.control.test_strategies import angle_deg, perpendicular_basis, random_unit, unit

DT = 1e-3  # [s]
V = 0.05  # hand speed [m/s]
WINDOW_S = 0.5  # [s]


def source(d0: np.ndarray, **changes: float) -> ModelTangentDirection:
    """Gated fallback (in its stall probe) and the identifier without grasp compliance."""
    fallback = defaults.estimator(d0, V, WINDOW_S)
    return ModelTangentDirectionParams(fallback, ArticulationIdentifierParams(), **changes).build()


def circle_path(radius: float, axis: np.ndarray, seed: int, t_s: float):
    """(t, p, v, true tangent) along a circle about ``axis`` through a random centre."""
    rng = np.random.default_rng(seed)
    e1, e2 = perpendicular_basis(axis)
    centre = rng.uniform(-1.0, 1.0, 3)
    for k in range(round(t_s / DT)):
        th = V * k * DT / radius
        tangent = -math.sin(th) * e1 + math.cos(th) * e2
        yield (
            k * DT,
            centre + radius * (math.cos(th) * e1 + math.sin(th) * e2),
            V * tangent,
            tangent,
        )


def start_d0(axis: np.ndarray) -> np.ndarray:
    """A d0 42° off the start tangent of :func:`circle_path` about ``axis``."""
    return unit(perpendicular_basis(axis)[1] + 0.9 * axis)


@settings(max_examples=4, deadline=None)
@given(radius=st.floats(0.25, 1.0), seed=st.integers(0, 2**32 - 1))
def test_on_a_circle_the_model_steers_and_removes_the_sma_lag(radius: float, seed: int) -> None:
    axis = random_unit(np.random.default_rng(seed))
    d0 = start_d0(axis)
    steering_errors, fallback_errors = [], []
    tested = source(d0)
    alone = defaults.estimator(d0, V, WINDOW_S).build()  # the gated estimate on its own
    for t, p, v, tangent in circle_path(radius, axis, seed, 6.0):
        out = tested.step(DT, v, p, np.zeros(3))
        gated = alone.step(DT, v, p, np.zeros(3))
        assert abs(np.linalg.norm(out.direction) - 1.0) < 1e-12
        if t > 3.0:  # well after the identifier's first confident fit
            assert tested.steering
            steering_errors.append(angle_deg(out.direction, tangent))
            fallback_errors.append(angle_deg(gated.direction, tangent))
    lag = math.degrees(V * WINDOW_S / (2 * radius))
    assert max(steering_errors) < 0.05
    assert np.median(fallback_errors) > 0.5 * lag  # what the model removes


def test_a_straight_path_steers_along_the_line() -> None:
    d0 = unit(np.array([1.0, 0.0, -1.0]))
    tested = source(d0)
    u = unit(np.array([1.0, 0.2, 0.0]))
    for k in range(6000):
        out = tested.step(DT, V * u, V * k * DT * u, np.zeros(3))
    assert tested.steering
    assert angle_deg(out.direction, u) < 1e-6


def test_a_latch_keeps_the_fallback_and_it_is_not_trusted() -> None:
    d0 = unit(np.array([1.0, 0.0, -1.0]))
    tested = source(d0)
    for _ in range(3000):  # the hand pressed still against a latch
        out = tested.step(DT, np.zeros(3), np.zeros(3), -10.0 * d0)
    assert not tested.steering and not out.trusted
    np.testing.assert_allclose(out.direction, d0, atol=1e-12)


def test_when_the_path_stops_being_the_model_the_fallback_steers_and_the_record_restarts() -> None:
    radius = 0.4
    axis = np.array([0.0, 0.0, 1.0])
    tested = source(start_d0(axis), restart_after_m=0.02)
    p = v = None
    for _, p, v, _ in circle_path(radius, axis, 3, 6.0):
        tested.step(DT, v, p, np.zeros(3))
    assert tested.steering
    points_before = len(tested.identifier.points)
    straight = unit(v)  # the mechanism goes on straight: not the circle that was fitted
    start = p.copy()
    used_fallback = 0
    for k in range(1, 2000):
        tested.step(DT, V * straight, start + V * k * DT * straight, np.zeros(3))
        used_fallback += not tested.steering
    assert used_fallback > 0  # off the circle: the fallback's direction
    assert len(tested.identifier.points) < points_before  # the record restarted


def test_the_model_tangent_of_a_circle_and_a_line() -> None:
    identifier = ArticulationIdentifierParams().build()
    radius, axis = 0.5, np.array([0.0, 0.0, 1.0])
    for _, p, _, _ in circle_path(radius, axis, 5, 5.0):
        estimate = identifier.step(DT, p)
    model = model_floats(estimate)
    assert model[0] and model[3] == estimate.circle.radius_m  # a revolute: its circle
    assert model[4] >= ArticulationIdentifierParams().min_noise_m
    *tangent, deviation = tangent_at(model, *p.tolist())
    assert deviation < 1e-4 and np.linalg.norm(tangent) == pytest.approx(1.0)
    centre = estimate.circle.centre_m
    assert abs(float(np.dot(tangent, p - centre))) < 1e-9  # across the radius
    outside = p + 0.01 * unit(p - centre)  # 1 cm out
    assert tangent_at(model, *outside.tolist())[3] == pytest.approx(0.01, rel=1e-3)
    assert tangent_at(model, *centre.tolist()) is None  # on the axis
    line = identifier.estimate._replace(type=ArticulationType.PRISMATIC)
    *along, off = tangent_at(model_floats(line), *(p + 0.003 * unit(p - centre)).tolist())
    np.testing.assert_allclose(along, line.line.direction, atol=1e-15)  # a line's direction
    assert off > 0.0


def test_reset_forgets_the_path_and_holds_d0() -> None:
    axis = np.array([0.0, 0.0, 1.0])
    tested = source(start_d0(axis))
    for _, p, v, _ in circle_path(0.4, axis, 2, 6.0):
        tested.step(DT, v, p, np.zeros(3))
    back = unit(np.array([1.0, 0.0, 0.0]))
    tested.reset(back)
    assert len(tested.identifier.points) == 0 and tested.identifier.estimate is None
    out = tested.step(DT, np.zeros(3), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(out.direction, back, atol=1e-12)


def test_without_a_position_or_a_needed_force_the_fallback_steers() -> None:
    fallback = DirectionEstimatorParams.paper(WINDOW_S, (1.0, 0.0, 0.0))
    tested = ModelTangentDirectionParams(
        fallback, ArticulationIdentifierParams(grasp_compliance_m_n=1e-4)
    ).build()
    out = tested.step(DT, np.array([V, 0.0, 0.0]))
    assert not tested.steering and out.direction.shape == (3,)
    tested.step(DT, np.array([V, 0.0, 0.0]), np.zeros(3))  # no force: the model is not fed
    assert len(tested.identifier.points) == 0


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("min_confidence", 0.4),
        ("min_confidence", 1.5),
        ("max_deviation_sigmas", 0.0),
        ("min_deviation_m", -1.0),
        ("max_disagreement_rad", math.pi / 2),
        ("max_disagreement_rad", 0.0),
        ("restart_after_m", 0.0),
    ],
)
def test_bad_parameters_name_the_parameter(name: str, value: float) -> None:
    fallback = defaults.estimator((1.0, 0.0, 0.0), V, WINDOW_S)
    with pytest.raises(ParameterError, match=name):
        ModelTangentDirectionParams(fallback, ArticulationIdentifierParams(), **{name: value})


def test_the_fallback_and_the_identifier_must_be_what_they_say() -> None:
    with pytest.raises(ParameterError, match="fallback"):
        ModelTangentDirectionParams(object(), ArticulationIdentifierParams())
    fallback = defaults.estimator((1.0, 0.0, 0.0), V, WINDOW_S)
    with pytest.raises(ParameterError, match="identifier"):
        ModelTangentDirectionParams(fallback, object())
