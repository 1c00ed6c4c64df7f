"""Tests of pliant.sim.mechanisms.schema.

The TOML schema: the example files are the presets; bad files name the file and the key.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.sim.mechanisms import (
    PRESETS,
    Latch,
    Prismatic,
    Revolute,
    describe_mechanism,
    drawer,
    load_mechanism,
    mechanism_from_dict,
    schema,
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
        (GOOD_DRAWER + "mass_kg = -1.0\n", ["mass_kg must be > 0, got -1.0"]),  # not "(0, inf]"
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
        (GOOD_DOOR.replace('type = "revolute"\n', ""), ["missing required key 'type'"]),
        (GOOD_DRAWER + "mass_kg = inf\n", ["mass_kg must be finite, got inf"]),
        (GOOD_DRAWER.replace("[-1.0, 0.0, 0.0]", "[nan, 0.0, 0.0]"), ["axis must be finite"]),
        (GOOD_DRAWER + "[latch]\nzone = -inf\n", ["latch.zone must be finite"]),
        ("[mechanism]\n" + GOOD_DRAWER, ["unknown table '[mechanism]'", "[latch]"]),
        (GOOD_DRAWER + "[handle]\nwidth_m = 0.1\n", ["unknown table '[handle]'"]),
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


# ------------------------------------------------------------------ every field, round trip

FULL_DRAWER = Prismatic(
    axis=(0.6, 0.8, 0.0),  # a sliding door: across the front
    handle_position_m=(0.765, 0.1, 0.9),
    travel_m=0.45,
    closing_spring_n_m=12.0,
    closing_spring_preload_n=3.5,
    latch=Latch(12.0, 0.015),
    handle_bar_axis=(0.0, 0.0, 1.0),
    front_normal=(-0.8, 0.6, 0.0),
    goal_m=0.3,
    plinth=True,
)
FULL_DOOR = Revolute(
    hinge_axis=(0.0, 0.0, -1.0),
    hinge_point_m=(0.80, 0.2, 1.1),
    handle_radius_m=0.35,
    opening_range_rad=1.6,
    front_normal=(-1.0, 0.0, 0.0),
    closing_spring_nm_rad=0.8,
    closing_spring_preload_nm=0.4,
    latch=Latch(15.0, 0.03),
    pushed=True,
    hinge_offset_m=0.012,
    goal_rad=1.2,
)


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(float(value))


def _to_toml(fields: dict) -> str:
    """A minimal TOML writer for describe_mechanism's dict: None fields left out."""
    lines, latch = [], None
    for key, value in fields.items():
        if key == "latch":
            latch = value
        elif value is not None:
            lines.append(f"{key} = {_toml_value(value)}")
    lines.append("[latch]")
    lines += [f"{key} = {_toml_value(value)}" for key, value in latch.items()]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("mech", [FULL_DRAWER, FULL_DOOR], ids=["prismatic", "revolute"])
def test_every_new_field_survives_a_toml_round_trip(tmp_path: Path, mech) -> None:
    described = describe_mechanism(mech)
    for key in (
        ("closing_spring_n_m", "closing_spring_preload_n", "front_normal", "goal_m")
        if isinstance(mech, Prismatic)
        else ("closing_spring_preload_nm", "pushed", "hinge_offset_m", "goal_rad")
    ):
        assert key in described, key
    json.dumps(described)  # JSON-ready
    path = tmp_path / "full.toml"
    path.write_text(_to_toml(described))
    loaded = load_mechanism(path)
    assert same(loaded, mech)
    # and without the file: the dict, None fields dropped
    values = {key: value for key, value in described.items() if value is not None}
    assert same(mechanism_from_dict(values), mech)


def test_describe_keeps_a_default_goal_as_none_and_the_round_trip_keeps_it() -> None:
    described = describe_mechanism(drawer())
    assert described["goal_m"] is None
    values = {key: value for key, value in described.items() if value is not None}
    rebuilt = mechanism_from_dict(values)
    assert rebuilt.goal_m is None and same(rebuilt, drawer())


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        (GOOD_DOOR + "pushed = 1\n", ["pushed", "true or false"]),
        (GOOD_DOOR + "hinge_offset_m = true\n", ["hinge_offset_m", "number"]),
        (GOOD_DOOR + "hinge_offset_m = 0.2\n", ["hinge_offset_m"]),
        (GOOD_DOOR + "goal_rad = 2.0\n", ["goal_rad"]),
        (GOOD_DOOR + "closing_spring_preload_nm = 1.0\n", ["closing_spring_preload_nm", "needs"]),
        (GOOD_DRAWER + "goal_m = 0.5\n", ["goal_m"]),
        (GOOD_DRAWER + "closing_spring_preload_n = 2.0\n", ["closing_spring_preload_n", "needs"]),
        (GOOD_DRAWER + "front_normal = [0.0, 1.0, 0.0]\n", ["front_normal", "handle_bar_axis"]),
        (GOOD_DRAWER + "pushed = true\n", ["unknown key 'pushed'"]),  # a drawer has no pushed
    ],
)
def test_bad_new_fields_in_toml_name_file_and_key(
    tmp_path: Path, text: str, needles: list[str]
) -> None:
    path = tmp_path / "bad_mechanism.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as error:
        load_mechanism(path)
    message = str(error.value)
    assert "bad_mechanism.toml" in message
    for needle in needles:
        assert needle in message, message


def test_pushed_reads_as_a_flag_from_toml(tmp_path: Path) -> None:
    path = tmp_path / "pushed.toml"
    path.write_text(GOOD_DOOR + "pushed = true\nhinge_offset_m = 0.01\ngoal_rad = 1.0\n")
    door = load_mechanism(path)
    assert door.pushed is True and door.hinge_offset_m == 0.01 and door.goal_rad == 1.0


def test_a_file_that_is_not_text_is_refused_naming_it(tmp_path: Path) -> None:
    path = tmp_path / "image.toml"
    path.write_bytes(b"type = 'prismatic'\n\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(ParameterError, match=r"image\.toml: not a TOML text file \(not UTF-8"):
        load_mechanism(path)


def test_a_file_beyond_the_size_limit_is_refused_before_it_is_parsed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "huge.toml"
    padding = "# padding\n" * (schema.MAX_TOML_BYTES // 10)  # valid TOML, over 1 MiB
    path.write_text(GOOD_DRAWER + padding)
    assert path.stat().st_size > schema.MAX_TOML_BYTES

    def no_parse(text: str) -> None:
        raise AssertionError("parsed")

    monkeypatch.setattr(tomllib, "loads", no_parse)
    with pytest.raises(ParameterError, match=r"huge\.toml: larger than 1024 KiB"):
        load_mechanism(path)
    monkeypatch.undo()
    path.write_text(GOOD_DRAWER + "# padding\n" * 1000)  # under the limit: read as usual
    assert isinstance(load_mechanism(path), Prismatic)
