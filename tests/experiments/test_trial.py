"""Tests of pliant.experiments.trial: the spec and its checks, d0, the description, the saved
series, and short closed-loop runs (their outcome, series and metrics; determinism).

The long closed-loop runs that open the presets are in test_closed_loop.py.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
from pathlib import Path

import numpy as np
import pytest

from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.control.supervisor import Status
from pliant.errors import ParameterError
from pliant.experiments.methods import METHODS
from pliant.experiments.recording import SAMPLE_EVERY, SERIES_SHAPES
from pliant.experiments.suites import draw_trial, suite_def
from pliant.experiments.trial import (
    OUTCOMES,
    TrialResult,
    TrialSpec,
    _supervisor_outcome,
    build_world,
    initial_direction,
    run_trial,
)
from pliant.sim.approaches import APPROACHES
from pliant.sim.grasp import GraspParams
from pliant.sim.mechanisms import Latch, cupboard_door, drawer, microwave_door
from pliant.sim.mechanisms import goal as default_goal
from pliant.sim.mechanisms.spec import DOOR_GOAL_RAD, DRAWER_GOAL_FRACTION
from pliant.sim.stance import CONSTRAINTS, Placement, PlacementError

SHORT_S = 0.5  # simulated seconds of a closed-loop test trial
METRICS = {
    "peak_f_perp_n",
    "rms_f_perp_n",
    "peak_f_par_n",
    "rms_f_par_n",
    "persistent_f_perp_n",
    "peak_force_n",
    "direction_convergence_s",
    "final_direction_error_deg",
    "motion_start_s",
    "base_travel_m",
    "min_joint_margin_rad",
}


# ----------------------------------------------------------------------------- the spec


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("v_d_m_s", 0.0005),
        ("v_d_m_s", 0.25),
        ("v_d_m_s", math.nan),
        ("window_s", 0.01),
        ("window_s", 6.0),
        ("d0_error_rad", -0.01),
        ("d0_error_rad", math.pi / 2),
        ("d0_error_rad", 2.0),
        ("d0_roll_rad", math.inf),
        ("method", "nope"),
        ("project", 1),
        ("project", "yes"),
        ("fixed_base", 0),
        ("fixed_base", None),
        ("goal", 0.0),
        ("time_limit_s", -1.0),
        ("time_limit_s", 7200.0),
        ("encoder_gear_ratio", 0.5),
        ("goal", 0.41),  # beyond the drawer's 0.40 m end stop
        ("d0", (0.0, 0.0, 0.0)),
        ("d0", (1.0, 0.0)),
        ("d0", (math.nan, 0.0, 1.0)),
        ("d0", "down"),
        ("approach", "sideways"),
        ("approach", "FRONT"),
        ("approach", None),
        ("seed", -1),
        ("seed", 1.5),
        ("seed", True),
    ],
)
def test_a_bad_spec_raises_naming_the_field(field: str, value: object) -> None:
    name = "method" if field == "method" else field
    with pytest.raises(ParameterError, match=name):
        TrialSpec(drawer(), **{field: value})


@pytest.mark.parametrize(
    ("mechanism", "end"),
    [(drawer(), 0.40), (cupboard_door(), 1.9), (microwave_door(), 1.75)],
    ids=["drawer", "cupboard", "microwave"],
)
def test_a_goal_beyond_the_end_stop_raises_naming_goal(mechanism, end: float) -> None:
    assert TrialSpec(mechanism, goal=end).goal == end  # up to the end stop itself
    with pytest.raises(ParameterError, match=r"goal must be in \(0, "):
        TrialSpec(mechanism, goal=math.nextafter(end, math.inf))
    with pytest.raises(ParameterError, match="goal"):
        TrialSpec(mechanism, goal=end + 0.05)


def test_a_scalar_d0_raises() -> None:
    with pytest.raises(ParameterError, match="d0"):
        TrialSpec(drawer(), d0=1.0)


def test_an_explicit_d0_is_normalised_read_only_and_described() -> None:
    spec = TrialSpec(drawer(), d0=(-2.0, 0.0, -2.0))
    np.testing.assert_allclose(spec.d0, [-math.sqrt(0.5), 0.0, -math.sqrt(0.5)], atol=1e-15)
    assert spec.d0.shape == (3,) and spec.d0.dtype == np.float64
    with pytest.raises(ValueError, match="read-only"):
        spec.d0[0] = 1.0
    assert spec.describe()["d0"] == spec.d0.tolist()
    assert TrialSpec(drawer()).d0 is None and TrialSpec(drawer()).describe()["d0"] is None


@pytest.mark.parametrize("approach", ["auto", "front", "above", "below", "side"])
def test_every_approach_and_auto_is_accepted_and_described(approach: str) -> None:
    spec = TrialSpec(cupboard_door(), approach=approach)
    assert spec.approach == approach and spec.describe()["approach"] == approach
    assert TrialSpec(cupboard_door()).approach == "auto"


@pytest.mark.parametrize("error", [0.0, 1.5, 1.55, math.nextafter(math.pi / 2, 0.0)])
def test_d0_error_accepts_angles_up_to_but_excluding_a_right_angle(error: float) -> None:
    assert TrialSpec(drawer(), d0_error_rad=error).d0_error_rad == error


def test_the_method_sets_the_projection_unless_given() -> None:
    for name, chosen in METHODS.items():
        assert TrialSpec(drawer(), method=name).project is chosen.project
        assert TrialSpec(drawer(), method=name, project=not chosen.project).project is (
            not chosen.project
        )


def test_default_goal_is_90_percent_of_a_drawer_and_80_degrees_for_a_door() -> None:
    assert DRAWER_GOAL_FRACTION == 0.9 and math.degrees(DOOR_GOAL_RAD) == pytest.approx(80.0)
    assert default_goal(drawer()) == pytest.approx(0.36)  # 0.40 m of travel
    short_drawer = dataclasses.replace(drawer(), travel_m=0.25)
    assert TrialSpec(short_drawer).goal == pytest.approx(0.225)
    for door in (cupboard_door(), microwave_door()):
        assert default_goal(door) == TrialSpec(door).goal == pytest.approx(math.radians(80.0))
    assert TrialSpec(drawer(), goal=0.1).goal == 0.1


def test_the_goal_defaults_to_the_mechanism_s_own() -> None:
    own = dataclasses.replace(drawer(), goal_m=0.25)
    assert default_goal(own) == TrialSpec(own).goal == 0.25
    assert TrialSpec(own, goal=0.3).goal == 0.3  # the spec's goal wins
    door = dataclasses.replace(cupboard_door(), goal_rad=1.2)
    assert default_goal(door) == TrialSpec(door).goal == 1.2
    # a hinge that opens less than 80°: 95 % of its range
    small = dataclasses.replace(cupboard_door(), opening_range_rad=1.2)
    assert TrialSpec(small).goal == pytest.approx(0.95 * 1.2)


CUPBOARD_R = math.hypot(0.40, 0.035)  # the handle 0.40 m from the axis, 35 mm off the leaf
MICROWAVE_R = math.hypot(0.35, 0.030)


@pytest.mark.parametrize(
    ("mechanism", "v_d", "goal", "expected"),
    [
        (drawer(), 0.03, None, 2.0 * 0.36 / 0.03 + 20.0),
        (drawer(), 0.05, 0.2, 2.0 * 0.2 / 0.05 + 20.0),
        # a hinge's path is the handle's arc: radius hypot(handle radius, standoff - offset)
        (cupboard_door(), 0.03, None, 2.0 * CUPBOARD_R * math.radians(80.0) / 0.03 + 20.0),
        (microwave_door(), 0.01, None, 2.0 * MICROWAVE_R * math.radians(80.0) / 0.01 + 20.0),
        (microwave_door(), 0.02, 1.0, 2.0 * MICROWAVE_R * 1.0 / 0.02 + 20.0),
    ],
    ids=["drawer", "drawer-goal", "cupboard", "microwave", "microwave-goal"],
)
def test_default_time_limit_is_twice_the_path_at_v_d_plus_20_s(
    mechanism, v_d: float, goal: float | None, expected: float
) -> None:
    spec = TrialSpec(mechanism, v_d_m_s=v_d, goal=goal)
    assert spec.time_limit_s == pytest.approx(expected)
    assert TrialSpec(mechanism, v_d_m_s=v_d, goal=goal, time_limit_s=3.0).time_limit_s == 3.0


# ----------------------------------------------------------------------------- d0


def test_initial_direction_is_the_paper_s_d0_for_a_pull_towards_the_robot() -> None:
    d0 = initial_direction(np.array([0.0, -1.0, 0.0]), math.pi / 4, 0.0)
    s = math.sin(-math.pi / 4)
    np.testing.assert_allclose(d0, [0.0, s, s], atol=1e-15)  # (0, sin(−π/4), sin(−π/4))


def test_initial_direction_is_a_unit_vector_at_the_requested_angle() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        tangent = rng.normal(size=3) * rng.uniform(0.1, 10.0)  # any length
        t = tangent / np.linalg.norm(tangent)
        error = rng.uniform(0.0, math.pi / 2)
        roll = rng.uniform(-math.pi, math.pi)
        d = initial_direction(tangent, error, roll)
        assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-12)
        assert d @ t == pytest.approx(math.cos(error), abs=1e-12)
        np.testing.assert_allclose(initial_direction(t, error, roll), d, atol=1e-12)


def test_roll_0_tilts_downward_and_a_quarter_roll_sideways() -> None:
    rng = np.random.default_rng(4)
    error = math.radians(30.0)
    for _ in range(100):
        t = rng.normal(size=3)
        t /= np.linalg.norm(t)
        if abs(t[2]) > 0.99:
            continue
        tilt = (initial_direction(t, error, 0.0) - math.cos(error) * t) / math.sin(error)
        # the unit vector across t that points most steeply down: -z projected, normalised
        down = np.array([0.0, 0.0, -1.0]) + t[2] * t
        np.testing.assert_allclose(tilt, down / np.linalg.norm(down), atol=1e-12)
        for roll in np.linspace(0.1, 2.0 * math.pi - 0.1, 7):  # any other roll is less steep
            assert initial_direction(t, error, roll)[2] > initial_direction(t, error, 0.0)[2]
        side = initial_direction(t, error, math.pi / 2)
        assert side[2] == pytest.approx(math.cos(error) * t[2], abs=1e-12)  # horizontal tilt
    horizontal = np.array([math.cos(0.3), math.sin(0.3), 0.0])
    assert initial_direction(horizontal, error, 0.0)[2] == pytest.approx(-math.sin(error))
    assert initial_direction(horizontal, error, math.pi)[2] == pytest.approx(math.sin(error))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_vertical_tangent_tilts_towards_world_x(sign: float) -> None:
    error = math.radians(40.0)
    t = np.array([0.0, 0.0, sign])
    np.testing.assert_allclose(
        initial_direction(2.0 * t, error, 0.0),
        math.cos(error) * t + math.sin(error) * np.array([1.0, 0.0, 0.0]),
        atol=1e-12,
    )
    assert np.all(np.isfinite(initial_direction(t, error, 1.0)))


# ----------------------------------------------------------------------------- describe


def test_describe_is_json_ready() -> None:
    spec = TrialSpec(
        cupboard_door(),
        Placement(0.02, -0.01, 0.1),
        v_d_m_s=0.02,
        d0_error_rad=math.radians(30.0),
        seed=5,
        method="epc",
    )
    described = spec.describe()
    text = json.dumps(described, allow_nan=False)  # strict JSON, no numpy left
    assert json.loads(text) == described
    assert described["v_d_m_s"] == 0.02 and described["method"] == "epc"
    assert described["d0_error_deg"] == pytest.approx(30.0)
    assert described["placement"] == {"forward_m": 0.02, "lateral_m": -0.01, "yaw_rad": 0.1}
    assert described["project"] is False and described["fixed_base"] is False
    assert described["d0"] is None and described["approach"] == "auto"
    assert set(described) == {
        "mechanism",
        "placement",
        "v_d_m_s",
        "window_s",
        "d0_error_deg",
        "d0_roll_deg",
        "d0",
        "method",
        "project",
        "seed",
        "goal",
        "time_limit_s",
        "fixed_base",
        "encoder_gear_ratio",
        "approach",
    }
    for change in ({"d0": (0.0, -1.0, 0.0)}, {"approach": "front"}, {"then_close": True}):
        other = TrialSpec(**{**vars(spec), **change}).describe()
        assert json.loads(json.dumps(other, allow_nan=False)) == other
        assert other != described  # d0, the approach and a closing identify the trial too
    assert TrialSpec(**{**vars(spec), "then_close": True}).describe()["then_close"] is True
    assert described == TrialSpec(**vars(spec)).describe()  # the same trial
    assert described != TrialSpec(**{**vars(spec), "seed": 6}).describe()


def test_gains_and_grasp_are_checked_and_identify_the_trial_only_when_set() -> None:
    spec = TrialSpec(drawer())
    assert not {"translation", "rotation", "grasp"} & set(spec.describe())  # journals kept
    gains = TrialSpec(
        drawer(),
        translation=TranslationalAdmittanceParams(damping_n_s_m=40.0),
        rotation=RotationalFollowerParams(damping_nm_s_rad=0.5),
        grasp=GraspParams(stiffness_n_m=2.0e3),
    ).describe()
    assert json.loads(json.dumps(gains, allow_nan=False)) == gains
    assert gains["translation"]["damping_n_s_m"] == (40.0 * np.eye(3)).tolist()
    assert gains["rotation"]["damping_nm_s_rad"] == (0.5 * np.eye(3)).tolist()
    assert gains["grasp"]["stiffness_n_m"] == 2.0e3
    for name in ("translation", "rotation", "grasp"):
        with pytest.raises(ParameterError, match=name):
            TrialSpec(drawer(), **{name: 40.0})


def test_the_grasp_of_the_spec_is_the_world_s() -> None:
    grasp = GraspParams(stiffness_n_m=2.0e3)
    assert build_world(TrialSpec(drawer(), grasp=grasp)).grasp is grasp


def test_describe_tells_two_mechanisms_of_the_same_type_apart() -> None:
    base = drawer()
    variants = [
        dataclasses.replace(base, travel_m=0.30),
        dataclasses.replace(base, handle_position_m=(0.765, 0.1, 0.75)),
        dataclasses.replace(base, mass_kg=3.0),
        dataclasses.replace(base, latch=Latch(breakaway_force_n=35.0, zone=0.01)),
        dataclasses.replace(base, friction_n=3.0),
    ]
    described = json.dumps(TrialSpec(base).describe())
    assert json.dumps(TrialSpec(drawer()).describe()) == described  # the same drawer again
    for other in variants:
        text = json.dumps(TrialSpec(other, goal=0.2, time_limit_s=30.0).describe())
        assert text != json.dumps(TrialSpec(base, goal=0.2, time_limit_s=30.0).describe())
        json.loads(text)
    door = cupboard_door()
    wider = dataclasses.replace(door, handle_radius_m=0.45)
    same = {"goal": 1.0, "time_limit_s": 30.0}
    assert TrialSpec(door, **same).describe() != TrialSpec(wider, **same).describe()


# ----------------------------------------------------------------------------- the series


def result_with(series: dict) -> TrialResult:
    return TrialResult(
        outcome="timeout",
        reason="test",
        opening=0.0,
        goal=0.36,
        time_to_open_s=None,
        sim_time_s=0.5,
        wall_time_s=0.1,
        metrics={},
        series=series,
    )


def test_save_series_writes_the_arrays_and_nothing_else(tmp_path: Path) -> None:
    series = {"t_s": np.arange(5.0), "base": np.arange(15.0).reshape(5, 3)}
    path = result_with(series).save_series(tmp_path / "deep" / "drawer-0.npz")
    assert path == tmp_path / "deep" / "drawer-0.npz"
    with np.load(path) as saved:
        assert set(saved.files) == set(series)
        for name, array in series.items():
            np.testing.assert_array_equal(saved[name], array)
    result_with({"t_s": np.ones(2)}).save_series(path)  # replaced
    with np.load(path) as saved:
        assert saved.files == ["t_s"]
    assert sorted(p.name for p in path.parent.iterdir()) == ["drawer-0.npz"]


class Unsavable:
    """An array-like that fails when numpy converts it: the write fails half-way."""

    def __array__(self, dtype: object = None, copy: object = None) -> np.ndarray:
        raise RuntimeError("cannot convert")


def test_save_series_leaves_no_temporary_file_when_writing_fails(tmp_path: Path) -> None:
    path = tmp_path / "drawer-0.npz"
    result_with({"t_s": np.arange(3.0)}).save_series(path)
    before = path.read_bytes()
    broken = result_with({"t_s": np.arange(1000.0), "z": Unsavable()})
    with pytest.raises(RuntimeError, match="cannot convert"):
        broken.save_series(path)
    assert path.read_bytes() == before  # the old series kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["drawer-0.npz"]
    with pytest.raises(RuntimeError):
        broken.save_series(tmp_path / "new.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["drawer-0.npz"]


# ----------------------------------------------------------------------------- closed loop


SPECS = {
    "drawer": TrialSpec(drawer(), Placement(0.02, -0.01, 0.05), seed=7, time_limit_s=SHORT_S),
    "microwave_fixed_base": TrialSpec(
        microwave_door(), seed=8, time_limit_s=SHORT_S, fixed_base=True
    ),
}


@pytest.fixture(scope="module")
def runs() -> dict[str, tuple[TrialResult, int]]:
    """Each spec run once: its result and the number of on_tick calls."""
    out = {}
    for name, spec in SPECS.items():
        ticks = []
        result = run_trial(spec, on_tick=lambda tick, world, ticks=ticks: ticks.append(tick))
        out[name] = (result, len(ticks))
    return out


@pytest.mark.parametrize("name", list(SPECS))
def test_a_short_trial_gives_an_outcome_series_and_metrics(runs: dict, name: str) -> None:
    spec = SPECS[name]
    result, ticks = runs[name]
    assert result.outcome in OUTCOMES and result.reason
    assert result.success == (result.outcome == "opened")
    assert result.goal == spec.goal and 0.0 < result.sim_time_s <= SHORT_S + 1e-9
    assert ticks == round(result.sim_time_s / 1e-3)  # on_tick after every control period
    assert result.wall_time_s > 0.0
    series = result.series
    assert set(series) == set(SERIES_SHAPES)
    n = math.ceil(ticks / SAMPLE_EVERY)
    for key, shape in SERIES_SHAPES.items():
        assert series[key].shape == (n, *shape), key
        assert series[key].dtype == np.float64
    np.testing.assert_allclose(np.diff(series["t_s"]), SAMPLE_EVERY * 1e-3, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(series["tangent"], axis=1), 1.0, atol=1e-9)
    valid = np.all(np.isfinite(series["direction"]), axis=1)
    assert valid.any()
    np.testing.assert_allclose(np.linalg.norm(series["direction"][valid], axis=1), 1.0)
    assert set(result.metrics) == METRICS
    for key, value in result.metrics.items():
        assert value is None or math.isfinite(value), key
    assert result.metrics["peak_force_n"] > 0.0
    assert result.opening == pytest.approx(series["opening"][-1], abs=0.01)
    summary = result.summary()
    assert json.loads(json.dumps(summary, allow_nan=False)) == summary
    assert "series" not in summary
    assert summary["identified"]["truth"]["type"] in ("prismatic", "revolute")


def test_a_fixed_base_stays_put(runs: dict) -> None:
    result, _ = runs["microwave_fixed_base"]
    base = result.series["base"]
    assert np.ptp(base, axis=0).max() < 1e-3
    assert result.metrics["base_travel_m"] < 1e-3


@pytest.mark.parametrize("name", list(SPECS))
def test_the_same_spec_and_world_give_identical_series(runs: dict, name: str) -> None:
    spec = SPECS[name]
    first, _ = runs[name]
    again = run_trial(spec, world=build_world(spec))
    assert again.outcome == first.outcome and again.metrics == first.metrics
    for key in SERIES_SHAPES:
        np.testing.assert_array_equal(again.series[key], first.series[key], err_msg=key)
    other = run_trial(dataclasses.replace(spec, seed=spec.seed + 1))  # other sensor noise
    assert not np.array_equal(other.series["f_norm_n"], first.series["f_norm_n"])


# ----------------------------------------------------------------------------- approach, d0


@pytest.mark.parametrize("mechanism", [drawer(), cupboard_door()], ids=["drawer", "cupboard"])
def test_the_approach_reaches_the_world(mechanism) -> None:
    built = []
    for approach in APPROACHES:
        try:
            world = build_world(TrialSpec(mechanism, approach=approach))
        except PlacementError as error:  # that approach gives no valid start: never another
            assert error.constraint in CONSTRAINTS
            continue
        assert world.stance.approach == approach
        assert world.collisions() == ()
        built.append(approach)
    assert "front" in built and len(built) >= 2  # a choice that matters (auto takes front)


def test_auto_takes_the_first_approach_with_a_valid_start() -> None:
    assert build_world(TrialSpec(drawer())).stance.approach == "front"


def test_an_approach_a_handle_does_not_offer_raises_placement_error() -> None:
    # a horizontal drawer bar has no side approach (the side would be vertical)
    with pytest.raises(PlacementError, match="side approach") as raised:
        build_world(TrialSpec(drawer(), approach="side"))
    assert raised.value.constraint == "approach"


D0_SHORT_S = 0.3


def test_every_stop_of_the_supervisor_is_an_outcome() -> None:
    """A status added to the supervisor (invalid_output, issue 14) must end a trial with an
    outcome, not a KeyError."""
    for status in Status:
        if status is not Status.RUNNING:
            assert _supervisor_outcome(status) in OUTCOMES, status


def test_a_reading_the_sensor_cannot_give_ends_the_trial_as_unstable() -> None:
    spec = TrialSpec(drawer(), time_limit_s=D0_SHORT_S)
    world = build_world(spec)
    measure, ticks = world.measure, []

    def spiked():
        m = measure()
        ticks.append(None)
        return m._replace(wrench_sensor=m.wrench_sensor + 1e5) if len(ticks) == 100 else m

    world.measure = spiked
    result = run_trial(spec, world)
    assert result.outcome == "unstable"
    assert "outside the sensor's range" in result.reason
    assert result.sim_time_s == pytest.approx(0.099, abs=1e-9)  # the tick it came in


def test_an_explicit_d0_is_the_controller_s_d0() -> None:
    d0 = np.array([-1.0, 0.3, -0.2])
    spec = TrialSpec(drawer(), d0=d0, d0_error_rad=0.1, time_limit_s=D0_SHORT_S)
    result = run_trial(spec)
    first = result.series["direction"][0]
    np.testing.assert_allclose(first, d0 / np.linalg.norm(d0), atol=1e-12)
    # not what the error and roll would have given (the drawer's tangent is -x when closed)
    np.testing.assert_allclose(result.series["tangent"][0], [-1.0, 0.0, 0.0], atol=1e-6)
    default = initial_direction(np.array([-1.0, 0.0, 0.0]), 0.1, 0.0)
    assert np.degrees(np.arccos(np.clip(first @ default, -1.0, 1.0))) > 10.0


def test_without_d0_the_controller_starts_from_the_error_and_roll() -> None:
    error, roll = math.radians(30.0), math.radians(60.0)
    spec = TrialSpec(drawer(), d0_error_rad=error, d0_roll_rad=roll, time_limit_s=D0_SHORT_S)
    result = run_trial(spec)
    tangent = result.series["tangent"][0]
    np.testing.assert_allclose(
        result.series["direction"][0], initial_direction(tangent, error, roll), atol=1e-9
    )
    assert result.series["direction_error_deg"][0] == pytest.approx(30.0, abs=1e-6)


@pytest.mark.parametrize(
    ("name", "chosen"),
    [
        # grasped from below, the wrist would meet the carcass's bottom panel as the drawer goes
        # in; from the front, the base following, the smallest margin along the path is 17 %
        # of a joint's range
        ("drawer_pushed-0025", "front"),
        # from the front or above, the base, held off the chest, cannot follow the lip to 70°
        ("lid-0022", "side"),
    ],
)
def test_the_stance_takes_an_approach_that_can_be_posed_at_the_goal(name: str, chosen: str) -> None:
    family, index = name.rsplit("-", 1)
    trial = draw_trial(suite_def("smoke").seed, int(index))
    assert trial.family == family
    assert build_world(trial.spec).stance.approach == chosen


def test_a_grasp_not_followed_from_its_first_posture_is_posed_again() -> None:
    """standard's door_pushed-0008 can be held from the front only; its first posture has
    both wrist joints near their limits (arm_6 1.73, arm_7 1.94 of 2.0 rad), the door turning
    in drives them onto them at once, and the trial timed out at 0.28 of 1.05 rad. Posed again
    from other seeds, the wrist starts well inside its range (and the trial opens)."""
    trial = draw_trial(suite_def("standard").seed, 8)
    assert trial.name == "door_pushed-0008"
    stance = build_world(trial.spec).stance
    assert stance.approach == "front"
    wrist = stance.q[-2:]  # arm_6, arm_7 [rad], ranges ±2.0
    assert np.all(np.abs(wrist) < 1.6)


def test_two_writers_of_one_series_never_collide(tmp_path: Path) -> None:
    """Two threads save the same series file at once (as two runs on one folder would): every
    save succeeds and what is on disk is always a whole file."""
    path = tmp_path / "drawer-0.npz"
    failures: list[BaseException] = []

    def write(value: float) -> None:
        result = result_with({"t_s": np.full(2000, value)})
        for _ in range(100):
            try:
                result.save_series(path)
            except Exception as error:  # the race: another writer's rename took our file
                failures.append(error)

    writers = [threading.Thread(target=write, args=(float(k),)) for k in range(2)]
    for writer in writers:
        writer.start()
    for writer in writers:
        writer.join()
    assert failures == []
    with np.load(path) as saved:
        assert saved["t_s"].shape == (2000,)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["drawer-0.npz"]
