"""Tests of pliant.control.strategies: the fixed, path-fit and force-adaptive direction sources."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control.articulation import Circle, Line
from pliant.control.estimator import DirectionEstimate, MovingAverage, MovingAverageParams
from pliant.control.operator import MechanismOperator, OperatorParams
from pliant.control.strategies import (
    FixedDirection,
    FixedDirectionParams,
    ForceAdaptiveDirectionParams,
    PathFitDirection,
    PathFitDirectionParams,
)
from pliant.errors import ParameterError

DT = 1e-3  # [s]
WINDOW_S = 0.5  # [s]

finite = st.floats(-1.0, 1.0, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = float(a @ b) / float(np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def random_unit(rng: np.random.Generator) -> np.ndarray:
    return unit(rng.normal(size=3))


def perpendicular_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``axis`` (unit) to a right-handed orthonormal basis."""
    e1 = unit(np.cross(axis, np.eye(3)[int(np.argmin(np.abs(axis)))]))
    return e1, np.cross(axis, e1)


ALL_PARAMS = (
    lambda d0: FixedDirectionParams(WINDOW_S, d0),
    lambda d0: PathFitDirectionParams(WINDOW_S, d0),
    lambda d0: ForceAdaptiveDirectionParams(WINDOW_S, d0),
)


# --- every source --------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    which=st.sampled_from(range(len(ALL_PARAMS))),
    d0=vec3.filter(lambda v: np.linalg.norm(v) > 1e-3),
    steps=st.lists(
        st.tuples(
            st.sampled_from([1e-3, 2e-3, 5e-3]),
            vec3.map(lambda v: 0.1 * v),  # velocity [m/s]
            vec3.map(lambda v: 0.05 * v),  # position increment [m]: fits on random points
            vec3.map(lambda v: 100.0 * v),  # force [N]
        ),
        min_size=1,
        max_size=200,
    ),
)
def test_direction_is_unit_and_v_filtered_is_the_velocity_sma(
    which: int, d0: np.ndarray, steps: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]
) -> None:
    source = ALL_PARAMS[which](d0).build()
    reference = MovingAverage(MovingAverageParams(WINDOW_S))
    p = np.zeros(3)
    for dt, v, dp, f in steps:
        p = p + dp
        out = source.step(dt, v, p, f)
        assert isinstance(out, DirectionEstimate)
        assert out.direction.shape == (3,)
        assert math.isclose(float(np.linalg.norm(out.direction)), 1.0, abs_tol=1e-12)
        np.testing.assert_allclose(out.v_filtered, reference.step(dt, v), rtol=0, atol=1e-15)


@pytest.mark.parametrize("make", ALL_PARAMS)
def test_reset_returns_to_d0_and_empties_the_sma(make) -> None:
    d0 = np.array([0.0, 1.0, 1.0])
    source = make(d0).build()
    for k in range(3000):  # a circle pressed by a force: the estimating sources move off d0
        th = 0.1 * k * DT
        p = 0.3 * np.array([math.cos(th), math.sin(th), 0.0])
        source.step(DT, np.array([0.0, 0.03, 0.0]), p, np.array([0.0, 0.0, -5.0]))
    source.reset()
    out = source.step(DT, np.array([0.01, 0.0, 0.0]), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(out.direction, unit(d0), atol=1e-15)
    np.testing.assert_allclose(out.v_filtered, [0.01, 0.0, 0.0])
    assert not out.trusted


@pytest.mark.parametrize("make", ALL_PARAMS)
def test_every_source_drives_the_mechanism_operator(make) -> None:
    d0 = np.array([-1.0, 0.0, -1.0])
    op = MechanismOperator(OperatorParams(v_d_m_s=0.03, estimator=make(d0)))
    p = np.array([0.8, 0.0, 0.75])
    for k in range(300):
        wrench = np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]) if k > 100 else np.zeros(6)
        v = np.array([-0.03, 0.0, 0.0])
        p = p + DT * v
        out = op.step(DT, wrench, np.eye(3), v, p)
        assert np.all(np.isfinite(out.twist))
        assert math.isclose(float(np.linalg.norm(out.direction)), 1.0, abs_tol=1e-12)
    np.testing.assert_allclose(out.v_filtered, [-0.03, 0.0, 0.0], atol=1e-15)


def test_dt_must_be_positive() -> None:
    for make in ALL_PARAMS:
        source = make(np.array([1.0, 0.0, 0.0])).build()
        with pytest.raises(ParameterError, match="dt"):
            source.step(0.0, np.zeros(3), np.zeros(3), np.zeros(3))


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: FixedDirectionParams(0.0, (1, 0, 0)), "window_s"),
        (lambda: FixedDirectionParams(0.5, (0, 0, 0)), "d0"),
        (lambda: FixedDirectionParams(0.5, (1, 0)), "d0"),
        (lambda: FixedDirectionParams(0.5, (1, 0, 0), nominal_dt_s=-1.0), "nominal_dt_s"),
        (lambda: PathFitDirectionParams(-1.0, (1, 0, 0)), "window_s"),
        (lambda: PathFitDirectionParams(0.5, (0, 0, 0)), "d0"),
        (lambda: PathFitDirectionParams(0.5, (1, 0, 0), point_spacing_m=0.0), "point_spacing_m"),
        (lambda: PathFitDirectionParams(0.5, (1, 0, 0), history_m=0.01), "history_m"),
        (lambda: PathFitDirectionParams(0.5, (1, 0, 0), history_m=math.inf), "history_m"),
        (lambda: PathFitDirectionParams(0.5, (1, 0, 0), min_points=2), "min_points"),
        (lambda: PathFitDirectionParams(0.5, (1, 0, 0), min_points=6.5), "min_points"),
        (lambda: PathFitDirectionParams(0.5, (1, 0, 0), max_radius_m=0.0), "max_radius_m"),
        (lambda: ForceAdaptiveDirectionParams(math.nan, (1, 0, 0)), "window_s"),
        (lambda: ForceAdaptiveDirectionParams(0.5, (0, 0, 0)), "d0"),
        (lambda: ForceAdaptiveDirectionParams(0.5, (1, 0, 0), gain_rad_s_n=0.0), "gain_rad_s_n"),
        (
            lambda: ForceAdaptiveDirectionParams(0.5, (1, 0, 0), force_deadband_n=-0.1),
            "force_deadband_n",
        ),
        (
            lambda: ForceAdaptiveDirectionParams(0.5, (1, 0, 0), min_speed_m_s=0.0),
            "min_speed_m_s",
        ),
    ],
)
def test_bad_parameters_name_the_parameter(make, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        make()


# --- fixed ---------------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(d0=vec3.filter(lambda v: np.linalg.norm(v) > 1e-3), v=vec3, f=vec3)
def test_fixed_is_always_d0_and_never_trusted(d0: np.ndarray, v: np.ndarray, f: np.ndarray) -> None:
    source = FixedDirectionParams(WINDOW_S, d0).build()
    assert isinstance(source, FixedDirection)
    for _ in range(50):
        out = source.step(DT, v, None, 100.0 * f)
        np.testing.assert_allclose(out.direction, unit(d0), rtol=0, atol=1e-15)
        assert not out.trusted


# --- path fit ------------------------------------------------------------------------------


def run_circle(
    radius: float, axis: np.ndarray, noise_m: float, seed: int, v: float = 0.03, t_s: float = 5.0
) -> tuple[list[float], PathFitDirection]:
    """Hand on a circle about ``axis``; direction errors [deg] vs the true tangent once trusted."""
    rng = np.random.default_rng(seed)
    e1, e2 = perpendicular_basis(axis)
    centre = rng.uniform(-1.0, 1.0, 3)
    d0 = unit(e2 + 0.9 * axis)  # the tangent at the start is e2: d0 is 42° off it
    source = PathFitDirectionParams(WINDOW_S, d0).build()
    errors = []
    for k in range(round(t_s / DT)):
        th = v * k * DT / radius
        tangent = -math.sin(th) * e1 + math.cos(th) * e2
        p = centre + radius * (math.cos(th) * e1 + math.sin(th) * e2)
        out = source.step(DT, v * tangent, p + noise_m * rng.normal(size=3))
        if out.trusted:
            errors.append(angle_deg(out.direction, tangent))
    return errors, source


@settings(max_examples=15, deadline=None)
@given(radius=st.floats(0.25, 1.0), seed=st.integers(0, 2**32 - 1))
def test_path_fit_follows_the_tangent_of_a_circle(radius: float, seed: int) -> None:
    axis = random_unit(np.random.default_rng(seed))
    errors, source = run_circle(radius, axis, 0.0, seed)
    assert len(errors) > 3000
    assert max(errors) < 3.0
    model = source.model
    assert isinstance(model, Circle)
    assert model.radius_m == pytest.approx(radius, rel=1e-4)  # points: means of 3 mm arcs


@settings(max_examples=10, deadline=None)
@given(radius=st.floats(0.25, 1.0), seed=st.integers(0, 2**32 - 1))
def test_path_fit_on_a_circle_with_position_noise(radius: float, seed: int) -> None:
    axis = random_unit(np.random.default_rng(seed))
    errors, _ = run_circle(radius, axis, 3e-4, seed)
    assert len(errors) > 3000
    assert max(errors) < 10.0


@pytest.mark.parametrize("noise_m", [0.0, 3e-4])
def test_path_fit_on_a_straight_line(noise_m: float) -> None:
    rng = np.random.default_rng(5)
    for _ in range(5):
        direction = random_unit(rng)
        d0 = unit(direction + random_unit(rng))
        if d0 @ direction < 0.2:
            d0 = unit(direction + 0.5 * d0)
        start = rng.uniform(-1.0, 1.0, 3)
        source = PathFitDirectionParams(WINDOW_S, d0).build()
        errors = []
        for k in range(4000):
            p = start + 0.03 * k * DT * direction + noise_m * rng.normal(size=3)
            out = source.step(DT, 0.03 * direction, p)
            if out.trusted:
                errors.append(angle_deg(out.direction, direction))
        assert len(errors) > 3000
        assert max(errors) < (1.0 if noise_m == 0.0 else 10.0)
        if noise_m == 0.0:
            assert isinstance(source.model, Line)


def test_path_fit_holds_d0_until_min_points() -> None:
    params = PathFitDirectionParams(WINDOW_S, (-1.0, 0.0, -1.0))
    source = params.build()
    direction = np.array([-1.0, 0.0, 0.0])
    # The first fit needs min_points pieces of point_spacing_m each (the first piece starts at
    # the first sample): not before (min_points - 1) spacings of travel.
    shortest = (params.min_points - 1) * params.point_spacing_m
    for k in range(3000):
        p = 0.03 * k * DT * direction
        out = source.step(DT, 0.03 * direction, p)
        if 0.03 * k * DT < shortest:
            assert out.direction is params.d0
            assert not out.trusted
    assert out.trusted
    assert angle_deg(out.direction, direction) < 1e-6


def test_path_fit_stores_no_zig_zag_from_a_jittering_hand() -> None:
    d0 = unit(np.array([-1.0, 0.0, -1.0]))
    source = PathFitDirectionParams(WINDOW_S, d0).build()
    for k in range(5000):  # ±5 mm back and forth along d0 at 2 Hz, as against a stuck latch
        p = 0.005 * math.sin(2 * math.pi * 2.0 * k * DT) * d0
        out = source.step(DT, np.zeros(3), p)
    assert len(source.points) <= 3
    assert out.direction is source.params.d0


def test_path_fit_requires_the_position() -> None:
    source = PathFitDirectionParams(WINDOW_S, (1.0, 0.0, 0.0)).build()
    with pytest.raises(ParameterError, match="p_world_hand"):
        source.step(DT, np.zeros(3))


# --- force adaptive ------------------------------------------------------------------------


def run_stiff_line(
    line: np.ndarray, t0: np.ndarray, v_d: float, t_s: float, k_n_m: float = 1e4
) -> tuple[list[float], DirectionEstimate]:
    """Toy: a hand held on a line through the origin by a stiff spring, driven along t̂.

    The hand is ideal with eq. (3): it moves at ``v_d t̂`` and yields across ``t̂`` to the
    contact force at ``1 / D`` (the projected admittance, massless, D = 150 N·s/m); the
    environment's force on the hand is ``−k × offset`` across the line. Returns the angle
    between t̂ and the line [deg] at every tick and the last estimate.
    """
    damping = 150.0  # [N·s/m]
    source = ForceAdaptiveDirectionParams(WINDOW_S, t0).build()
    p = np.zeros(3)
    t_hat = source.params.d0
    angles = []
    for _ in range(round(t_s / DT)):
        offset = p - (p @ line) * line
        f = -k_n_m * offset
        v = v_d * t_hat + (f - (f @ t_hat) * t_hat) / damping
        p = p + DT * v
        out = source.step(DT, v, p, f)
        t_hat = out.direction
        angles.append(angle_deg(t_hat, line))
    return angles, out


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), v_d=st.sampled_from([0.03, 0.05]))
def test_force_adaptive_converges_to_a_stiff_line(seed: int, v_d: float) -> None:
    rng = np.random.default_rng(seed)
    line = random_unit(rng)
    across, _ = perpendicular_basis(line)
    t0 = unit(line + across)  # 45° off, tilted into the spring
    angles, last = run_stiff_line(line, t0, v_d, 6.0)
    assert angles[0] == pytest.approx(45.0, abs=0.5)
    assert max(angles[1:]) <= 45.0 + 1e-6  # turned towards the line, never away
    assert max(angles[-1000:]) < 2.0  # converged within 5 s
    assert last.trusted


def test_force_adaptive_turns_away_from_a_wall() -> None:
    # The sign check: t̂ tilted into a wall (the plane y = 0, free side y > 0) meets the wall's
    # reaction +y on the hand; one step must turn t̂ towards the wall's tangent +x.
    t0 = unit(np.array([1.0, -1.0, 0.0]))
    source = ForceAdaptiveDirectionParams(WINDOW_S, t0).build()
    out = source.step(DT, 0.03 * t0, np.zeros(3), np.array([0.0, 10.0, 0.0]))
    assert angle_deg(out.direction, np.array([1.0, 0.0, 0.0])) < 45.0
    assert out.direction[1] > t0[1]
    assert out.direction[2] == 0.0
    # the turn is γ |f⊥| dt (f⊥ = 7.07 N beyond the deadband of 0.1 N)
    expected = math.atan(DT * 0.2 * (10.0 / math.sqrt(2.0) - 0.1))
    assert math.radians(45.0 - angle_deg(out.direction, [1.0, 0.0, 0.0])) == pytest.approx(
        expected, rel=1e-9
    )


def test_force_adaptive_stays_put_without_force_or_without_motion() -> None:
    t0 = unit(np.array([1.0, -1.0, 0.5]))
    moving = ForceAdaptiveDirectionParams(WINDOW_S, t0).build()
    stuck = ForceAdaptiveDirectionParams(WINDOW_S, t0).build()
    small = ForceAdaptiveDirectionParams(WINDOW_S, t0).build()
    for _ in range(2000):
        a = moving.step(DT, np.array([0.03, 0.0, 0.0]), None, np.zeros(3))
        b = stuck.step(DT, np.zeros(3), None, np.array([0.0, 30.0, 0.0]))  # a latch: no motion
        c = small.step(DT, np.array([0.03, 0.0, 0.0]), None, np.array([0.0, 0.0, 0.05]))
    for source, out in ((moving, a), (stuck, b), (small, c)):
        assert out.direction is source.params.d0
        assert not out.trusted


def test_force_adaptive_requires_the_force() -> None:
    source = ForceAdaptiveDirectionParams(WINDOW_S, (1.0, 0.0, 0.0)).build()
    with pytest.raises(ParameterError, match="f_world"):
        source.step(DT, np.zeros(3), np.zeros(3))


@pytest.mark.parametrize(
    "params",
    [
        FixedDirectionParams(0.3, (1.0, 0.0, 0.0)),
        PathFitDirectionParams(0.3, (1.0, 0.0, 0.0)),
        ForceAdaptiveDirectionParams(0.3, (1.0, 0.0, 0.0)),
    ],
    ids=["fixed", "epc", "adaptive"],
)
def test_lists_are_vectors_and_other_shapes_name_the_argument(params):
    """Issue 12, item 3: every direction source takes lists as vectors (the same result as
    arrays) and names a wrong-shaped argument, never an AttributeError."""
    a, b = params.build(), params.build()
    for k in range(300):
        v, p, f = [-0.03, 0.0, 0.0], [-0.03 * k * 1e-3, 0.0, 0.0], [0.0, 1.0, 0.0]
        x = a.step(1e-3, np.array(v), np.array(p), np.array(f))
        y = b.step(1e-3, v, p, f)
        np.testing.assert_array_equal(x.direction, y.direction)
        np.testing.assert_array_equal(x.v_filtered, y.v_filtered)
    with pytest.raises(ParameterError, match="v_world_hand"):
        a.step(1e-3, np.zeros((3, 1)), np.zeros(3), np.zeros(3))
