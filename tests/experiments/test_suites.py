"""Tests of pliant.experiments.suites: reproducible, size-independent, in range, reachable, and
selected by family (the ranges each family draws from are tested in test_families.py)."""

from __future__ import annotations

import collections
import json
import math

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.experiments import suites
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
from pliant.sim.mechanisms import Prismatic, Revolute, mechanism_state
from pliant.sim.stance import CONSTRAINTS, START_CLEARANCE_M, Placement, PlacementError
from pliant.sim.world import World

RAW_DRAWS = 200  # mechanisms drawn per family for the range checks (no World: fast)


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
