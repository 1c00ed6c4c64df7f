"""Tests of pliant.sim.mechanisms.schema.

The TOML schema: the example files are the presets; bad files name the file and the key.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.sim.mechanisms import (
    PRESETS,
    Prismatic,
    Revolute,
    load_mechanism,
    mechanism_from_dict,
)
from tests.sim.mechanisms.helpers import (
    ASSETS,
    same,
)


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_example_toml_matches_preset(preset: str) -> None:
    assert same(load_mechanism(ASSETS / f"{preset}.toml"), PRESETS[preset]())


def test_every_example_is_a_preset() -> None:
    assert sorted(p.stem for p in ASSETS.glob("*.toml")) == sorted(PRESETS)


GOOD_DRAWER = """
type = "prismatic"
axis = [-1.0, 0.0, 0.0]
handle_position_m = [0.765, 0.0, 0.75]
travel_m = 0.4
"""


GOOD_DOOR = """
type = "revolute"
hinge_axis = [0.0, 0.0, 1.0]
hinge_point_m = [0.765, -0.2, 1.0]
handle_radius_m = 0.4
opening_range_rad = 1.9
"""


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        (GOOD_DRAWER + "colour = 'red'\n", ["unknown key 'colour'", "allowed keys", "travel_m"]),
        (GOOD_DRAWER + "mass_kg = -1.0\n", ["mass_kg"]),
        (GOOD_DRAWER.replace("0.4\n", "0.0\n"), ["travel_m"]),
        (GOOD_DRAWER + "mass_kg = 'heavy'\n", ["mass_kg", "real number"]),
        (GOOD_DRAWER + "mass_kg = true\n", ["mass_kg", "number"]),
        (GOOD_DRAWER + "plinth = 1\n", ["plinth", "true or false"]),
        (GOOD_DRAWER.replace("[-1.0, 0.0, 0.0]", "-1.0"), ["axis", "3 numbers"]),
        (GOOD_DRAWER.replace("[-1.0, 0.0, 0.0]", "[-1.0, 0.0]"), ["axis"]),
        (GOOD_DRAWER + "handle_bar_axis = [-1.0, 0.0, 0.0]\n", ["handle_bar_axis", "axis"]),
        (GOOD_DRAWER.replace("travel_m = 0.4\n", ""), ["missing required key 'travel_m'"]),
        (GOOD_DRAWER + "[latch]\nbreakaway_force_n = -5.0\n", ["latch.breakaway_force_n"]),
        (GOOD_DRAWER + "[latch]\nforce = 5.0\n", ["unknown key 'latch.force'", "zone"]),
        (GOOD_DRAWER + "[latch]\nzone = 0.5\n", ["latch.zone", "travel_m"]),
        (GOOD_DRAWER + "latch = 5.0\n", ["latch", "table"]),
        (GOOD_DOOR + "front_normal = [0.0, 0.5, 1.0]\n", ["front_normal", "perpendicular"]),
        (GOOD_DOOR.replace("1.9\n", "4.0\n"), ["opening_range_rad"]),
        (GOOD_DOOR.replace("0.4\n", "0.9\n"), ["handle_radius_m", "leaf"]),
        (GOOD_DOOR.replace('"revolute"', '"hinge"'), ["type", "'prismatic'", "'hinge'"]),
        (GOOD_DOOR.replace('type = "revolute"\n', ""), ["type"]),
        (GOOD_DOOR + "travel_m = 0.4\n", ["unknown key 'travel_m'"]),
        ("type = [\n", ["invalid TOML"]),
    ],
)
def test_bad_toml_names_file_and_key(tmp_path: Path, text: str, needles: list[str]) -> None:
    path = tmp_path / "bad_mechanism.toml"
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        load_mechanism(path)
    assert isinstance(error.value, ParameterError)
    message = str(error.value)
    assert "bad_mechanism.toml" in message
    for needle in needles:
        assert needle in message, message


def test_minimal_dicts_give_valid_defaults() -> None:
    assert isinstance(mechanism_from_dict(tomllib.loads(GOOD_DRAWER)), Prismatic)
    door = mechanism_from_dict(tomllib.loads(GOOD_DOOR))
    assert isinstance(door, Revolute)
    np.testing.assert_allclose(door.handle_direction, [0.0, 1.0, 0.0])
