"""Tests of the stall probe: validation, the sweep's geometry, hand-over, and a held latch."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control import defaults
from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.estimator import DirectionEstimatorParams
from pliant.control.operator import MechanismOperator, OperatorParams
from pliant.control.probe import StallProbe, StallProbeParams
from pliant.control.wrench import WrenchConditioningParams
from pliant.errors import ParameterError
from tests.control.toy_drawer import run_toy_drawer

DT = 1e-3
D0 = np.array([-1.0, 0.0, 0.0])
STILL = np.zeros(3)


def gated(d0: np.ndarray = D0, v_d: float = 0.03) -> DirectionEstimatorParams:
    return DirectionEstimatorParams.gated(0.5, d0, v_d)


def push(newtons: float, d: np.ndarray = D0) -> np.ndarray:
    """The reaction of a held mechanism to a push of ``newtons`` along ``d`` (on the hand)."""
    return -newtons * np.asarray(d, dtype=float)


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"start_force_n": 0.0}, "start_force_n"),
        ({"full_force_n": 40.0}, "full_force_n"),
        ({"full_force_n": 30.0}, "full_force_n"),
        ({"cone_rad": 0.0}, "cone_rad"),
        ({"cone_rad": math.pi / 2}, "cone_rad"),
        ({"period_s": -1.0}, "period_s"),
        ({"period_s": math.nan}, "period_s"),
    ],
)
def test_bad_parameters_name_themselves(change: dict, named: str) -> None:
    with pytest.raises(ParameterError, match=named):
        StallProbeParams(gated(), **change)


def test_inner_must_build_a_source() -> None:
    with pytest.raises(ParameterError, match="inner"):
        StallProbeParams(object())  # type: ignore[arg-type]


def test_below_the_start_force_the_inner_estimate_passes_unchanged() -> None:
    probe = StallProbeParams(gated()).build()
    for newtons in np.linspace(0.0, 39.9, 200):
        estimate = probe.step(DT, STILL, None, push(newtons))
        np.testing.assert_array_equal(estimate.direction, D0)
        assert not estimate.trusted
    assert not probe.sweeping


def sweep(probe: StallProbe, newtons: float, seconds: float, d0: np.ndarray = D0) -> np.ndarray:
    """The probe's directions (n, 3) under a constant push along ``d0`` while nothing moves."""
    return np.array(
        [
            probe.step(DT, STILL, None, push(newtons, d0)).direction
            for _ in range(round(seconds / DT))
        ]
    )


@settings(max_examples=30, deadline=None)
@given(
    d0=st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
    newtons=st.floats(40.5, 120.0),
)
def test_the_sweep_is_a_unit_vector_within_the_cone(d0: tuple, newtons: float) -> None:
    d0 = np.array(d0) / np.linalg.norm(d0)
    params = StallProbeParams(gated(d0))
    directions = sweep(params.build(), newtons, 0.5, d0)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
    alpha = min(params.cone_rad, params.cone_rad * (newtons - 40.0) / 30.0)
    angles = np.arccos(np.clip(directions @ d0, -1.0, 1.0))
    np.testing.assert_allclose(angles, alpha, atol=1e-7)  # on the cone of that push


def test_a_full_push_passes_every_direction_on_the_cone_once_a_period() -> None:
    params = StallProbeParams(gated())
    directions = sweep(params.build(), params.full_force_n, params.period_s)
    for roll in np.linspace(-math.pi, math.pi, 13):  # targets 45° from d0, all round it
        target = np.array([-math.cos(params.cone_rad), 0.0, 0.0]) + math.sin(params.cone_rad) * (
            np.array([0.0, math.cos(roll), math.sin(roll)])
        )
        closest = np.arccos(np.clip(directions @ target, -1.0, 1.0)).min()
        assert closest < math.radians(1.0), math.degrees(roll)


def test_the_cone_never_closes_when_the_push_drops() -> None:
    probe = StallProbeParams(gated()).build()
    sweep(probe, 70.0, 0.2)
    directions = sweep(probe, 45.0, 0.2)
    angles = np.arccos(np.clip(directions @ D0, -1.0, 1.0))
    np.testing.assert_allclose(angles, math.radians(45.0), atol=1e-9)


def test_motion_hands_over_to_the_inner_estimate_for_the_rest_of_the_run() -> None:
    v_d = 0.03
    probe = StallProbeParams(gated(v_d=v_d)).build()
    sweep(probe, 60.0, 0.5)
    assert probe.sweeping
    along = np.array([0.0, 0.0, 1.0])  # the latch gave: the hand moves up at v_d
    for _ in range(round(0.6 / DT)):  # 18 mm, past the 10 mm gate
        estimate = probe.step(DT, v_d * along, None, push(60.0))
    assert estimate.trusted and not probe.sweeping
    np.testing.assert_allclose(estimate.direction, along, atol=1e-6)
    estimate = probe.step(DT, STILL, None, push(75.0))  # a new stall no longer sweeps
    np.testing.assert_allclose(estimate.direction, along, atol=1e-6)
    probe.reset()
    first = probe.step(DT, STILL, None, push(10.0))
    np.testing.assert_array_equal(first.direction, D0)
    assert not first.trusted and not probe.sweeping


def test_reset_takes_a_new_d0() -> None:
    probe = StallProbeParams(gated()).build()
    d0 = np.array([0.0, -1.0, 0.0])
    probe.reset(d0)
    np.testing.assert_array_equal(probe.step(DT, STILL, None, push(10.0, d0)).direction, d0)
    assert sweep(probe, 70.0, 0.1, d0)[-1] @ d0 == pytest.approx(math.cos(math.radians(45.0)))


def latched_drawer_peak(direction: object, breakaway_n: float) -> float:
    """Largest contact force before a latched toy drawer, taken 60° off, breaks away [N]."""
    axis = np.array([-1.0, 0.0, 0.0])
    d0 = np.array([-math.cos(math.radians(60.0)), 0.0, -math.sin(math.radians(60.0))])
    operator = MechanismOperator(
        OperatorParams(
            v_d_m_s=0.03,
            estimator=direction(d0),  # type: ignore[operator]
            translation=TranslationalAdmittanceParams(project=True),
            conditioning=WrenchConditioningParams(),
        )
    )
    trace = run_toy_drawer(operator, axis, seconds=14.0, breakaway_n=breakaway_n)
    moved = np.flatnonzero(trace.opening > 1e-3)
    assert moved.size, "the drawer never broke away"
    force = np.hypot(trace.f_par, trace.f_perp)
    return float(force[: moved[0]].max())


def test_the_probe_breaks_a_latch_that_the_held_guess_would_need_100_n_for() -> None:
    # A 50 N catch along the axis, d0 60° off: the held guess gets there only at 50 / cos 60°.
    held = latched_drawer_peak(lambda d0: gated(d0), breakaway_n=50.0)
    probed = latched_drawer_peak(lambda d0: defaults.estimator(d0), breakaway_n=50.0)
    assert held > 95.0
    assert probed < 75.0


def test_a_light_latch_never_starts_the_probe() -> None:
    held = latched_drawer_peak(lambda d0: gated(d0), breakaway_n=15.0)
    probed = latched_drawer_peak(lambda d0: defaults.estimator(d0), breakaway_n=15.0)
    assert probed == held  # 30 N along d0: below the start force, the same run
