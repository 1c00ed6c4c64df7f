"""Tests of the start pose: Placement and stance()."""

import dataclasses
import math
import pickle

import mujoco
import numpy as np
import pytest

from pliant.errors import ParameterError, PliantError
from pliant.sim import stance as stance_module
from pliant.sim.approaches import APPROACHES, OBLIQUE_RAD, approach_directions, grasp_frame
from pliant.sim.contacts import RobotContacts
from pliant.sim.mechanisms import (
    PRESETS,
    Latch,
    Revolute,
    add_mechanism,
    cupboard_door,
    drawer,
    goal,
    microwave_door,
    translated,
)
from pliant.sim.robot import GRASP_SITE, JOINTS, Q_READY, RobotIndices, load_robot_spec
from pliant.sim.stance import (
    BASE_FURNITURE_CLEARANCE_M,
    CONSTRAINTS,
    PLACEMENT_MARGIN_RAD,
    START_CLEARANCE_M,
    Placement,
    PlacementError,
    Stance,
    _candidate,
    stance,
    start_failure,
)
from pliant.sim.world import World, standing_side
from tests.sim.helpers import angle_between, compiled_world

PLACEMENTS = [Placement(), Placement(0.1, -0.1, 0.26), Placement(-0.1, 0.1, -0.26)]


def _pose(model, q):
    """Data with the robot at q (11,) and everything else at qpos0, after mj_kinematics."""
    data = mujoco.MjData(model)
    data.qpos[RobotIndices.from_model(model).qpos_adr] = q
    mujoco.mj_kinematics(model, data)
    return data


# ---------------------------------------------------------------------------- Placement


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("forward_m", 0.31),
        ("forward_m", -0.31),
        ("lateral_m", 0.31),
        ("lateral_m", -0.31),
        ("yaw_rad", math.pi / 4 + 0.01),
        ("yaw_rad", -math.pi / 4 - 0.01),
        ("forward_m", math.nan),
        ("yaw_rad", math.inf),
    ],
)
def test_placement_out_of_range_raises_naming_the_field(field, value):
    with pytest.raises(ParameterError, match=field):
        Placement(**{field: value})


def test_placement_accepts_its_range_ends_as_floats():
    placement = Placement(forward_m=-0.3, lateral_m=0.3, yaw_rad=math.pi / 4)
    assert (placement.forward_m, placement.lateral_m, placement.yaw_rad) == (
        -0.3,
        0.3,
        math.pi / 4,
    )
    assert type(Placement(0, 0, 0).yaw_rad) is float
    with pytest.raises(dataclasses.FrozenInstanceError):
        placement.forward_m = 0.0


def test_bad_placement_fails_with_the_parameter_name():
    with pytest.raises(ValueError, match="forward_m"):
        Placement(forward_m=1.0)


# ---------------------------------------------------------------------------- stance


def _stance(mech, placement=None, approach="auto"):
    """stance() on the world of ``mech``, standing on its standing side; also the model, the
    handle site and the handle frame (closed)."""
    model, handle = compiled_world(mech)
    placement = Placement() if placement is None else placement
    result = stance(model, handle, placement, standing_side(mech), approach)
    R_handle = _pose(model, result.q).site_xmat[handle].reshape(3, 3).copy()
    return result, model, handle, R_handle


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("placement", PLACEMENTS)
def test_stance_puts_the_grasp_site_on_the_handle_site_inside_the_margins(preset, placement):
    result, model, handle, R_handle = _stance(PRESETS[preset](), placement)
    assert isinstance(result, Stance)
    q = result.q
    assert q.shape == (len(JOINTS),)
    assert result.approach == "front"  # the presets' handles face the robot
    data = _pose(model, q)
    grasp = model.site(GRASP_SITE).id
    position_error = np.linalg.norm(data.site_xpos[grasp] - data.site_xpos[handle])
    R_grasp = R_handle @ result.R_handle_grasp  # where the stance holds the handle
    angle = angle_between(data.site_xmat[grasp].reshape(3, 3), R_grasp)
    assert position_error < 1e-5
    assert angle < 1e-4
    np.testing.assert_allclose(
        result.R_handle_grasp.T @ result.R_handle_grasp, np.eye(3), atol=1e-12
    )
    robot = RobotIndices.from_model(model)
    assert np.all(q[3:] >= robot.q_lower[3:] + PLACEMENT_MARGIN_RAD)
    assert np.all(q[3:] <= robot.q_upper[3:] - PLACEMENT_MARGIN_RAD)


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_stance_offsets_the_base_in_the_nominal_base_frame(preset):
    """The placement moves the base from the nominal stance of the same grasp: forward along the
    grasp's approach (projected on the floor), lateral to its left, and turns it by yaw_rad. The
    nominal stance stands on the handle's line along the approach, facing along it.

    (The placed start may hold the bar with the other roll than the nominal start, when that
    scores better there: the nominal of the same grasp is the private ``_candidate``.)"""
    mech = PRESETS[preset]()
    model, handle = compiled_world(mech)
    side = standing_side(mech)
    placement = Placement(forward_m=0.1, lateral_m=-0.05, yaw_rad=0.2)
    placed = stance(model, handle, placement, side)
    data = _pose(model, placed.q)
    p_handle = data.site_xpos[handle].copy()
    R_grasp = data.site_xmat[handle].reshape(3, 3) @ placed.R_handle_grasp
    nominal = _candidate(model, p_handle, R_grasp, Placement(), side, frozenset())
    assert nominal.failure is None
    heading = R_grasp[:2, 0] / np.linalg.norm(R_grasp[:2, 0])
    left = np.array([-heading[1], heading[0]])
    np.testing.assert_allclose(nominal.q[2], math.atan2(heading[1], heading[0]), atol=1e-12)
    assert (nominal.q[:2] - p_handle[:2]) @ left == pytest.approx(0.0, abs=1e-12)
    assert (p_handle[:2] - nominal.q[:2]) @ heading > 0.3  # in front of the handle
    np.testing.assert_allclose(
        placed.q[:2] - nominal.q[:2], 0.1 * heading - 0.05 * left, atol=1e-12
    )
    np.testing.assert_allclose(placed.q[2] - nominal.q[2], 0.2, atol=1e-12)


def test_stance_is_deterministic():
    model, handle = compiled_world(drawer())
    placement = Placement(0.1, -0.1, 0.26)
    side = standing_side(drawer())
    a, b = stance(model, handle, placement, side), stance(model, handle, placement, side)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.R_handle_grasp, b.R_handle_grasp)
    assert a.approach == b.approach


# A drawer whose handle stands 6 cm off its front (room for the palm beside the bar), 1 m up:
# it can be held from the front, from above and from below. A door with the same standoff can
# be held from the side too.
HIGH_DRAWER = dataclasses.replace(
    drawer(), handle_standoff_m=0.06, handle_position_m=(0.765, 0.0, 1.0)
)
SIDE_DOOR = dataclasses.replace(cupboard_door(), handle_standoff_m=0.06)
DOWN, UP = np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])


def _expected_approaches(approach, R_handle):
    """The approach directions the docs name, from the handle frame alone."""
    x_h, y_h = R_handle[:, 0], R_handle[:, 1]
    return {"front": [x_h], "above": [DOWN], "below": [UP], "side": [y_h, -y_h]}[approach]


@pytest.mark.parametrize(
    ("mech", "approach"),
    [
        (drawer(), "front"),
        (HIGH_DRAWER, "front"),
        (HIGH_DRAWER, "above"),
        (HIGH_DRAWER, "below"),
        (cupboard_door(), "front"),
        (SIDE_DOOR, "side"),
    ],
    ids=["drawer-front", "high-front", "high-above", "high-below", "door-front", "door-side"],
)
def test_each_approach_holds_the_bar_with_x_along_it_and_z_along_the_bar(mech, approach):
    """The grasp frame's x is the approach (the front normal inwards, world down or up, along
    the front), its z the bar either way; the start touches nothing and keeps the clearance."""
    result, model, handle, R_handle = _stance(mech, approach=approach)
    assert result.approach == approach
    R_grasp = R_handle @ result.R_handle_grasp
    assert any(
        np.allclose(R_grasp[:, 0], a, atol=1e-9) for a in _expected_approaches(approach, R_handle)
    ), R_grasp[:, 0]
    bar = R_handle[:, 2]
    assert abs(R_grasp[:, 2] @ bar) == pytest.approx(1.0, abs=1e-12)  # z along ±bar
    np.testing.assert_allclose(np.cross(R_grasp[:, 2], R_grasp[:, 0]), R_grasp[:, 1], atol=1e-12)
    data = _pose(model, result.q)
    grasp = model.site(GRASP_SITE).id
    np.testing.assert_allclose(data.site_xpos[grasp], data.site_xpos[handle], atol=1e-5)
    assert angle_between(data.site_xmat[grasp].reshape(3, 3), R_grasp) < 1e-4
    mujoco.mj_forward(model, data)
    contacts = RobotContacts(model)
    assert contacts.contacts(data) == ()
    assert contacts.self_clearance_m(data) >= START_CLEARANCE_M
    # the base faces along the approach when it is level enough, else towards the device
    heading = np.array([math.cos(result.q[2]), math.sin(result.q[2])])
    level = R_grasp[:2, 0]
    if np.linalg.norm(level) >= 0.5:
        np.testing.assert_allclose(heading, level / np.linalg.norm(level), atol=1e-12)
    else:
        np.testing.assert_allclose(heading, -standing_side(mech)[:2], atol=1e-12)


def test_auto_takes_the_first_approach_that_works_in_the_documented_order():
    assert APPROACHES == ("front", "above", "below", "side", "oblique")
    front = _stance(HIGH_DRAWER)[0]
    assert front.approach == "front"
    np.testing.assert_array_equal(front.q, _stance(HIGH_DRAWER, approach="front")[0].q)
    # a cramped handle (3.5 cm standoff) high up: the front works, the palm hits the front from
    # above; "above" alone refuses
    cramped = dataclasses.replace(HIGH_DRAWER, handle_standoff_m=0.035)
    assert _stance(cramped)[0].approach == "front"
    with pytest.raises(PlacementError) as error:
        _stance(cramped, approach="above")
    assert error.value.constraint == "contact"


@pytest.mark.parametrize("seed", range(8))
def test_oblique_approaches_turn_the_front_one_about_the_bar(seed):
    """Each oblique direction is a unit vector across the bar, OBLIQUE_RAD from the front one,
    both ways, for a bar within 60° of horizontal (none else): the grasp frame stays a rotation
    with its z along the bar."""
    Q, R = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    R_handle = Q * np.sign(np.diag(R)) * np.sign(np.linalg.det(Q * np.sign(np.diag(R))))
    x_h, bar = R_handle[:, 0], R_handle[:, 2]
    directions = approach_directions(R_handle, "oblique")
    if math.hypot(*bar[:2]) < 0.5:
        assert directions == []
        return
    assert len(directions) == 2 * len(OBLIQUE_RAD)
    angles = sorted(math.acos(float(np.clip(a @ x_h, -1.0, 1.0))) for a in directions)
    np.testing.assert_allclose(angles, sorted(2 * OBLIQUE_RAD), atol=1e-12)
    for a in directions:
        assert np.linalg.norm(a) == pytest.approx(1.0, abs=1e-12)
        assert abs(a @ bar) < 1e-12
        R_grasp = grasp_frame(a, bar)
        np.testing.assert_allclose(R_grasp.T @ R_grasp, np.eye(3), atol=1e-12)
        assert np.linalg.det(R_grasp) == pytest.approx(1.0, abs=1e-12)


def test_a_low_oven_door_is_grasped_from_above_front():
    """An oven door hinged 0.33 m up: grasped from the front, its handle turns 80° and ends
    under the leaf with the hand pointing up from near the floor (the grasp cannot follow); from
    above, the palm meets the oven's top panel. Knowing the goal, the world holds the bar
    obliquely from above the front, and the hand ends pointing forward-up."""
    oven = dataclasses.replace(
        _oven_door(0.0), hinge_point_m=(0.80, 0.0, 0.33), handle_radius_m=0.33, goal_rad=1.396
    )
    world = World(oven, noise=None)
    assert world.stance.approach == "oblique"
    R_world_grasp = world.data.site_xmat[world.robot.grasp_site_id].reshape(3, 3)
    assert R_world_grasp[2, 0] < -0.4  # the hand starts pointing down onto the bar
    assert world.truth().collisions == ()


@pytest.mark.parametrize("make", [cupboard_door, microwave_door])
def test_the_papers_doors_are_grasped_from_the_front(make):
    """A person holds an upright bar from the front: no oblique grasp of the paper's doors,
    although one of a microwave door's passes the path check where the front one does not."""
    assert World(make(), noise=None).stance.approach == "front"


def _oven_door(tilt):
    """A door hinged at the bottom (axis along −y, tilted by ``tilt`` towards +z)."""
    return Revolute(
        hinge_axis=(0.0, -1.0, tilt),
        hinge_point_m=(0.80, 0.0, 0.45),
        handle_radius_m=0.35,
        opening_range_rad=1.6,
        front_normal=(-1.0, 0.0, 0.0),
        leaf_size_m=(0.02, 0.40, 0.55),
    )


def _tilted_drawer(tilt):
    return dataclasses.replace(drawer(), handle_bar_axis=(0.0, 1.0, tilt))


@pytest.mark.parametrize("make", [_oven_door, _tilted_drawer], ids=["oven door", "drawer"])
def test_a_slightly_tilted_horizontal_bar_gets_the_same_grasp(make):
    """The choice of approach and roll is continuous in the geometry: a bar 1e-5 rad off the
    horizontal, either way, is held as the exact one, in the world (the handle frame of the oven
    door flips its z with the sign of the tilt; the grasp must not)."""
    exact, _, _, R_exact = _stance(make(0.0))
    R_world_grasp = R_exact @ exact.R_handle_grasp
    for tilt in (1e-5, -1e-5):
        tilted, _, _, R_tilted = _stance(make(tilt))
        assert tilted.approach == exact.approach
        assert angle_between(R_tilted @ tilted.R_handle_grasp, R_world_grasp) < 1e-4
        np.testing.assert_allclose(tilted.q, exact.q, atol=1e-3)


def test_the_oven_door_tilt_flips_the_handle_frame_but_not_the_grasp():
    """The premise of the continuity test above: a −1e-5 tilt turns the handle's z over."""
    R_up = _stance(_oven_door(1e-5))[3]
    R_down = _stance(_oven_door(-1e-5))[3]
    assert R_up[:, 2] @ R_down[:, 2] < -0.99


# A chest's lid hinged at its back (axis +y), its front lip at x = 0.80 m, 0.80 m up: the
# leaf's front faces up.
LID = Revolute(
    hinge_axis=(0.0, 1.0, 0.0),
    hinge_point_m=(1.20, 0.0, 0.80),
    handle_radius_m=0.40,
    opening_range_rad=1.7,
    front_normal=(0.0, 0.0, 1.0),
    leaf_size_m=(0.02, 0.45, 0.60),
)


def test_a_lid_is_set_up_from_above():
    """A lid's handle points its x down into the leaf: the hand comes from above, the robot
    stands on the handle's side of the hinge facing the chest (this used to be refused as "the
    approach axis is too steep")."""
    side = standing_side(LID)
    np.testing.assert_allclose(side, [-1.0, 0.0, 0.0], atol=1e-12)
    result, model, handle, R_handle = _stance(LID)
    np.testing.assert_allclose(R_handle[:, 0], DOWN, atol=1e-12)
    R_grasp = R_handle @ result.R_handle_grasp
    np.testing.assert_allclose(R_grasp[:, 0], DOWN, atol=1e-9)  # from above
    assert result.q[2] == pytest.approx(0.0, abs=1e-12)  # facing +x, towards the chest
    data = _pose(model, result.q)
    grasp = model.site(GRASP_SITE).id
    np.testing.assert_allclose(data.site_xpos[grasp], data.site_xpos[handle], atol=1e-5)
    assert data.site_xpos[grasp][0] > result.q[0] + 0.3  # the hand reaches over the chest front
    world = World(LID, noise=None)
    # Knowing the goal (80°), the world's stance holds the lip from the side: from above, the
    # grasp turned with the lid cannot be posed at the goal (in a trial the arm stops near 30°).
    assert world.stance.approach == "side"
    assert world.truth().collisions == ()


def test_the_nominal_stance_keeps_the_base_off_the_furniture_it_reaches_over():
    """Reaching over a chest to its lid from above, a pose IK that knows only the hand stood the
    chassis in the chest's plinth (the bent wrist reaches far); the stance backs the base off
    until its base, column and torso keep their clearance, and the arm reaches from there."""
    result, model, handle, _ = _stance(LID, approach="above")
    data = _pose(model, result.q)
    contacts = RobotContacts(model)
    static = frozenset({model.body("mech/static").id})
    cap = BASE_FURNITURE_CLEARANCE_M
    assert contacts.clearance_m(data, static, cap, body_only=True) >= cap - 1e-3
    assert contacts.contacts(data) == ()
    np.testing.assert_allclose(
        data.site_xpos[model.site(GRASP_SITE).id], data.site_xpos[handle], atol=1e-5
    )


def test_an_oblique_grasp_from_beyond_the_device_is_refused_not_stood_behind_it():
    """A lid's bar is horizontal, so its oblique approaches lean towards and away from the
    robot's side: one that comes towards the robot would stand it behind the chest, facing
    back (it once did, and was chosen). Such a start is refused as an ``approach``."""
    model, handle = compiled_world(LID)
    side = standing_side(LID)
    data = _pose(model, np.r_[np.zeros(3), Q_READY])
    p_handle, R_handle = data.site_xpos[handle], data.site_xmat[handle].reshape(3, 3)
    towards = [
        a
        for a in approach_directions(R_handle, "oblique")
        if np.linalg.norm(a[:2]) >= 0.5 and a[:2] @ side[:2] > 0.0
    ]
    assert towards
    for a in towards:
        for bar in (R_handle[:, 2], -R_handle[:, 2]):
            candidate = _candidate(
                model, p_handle, grasp_frame(a, bar), Placement(), side, frozenset()
            )
            assert candidate.failure is not None
            assert candidate.failure.constraint == "approach"


def test_a_sliding_lid_has_no_standing_side_but_is_held_from_above_given_one():
    """A drawer pulled straight up (its front faces up, no hinge): standing_side cannot tell where
    to stand; given a side, the stance holds it from above."""
    lid = dataclasses.replace(
        drawer(), axis=(0.0, 0.0, 1.0), front_normal=None, handle_position_m=(0.765, 0.0, 0.85)
    )
    np.testing.assert_allclose(lid.front_normal, UP)
    with pytest.raises(PlacementError) as error:
        standing_side(lid)
    assert error.value.constraint == "approach"
    with pytest.raises(PlacementError, match="approach"):
        World(lid)
    model, handle = compiled_world(lid)
    result = stance(model, handle, Placement(), np.array([-1.0, 0.0, 0.0]))
    R_handle = _pose(model, result.q).site_xmat[handle].reshape(3, 3)
    np.testing.assert_allclose((R_handle @ result.R_handle_grasp)[:, 0], DOWN, atol=1e-9)


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("placement", PLACEMENTS)
def test_placement_poses_the_hand_on_the_handle_within_limits(preset, placement):
    world = World(PRESETS[preset](), placement)
    q = world.q_start
    np.testing.assert_array_equal(q, world.stance.q)
    lower, upper = world.robot.q_lower, world.robot.q_upper
    assert np.all(q >= lower) and np.all(q <= upper)
    truth = world.truth()
    hand = world.data.site_xpos[world.robot.grasp_site_id]
    np.testing.assert_allclose(hand, truth.mechanism.p_world_handle, atol=1e-5)
    assert truth.collisions == ()
    assert truth.grasp_held
    assert world.self_clearance_m() >= START_CLEARANCE_M


# ------------------------------------------------------------------- impossible set-ups


def test_placement_error_names_its_constraint():
    error = PlacementError("clearance", "the arm starts 5 mm from the body")
    assert isinstance(error, PliantError)
    assert error.constraint == "clearance"
    assert str(error) == "clearance: the arm starts 5 mm from the body"
    assert CONSTRAINTS == ("reach", "joint limit", "contact", "clearance", "approach")


def _refusal(mech, placement=None, approach="auto"):
    with pytest.raises(PlacementError) as error:
        _stance(mech, Placement() if placement is None else placement, approach)
    assert error.value.constraint in CONSTRAINTS
    assert str(error.value).startswith(error.value.constraint + ": ")
    return error.value


def test_a_placement_error_survives_pickling_with_its_constraint():
    error = pickle.loads(pickle.dumps(PlacementError("reach", "the hand is 0.3 m short")))
    assert error.constraint == "reach"
    assert str(error) == "reach: the hand is 0.3 m short"


def test_a_vertical_bar_has_no_approach_from_above_below_or_oblique():
    for approach in ("above", "below", "oblique"):
        error = _refusal(cupboard_door(), approach=approach)
        assert error.constraint == "approach"
        assert approach in str(error)


def test_a_horizontal_bar_on_an_upright_front_has_no_side_approach():
    assert _refusal(drawer(), approach="side").constraint == "approach"


def test_an_unknown_approach_is_a_parameter_error():
    model, handle = compiled_world(drawer())
    with pytest.raises(ParameterError, match="approach must be one of front, above, below"):
        stance(model, handle, Placement(), standing_side(drawer()), "diagonal")


def test_a_hand_that_would_start_in_the_front_panel_is_refused_as_contact():
    cramped = dataclasses.replace(HIGH_DRAWER, handle_standoff_m=0.035)
    error = _refusal(cramped, approach="below")
    assert error.constraint == "contact"
    assert "palm" in str(error)


def test_a_start_with_the_arm_close_to_the_body_is_refused_as_clearance():
    """A low handle held from above: the forearm comes down along the torso, 1 cm off it."""
    low = dataclasses.replace(HIGH_DRAWER, handle_position_m=(0.765, 0.0, 0.5))
    error = _refusal(low, approach="above")
    assert error.constraint == "clearance"
    assert f"at least {START_CLEARANCE_M * 1e3:.0f} mm" in str(error)


def test_a_placement_too_far_back_is_refused_with_the_residual():
    with pytest.raises(PlacementError) as error:
        World(drawer(), Placement(forward_m=-0.3, lateral_m=-0.3))
    assert error.value.constraint in ("reach", "joint limit")
    assert "residual" in str(error.value)


def test_a_handle_3_m_up_is_refused_as_out_of_reach():
    error = _refusal(translated(drawer(), (0.0, 0.0, 2.25)))
    assert error.constraint == "reach"


LOW_PUSHED_DOOR = Revolute(
    hinge_axis=np.array([0.0, 0.0, 1.0]),
    hinge_point_m=np.array([0.8, -0.56, 1.083]),
    handle_radius_m=0.56,
    opening_range_rad=2.1,
    front_normal=np.array([-1.0, 0.0, 0.0]),
    mass_kg=3.26,
    friction_nm=0.29,
    damping_nm_s_rad=0.39,
    latch=Latch(breakaway_force_n=8.2, zone=0.023),
    pushed=True,
    hinge_offset_m=0.0073,
    goal_rad=math.pi / 3,
    leaf_size_m=np.array([0.023, 0.592, 0.824]),
    leaf_axial_offset_m=0.306,
    handle_length_m=0.164,
    handle_standoff_m=0.038,
    carcass_size_m=np.array([0.832, 0.868, 0.860]),
    carcass_center_m=np.array([1.234, -0.144, 1.389]),
)  # `standard`'s door_pushed-0539: the handle 9 cm above the carcass's bottom panel


def test_a_pushed_door_just_above_its_shelf_is_held_so_the_forearm_clears_the_shelf(monkeypatch):
    """Pushing a door 60° into a cupboard whose bottom panel is 9 cm under the handle: held
    with one roll, the wrist hangs under the hand and the forearm comes within a few mm of the
    panel as the leaf goes in (the controller's arm damper then holds the hand 0.8 rad short).
    The path check, which keeps the arm :data:`PATH_ARM_CLEARANCE_M` from the furniture, takes
    the other roll; without it (a clearance of 0) the stance took the one that skims."""
    model, handle = compiled_world(LOW_PUSHED_DOOR)
    goal_joint = (int(model.joint("mech/joint").qposadr[0]), goal(LOW_PUSHED_DOOR))
    placement = Placement(0.1, -0.045, 0.047)
    side = standing_side(LOW_PUSHED_DOOR)
    chosen = stance(model, handle, placement, side, "auto", goal_joint)
    monkeypatch.setattr(stance_module, "PATH_ARM_CLEARANCE_M", 0.0)
    unchecked = stance(model, handle, placement, side, "auto", goal_joint)
    assert chosen.approach == unchecked.approach == "front"
    # the grasp's z along the bar one way, then the other: the hand rolled by 180°
    z_chosen, z_unchecked = chosen.R_handle_grasp[:, 2], unchecked.R_handle_grasp[:, 2]
    np.testing.assert_allclose(z_chosen, -z_unchecked, atol=1e-9)


@pytest.mark.parametrize(
    ("mech", "placement", "approach"),
    [
        (drawer(), Placement(), "auto"),  # a valid start, the first one posed
        (SIDE_DOOR, Placement(0.1, -0.1, 0.26), "auto"),
        (drawer(), Placement(forward_m=-0.3, lateral_m=-0.3), "auto"),  # reach or joint limit
        (dataclasses.replace(HIGH_DRAWER, handle_standoff_m=0.035), Placement(), "below"),
        (dataclasses.replace(HIGH_DRAWER, handle_position_m=(0.765, 0.0, 0.5)), None, "above"),
        (cupboard_door(), Placement(), "oblique"),  # no such approach to a vertical bar
    ],
)
def test_start_failure_is_the_error_stance_raises_or_none(mech, placement, approach):
    """With and without a goal: whether a start exists does not depend on the path."""
    model, handle = compiled_world(mech)
    placement = Placement() if placement is None else placement
    side = standing_side(mech)
    failure = start_failure(model, handle, placement, side, approach)
    joint = add_mechanism(load_robot_spec(), mech).joint  # as named in compiled_world's model
    goal_joint = (int(model.joint(joint).qposadr[0]), goal(mech))
    for path in (None, goal_joint):
        try:
            stance(model, handle, placement, side, approach, path)
        except PlacementError as error:
            assert failure is not None
            assert (failure.constraint, failure.message) == (error.constraint, error.message)
        else:
            assert failure is None
