"""Tests of pliant.experiments.suites: reproducible, size-independent, in range, reachable."""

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
    assert [trial.name for trial in smoke[:4]] == [
        "drawer-0000",
        "door_left-0001",
        "door_right-0002",
        "drawer-0003",
    ]
    counts = collections.Counter(trial.family for trial in smoke)
    assert set(counts) == set(FAMILIES) and max(counts.values()) - min(counts.values()) <= 1
    for trial in smoke:
        assert family_of(trial.name) == trial.family
        assert isinstance(trial.spec.mechanism, Prismatic) == (trial.family == "drawer")


def test_every_smoke_trial_builds_a_world_touching_nothing(
    smoke: list[suites.SuiteTrial],
) -> None:
    for trial in smoke:
        world = World(trial.spec.mechanism, trial.spec.placement, seed=trial.spec.seed)
        assert world.collisions() == ()
        assert world.self_clearance_m() >= suites.START_CLEARANCE_M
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


def test_drawers_are_in_range() -> None:
    rng = np.random.default_rng(1)
    latched = 0
    for _ in range(RAW_DRAWS):
        mech = draw_mechanism(rng, "drawer")
        assert isinstance(mech, Prismatic)
        tilt = math.degrees(math.acos(-mech.axis[0]))
        assert tilt <= 15.0 + 1e-9
        assert abs(float(mech.handle_bar_axis @ mech.axis)) < 1e-9
        assert 0.25 <= mech.travel_m <= 0.5 and 0.6 <= mech.handle_position_m[2] <= 1.1
        assert 1.0 <= mech.mass_kg <= 4.0 and 0.5 <= mech.friction_n <= 5.0
        assert mech.box_size_m[0] > mech.travel_m
        front_x = mech.handle_position_m[0] + mech.handle_standoff_m
        assert front_x == pytest.approx(suites.FRONT_X_M)
        force = mech.latch.breakaway_force_n
        assert force == 0.0 or 5.0 <= force <= 40.0
        latched += force > 0.0
    assert 0.5 * RAW_DRAWS < latched < RAW_DRAWS  # most with a latch, some with none


@pytest.mark.parametrize("family", ["door_left", "door_right"])
def test_doors_are_in_range(family: str) -> None:
    rng = np.random.default_rng(2)
    sprung = 0
    for _ in range(RAW_DRAWS):
        mech = draw_mechanism(rng, family)
        assert isinstance(mech, Revolute)
        # left: hinge at +y of the handle, axis down; right: at -y, axis up
        side = 1.0 if family == "door_left" else -1.0
        assert mech.hinge_axis.tolist() == [0.0, 0.0, -side]
        handle = mech.hinge_point_m + mech.handle_radius_m * mech.handle_direction
        assert (mech.hinge_point_m[1] - handle[1]) == pytest.approx(side * mech.handle_radius_m)
        assert 0.25 <= mech.handle_radius_m <= 0.9 and 0.8 <= handle[2] <= 1.2
        thickness, width, height = mech.leaf_size_m
        assert mech.handle_radius_m < width <= mech.handle_radius_m + 0.08
        assert 0.4 <= height <= 2.0 and 0.016 <= thickness <= 0.03
        centre_z = handle[2] + mech.leaf_axial_offset_m * mech.hinge_axis[2]
        assert centre_z - height / 2.0 >= suites.DOOR_FLOOR_GAP_M - 1e-9
        assert abs(handle[2] - centre_z) <= height / 2.0 - suites.DOOR_HANDLE_MARGIN_M + 1e-9
        assert 0.05 <= mech.friction_nm <= 0.5 and 0.05 <= mech.damping_nm_s_rad <= 0.5
        assert 0.0 <= mech.closing_spring_nm_rad <= 1.0
        assert mech.opening_range_rad > math.radians(80.0)
        force = mech.latch.breakaway_force_n
        assert force == 0.0 or 5.0 <= force <= 40.0
        sprung += mech.closing_spring_nm_rad > 0.0
    assert 0.25 * RAW_DRAWS < sprung < 0.75 * RAW_DRAWS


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
    with pytest.raises(ParameterError, match="trials must be <= 21"):
        suite("smoke", 22)
    with pytest.raises(ParameterError, match="trials must be an integer >= 1"):
        suite("smoke", 0)
    with pytest.raises(ParameterError, match="family must be one of"):
        draw_mechanism(np.random.default_rng(0), "lid")
    with pytest.raises(ParameterError, match="trial names must be"):
        family_of("wardrobe-0001")
    with pytest.raises(ParameterError, match="index"):
        draw_trial(7, -1)
