"""Tests of pliant.experiments.suites: reproducible, size-independent, in range, reachable, and
selected by family (the ranges each family draws from are tested in test_families.py)."""

from __future__ import annotations

import collections
import dataclasses
import json
import math

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.experiments import suites
from pliant.experiments.families import describe_family
from pliant.experiments.journal import json_ready
from pliant.experiments.suites import (
    FAMILIES,
    SUITES,
    draw_mechanism,
    draw_trial,
    family_of,
    generate,
    suite,
)
from pliant.experiments.trial import initial_direction
from pliant.sim.mechanisms import Prismatic, Revolute, drawer, mechanism_state
from pliant.sim.stance import CONSTRAINTS, START_CLEARANCE_M, Placement, PlacementError
from pliant.sim.world import World


@pytest.fixture(scope="module")
def smoke() -> list[suites.SuiteTrial]:
    return generate(SUITES["smoke"].seed, SUITES["smoke"].trials)


def described(trials: list[suites.SuiteTrial]) -> list[tuple[str, dict]]:
    return [(trial.name, json_ready(trial.spec.describe())) for trial in trials]


def test_suites_are_reproducible(smoke: list[suites.SuiteTrial]) -> None:
    again = suite("smoke")
    assert [(name, json_ready(spec.describe())) for name, spec in again] == described(smoke)
    other = generate(SUITES["smoke"].seed + 1, 3)
    assert described(other) != described(smoke[:3])


def test_trial_i_does_not_depend_on_the_suite_size(smoke: list[suites.SuiteTrial]) -> None:
    assert described(generate(SUITES["smoke"].seed, 4)) == described(smoke[:4])
    assert described([draw_trial(SUITES["smoke"].seed, 11)]) == described([smoke[11]])
    assert [name for name, _ in suite("smoke", 5)] == [trial.name for trial in smoke[:5]]


def test_names_and_families_are_balanced(smoke: list[suites.SuiteTrial]) -> None:
    assert len(smoke) == SUITES["smoke"].trials
    assert len(FAMILIES) == 9 and SUITES["smoke"].trials == 27
    assert [trial.name for trial in smoke[:10]] == [
        "drawer-0000",
        "door_left-0001",
        "door_right-0002",
        "door_bottom-0003",
        "lid-0004",
        "flap-0005",
        "sliding_door-0006",
        "drawer_pushed-0007",
        "door_pushed-0008",
        "drawer-0009",
    ]
    counts = collections.Counter(trial.family for trial in smoke)
    assert counts == {name: 3 for name in FAMILIES}  # round robin: 3 trials per family
    sliding = {"drawer", "sliding_door", "drawer_pushed"}
    for trial in smoke:
        assert family_of(trial.name) == trial.family
        assert trial.index == int(trial.name.rpartition("-")[2])
        assert isinstance(trial.spec.mechanism, Prismatic) == (trial.family in sliding)
        assert isinstance(trial.spec.mechanism, Prismatic | Revolute)


def test_every_smoke_trial_builds_a_world_touching_nothing(
    smoke: list[suites.SuiteTrial],
) -> None:
    for trial in smoke:
        world = World(
            trial.spec.mechanism,
            trial.spec.placement,
            seed=trial.spec.seed,
            approach=trial.spec.approach,
        )
        assert world.collisions() == ()
        assert world.self_clearance_m() >= START_CLEARANCE_M
        assert trial.mechanism_draws >= 1 and trial.placement_draws >= 1


def test_controller_inputs_and_placements_are_in_range(smoke: list[suites.SuiteTrial]) -> None:
    specs = [trial.spec for trial in smoke]
    for spec in specs:
        assert 0.01 <= spec.v_d_m_s <= 0.05 and 0.3 <= spec.window_s <= 1.0
        assert 0.0 <= spec.d0_error_rad <= math.radians(60.0)
        assert -math.pi <= spec.d0_roll_rad <= math.pi
        assert abs(spec.placement.forward_m) <= 0.1 and abs(spec.placement.lateral_m) <= 0.1
        assert abs(spec.placement.yaw_rad) <= math.radians(15.0)
        assert spec.method == "gated" and spec.project
        assert spec.d0 is None and spec.approach == "auto"  # d0 from the error and roll
    assert len({spec.seed for spec in specs}) == len(specs)
    assert np.ptp([spec.v_d_m_s for spec in specs]) > 0.02


def test_d0_lies_in_the_opening_hemisphere(smoke: list[suites.SuiteTrial]) -> None:
    for trial in smoke[:6]:
        world = World(trial.spec.mechanism, trial.spec.placement)
        tangent = mechanism_state(world.model, world.data, world.names).t_world_handle
        d0 = initial_direction(tangent, trial.spec.d0_error_rad, trial.spec.d0_roll_rad)
        assert d0 @ tangent == pytest.approx(math.cos(trial.spec.d0_error_rad))
        assert d0 @ tangent >= 0.5 - 1e-9


def test_descriptions_identify_the_mechanism(smoke: list[suites.SuiteTrial]) -> None:
    drawer, door = smoke[0].spec, smoke[1].spec
    text = json.dumps(json_ready(drawer.describe()))  # JSON-ready
    mech = json.loads(text)["mechanism"]
    assert mech["type"] == "prismatic" and mech["travel_m"] == drawer.mechanism.travel_m
    assert mech["axis"] == drawer.mechanism.axis.tolist()
    assert mech["latch"]["breakaway_force_n"] == drawer.mechanism.latch.breakaway_force_n
    assert mech["friction_n"] == drawer.mechanism.friction_n
    door_mech = door.describe()["mechanism"]
    assert door_mech["type"] == "revolute"
    assert door_mech["handle_radius_m"] == door.mechanism.handle_radius_m
    assert door_mech["hinge_axis"] == door.mechanism.hinge_axis.tolist()


def test_bad_arguments_raise() -> None:
    with pytest.raises(ParameterError, match="suite must be one of smoke, standard"):
        suite("huge")
    with pytest.raises(ParameterError, match="trials must be <= 27"):
        suite("smoke", 28)
    with pytest.raises(ParameterError, match="trials must be an integer >= 1"):
        suite("smoke", 0)
    with pytest.raises(ParameterError, match="family must be one of drawer, door_left"):
        draw_mechanism(np.random.default_rng(0), "wardrobe")
    with pytest.raises(ParameterError, match="trial names must be"):
        family_of("wardrobe-0001")
    with pytest.raises(ParameterError, match="index"):
        draw_trial(7, -1)


# ------------------------------------------------------------------------------ families


@pytest.mark.parametrize("chosen", [["lid"], ["door_pushed", "drawer"]], ids=["one", "two"])
def test_families_select_the_same_trials_out_of_the_suite(
    smoke: list[suites.SuiteTrial], chosen: list[str]
) -> None:
    picked = suites.suite_trials("smoke", families=chosen)
    expected = [trial for trial in smoke if trial.family in chosen]
    assert len(picked) == 3 * len(chosen)
    assert [trial.name for trial in picked] == [trial.name for trial in expected]  # suite order
    assert {trial.family for trial in picked} == set(chosen)
    assert described(picked) == described(expected)
    pairs = suite("smoke", families=chosen)
    assert [(name, json_ready(spec.describe())) for name, spec in pairs] == described(expected)


def test_two_workers_draw_the_same_trials_in_the_same_order(
    smoke: list[suites.SuiteTrial],
) -> None:
    picked = suites.suite_trials("smoke", families=["lid", "drawer"], workers=2)
    expected = [trial for trial in smoke if trial.family in ("lid", "drawer")]
    assert [trial.name for trial in picked] == [trial.name for trial in expected]
    assert described(picked) == described(expected)
    assert [trial.redraws for trial in picked] == [trial.redraws for trial in expected]


def test_workers_must_be_positive() -> None:
    with pytest.raises(ParameterError, match="workers"):
        suites.suite_trials("smoke", workers=0)


def test_families_and_trials_select_out_of_the_prefix(smoke: list[suites.SuiteTrial]) -> None:
    picked = suite("smoke", 12, families=["drawer", "door_right"])
    names = ["drawer-0000", "door_right-0002", "drawer-0009", "door_right-0011"]
    assert [name for name, _ in picked] == names
    assert [json_ready(spec.describe()) for _, spec in picked] == [
        json_ready(smoke[i].spec.describe()) for i in (0, 2, 9, 11)
    ]


@pytest.mark.parametrize("families", [["wardrobe"], ["lid", "oven"], ["Lid"]])
def test_an_unknown_family_raises_listing_the_known_ones(families: list[str]) -> None:
    known = ", ".join(FAMILIES)
    with pytest.raises(ParameterError, match=f"family must be one of {known}, got '"):
        suite("smoke", families=families)
    with pytest.raises(ParameterError, match="family must be one of"):
        suites.suite_description("smoke", families=families)


def test_no_family_raises() -> None:
    with pytest.raises(ParameterError, match="at least one family"):
        suite("smoke", families=[])


def test_the_description_lists_each_family_s_ranges() -> None:
    whole = suites.suite_description("smoke")
    assert list(whole["families"]) == list(FAMILIES)
    assert json.loads(json.dumps(json_ready(whole), allow_nan=False)) == json_ready(whole)
    for name, ranges in whole["families"].items():
        assert ranges == describe_family(FAMILIES[name]) and ranges["name"] == name
    assert whole["families"]["drawer"]["handle_z_m"] == (0.2, 1.5)
    assert whole["families"]["lid"]["goal_deg"] == 70.0
    assert whole["front_x_m"] == suites.FRONT_X_M == 0.8
    some = suites.suite_description("smoke", families=["flap", "lid"])
    assert list(some["families"]) == ["flap", "lid"]
    assert some["seed"] == SUITES["smoke"].seed and some["trials"] == 27


# ------------------------------------------------------------------------------ redraws


UNREACHABLE = Placement(0.3, -0.3, -math.pi / 4)  # 30 cm in, 30 cm right, turned 45° right


def test_start_failure_names_the_constraint() -> None:
    high = dataclasses.replace(drawer(), handle_position_m=(0.765, 0.0, 3.0))  # 3 m up
    assert suites.start_failure(high, Placement()) in CONSTRAINTS
    with pytest.raises(PlacementError) as raised:
        World(high)
    assert suites.start_failure(high, Placement()) == raised.value.constraint
    assert suites.start_failure(drawer(), Placement()) is None
    assert suites.start_failure(drawer(), UNREACHABLE) in CONSTRAINTS


def test_redraws_record_the_constraint_of_each_refused_draw(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    drawn: list[Placement] = []
    real = suites.draw_placement

    def first_unreachable(rng: np.random.Generator) -> Placement:
        drawn.append(UNREACHABLE if not drawn else real(rng))
        return drawn[-1]

    monkeypatch.setattr(suites, "draw_placement", first_unreachable)
    trial = draw_trial(SUITES["smoke"].seed, 0)
    constraint = suites.start_failure(trial.spec.mechanism, UNREACHABLE)
    assert constraint in CONSTRAINTS  # the premise: that placement is refused
    assert trial.redraws == (constraint,)
    assert (trial.mechanism_draws, trial.placement_draws) == (1, 2)
    assert len(drawn) == 2 and trial.spec.placement is drawn[1]
    assert trial.name == "drawer-0000" and isinstance(trial.spec.mechanism, Prismatic)


def test_redraws_follow_the_failures_and_count_both_draws(monkeypatch: pytest.MonkeyPatch) -> None:
    script = iter(["reach", "contact", "joint limit", "clearance", "reach", None])
    calls: list[tuple[object, Placement]] = []

    def scripted(mechanism: object, placement: Placement) -> str | None:
        calls.append((mechanism, placement))
        return next(script)

    monkeypatch.setattr(suites, "start_failure", scripted)
    trial = draw_trial(SUITES["smoke"].seed, 4)
    assert trial.redraws == ("reach", "contact", "joint limit", "clearance", "reach")
    assert (trial.mechanism_draws, trial.placement_draws) == (2, 2)
    assert len(calls) == 6 and trial.spec.placement is calls[-1][1]
    assert trial.spec.mechanism is calls[-1][0] and calls[0][0] is not calls[-1][0]
    assert {id(mech) for mech, _ in calls[:4]} == {id(calls[0][0])}  # 4 placements, then redraw
    assert set(trial.redraws) <= set(CONSTRAINTS)


def test_a_trial_that_never_starts_raises_with_the_counts(monkeypatch: pytest.MonkeyPatch) -> None:
    failures = iter(["contact", "reach"] * 100)
    monkeypatch.setattr(suites, "start_failure", lambda mechanism, placement: next(failures))
    attempts = suites.MECHANISM_ATTEMPTS * suites.PLACEMENT_ATTEMPTS
    with pytest.raises(PlacementError, match=rf"lid-0004 \(seed 7\).*contact {attempts // 2}"):
        draw_trial(7, 4)
