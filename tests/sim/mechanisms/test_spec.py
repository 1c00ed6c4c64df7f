"""Tests of pliant.sim.mechanisms.spec: Validation of the mechanism specs."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.sim.mechanisms import (
    Latch,
    Prismatic,
    add_mechanism,
    cupboard_door,
    drawer,
    goal,
)
from pliant.sim.mechanisms.spec import closing_spring


def test_spec_validation() -> None:
    with pytest.raises(ParameterError, match="breakaway_force_n"):
        Latch(breakaway_force_n=-1.0)
    with pytest.raises(ParameterError, match="zone"):
        Latch(zone=0.0)
    with pytest.raises(ParameterError, match="friction_n"):
        dataclasses.replace(drawer(), friction_n=30.0)  # catch weaker than friction
    with pytest.raises(ParameterError, match="friction_nm"):
        dataclasses.replace(cupboard_door(), friction_nm=9.0)  # 20 N x 0.4 m = 8 N m
    with pytest.raises(ParameterError, match="leaf_axial_offset_m"):
        dataclasses.replace(cupboard_door(), leaf_axial_offset_m=0.5)
    with pytest.raises(ParameterError, match="carcass_size_m"):
        dataclasses.replace(drawer(), carcass_size_m=(0.5, 0.5, 0.03))
    with pytest.raises(ParameterError, match="name"):
        add_mechanism(mujoco.MjSpec(), drawer(), "a/b")


# ------------------------------------------------------------------ the newer fields


@pytest.mark.parametrize(
    ("make", "changes", "field"),
    [
        (drawer, {"closing_spring_n_m": -1.0}, "closing_spring_n_m"),
        (drawer, {"closing_spring_n_m": math.nan}, "closing_spring_n_m"),
        (drawer, {"closing_spring_preload_n": -0.5}, "closing_spring_preload_n"),
        (drawer, {"front_normal": (0.0, 0.0, 0.0)}, "front_normal"),
        (drawer, {"front_normal": (0.0, 1.0, 0.0)}, "front_normal"),  # along the bar
        (drawer, {"front_normal": (1.0, 2.0)}, "front_normal"),
        (drawer, {"goal_m": 0.0}, "goal_m"),
        (drawer, {"goal_m": -0.1}, "goal_m"),
        (drawer, {"goal_m": 0.41}, "goal_m"),  # past the 0.40 m travel
        (drawer, {"goal_m": math.inf}, "goal_m"),
        (cupboard_door, {"closing_spring_nm_rad": -0.1}, "closing_spring_nm_rad"),
        (cupboard_door, {"closing_spring_preload_nm": -0.1}, "closing_spring_preload_nm"),
        (cupboard_door, {"pushed": 1}, "pushed"),
        (cupboard_door, {"pushed": "yes"}, "pushed"),
        (cupboard_door, {"hinge_offset_m": 0.11}, "hinge_offset_m"),
        (cupboard_door, {"hinge_offset_m": -0.11}, "hinge_offset_m"),
        (cupboard_door, {"hinge_offset_m": math.nan}, "hinge_offset_m"),
        (cupboard_door, {"goal_rad": 0.0}, "goal_rad"),
        (cupboard_door, {"goal_rad": 1.95}, "goal_rad"),  # past the 1.9 rad end stop
    ],
)
def test_new_fields_are_validated_naming_the_field(make, changes, field) -> None:
    with pytest.raises(ParameterError, match=field):
        dataclasses.replace(make(), **changes)


@pytest.mark.parametrize(
    ("make", "stiffness", "preload"),
    [
        (drawer, "closing_spring_n_m", "closing_spring_preload_n"),
        (cupboard_door, "closing_spring_nm_rad", "closing_spring_preload_nm"),
    ],
)
def test_a_preload_needs_a_stiffness(make, stiffness, preload) -> None:
    with pytest.raises(ParameterError, match=f"{preload} needs {stiffness} > 0"):
        dataclasses.replace(make(), **{stiffness: 0.0, preload: 2.0})
    sprung = dataclasses.replace(make(), **{stiffness: 3.0, preload: 2.0})
    assert closing_spring(sprung) == (3.0, 2.0)
    assert closing_spring(dataclasses.replace(make(), **{stiffness: 3.0})) == (3.0, 0.0)
    assert closing_spring(make()) == (getattr(make(), stiffness), 0.0)  # the preset's own


@pytest.mark.parametrize(
    ("make", "field", "zone"), [(drawer, "goal_m", 0.02), (cupboard_door, "goal_rad", 0.05)]
)
def test_a_goal_must_lie_past_the_latch(make, field, zone) -> None:
    mech = dataclasses.replace(make(), latch=Latch(10.0, zone))
    with pytest.raises(ParameterError, match=f"{field} must be > latch.zone"):
        dataclasses.replace(mech, **{field: zone})
    assert getattr(dataclasses.replace(mech, **{field: 2.0 * zone}), field) == 2.0 * zone


def test_new_fields_default_to_the_documented_values() -> None:
    d = drawer()
    np.testing.assert_array_equal(d.front_normal, d.axis)  # pulled towards the robot
    assert (d.closing_spring_n_m, d.closing_spring_preload_n, d.goal_m) == (0.0, 0.0, None)
    door = cupboard_door()
    assert (door.pushed, door.hinge_offset_m, door.goal_rad) == (False, 0.0, None)
    assert door.closing_spring_preload_nm == 0.0
    # a pushed drawer: the front faces the robot, the drawer slides away from it
    pushed = Prismatic(
        axis=(1.0, 0.0, 0.0),
        handle_position_m=(0.765, 0.0, 0.75),
        travel_m=0.3,
        front_normal=(-1.0, 0.0, 0.0),
    )
    np.testing.assert_array_equal(pushed.front_normal, [-1.0, 0.0, 0.0])
    assert type(dataclasses.replace(door, hinge_offset_m=0).hinge_offset_m) is float


def test_goal_is_the_specs_own_or_the_default() -> None:
    assert goal(drawer()) == pytest.approx(0.9 * 0.40)
    assert goal(dataclasses.replace(drawer(), goal_m=0.25)) == 0.25
    assert goal(cupboard_door()) == pytest.approx(math.radians(80.0))  # the range is 1.9 rad
    small = dataclasses.replace(cupboard_door(), opening_range_rad=1.2)
    assert goal(small) == pytest.approx(0.95 * 1.2)  # 95 % of a range below 80°
    assert goal(dataclasses.replace(small, goal_rad=1.2)) == 1.2  # the end stop itself
    assert goal(dataclasses.replace(cupboard_door(), goal_rad=0.5)) == 0.5


def test_hinge_offset_moves_the_handle_and_the_path_radius() -> None:
    """The handle is hinge_point + r·u + (standoff + offset)·front_normal."""
    door = dataclasses.replace(cupboard_door(), handle_standoff_m=0.04, hinge_offset_m=0.01)
    expected = door.hinge_point_m + 0.40 * door.handle_direction + 0.05 * door.front_normal
    np.testing.assert_allclose(door.handle_position_m, expected, atol=1e-15)
    assert door.path_radius_m == pytest.approx(math.hypot(0.40, 0.05), abs=1e-15)
    ahead = dataclasses.replace(door, hinge_offset_m=-0.02)  # the axis in front of the face
    assert ahead.path_radius_m == pytest.approx(math.hypot(0.40, 0.02), abs=1e-15)
