"""Tests of the coherence rule of pliant.control.estimator (the ``quick`` estimator).

The hand's velocity here is what the simulated robot measures: a position quantised to counts
(``COUNT_M`` at the hand) and differenced at 1 kHz, so a hand at 2 mm/s reads mostly zero and a
10 mm/s spike every count.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control.estimator import (
    QUICK_MIN_COHERENCE,
    QUICK_MIN_SPEED_FRACTION,
    DirectionEstimator,
    DirectionEstimatorParams,
)
from pliant.errors import ParameterError

DT = 1e-3  # [s]
COUNT_M = 1e-5  # one count of the hand's position per axis [m], ~ the simulated encoders'

windows = st.floats(0.3, 1.0)  # T_MA of Sec. III-C [s]
speeds = st.floats(0.01, 0.05)  # v_d of Sec. III-C [m/s]
units = (
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(lambda v: np.array(v) / np.linalg.norm(v))
)


def measured(positions: np.ndarray) -> np.ndarray:
    """The hand velocity (n, 3) [m/s] the encoders give for true positions (n + 1, 3) [m]:
    quantised to counts, differenced over DT."""
    counts = np.round(positions / COUNT_M)
    return np.diff(counts, axis=0) * (COUNT_M / DT)


def across(u: np.ndarray, seed: int) -> np.ndarray:
    """A unit vector perpendicular to the unit ``u``."""
    w = np.cross(u, np.random.default_rng(seed).normal(size=3))
    return w / np.linalg.norm(w)


def quick(window_s: float, d0: np.ndarray, v_d: float) -> DirectionEstimator:
    return DirectionEstimator(DirectionEstimatorParams.quick(window_s, d0, v_d), compiled=False)


@settings(max_examples=60, deadline=None)
@given(
    window_s=windows,
    v_d=speeds,
    d0=units,
    steps=st.lists(
        st.tuples(
            st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
            st.lists(st.floats(-50.0, 50.0), min_size=3, max_size=3),
            st.integers(1, 300),
        ),
        min_size=1,
        max_size=8,
    ),
)
def test_output_is_unit_or_held_and_coherence_is_in_0_1(window_s, v_d, d0, steps) -> None:
    """Runs of constant velocity and force: the direction is a unit vector, the held one or one
    turned by at most the turn rate (the first trusted one: the normalised SMA, or the
    normalised mean over the rule's window when the rule trusted before the gates)."""
    est = quick(window_s, d0, v_d)
    held, trusted = est.params.d0, False
    max_turn = est.params.max_turn_rate_rad_s * DT
    for v, f, n in steps:
        v, f = np.array(v), np.array(f)
        for _ in range(n):
            out = est.step(DT, v, None, f)
            assert 0.0 <= est.coherence <= 1.0
            assert math.isclose(float(np.linalg.norm(out.direction)), 1.0, abs_tol=1e-12)
            if out.direction is not held:
                assert out.trusted
                if trusted:
                    turn = math.acos(min(1.0, float(out.direction @ held)))
                    assert turn <= max_turn + 1e-9
                else:
                    sources = [out.v_filtered, est.judged_velocity_m_s]
                    gaps = [
                        np.linalg.norm(out.direction - v / np.linalg.norm(v))
                        for v in sources
                        if np.linalg.norm(v) > 0.0
                    ]
                    assert min(gaps) < 1e-12
            held, trusted = out.direction, out.trusted


@settings(max_examples=60, deadline=None)
@given(
    window_s=windows,
    v_d=speeds,
    d0=units,
    swings=st.lists(
        st.tuples(units, st.floats(0.0, 0.0013), st.floats(0.02, 0.5), st.floats(0.0, 6.3)),
        min_size=1,
        max_size=3,
    ),
    creep=st.floats(0.0, 0.05),
    push_n=st.floats(0.0, 40.0),
)
def test_jitter_about_a_held_latch_is_never_trusted(window_s, v_d, d0, swings, creep, push_n):
    """A hand pressed on a latch that holds: it gives elastically (5000 N/m) while the push
    builds, creeping along ``d0`` at up to 0.05 v_d, and swings back and forth (periods up to
    half the window, up to 4 mm in all, so the 10 mm displacement gate stays shut)."""
    n = round(3.0 * window_s / DT)
    t = np.arange(n + 1)[:, None] * DT
    positions = creep * v_d * t * d0
    for axis, amplitude, period_fraction, phase in swings:
        period = period_fraction * window_s
        positions = positions + amplitude * np.sin(2 * math.pi * t / period + phase) * axis
    velocities = measured(positions)
    est = quick(window_s, d0, v_d)
    for k, v in enumerate(velocities):
        f = -push_n * d0 - 5000.0 * (positions[k + 1] - positions[0])  # on the hand
        out = est.step(DT, v, None, f)
        assert not out.trusted
        assert out.direction is est.params.d0


@settings(max_examples=60, deadline=None)
@given(
    window_s=windows,
    v_d=speeds,
    d0=units,
    u=units,
    fraction=st.floats(QUICK_MIN_SPEED_FRACTION * 1.05, 3.0),
    resistance_n=st.floats(0.5, 40.0),
    normal_n=st.floats(-40.0, 40.0),
    seed=st.integers(0, 2**16),
)
def test_a_straight_motion_doing_work_is_trusted_within_a_window(
    window_s, v_d, d0, u, fraction, resistance_n, normal_n, seed
):
    """A mechanism moving along ``u`` (within 80° of d0) at 0.21–3 v_d, resisting the hand
    with a force along −u and pressing it with any force across: trusted 0.3 s after the start
    (or one window, when shorter), along ``u`` within the counts' error (at 0.21 v_d that is
    0.6–3 mm of travel, where ``gated`` waits for 10 mm)."""
    if float(u @ d0) < math.cos(math.radians(80.0)):
        u = across(d0, seed) * math.sin(math.radians(80.0)) + d0 * math.cos(math.radians(80.0))
    speed = fraction * v_d
    n = round(min(window_s, 0.3) / DT) + 1
    positions = speed * np.arange(n + 1)[:, None] * DT * u
    f = -resistance_n * u + normal_n * across(u, seed)
    est = quick(window_s, d0, v_d)
    outs = [est.step(DT, v, None, f) for v in measured(positions)]
    assert outs[-1].trusted
    assert est.coherence >= QUICK_MIN_COHERENCE
    error = math.degrees(math.acos(min(1.0, float(outs[-1].direction @ u))))
    assert error < 3.0


@settings(max_examples=40, deadline=None)
@given(
    window_s=st.floats(0.6, 1.0),
    v_d=speeds,
    d0=units,
    jerk=st.floats(0.0005, 0.0025),
    stall_s=st.floats(0.1, 0.5),
    fraction=st.floats(0.3, 1.0),
    resistance_n=st.floats(2.0, 20.0),
    seed=st.integers(0, 2**16),
)
def test_a_motion_that_starts_late_in_a_long_window_is_trusted_within_0_3_s(
    window_s, v_d, d0, jerk, stall_s, fraction, resistance_n, seed
):
    """The grasp's jerk at the start (out ``jerk`` across the path against the grasp's
    5000 N/m and back within 0.2 s), a stall, then the mechanism moving along d0 (30° off it,
    as the suites' d0 errors) against the hand: the rule judges its own 0.3 s, not the long
    SMA window that still holds the jerk, so it trusts within 0.3 s (plus the low-pass's lag)
    of the motion's start. While the jerk's return is in the rule's window, that window is
    coherent and, against a mechanism resisting hard, the hand's work is positive; the SMA
    then holds the jerk out and back and disagrees, so the rule waits: the first estimate is
    within 20° of the path and within 5° 0.2 s later (the turn-rate limit's 1 rad/s)."""
    u = across(d0, seed) * math.sin(math.radians(30.0)) + d0 * math.cos(math.radians(30.0))
    side = across(u, seed + 1)
    out_and_back = (jerk * np.sin(math.pi * np.arange(201) * DT / 0.2))[:, None] * side
    still = np.zeros((round(stall_s / DT), 3))
    start = len(out_and_back) + len(still)
    moving = fraction * v_d * (np.arange(1, round(0.6 / DT)) * DT)[:, None] * u
    positions = np.vstack([out_and_back, still, moving])
    est = quick(window_s, d0, v_d)
    errors = []
    for k, v in enumerate(measured(positions)):
        f = -5000.0 * float(positions[k + 1] @ side) * side  # the grasp's spring across u
        if k >= start:
            f = f - resistance_n * u  # the mechanism resists its motion
        out = est.step(DT, v, None, f)
        if out.trusted:
            errors.append(math.degrees(math.acos(min(1.0, float(out.direction @ u)))))
            if len(errors) == 1:
                trusted_at = k
    assert errors and trusted_at - start <= 0.33 / DT
    assert errors[0] < 20.0
    assert errors[200] < 5.0


@pytest.mark.parametrize("window_s", [0.2, 0.5])
def test_the_rule_judges_after_0_3_s_or_the_window(window_s: float) -> None:
    """While the window fills, its samples are all there is: the rule waits for 0.3 s of them
    (the paper's shortest window), or for the whole window when that is shorter."""
    d0 = np.array([1.0, 0.0, 0.0])
    est = quick(window_s, d0, 0.03)
    v, f = np.array([0.02, 0.0, 0.0]), np.array([-5.0, 0.0, 0.0])
    judged = round(min(window_s, 0.3) / DT)
    outs = [est.step(DT, v, None, f) for _ in range(judged - 1)]
    assert est.coherence > 0.99
    assert not any(out.trusted for out in outs)  # under 6 mm: gated's gate is shut too
    assert est.step(DT, v, None, f).trusted


def test_the_grasps_jerk_at_the_start_is_not_trusted() -> None:
    """When the controller starts the grasp takes up its load: the hand jerks 2.5 mm out in
    50 ms, against a force rising to 23 N (work done on the grasp), and back in 150 ms
    (`smoke` lid-0004); coherent while it goes out, it is never a direction."""
    d0 = np.array([0.6, 0.0, 0.8])
    out_dir = np.array([0.75, 0.6, -0.28]) / np.linalg.norm([0.75, 0.6, -0.28])
    t = np.arange(1001) * DT
    reach = np.where(t < 0.05, t / 0.05, np.clip(1.0 - (t - 0.05) / 0.15, 0.2, 1.0))
    positions = 0.0025 * reach[:, None] * out_dir
    est = quick(0.5, d0, 0.018)
    for k, v in enumerate(measured(positions)):
        f = -9000.0 * (positions[k + 1] - positions[0])  # the grasp's spring, on the hand
        assert not est.step(DT, v, None, f).trusted


@pytest.mark.parametrize("force", [None, np.array([5.0, 0.0, 0.0]), np.zeros(3)])
def test_without_positive_work_the_rule_waits_as_gated_does(force) -> None:
    """A hand that the mechanism drags (the force on it along its motion: a lid's weight, an
    oven door falling open), or with no force at all, is not trusted before the 10 mm of
    ``gated``: the two estimators agree step for step."""
    d0 = np.array([1.0, 0.0, 0.0])
    u = np.array([math.sqrt(0.5), math.sqrt(0.5), 0.0])
    velocities = measured(0.02 * np.arange(1201)[:, None] * DT * u)
    rule = quick(0.3, d0, 0.03)
    gated = DirectionEstimator(DirectionEstimatorParams.gated(0.3, d0, 0.03), compiled=False)
    outs = []
    for v in velocities:
        a, b = rule.step(DT, v, None, force), gated.step(DT, v, None, force)
        np.testing.assert_array_equal(a.direction, b.direction)
        assert a.trusted == b.trusted
        outs.append(a)
    first = next(k for k, out in enumerate(outs) if out.trusted)
    assert 0.0095 < float(np.linalg.norm(rule.displacement_m)) and first > 480  # 10 mm at 20 mm/s


@settings(max_examples=60, deadline=None)
@given(
    window_s=st.floats(0.02, 0.3),
    d0=units,
    steps=st.lists(
        st.tuples(
            st.lists(st.floats(-0.06, 0.06), min_size=3, max_size=3),
            st.lists(st.floats(-30.0, 30.0), min_size=3, max_size=3),
            st.integers(1, 200),
        ),
        min_size=1,
        max_size=10,
    ),
)
def test_quick_trusts_no_later_than_gated(window_s, d0, steps) -> None:
    """The coherence rule only adds a way to trust: until ``quick`` has trusted, it sees the
    same SMA and gates as ``gated``."""
    rule = quick(window_s, d0, 0.03)
    gated = DirectionEstimator(DirectionEstimatorParams.gated(window_s, d0, 0.03), compiled=False)
    for v, f, n in steps:
        v, f = np.array(v), np.array(f)
        for _ in range(n):
            a, b = rule.step(DT, v, None, f), gated.step(DT, v, None, f)
            np.testing.assert_array_equal(a.v_filtered, b.v_filtered)
            assert a.trusted or not b.trusted
            if not a.trusted:
                assert a.direction is rule.params.d0


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("min_coherence", -0.1),
        ("min_coherence", 1.5),
        ("min_coherence", math.nan),
        ("coherent_min_speed_m_s", 0.0),
        ("coherent_min_speed_m_s", -1.0),
        ("coherence_time_s", 0.0),
        ("coherence_time_s", math.inf),
        ("coherent_max_angle_rad", 0.0),
        ("coherent_max_angle_rad", 3.5),
    ],
)
def test_bad_coherence_parameters_name_the_field(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=name):
        DirectionEstimatorParams(0.5, (1.0, 0.0, 0.0), **{name: value})


def test_the_quick_preset_is_gated_plus_the_rule() -> None:
    quick_params = DirectionEstimatorParams.quick(0.5, (1.0, 0.0, 0.0), 0.03)
    gated = DirectionEstimatorParams.gated(0.5, (1.0, 0.0, 0.0), 0.03)
    for name in ("min_speed_m_s", "min_displacement_m", "max_turn_rate_rad_s", "deadzone_m_s"):
        assert getattr(quick_params, name) == getattr(gated, name)
    assert gated.min_coherence == 0.0
    assert quick_params.min_coherence == QUICK_MIN_COHERENCE
    assert quick_params.coherent_min_speed_m_s == pytest.approx(QUICK_MIN_SPEED_FRACTION * 0.03)
    with pytest.raises(ParameterError, match="v_d_m_s"):
        DirectionEstimatorParams.quick(0.5, (1.0, 0.0, 0.0), 0.0)


@pytest.mark.parametrize(("push_n", "by_rule"), [(39.0, True), (41.0, False)])
def test_a_push_of_40_n_turns_the_rule_off_for_the_run(push_n: float, by_rule: bool) -> None:
    """A catch loaded to the stall probe's 40 N, then giving: its first motion is not judged by
    the rule (the hand's elastic release), the estimate waits for gated's 10 mm."""
    d0 = np.array([1.0, 0.0, 0.0])
    u = np.array([math.sqrt(0.5), math.sqrt(0.5), 0.0])
    est = quick(0.3, d0, 0.03)
    for _ in range(400):  # held: the push builds along d0 to push_n
        assert not est.step(DT, np.zeros(3), None, -push_n * d0).trusted
    outs = [est.step(DT, 0.02 * u, None, -5.0 * u) for _ in range(600)]
    first = next(k for k, out in enumerate(outs) if out.trusted)
    assert (first < 400) == by_rule  # the rule: once the moving window is coherent enough
    if not by_rule:
        assert 499 <= first <= 500  # 10 mm at 20 mm/s
