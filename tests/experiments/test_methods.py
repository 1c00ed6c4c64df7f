"""Tests of pliant.experiments.methods: the registry, as docs/methods.md tables it, and the
direction source each method builds."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from pliant.control.estimator import (
    GATED_MAX_TURN_RATE_RAD_S,
    GATED_MIN_DISPLACEMENT_M,
    GATED_MIN_SPEED_FRACTION,
    PAPER_MIN_SPEED_M_S,
    DirectionEstimatorParams,
)
from pliant.control.probe import StallProbeParams
from pliant.control.strategies import ForceAdaptiveDirectionParams
from pliant.errors import ParameterError
from pliant.experiments.methods import METHODS, Method, method

DOC = Path(__file__).resolve().parents[2] / "docs" / "methods.md"
DT = 1e-3  # [s]
D0 = np.array([0.0, -1.0, -1.0]) / math.sqrt(2.0)  # (3,) the paper's d0, 45° down
ALONG = np.array([0.0, -1.0, 0.0])  # (3,) the true path in the toy steps below


def doc_table() -> list[tuple[str, str, str]]:
    """(name, direction source, eq. (3)) of each row of the table in docs/methods.md."""
    rows = []
    for line in DOC.read_text(encoding="utf-8").splitlines():
        match = re.match(r"\| `(\w+)` \| `([\w.]+)`( \(gates on\))? \| (on|off) \|", line)
        if match:
            name, source, gates, projection = match.groups()
            rows.append((name, source + (gates or ""), projection))
    return rows


def fields(params: object) -> dict:
    """The fields of a parameter dataclass, arrays as lists (the classes compare by identity)."""
    return {
        key: value.tolist() if isinstance(value, np.ndarray) else value
        for key, value in dataclasses.asdict(params).items()
    }


def test_the_registry_is_the_table_of_the_docs() -> None:
    table = doc_table()
    assert [name for name, _, _ in table] == list(METHODS)
    for name, source, projection in table:
        chosen = METHODS[name]
        assert isinstance(chosen, Method) and chosen.name == name and chosen.description
        assert chosen.project == (projection == "on"), name
        params = chosen.direction(0.03, 0.5, D0)
        assert type(params).__name__ == source.split(".")[0].split(" ")[0], name
        plain = DirectionEstimatorParams.paper(0.5, D0)
        if source == "DirectionEstimatorParams.paper":
            assert fields(params) == fields(plain), name
        elif source.startswith("StallProbeParams"):  # the gated estimator inside
            assert params.inner.reject_reversal and params.inner.min_displacement_m > 0.0, name
            assert fields(params.inner) != fields(plain)


@pytest.mark.parametrize("name", list(METHODS))
@pytest.mark.parametrize("v_d", [0.01, 0.05])
@pytest.mark.parametrize("window", [0.3, 1.0])
def test_every_method_builds_resets_and_steps(name: str, v_d: float, window: float) -> None:
    params = method(name).direction(v_d, window, 2.0 * D0)  # d0 need not be unit
    described = getattr(params, "fallback", params)  # fitted falls back on the gated source
    described = getattr(described, "inner", described)  # the stall probe wraps its estimator
    assert described.window_s == window
    np.testing.assert_allclose(described.d0, D0)
    source = params.build()
    source.reset()
    rng = np.random.default_rng(0)
    p = np.array([0.7, 0.0, 0.75])  # (3,) the hand [m]
    for _ in range(round(2.0 * window / DT)):
        v = v_d * ALONG + rng.normal(0.0, 1e-4, 3)  # (3,) along the path, a little noise
        p = p + v * DT
        force = np.array([0.0, 0.0, 2.0])  # (3,) the path's reaction to d0's downward tilt
        estimate = source.step(DT, v, p, force)
        assert estimate.direction.shape == (3,)
        assert np.linalg.norm(estimate.direction) == pytest.approx(1.0)
        assert isinstance(estimate.trusted, bool | np.bool_)
    # a full window of motion at v_d along the path: the SMA reports it, whatever the source
    np.testing.assert_allclose(estimate.v_filtered, v_d * ALONG, atol=2e-4)
    source.reset()
    first = source.step(DT, np.zeros(3), p, np.zeros(3))
    np.testing.assert_allclose(first.direction, D0)  # back to d0
    assert not first.trusted
    np.testing.assert_array_equal(first.v_filtered, np.zeros(3))


def test_projection_flags_are_as_registered() -> None:
    assert {name: m.project for name, m in METHODS.items()} == {
        "gated": True,
        "quick": True,
        "fitted": True,
        "paper": True,
        "no_projection": False,
        "fixed": False,
        "epc": False,
        "adaptive": True,
    }


def test_an_unknown_method_raises_listing_the_known_ones() -> None:
    with pytest.raises(ParameterError, match="'nope'") as raised:
        method("nope")
    message = str(raised.value)
    assert all(name in message for name in METHODS)
    for name in METHODS:
        assert method(name) is METHODS[name]
    with pytest.raises(ParameterError):
        method("Gated")  # names are exact


@pytest.mark.parametrize("v_d", [0.01, 0.03, 0.05])
def test_the_gated_estimator_gates_speed_at_0_4_v_d_and_displacement_at_10_mm(
    v_d: float,
) -> None:
    assert GATED_MIN_SPEED_FRACTION == 0.4 and GATED_MIN_DISPLACEMENT_M == 0.01
    probe = method("gated").direction(v_d, 0.5, D0)
    assert isinstance(probe, StallProbeParams)  # the stall probe around the gated estimator
    params = probe.inner
    assert isinstance(params, DirectionEstimatorParams)
    assert params.min_speed_m_s == pytest.approx(0.4 * v_d)
    assert params.min_displacement_m == 0.01
    assert params.reject_reversal and params.reject_retreat
    assert params.max_turn_rate_rad_s == GATED_MAX_TURN_RATE_RAD_S == 1.0
    adaptive = method("adaptive").direction(v_d, 0.5, D0)
    assert isinstance(adaptive, ForceAdaptiveDirectionParams)
    assert adaptive.min_speed_m_s == pytest.approx(0.4 * v_d)  # the same motion gate


def test_the_gated_estimator_holds_d0_for_the_first_10_mm() -> None:
    v_d = 0.05
    params = method("gated").direction(v_d, 0.05, D0)
    estimator = params.build()
    travelled = 0.0
    while travelled < 0.0099:  # at v_d along the path, the speed gate is open
        estimate = estimator.step(DT, v_d * ALONG)
        travelled += v_d * DT
        assert not estimate.trusted
        np.testing.assert_array_equal(estimate.direction, params.inner.d0)  # held exactly
    for _ in range(10):  # 0.5 mm more
        estimate = estimator.step(DT, v_d * ALONG)
    assert estimate.trusted
    np.testing.assert_allclose(estimate.direction, ALONG, atol=1e-9)


def test_the_gated_estimator_holds_below_0_4_v_d() -> None:
    v_d = 0.05
    for speed, turns in [(0.38 * v_d, False), (0.42 * v_d, True)]:
        estimator = method("gated").direction(v_d, 0.05, D0).build()
        for _ in range(round(1.0 / DT)):  # 1 s: 19–21 mm, past the displacement gate
            estimate = estimator.step(DT, speed * ALONG)
        assert estimate.trusted == turns, speed
        expected = ALONG if turns else D0
        np.testing.assert_allclose(estimate.direction, expected, atol=1e-9)


@pytest.mark.parametrize("v_d", [0.01, 0.05])
def test_the_quick_estimator_is_gated_plus_the_coherence_rule_in_the_probe(v_d: float) -> None:
    quick, gated = (method(name).direction(v_d, 0.5, D0) for name in ("quick", "gated"))
    assert isinstance(quick, StallProbeParams)
    assert fields(quick) | {"inner": None} == fields(gated) | {"inner": None}  # the same probe
    rule = {
        "min_coherence",
        "coherent_min_speed_m_s",
        "coherent_max_push_n",
        "coherent_max_angle_rad",
    }
    differ = {k for k, v in fields(quick.inner).items() if fields(gated.inner)[k] != v}
    assert rule - {"coherent_min_speed_m_s"} <= differ <= rule  # the speed: v_d's
    assert math.degrees(quick.inner.coherent_max_angle_rad) == pytest.approx(36.87, abs=0.01)
    assert quick.inner.min_coherence == 0.8
    assert quick.inner.coherent_min_speed_m_s == pytest.approx(0.2 * v_d)
    assert quick.inner.coherent_max_push_n == quick.start_force_n == 40.0


def test_paper_and_no_projection_share_the_plain_estimator() -> None:
    paper, plain = METHODS["paper"], METHODS["no_projection"]
    assert paper.project and not plain.project
    for v_d, window in [(0.01, 0.3), (0.05, 1.0)]:
        a, b = paper.direction(v_d, window, D0), plain.direction(v_d, window, D0)
        assert fields(a) == fields(b) == fields(DirectionEstimatorParams.paper(window, D0))
        assert a.min_speed_m_s == PAPER_MIN_SPEED_M_S and a.min_displacement_m == 0.0
        assert not a.reject_reversal
    gated = METHODS["gated"].direction(0.03, 0.5, D0).inner
    assert fields(gated) != fields(paper.direction(0.03, 0.5, D0))
