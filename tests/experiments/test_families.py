"""Tests of pliant.experiments.families: every family's raw draws (no World, fast) stay within
its documented ranges, make valid specs and models, face the robot and open the documented way.

The ranges are read from each family's dataclass (what ``summary.json`` reports); the numbers the
module's docstring names are checked against those dataclasses once.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, NamedTuple

import mujoco
import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.experiments.families import (
    COMMON,
    FAMILIES,
    FRONT_X_M,
    GRAVITY_M_S2,
    PUSHED_CLEARANCE_M,
    DoorFamily,
    DrawerFamily,
    HorizontalHingeFamily,
    SlidingDoorFamily,
    describe_family,
    draw_mechanism,
    family,
)
from pliant.experiments.journal import json_ready
from pliant.experiments.trial import TrialSpec
from pliant.sim.mechanisms import (
    PANEL_M,
    Mechanism,
    MechanismNames,
    Prismatic,
    Revolute,
    add_mechanism,
    describe_mechanism,
    goal,
    mechanism_from_dict,
)
from pliant.sim.world import standing_side

N_DRAWS = 200  # raw draws per family
NAMES = (
    "drawer",
    "door_left",
    "door_right",
    "door_bottom",
    "lid",
    "flap",
    "sliding_door",
    "drawer_pushed",
    "door_pushed",
)
PUSHED = ("drawer_pushed", "door_pushed")
SLOWEST_V_D = 0.01  # the suites' slowest v_d [m/s]: the longest default time limit
TOL = 1e-9


def within(value: float, bounds: tuple[float, float], tol: float = TOL) -> bool:
    return bounds[0] - tol <= value <= bounds[1] + tol


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


class Compiled(NamedTuple):
    """A mechanism built alone into an MjSpec and compiled, in its closed state."""

    mechanism: Mechanism
    model: mujoco.MjModel
    data: mujoco.MjData
    names: MechanismNames

    def handle(self, q: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The handle site's position (3,) and frame (3, 3) at opening ``q``."""
        self.data.qpos[self.model.joint(self.names.joint).qposadr[0]] = q
        mujoco.mj_kinematics(self.model, self.data)
        site = self.model.site(self.names.handle_site).id
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()

    def geom_boxes(self, body: str) -> list[tuple[np.ndarray, np.ndarray]]:
        """World AABBs (low, high) of the box geoms of ``body``, in the current state."""
        body_id = self.model.body(body).id
        boxes = []
        for g in np.flatnonzero(self.model.geom_bodyid == body_id):
            R = self.data.geom_xmat[g].reshape(3, 3)
            extent = np.abs(R) @ self.model.geom_size[g]
            boxes.append((self.data.geom_xpos[g] - extent, self.data.geom_xpos[g] + extent))
        return boxes


def compile_alone(mechanism: Mechanism) -> Compiled:
    spec = mujoco.MjSpec()
    spec.memory = 1 << 20  # [bytes] a 1 MiB arena (not MuJoCo's default 13 MiB): 1800 are kept
    names = add_mechanism(spec, mechanism)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return Compiled(mechanism, model, data, names)


@pytest.fixture(scope="module")
def draws() -> dict[str, list[Mechanism]]:
    """N_DRAWS mechanisms of every family, from one generator per family."""
    out = {}
    for i, name in enumerate(NAMES):
        rng = np.random.default_rng((2010, i))
        out[name] = [draw_mechanism(rng, name) for _ in range(N_DRAWS)]
    return out


@pytest.fixture(scope="module")
def compiled(draws: dict[str, list[Mechanism]]) -> dict[str, list[Compiled]]:
    return {name: [compile_alone(mech) for mech in mechs] for name, mechs in draws.items()}


# ------------------------------------------------------------------------------ the registry


def test_the_nine_families_in_round_robin_order() -> None:
    assert tuple(FAMILIES) == NAMES
    kinds = {
        DrawerFamily: ("drawer", "drawer_pushed"),
        DoorFamily: ("door_left", "door_right", "door_pushed"),
        HorizontalHingeFamily: ("door_bottom", "lid", "flap"),
        SlidingDoorFamily: ("sliding_door",),
    }
    for kind, names in kinds.items():
        for name in names:
            assert type(FAMILIES[name]) is kind and FAMILIES[name].name == name
            assert family(name) is FAMILIES[name]


@pytest.mark.parametrize("name", ["nope", "Drawer", "", None, 3, ["lid"]])
def test_an_unknown_family_raises_listing_the_names(name: Any) -> None:
    with pytest.raises(ParameterError, match="family must be one of") as raised:
        family(name)
    message = str(raised.value)
    assert message.startswith(f"family must be one of {', '.join(NAMES)}, got ")
    assert message.endswith(repr(name))
    with pytest.raises(ParameterError, match="family must be one of"):
        draw_mechanism(np.random.default_rng(0), name)


def test_the_ranges_the_docstring_names() -> None:
    drawer = FAMILIES["drawer"]
    assert drawer.tilt_max_deg == 15.0 and drawer.handle_z_m == (0.20, 1.50)
    assert FAMILIES["door_left"].side == "left" and FAMILIES["door_right"].side == "right"
    assert FAMILIES["door_pushed"].side == "either"
    assert FAMILIES["drawer_pushed"].pushed and FAMILIES["door_pushed"].pushed
    assert not any(FAMILIES[name].pushed for name in ("drawer", "door_left", "door_right"))
    assert FAMILIES["door_bottom"].mass_kg == (2.0, 8.0)
    assert (FAMILIES["door_bottom"].kind, FAMILIES["lid"].kind, FAMILIES["flap"].kind) == (
        "bottom",
        "lid",
        "top",
    )
    assert COMMON.breakaway_n == (5.0, 40.0) and COMMON.latch_probability == 0.75
    assert FRONT_X_M == 0.80


@pytest.mark.parametrize("name", NAMES)
def test_the_description_is_json_ready_and_names_the_ranges(name: str) -> None:
    chosen = FAMILIES[name]
    described = describe_family(chosen)
    text = json.dumps(json_ready(described), allow_nan=False)
    assert json.loads(text)["name"] == name
    for field in dataclasses.fields(chosen):
        assert described[field.name] == getattr(chosen, field.name), field.name
    assert set(described) == {"class", *(field.name for field in dataclasses.fields(chosen))}


@pytest.mark.parametrize("name", NAMES)
def test_the_description_names_the_family_s_class(name: str, request) -> None:
    described = describe_family(FAMILIES[name])
    assert described["class"] == type(FAMILIES[name]).__name__


# ------------------------------------------------------------------------------ valid specs


@pytest.mark.parametrize("name", NAMES)
def test_draws_are_valid_specs_and_trials(draws: dict, name: str) -> None:
    sliding = name in ("drawer", "drawer_pushed", "sliding_door")
    for mech in draws[name]:
        assert isinstance(mech, Prismatic if sliding else Revolute)
        again = mechanism_from_dict(describe_mechanism(mech))  # through the TOML schema
        for key, value in describe_mechanism(again).items():
            expected = describe_mechanism(mech)[key]
            if isinstance(value, list):
                np.testing.assert_allclose(value, expected, rtol=1e-12, atol=1e-15)
            else:
                assert value == expected, key
        spec = TrialSpec(mech, v_d_m_s=SLOWEST_V_D)
        end = mech.travel_m if sliding else mech.opening_range_rad
        assert 0.0 < spec.goal == goal(mech) <= end
        assert spec.time_limit_s <= 3600.0


def test_a_draw_depends_on_its_generator_only() -> None:
    for name in NAMES:
        a = draw_mechanism(np.random.default_rng(5), name)
        b = draw_mechanism(np.random.default_rng(5), name)
        c = draw_mechanism(np.random.default_rng(6), name)
        assert describe_mechanism(a) == describe_mechanism(b) != describe_mechanism(c)


# ------------------------------------------------------------------------------ compiled


@pytest.mark.parametrize("name", NAMES)
def test_draws_compile_with_the_handle_facing_the_robot(compiled: dict, name: str) -> None:
    for built in compiled[name]:
        mech = built.mechanism
        p, R = built.handle()
        np.testing.assert_allclose(p, mech.handle_position_m, atol=1e-9)
        # the handle frame's x goes into the front, out of the robot's way
        np.testing.assert_allclose(R[:, 0], -mech.front_normal, atol=1e-9)
        side = standing_side(mech)  # from the handle to where the robot stands
        assert side[0] <= -math.cos(math.radians(15.0))  # the robot is at -x
        assert float(R[:, 0] @ side) <= 1e-9
        if name == "lid":  # the front faces up; the handle at the robot's end of the lid
            assert mech.front_normal.tolist() == [0.0, 0.0, 1.0]
            assert p[0] == pytest.approx(FRONT_X_M) and mech.hinge_point_m[0] > p[0]
        else:  # the front faces the robot, the handle stands in front of it
            assert float(mech.front_normal @ side) >= math.cos(math.radians(15.0))
            assert p[0] < FRONT_X_M
        joint = built.model.joint(built.names.joint)
        end = mech.travel_m if isinstance(mech, Prismatic) else mech.opening_range_rad
        np.testing.assert_allclose(joint.range, [0.0, end])


OPENS = {  # the handle's first motion: towards (+1) or away from (-1) the robot, 0 across
    "drawer": 1,
    "door_left": 1,
    "door_right": 1,
    "door_bottom": 1,
    "flap": 1,
    "sliding_door": 0,
    "drawer_pushed": -1,
    "door_pushed": -1,
}
VERTICAL = {"door_bottom": -1, "lid": 1, "flap": 1}  # the handle at the goal: lower / higher


@pytest.mark.parametrize("name", NAMES)
def test_draws_open_the_documented_way(compiled: dict, name: str) -> None:
    for built in compiled[name]:
        mech = built.mechanism
        side = standing_side(mech)
        p0, _ = built.handle(0.0)
        step = 1e-4
        tangent = unit(built.handle(step)[0] - p0)
        towards = float(tangent @ side)
        if name == "lid":  # lifted: up, across the robot's side
            assert tangent[2] > 0.9
        elif OPENS[name] == 0:  # across the front, left or right
            assert abs(towards) < 1e-6 and abs(tangent[1]) == pytest.approx(1.0)
        else:
            assert OPENS[name] * towards > 0.5, towards
        if name in VERTICAL:
            p_goal, _ = built.handle(goal(mech))
            assert VERTICAL[name] * (p_goal[2] - p0[2]) > 0.5 * mech.handle_radius_m


@pytest.mark.parametrize("name", PUSHED)
def test_the_pushed_families_open_away_from_the_robot(compiled: dict, name: str) -> None:
    for built in compiled[name]:
        mech = built.mechanism
        side = standing_side(mech)
        p0, _ = built.handle(0.0)
        p_goal, _ = built.handle(goal(mech))
        assert float((p_goal - p0) @ side) < -0.05  # at least 5 cm further away
        if isinstance(mech, Prismatic):
            assert float(mech.axis @ mech.front_normal) == pytest.approx(-1.0)
            # the carcass leaves the hand room around the drawer and is deep enough for it
            depth, width, height = mech.box_size_m
            size = mech.carcass_size_m
            assert size[0] >= depth + mech.travel_m
            assert size[1] >= width + 2.0 * (PANEL_M + PUSHED_CLEARANCE_M) - TOL
            assert size[2] >= height + 2.0 * (PANEL_M + PUSHED_CLEARANCE_M) - TOL
        else:
            assert mech.pushed
            # a cupboard deep enough for the leaf to swing in, wider on the handle side
            assert mech.carcass_size_m[0] >= mech.leaf_size_m[1]
            assert mech.carcass_size_m[1] >= mech.leaf_size_m[1] + PUSHED_CLEARANCE_M - TOL
    sides = {np.sign(b.mechanism.hinge_axis[2]) for b in compiled["door_pushed"]}
    assert sides == {-1.0, 1.0}  # hinged on either side


@pytest.mark.parametrize("name", NAMES)
def test_no_device_reaches_below_the_floor(compiled: dict, name: str, request) -> None:
    for built in compiled[name]:
        mech = built.mechanism
        built.handle(0.0)
        lowest = [
            low[2]
            for body in (built.names.static_body, built.names.moving_body)
            for low, _ in built.geom_boxes(body)
        ]
        assert min(lowest) >= -1e-9, describe_mechanism(mech)


# ------------------------------------------------------------------------------ ranges


def test_latches_are_drawn_for_75_percent_of_every_family(draws: dict) -> None:
    for name, mechs in draws.items():
        zone = getattr(FAMILIES[name], "latch_zone_m", None) or FAMILIES[name].latch_zone_rad
        forces = [mech.latch.breakaway_force_n for mech in mechs]
        for mech, force in zip(mechs, forces, strict=True):
            assert force == 0.0 or within(force, COMMON.breakaway_n)
            assert within(mech.latch.zone, zone)
        latched = sum(force > 0.0 for force in forces)
        assert 0.6 * N_DRAWS < latched < 0.9 * N_DRAWS, name


def test_every_family_draws_the_common_handle(draws: dict) -> None:
    for mechs in draws.values():
        for mech in mechs:
            assert within(mech.handle_standoff_m, COMMON.handle_standoff_m)
            assert mech.handle_length_m <= COMMON.handle_length_m[1] + TOL
            if isinstance(mech, Revolute):
                assert within(mech.leaf_size_m[0], COMMON.thickness_m)
                assert 0.0 <= mech.hinge_offset_m <= mech.leaf_size_m[0] / 2.0 + TOL


@pytest.mark.parametrize("name", ["drawer", "drawer_pushed"])
def test_drawers_are_in_range(draws: dict, name: str) -> None:
    chosen = FAMILIES[name]
    for mech in draws[name]:
        out = mech.front_normal  # towards the robot
        tilt = math.degrees(math.acos(min(1.0, -out[0])))
        assert tilt <= chosen.tilt_max_deg + 1e-9
        np.testing.assert_allclose(mech.axis, -out if chosen.pushed else out, atol=1e-12)
        assert abs(float(mech.handle_bar_axis @ mech.axis)) < 1e-9
        assert abs(float(mech.handle_bar_axis @ out)) < 1e-9 and mech.handle_bar_axis[1] > 0.9
        handle = mech.handle_position_m
        assert handle[0] + mech.handle_standoff_m == pytest.approx(FRONT_X_M)
        assert handle[1] == 0.0 and within(handle[2], chosen.handle_z_m)
        assert within(mech.travel_m, chosen.travel_m)
        assert within(mech.mass_kg, chosen.mass_kg)
        assert within(mech.friction_n, chosen.friction_n)
        assert within(mech.damping_n_s_m, chosen.damping_n_s_m)
        depth, width, height = mech.box_size_m
        assert within(depth - mech.travel_m, chosen.depth_extra_m)
        assert within(width, chosen.width_m) and height <= chosen.height_m[1] + TOL
        assert handle[2] - height / 2.0 >= 0.03 - TOL  # the box's bottom 3 cm above the floor
        assert mech.goal_m is None and goal(mech) == pytest.approx(0.9 * mech.travel_m)


@pytest.mark.parametrize("name", ["door_left", "door_right", "door_pushed"])
def test_doors_are_in_range(draws: dict, name: str) -> None:
    chosen = FAMILIES[name]
    sprung = 0
    for mech in draws[name]:
        assert abs(mech.hinge_axis[2]) == 1.0 and mech.pushed == chosen.pushed
        # left: the hinge at +y of the handle, axis down; right: at -y, axis up
        side = -mech.hinge_axis[2]
        if chosen.side != "either":
            assert side == (1.0 if chosen.side == "left" else -1.0)
        handle = mech.handle_position_m
        assert mech.hinge_point_m[1] - handle[1] == pytest.approx(side * mech.handle_radius_m)
        assert mech.hinge_point_m[0] == FRONT_X_M and handle[1] == pytest.approx(0.0)
        assert mech.front_normal.tolist() == [-1.0, 0.0, 0.0]
        assert within(mech.handle_radius_m, chosen.radius_m)
        assert within(handle[2], chosen.handle_z_m)
        _, width, height = mech.leaf_size_m
        assert within(width - mech.handle_radius_m, chosen.edge_m)
        assert within(height, chosen.height_m)
        centre_z = handle[2] + mech.leaf_axial_offset_m * mech.hinge_axis[2]
        assert centre_z - height / 2.0 >= 0.05 - TOL  # 5 cm above the floor
        assert abs(handle[2] - centre_z) <= height / 2.0 - 0.08 + TOL  # 8 cm from top, bottom
        density = mech.mass_kg / (width * height)
        assert within(density, COMMON.areal_density_kg_m2, 1e-6)
        assert within(mech.friction_nm, chosen.friction_nm)
        assert within(mech.damping_nm_s_rad, chosen.damping_nm_s_rad)
        assert within(mech.closing_spring_nm_rad, chosen.spring_nm_rad)
        assert mech.closing_spring_preload_nm == 0.0
        assert within(mech.opening_range_rad, chosen.range_rad)
        assert goal(mech) == pytest.approx(math.radians(chosen.goal_deg))
        sprung += mech.closing_spring_nm_rad > 0.0
    assert 0.35 * N_DRAWS < sprung < 0.65 * N_DRAWS  # spring_probability 0.5


@pytest.mark.parametrize("name", ["door_bottom", "lid", "flap"])
def test_horizontal_hinges_are_in_range(draws: dict, name: str) -> None:
    chosen = FAMILIES[name]
    for mech in draws[name]:
        _, width, length = mech.leaf_size_m
        assert mech.hinge_axis.tolist() == [0.0, -1.0 if chosen.kind == "bottom" else 1.0, 0.0]
        assert within(mech.handle_radius_m, chosen.radius_m)
        assert within(width - mech.handle_radius_m, chosen.edge_m)
        assert within(length, chosen.length_m)
        assert mech.handle_length_m <= length - 0.02 + TOL
        hinge, handle = mech.hinge_point_m, mech.handle_position_m
        assert within(hinge[2], chosen.hinge_z_m) and hinge[1] == 0.0
        u = mech.handle_direction  # hinge to handle: up (bottom), down (top), -x (lid)
        expected_u = {"bottom": [0.0, 0.0, 1.0], "top": [0.0, 0.0, -1.0], "lid": [-1.0, 0, 0]}
        np.testing.assert_allclose(u, expected_u[chosen.kind], atol=1e-15)
        assert hinge[0] == pytest.approx(FRONT_X_M + (mech.handle_radius_m if name == "lid" else 0))
        assert abs(float((handle - hinge) @ u)) == pytest.approx(mech.handle_radius_m)
        if chosen.mass_kg is None:
            density = mech.mass_kg / (width * length)
            assert within(density, COMMON.areal_density_kg_m2, 1e-6)
        else:
            assert within(mech.mass_kg, chosen.mass_kg)
        assert within(mech.friction_nm, chosen.friction_nm)
        assert within(mech.damping_nm_s_rad, chosen.damping_nm_s_rad)
        assert within(mech.opening_range_rad, chosen.range_rad)
        if chosen.kind != "bottom":
            assert mech.closing_spring_nm_rad == 0.0  # only the oven door has a spring


def test_sliding_doors_are_in_range(draws: dict) -> None:
    chosen = FAMILIES["sliding_door"]
    directions = set()
    for mech in draws["sliding_door"]:
        assert abs(mech.axis[1]) == 1.0 and mech.axis[0] == mech.axis[2] == 0.0
        directions.add(mech.axis[1])
        assert mech.front_normal.tolist() == [-1.0, 0.0, 0.0]
        assert mech.handle_bar_axis.tolist() == [0.0, 0.0, 1.0]  # a vertical bar
        handle = mech.handle_position_m
        assert within(handle[2], chosen.handle_z_m) and within(mech.travel_m, chosen.travel_m)
        _, height, width = mech.box_size_m  # along the bar (vertical), then across
        assert within(width, chosen.panel_width_m) and height <= chosen.panel_height_m[1] + TOL
        assert handle[2] - height / 2.0 >= 0.05 - TOL
        assert within(mech.mass_kg, chosen.mass_kg) and within(mech.friction_n, chosen.friction_n)
        assert within(mech.damping_n_s_m, chosen.damping_n_s_m)
    assert directions == {-1.0, 1.0}


# ------------------------------------------------------------------------------ gravity, goals


def gravity_and_spring(built: Compiled, q: float) -> tuple[float, float]:
    """Generalized forces of gravity and of the joint spring at opening ``q``, at rest [N m]."""
    joint = built.model.joint(built.names.joint)
    built.data.qpos[joint.qposadr[0]] = q
    built.data.qvel[:] = 0.0
    mujoco.mj_forward(built.model, built.data)
    dof = joint.dofadr[0]
    return -float(built.data.qfrc_bias[dof]), float(built.data.qfrc_spring[dof])


def test_door_bottom_springs_balance_at_most_the_documented_share(compiled: dict) -> None:
    chosen = FAMILIES["door_bottom"]
    h = 1e-4
    sprung = 0
    for built in compiled["door_bottom"]:
        mech = built.mechanism
        # the weight's torque per radian at closed, and the spring's, from MuJoCo's physics
        g_minus, s_minus = gravity_and_spring(built, -h)
        g_plus, s_plus = gravity_and_spring(built, h)
        weight = (g_plus - g_minus) / (2.0 * h)
        spring = -(s_plus - s_minus) / (2.0 * h)
        assert weight > 0.0  # gravity pulls the leaf open, the more the further it is open
        width = mech.leaf_size_m[1]
        assert weight == pytest.approx(mech.mass_kg * GRAVITY_M_S2 * width / 2.0, rel=1e-4)
        assert spring == pytest.approx(mech.closing_spring_nm_rad, rel=1e-6, abs=1e-9)
        if spring > 0.0:
            sprung += 1
            assert within(spring / weight, chosen.balance, 1e-4)  # 0.3 … 0.9 of the weight
        assert spring <= chosen.balance[1] * weight * (1.0 + 1e-4)
    assert 0.35 * N_DRAWS < sprung < 0.65 * N_DRAWS  # spring_probability 0.5
    assert chosen.balance == (0.3, 0.9)


def test_door_bottom_without_a_spring_falls_open_a_few_degrees_past_closed(compiled: dict) -> None:
    # the centre of mass lies up to half the leaf's thickness behind the axis, so gravity holds
    # the leaf closed for the first degrees and pulls it open beyond
    unsprung = [b for b in compiled["door_bottom"] if b.mechanism.closing_spring_nm_rad == 0.0]
    assert unsprung
    for built in unsprung:
        gravity, _ = gravity_and_spring(built, math.radians(6.0))
        assert gravity > 0.0


def test_door_bottom_springs_make_some_doors_fall_open_and_others_close_themselves(
    compiled: dict,
) -> None:
    halfway = math.radians(40.0)
    net = [
        sum(gravity_and_spring(b, halfway))
        for b in compiled["door_bottom"]
        if b.mechanism.closing_spring_nm_rad > 0.0
    ]
    assert any(torque > 0.0 for torque in net)
    assert any(torque < 0.0 for torque in net)


@pytest.mark.parametrize("name", ["door_left", "door_bottom"])
def test_the_hinge_axis_lies_at_the_leaf(compiled: dict, name: str) -> None:
    for built in compiled[name]:
        mech = built.mechanism
        built.handle(0.0)
        ((low, high),) = built.geom_boxes(built.names.moving_body)[:1]
        n = mech.front_normal  # the leaf's front face is its side along n
        face = max(low @ n, high @ n)
        axis = float(mech.hinge_point_m @ n)
        # on the front face, or up to half the thickness behind it (into the leaf)
        assert face - mech.leaf_size_m[0] / 2.0 - 1e-9 <= axis <= face + 1e-9


@pytest.mark.parametrize(
    ("name", "degrees"), [("lid", 70.0), ("flap", 80.0), ("door_bottom", 80.0)]
)
def test_lid_and_flap_goals_are_the_documented_ones(draws: dict, name: str, degrees: float) -> None:
    assert FAMILIES[name].goal_deg == degrees
    for mech in draws[name]:
        assert mech.goal_rad == pytest.approx(math.radians(degrees))
        assert goal(mech) == TrialSpec(mech).goal == mech.goal_rad < mech.opening_range_rad


def test_every_sliding_door_draw_is_a_valid_spec() -> None:
    for seed in range(1000):
        draw_mechanism(np.random.default_rng(seed), "sliding_door")


def test_a_sliding_door_bar_is_at_the_middle_of_the_panel(compiled: dict) -> None:
    for built in compiled["sliding_door"]:
        mech = built.mechanism
        built.handle(0.0)
        boxes = built.geom_boxes(built.names.moving_body)
        low = min(lo[1] for lo, _ in boxes)
        high = max(hi[1] for _, hi in boxes)
        assert (low + high) / 2.0 == pytest.approx(mech.handle_position_m[1], abs=0.01)
        assert high - low > 0.2  # a panel, not the bar alone
