"""Tests of pliant.control.estimator: the SMA of Sec. II-C and the gated direction estimate."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pliant.control.estimator import (
    PAPER_MIN_SPEED_M_S,
    DirectionEstimate,
    DirectionEstimator,
    DirectionEstimatorParams,
    MovingAverage,
    MovingAverageParams,
)
from pliant.errors import ParameterError

DT = 1e-3  # [s]


def brute_force_mean(samples: list[tuple[float, list[float]]], window_s: float) -> list[float]:
    """Time-weighted mean over the samples whose midpoint is within the last window_s."""
    kept: list[tuple[float, list[float]]] = []
    age = 0.0  # time from the end to the end of the current sample [s]
    for dt, value in reversed(samples):
        if kept and age + dt / 2 > window_s:
            break
        kept.append((dt, value))
        age += dt
    total = math.fsum(dt for dt, _ in kept)
    size = len(samples[0][1])
    return [math.fsum(dt * v[k] for dt, v in kept) / total for k in range(size)]


def run_estimator(
    params: DirectionEstimatorParams, velocities: np.ndarray, dt: float = DT
) -> list[DirectionEstimate]:
    est = DirectionEstimator(params)
    return [est.step(dt, v) for v in velocities]


# --- moving average ----------------------------------------------------------------------------


@settings(max_examples=150, deadline=None)
@given(
    window_4096=st.integers(0, 3000),
    size=st.integers(1, 4),
    nominal_1024=st.integers(1, 64),
    data=st.data(),
)
def test_sma_equals_brute_force_with_varying_dt(
    window_4096: int, size: int, nominal_1024: int, data: st.DataObject
) -> None:
    # Dyadic dt and an odd multiple of 1/4096 for the window: all time sums are exact and no
    # midpoint ever lands on the window edge, so the kept set is unambiguous.
    window_s = (2 * window_4096 + 1) / 4096
    ma = MovingAverage(MovingAverageParams(window_s, size=size, nominal_dt_s=nominal_1024 / 1024))
    steps = data.draw(
        st.lists(
            st.tuples(
                st.integers(1, 64).map(lambda k: k / 1024),
                st.lists(st.floats(-1e3, 1e3), min_size=size, max_size=size),
            ),
            min_size=1,
            max_size=300,
        )
    )
    samples: list[tuple[float, list[float]]] = []
    for dt, value in steps:
        samples.append((dt, value))
        mean = ma.step(dt, value)
        expected = brute_force_mean(samples, window_s)
        np.testing.assert_allclose(mean, expected, rtol=0, atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(
    dt=st.sampled_from([1e-3, 2e-3, 4e-3, 1e-2]),
    window_s=st.floats(0.01, 1.0),
    values=st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=400),
)
def test_sma_constant_dt_is_mean_of_last_n(dt: float, window_s: float, values: list[float]) -> None:
    ratio = window_s / dt
    assume(abs(ratio - math.floor(ratio) - 0.5) > 1e-6)  # exact halves are ambiguous
    n = max(1, math.floor(ratio + 0.5))
    ma = MovingAverage(MovingAverageParams(window_s, size=1))
    for i, v in enumerate(values):
        mean = ma.step(dt, [v])
        last = values[max(0, i + 1 - n) : i + 1]
        assert ma.count == len(last)
        assert math.isclose(mean[0], math.fsum(last) / len(last), rel_tol=0, abs_tol=1e-9)


@pytest.mark.parametrize(
    ("window_s", "dt", "n"),
    [(0.5, 1e-3, 500), (0.3, 0.004, 75), (1.0, 0.003, 333), (0.37, 0.1, 4), (0.01, 0.1, 1)],
)
def test_sma_window_holds_round_window_over_dt_samples(window_s: float, dt: float, n: int) -> None:
    ma = MovingAverage(MovingAverageParams(window_s, size=2, nominal_dt_s=dt))
    rng = np.random.default_rng(3)
    values = rng.normal(size=(3 * n + 7, 2))
    for v in values:
        mean = ma.step(dt, v)
    assert ma.count == n
    assert math.isclose(ma.duration_s, n * dt, rel_tol=1e-12)
    np.testing.assert_allclose(mean, values[-n:].mean(axis=0), atol=1e-12)


def test_sma_start_up_is_mean_of_what_is_there() -> None:
    ma = MovingAverage(MovingAverageParams(0.5))
    np.testing.assert_allclose(ma.step(DT, [3.0, 0.0, -1.0]), [3.0, 0.0, -1.0])
    np.testing.assert_allclose(ma.step(DT, np.array([1.0, 2.0, 1.0])), [2.0, 1.0, 0.0])
    assert ma.count == 2
    ma.reset()
    assert ma.count == 0
    np.testing.assert_allclose(ma.step(DT, [5.0, 5.0, 5.0]), [5.0, 5.0, 5.0])


def test_sma_weights_by_dt() -> None:
    ma = MovingAverage(MovingAverageParams(10.0, size=1))
    ma.step(1.0, [0.0])
    assert ma.step(3.0, [4.0])[0] == pytest.approx(3.0)  # (0·1 + 4·3) / 4


def test_sma_grows_beyond_nominal_capacity() -> None:
    ma = MovingAverage(MovingAverageParams(0.5, size=1, nominal_dt_s=0.1))  # 6 slots
    values = [float(i) for i in range(2000)]
    for v in values:
        mean = ma.step(1e-3, [v])
    assert ma.count == 500
    assert mean[0] == pytest.approx(np.mean(values[-500:]), abs=1e-9)


def test_sma_drift_stays_bounded_over_a_million_samples() -> None:
    rng = random.Random(1)
    period = 1009  # prime, so the window content keeps changing
    pattern = [
        [1e6 * rng.choice((-1.0, 1.0)) + rng.random(), 1e6 + rng.random(), -3e5 * rng.random()]
        for _ in range(period)
    ]
    window_n = 500
    ma = MovingAverage(MovingAverageParams(window_n * DT))
    step = ma.step
    n = 10**6
    for i in range(n - 1000):
        step(DT, pattern[i % period])
    worst = 0.0
    for i in range(n - 1000, n):  # two full turns of the ring: every point between recomputes
        mean = step(DT, pattern[i % period]).tolist()
        last = [pattern[j % period] for j in range(i + 1 - window_n, i + 1)]
        for k in range(3):
            exact = math.fsum(v[k] for v in last) / window_n
            worst = max(worst, abs(mean[k] - exact))
    # Values up to 1e6: plain running sums drift to ~7e-8 here, the periodic recompute keeps the
    # error at round-off (~1e-9, i.e. 1e-15 relative).
    assert worst < 5e-9


@pytest.mark.parametrize("bad", [0, 1.5, True, "3"])
def test_sma_bad_size(bad: object) -> None:
    with pytest.raises(ValueError, match="size"):
        MovingAverageParams(0.5, size=bad)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("name", "value"), [("window_s", 0.0), ("window_s", math.inf), ("nominal_dt_s", -1e-3)]
)
def test_sma_bad_params(name: str, value: float) -> None:
    args = {"window_s": 0.5, name: value}
    with pytest.raises(ValueError, match=name):
        MovingAverageParams(**args)


def test_sma_bad_inputs() -> None:
    ma = MovingAverage(MovingAverageParams(0.5, size=3))
    with pytest.raises(ParameterError, match="dt"):
        ma.step(0.0, [0.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="value"):
        ma.step(DT, [0.0, 0.0])


# --- direction estimator -----------------------------------------------------------------------

velocity = st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3).map(np.array)
tiny_or_zero = st.sampled_from([np.zeros(3), np.array([1e-4, 0.0, -1e-4])])


@settings(max_examples=100, deadline=None)
@given(
    paper=st.booleans(),
    window_s=st.floats(0.005, 0.2),
    d0=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(
        lambda v: np.linalg.norm(v) > 1e-3
    ),
    velocities=st.lists(st.one_of(velocity, tiny_or_zero), min_size=1, max_size=200),
)
def test_output_is_unit_or_exactly_the_held_direction(
    paper: bool, window_s: float, d0: list[float], velocities: list[np.ndarray]
) -> None:
    make = DirectionEstimatorParams.paper if paper else DirectionEstimatorParams.robust
    est = DirectionEstimator(make(window_s, d0))
    held = est.params.d0
    for v in velocities:
        out = est.step(DT, v)
        assert math.isclose(float(np.linalg.norm(out.direction)), 1.0, abs_tol=1e-12)
        if not np.array_equal(out.direction, held):
            # A new direction is the normalised SMA output.
            np.testing.assert_allclose(
                out.direction, out.v_filtered / np.linalg.norm(out.v_filtered), atol=1e-12
            )
            assert out.trusted
        held = out.direction


@pytest.mark.parametrize("paper", [True, False])
def test_constant_velocity_gives_its_direction(paper: bool) -> None:
    d0 = (0.0, math.sin(-math.pi / 4), math.sin(-math.pi / 4))  # Sec. III-C
    u = np.array([0.6, -0.8, 0.0])  # 55° from d0
    make = DirectionEstimatorParams.paper if paper else DirectionEstimatorParams.robust
    outs = run_estimator(make(0.5, d0), np.tile(0.02 * u, (1000, 1)))
    last = outs[-1]
    assert last.trusted
    np.testing.assert_allclose(last.direction, u, atol=1e-12)
    np.testing.assert_allclose(last.v_filtered, 0.02 * u, atol=1e-12)


def test_robust_variant_needs_the_right_hemisphere() -> None:
    d0 = np.array([1.0, 0.0, 0.0])
    u = np.array([-0.6, 0.8, 0.0])  # 127° from d0: the wrong hemisphere (Sec. II-B)
    velocities = np.tile(0.02 * u, (1000, 1))
    robust = run_estimator(DirectionEstimatorParams(0.3, d0), velocities)[-1]
    assert not robust.trusted
    np.testing.assert_array_equal(robust.direction, d0)
    paper = run_estimator(DirectionEstimatorParams.paper(0.3, d0), velocities)[-1]
    np.testing.assert_allclose(paper.direction, u, atol=1e-12)


def test_perpendicular_estimate_passes_at_max_turn_of_half_pi() -> None:
    est = DirectionEstimator(DirectionEstimatorParams(0.1, (1.0, 0.0, 0.0), min_displacement_m=0))
    out = est.step(DT, np.array([0.0, 0.02, 0.0]))
    assert out.trusted
    np.testing.assert_array_equal(out.direction, [0.0, 1.0, 0.0])


def test_displacement_gate_holds_d0_until_five_mm() -> None:
    d0 = np.array([1.0, 0.0, 0.0])
    u = np.array([0.0, 1.0, 0.0]) * math.sqrt(0.5) + d0 * math.sqrt(0.5)
    est = DirectionEstimator(DirectionEstimatorParams(0.1, d0))
    v = 0.01 * u  # 10 mm/s: 5 mm after 0.5 s
    for _ in range(495):
        out = est.step(DT, v)
        assert not out.trusted
        assert out.direction is est.params.d0
    for _ in range(10):
        out = est.step(DT, v)
    assert out.trusted
    np.testing.assert_allclose(out.direction, u, atol=1e-12)
    np.testing.assert_allclose(est.displacement_m, 505 * DT * v, atol=1e-12)


def jitter(seconds: float, amplitude_m_s: float, freq_hz: float, axis: np.ndarray) -> np.ndarray:
    """Back-and-forth velocity of a hand pushing a stuck latch, (n, 3) [m/s]."""
    t = np.arange(round(seconds / DT)) * DT
    return amplitude_m_s * np.sin(2.0 * math.pi * freq_hz * t)[:, None] * axis[None, :]


def test_paper_variant_follows_jitter_robust_holds_d0() -> None:
    d0 = np.array([1.0, 0.0, 0.0])
    axis = np.array([-0.6, 0.8, 0.0])  # pushed back and forth, mostly across d0
    velocities = jitter(2.0, 0.03, 3.0, axis)  # ±3.2 mm excursions
    paper = run_estimator(DirectionEstimatorParams.paper(0.3, d0), velocities)
    dots = [float(o.direction @ d0) for o in paper]
    assert min(dots) < -0.5  # flipped into the opposite hemisphere of d0
    assert max(dots) > 0.5
    robust = run_estimator(DirectionEstimatorParams(0.3, d0), velocities)
    for out in robust:
        assert not out.trusted
        np.testing.assert_array_equal(out.direction, d0)


def test_deadzone_keeps_d0() -> None:
    rng = np.random.default_rng(0)
    noise = rng.normal(size=(2000, 3))
    noise *= 0.0015 / np.linalg.norm(noise, axis=1, keepdims=True)  # 1.5 mm/s < 2 mm/s
    d0 = np.array([0.0, 0.0, 1.0])
    for params in (DirectionEstimatorParams.paper(0.3, d0), DirectionEstimatorParams(0.3, d0)):
        for out in run_estimator(params, noise):
            assert not out.trusted
            np.testing.assert_array_equal(out.v_filtered, np.zeros(3))
            np.testing.assert_array_equal(out.direction, d0)
    # Without the deadzone the paper variant follows the noise.
    outs = run_estimator(DirectionEstimatorParams.paper(0.3, d0, deadzone_m_s=0.0), noise)
    assert outs[-1].trusted


def test_min_speed_holds_the_last_direction() -> None:
    params = DirectionEstimatorParams(
        0.1, (1.0, 0.0, 0.0), min_displacement_m=0.0, min_speed_m_s=0.005
    )
    est = DirectionEstimator(params)
    for _ in range(200):
        out = est.step(DT, np.array([0.0, 0.02, 0.0]))
    np.testing.assert_allclose(out.direction, [0.0, 1.0, 0.0])
    # 3 mm/s along x passes the 2 mm/s deadzone but not the 5 mm/s minimum speed: once the
    # SMA has slowed below it, the direction is frozen (the same array every step).
    slow = [est.step(DT, np.array([0.003, 0.0, 0.0])) for _ in range(300)]
    first_held = next(i for i, o in enumerate(slow) if np.linalg.norm(o.v_filtered) < 0.005)
    for out in slow[first_held:]:
        assert out.direction is slow[first_held - 1].direction
        assert out.trusted
    np.testing.assert_allclose(slow[-1].v_filtered, [0.003, 0.0, 0.0], atol=1e-12)
    assert slow[-1].direction[1] > 0.5  # still pointing (mostly) along y


def test_reversal_gate_rejects_a_flip() -> None:
    d0 = np.array([1.0, 0.0, 0.0])
    forward = np.tile([0.02, 0.0, 0.0], (500, 1))
    backward = -forward
    velocities = np.concatenate([forward, backward])
    robust = run_estimator(DirectionEstimatorParams(0.2, d0, min_displacement_m=0.001), velocities)
    for out in robust[300:]:
        np.testing.assert_allclose(out.direction, d0, atol=1e-12)
    assert robust[-1].trusted
    assert robust[-1].v_filtered[0] < 0.0  # the SMA did reverse
    paper = run_estimator(DirectionEstimatorParams.paper(0.2, d0), velocities)
    np.testing.assert_allclose(paper[-1].direction, -d0)


def test_retreat_gate_holds_against_a_mechanism_that_drags_the_hand_back() -> None:
    # 10 mm forward, then the hand is dragged round and back (a lid's weight, the robot unable
    # to follow): each step turns the SMA far less than the reversal gate's π/2, so only the
    # retreat gate tells it apart from a path that curves.
    d0 = np.array([1.0, 0.0, 0.0])
    forward = np.tile([0.02, 0.0, 0.0], (500, 1))
    phi = np.linspace(0.0, math.pi, 1000)
    turn = 0.02 * np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    back = np.tile([-0.02, 0.0, 0.0], (500, 1))
    velocities = np.concatenate([forward, turn, back])
    gated = DirectionEstimator(DirectionEstimatorParams(0.2, d0))
    outs = [gated.step(DT, v) for v in velocities]
    displacement = np.cumsum(velocities, axis=0) * DT
    for out, moved in zip(outs[250:], displacement[250:], strict=True):
        assert float(out.direction @ moved) >= -1e-12  # never back towards the start
    assert outs[-1].trusted
    assert outs[-1].v_filtered[0] < 0.0  # the SMA did turn back
    assert outs[-1].direction[1] > 0.5  # held where the path still led away
    follows = DirectionEstimatorParams(0.2, d0, reject_retreat=False)
    np.testing.assert_allclose(run_estimator(follows, velocities)[-1].direction, -d0, atol=1e-9)


def test_turn_rate_limit_turns_a_trusted_estimate_at_most_rate_dt_per_step() -> None:
    d0 = np.array([1.0, 0.0, 0.0])
    along_y = np.array([0.0, 1.0, 0.0])
    params = DirectionEstimatorParams(0.05, d0, min_displacement_m=0.0, max_turn_rate_rad_s=2.0)
    est = DirectionEstimator(params)
    first = est.step(DT, 0.02 * np.array([math.sqrt(0.5), math.sqrt(0.5), 0.0]))
    np.testing.assert_allclose(first.direction, [math.sqrt(0.5), math.sqrt(0.5), 0.0])  # free
    previous = first.direction
    for _ in range(500):  # the SMA swings to +y within its 50 ms window; d follows at 2 rad/s
        out = est.step(DT, 0.02 * along_y)
        turn = math.acos(min(1.0, float(out.direction @ previous)))
        assert turn <= 2.0 * DT + 1e-9
        assert float(out.direction @ out.direction) == pytest.approx(1.0, abs=1e-12)
        assert abs(out.direction[2]) < 1e-12  # on the great circle of the two
        previous = out.direction
    assert float(out.direction @ along_y) == pytest.approx(1.0, abs=1e-12)  # 45° by 0.4 s
    unlimited = DirectionEstimatorParams(0.05, d0, min_displacement_m=0.0)
    assert unlimited.max_turn_rate_rad_s == math.inf


def test_max_turn_rejects_a_jump_after_standstill() -> None:
    d0 = np.array([1.0, 0.0, 0.0])
    jump = np.array([0.5, math.sqrt(0.75), 0.0])  # 60° from d0
    velocities = np.tile(0.02 * jump, (300, 1))
    wide = run_estimator(DirectionEstimatorParams(0.1, d0, min_displacement_m=0.0), velocities)
    np.testing.assert_allclose(wide[-1].direction, jump, atol=1e-12)
    narrow = run_estimator(
        DirectionEstimatorParams(0.1, d0, min_displacement_m=0.0, max_turn_rad=0.5), velocities
    )
    assert not narrow[-1].trusted
    np.testing.assert_array_equal(narrow[-1].direction, d0)


def test_reset_restores_d0_and_accepts_a_new_one() -> None:
    est = DirectionEstimator(DirectionEstimatorParams.paper(0.1, (1.0, 0.0, 0.0)))
    for _ in range(100):
        est.step(DT, np.array([0.0, 0.03, 0.0]))
    est.reset(d0=(0.0, 0.0, -2.0))
    assert not est.step(DT, np.zeros(3)).trusted
    np.testing.assert_array_equal(est.step(DT, np.zeros(3)).direction, [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(est.displacement_m, np.zeros(3))
    est.reset()
    np.testing.assert_array_equal(est.step(DT, np.zeros(3)).direction, [1.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="d0"):
        est.reset(d0=(0.0, 0.0, 0.0))


def test_direction_is_read_only() -> None:
    est = DirectionEstimator(DirectionEstimatorParams.paper(0.1, (1.0, 0.0, 0.0)))
    for v in ([0.0, 0.0, 0.0], [0.0, 0.02, 0.0]):
        out = est.step(DT, np.array(v))
        with pytest.raises(ValueError, match="read-only"):
            out.direction[0] = 2.0


def test_named_constructors() -> None:
    paper = DirectionEstimatorParams.paper(0.4, (0.0, 3.0, 4.0), deadzone_m_s=0.001)
    assert paper.window_s == 0.4
    np.testing.assert_allclose(paper.d0, [0.0, 0.6, 0.8])
    assert paper.deadzone_m_s == 0.001
    assert paper.min_speed_m_s == PAPER_MIN_SPEED_M_S
    assert paper.min_displacement_m == 0.0
    assert not paper.reject_reversal
    assert not paper.reject_retreat
    robust = DirectionEstimatorParams.robust(0.4, (1.0, 0.0, 0.0))
    assert robust.min_displacement_m == 0.005
    assert robust.reject_reversal
    assert robust.reject_retreat
    assert robust.max_turn_rad == pytest.approx(math.pi / 2)
    assert robust.deadzone_m_s == 0.002
    assert robust.min_speed_m_s == 0.002


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("window_s", 0.0),
        ("window_s", -1.0),
        ("d0", (0.0, 0.0, 0.0)),
        ("d0", (1.0, 0.0)),
        ("deadzone_m_s", -1e-3),
        ("min_speed_m_s", 0.0),
        ("min_displacement_m", -0.001),
        ("min_displacement_m", math.nan),
        ("reject_reversal", "yes"),
        ("reject_retreat", 1),
        ("max_turn_rate_rad_s", 0.0),
        ("max_turn_rate_rad_s", -math.inf),
        ("max_turn_rate_rad_s", math.nan),
        ("max_turn_rad", 0.0),
        ("max_turn_rad", 3.5),
        ("nominal_dt_s", 0.0),
    ],
)
def test_bad_params_name_the_parameter(name: str, value: object) -> None:
    args: dict[str, object] = {"window_s": 0.5, "d0": (1.0, 0.0, 0.0), name: value}
    with pytest.raises(ValueError, match=name):
        DirectionEstimatorParams(**args)  # type: ignore[arg-type]


def test_max_turn_of_pi_disables_the_gate() -> None:
    params = DirectionEstimatorParams(0.1, (1.0, 0.0, 0.0), max_turn_rad=math.pi)
    assert params.cos_max_turn == -1.0


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.nan, math.inf])
def test_bad_dt_raises(dt: float) -> None:
    est = DirectionEstimator(DirectionEstimatorParams(0.5, (1.0, 0.0, 0.0)))
    with pytest.raises(ParameterError, match="dt"):
        est.step(dt, np.zeros(3))


@pytest.mark.parametrize("v_d", [0.01, 0.05])
def test_the_gated_preset_takes_v_d_and_the_paper_preset_the_control_period(v_d):
    """Issue 12, items 3 and 7: the gated values (0.4·v_d, 10 mm, 1 rad/s) live in
    pliant.control, and both presets take the control period."""
    gated = DirectionEstimatorParams.gated(0.5, (1.0, 0.0, 0.0), v_d, nominal_dt_s=2e-3)
    assert gated.min_speed_m_s == pytest.approx(0.4 * v_d)
    assert gated.min_displacement_m == 0.01
    assert gated.max_turn_rate_rad_s == 1.0
    assert gated.reject_reversal and gated.reject_retreat
    assert gated.nominal_dt_s == 2e-3
    assert (
        DirectionEstimatorParams.paper(0.5, (1.0, 0.0, 0.0), nominal_dt_s=4e-3).nominal_dt_s == 4e-3
    )
    with pytest.raises(ParameterError, match="v_d_m_s"):
        DirectionEstimatorParams.gated(0.5, (1.0, 0.0, 0.0), 0.0)


@pytest.mark.parametrize(
    "params",
    [
        DirectionEstimatorParams(0.3, (1.0, 0.0, 0.0)),
        DirectionEstimatorParams.paper(0.3, (1.0, 0.0, 0.0)),
    ],
)
def test_list_velocities_are_vectors_and_other_shapes_name_the_argument(params):
    """Issue 12, item 3 (friction 8): lists are vectors; never an AttributeError."""
    a, b = DirectionEstimator(params), DirectionEstimator(params)
    for k in range(200):
        v = [0.02, 0.01 * math.sin(k / 10.0), 0.0]
        x, y = a.step(1e-3, np.array(v)), b.step(1e-3, v)
        np.testing.assert_array_equal(x.direction, y.direction)
        np.testing.assert_array_equal(x.v_filtered, y.v_filtered)
    for bad in (np.zeros((3, 1)), [0.0, 0.0], "fast"):
        with pytest.raises(ParameterError, match="v_world_hand"):
            a.step(1e-3, bad)
    with pytest.raises(ParameterError, match=r"value must be a vector of shape \(2,\)"):
        MovingAverage(MovingAverageParams(0.1, size=2)).step(1e-3, np.zeros((2, 1)))
