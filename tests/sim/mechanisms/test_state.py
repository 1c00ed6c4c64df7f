"""Tests of pliant.sim.mechanisms.state.

mechanism_state: handle paths are circles about the hinge and lines along the slide.
MechanismGauge: one gauge read again and again gives each state as afresh.
articulation_truth: the joint's type and axis, the handle's circle, as the specs say.
start_force_n: latch or friction, weight and spring at closed, as a force at the handle.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given

from pliant.experiments.families import HorizontalHingeFamily
from pliant.sim.mechanisms import (
    MechanismGauge,
    Prismatic,
    Revolute,
    articulation_truth,
    drawer,
    mechanism_state,
    start_force_n,
)
from tests.sim.mechanisms.helpers import (
    AXES,
    FEW,
    build,
    handle_path,
    prismatics,
    revolutes,
)


def _turned(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` about the unit ``axis`` (Rodrigues)."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


@pytest.mark.parametrize("case", sorted(AXES))
def test_revolute_handle_path_is_a_circle_about_the_axis(case: str) -> None:
    """The bar sits ``handle_radius_m`` from the axis along u and ``handle_standoff_m`` in front
    of the leaf's face, which is on the axis (hinge_offset_m = 0): its circle's radius is
    hypot(r, s), and it starts along the tangent of that circle, a little off the normal."""
    axis, normal = (np.array(v) for v in AXES[case])
    mech = Revolute(
        hinge_axis=axis,
        hinge_point_m=(0.8, 0.1, 1.2),
        handle_radius_m=0.37,
        opening_range_rad=2.5,
        front_normal=normal,
        leaf_axial_offset_m=0.1,
    )
    hinge = np.array([0.8, 0.1, 1.2])
    s = mech.handle_standoff_m
    radius = np.hypot(0.37, s)
    assert mech.path_radius_m == pytest.approx(radius, abs=1e-12)
    for q, state, R in handle_path(mech):
        radial = state.p_world_handle - hinge
        assert radial @ axis == pytest.approx(0.0, abs=1e-9)  # in the plane ⟂ axis
        assert np.linalg.norm(radial) == pytest.approx(radius, abs=1e-9)
        tangent = np.cross(axis, radial) / radius  # the opening direction
        np.testing.assert_allclose(state.t_world_handle, tangent, atol=1e-9)
        assert state.q == pytest.approx(q) and state.arc_length_m == pytest.approx(radius * q)
        np.testing.assert_allclose(R[:, 2], np.sign(axis[2] + 1e-12) * axis, atol=1e-9)
        # x stays normal to the leaf: the closed leaf's −normal, turned with it
        np.testing.assert_allclose(R[:, 0], -_turned(axis, q) @ normal, atol=1e-9)
    _, closed, R0 = next(handle_path(mech, 1))
    u = np.cross(normal, axis)
    np.testing.assert_allclose(closed.p_world_handle, hinge + 0.37 * u + s * normal, atol=1e-9)
    np.testing.assert_allclose(closed.p_world_handle, mech.handle_position_m, atol=1e-12)
    # opens outward: along the normal, less the standoff's share towards the axis
    np.testing.assert_allclose(closed.t_world_handle, (0.37 * normal - s * u) / radius, atol=1e-9)
    np.testing.assert_allclose(R0[:, 0], -normal, atol=1e-9)  # x into the device front
    np.testing.assert_allclose(np.cross(R0[:, 2], R0[:, 0]), R0[:, 1], atol=1e-9)


@FEW
@given(mech=revolutes())
def test_random_revolute_handle_path_is_a_circle(mech: Revolute) -> None:
    for _, state, _ in handle_path(mech, 5):
        radial = state.p_world_handle - mech.hinge_point_m
        assert radial @ mech.hinge_axis == pytest.approx(0.0, abs=1e-9)
        assert np.linalg.norm(radial) == pytest.approx(mech.path_radius_m, abs=1e-9)


@FEW
@given(mech=prismatics())
def test_prismatic_handle_path_is_a_line_along_the_axis(mech: Prismatic) -> None:
    for q, state, R in handle_path(mech, 5):
        expected = mech.handle_position_m + q * mech.axis
        np.testing.assert_allclose(state.p_world_handle, expected, atol=1e-9)
        np.testing.assert_allclose(state.t_world_handle, mech.axis, atol=1e-9)
        assert state.arc_length_m == pytest.approx(q)
        np.testing.assert_allclose(R[:, 0], -mech.axis, atol=1e-9)
        np.testing.assert_allclose(R[:, 2], mech.handle_bar_axis, atol=1e-9)


# --- articulation_truth ----------------------------------------------------------------------


@FEW
@given(mech=revolutes())
def test_a_hinge_is_revolute_about_its_axis_with_the_handle_circle(mech: Revolute) -> None:
    """Its axis is the spec's, reversed for a door that swings away (a positive q opens); the
    centre on the axis, the radius the handle's path radius, at any opening."""
    model, data, names = build(mech)
    sign = -1.0 if mech.pushed else 1.0
    qadr = model.joint(names.joint).qposadr[0]
    for q in (0.0, 0.3 * mech.opening_range_rad):
        data.qpos[qadr] = q
        truth = articulation_truth(model, data, names)
        assert truth.type == "revolute"
        np.testing.assert_allclose(truth.axis, sign * mech.hinge_axis, atol=1e-9)
        offset = truth.centre_m - mech.hinge_point_m
        np.testing.assert_allclose(np.cross(offset, mech.hinge_axis), 0.0, atol=1e-9)
        assert truth.radius_m == pytest.approx(mech.path_radius_m, abs=1e-9)
        handle = mechanism_state(model, data, names).p_world_handle
        assert (handle - truth.centre_m) @ truth.axis == pytest.approx(0.0, abs=1e-9)
        # the opening sense: the tangent is the axis × the radial direction
        radial = (handle - truth.centre_m) / truth.radius_m
        tangent = mechanism_state(model, data, names).t_world_handle
        np.testing.assert_allclose(np.cross(truth.axis, radial), tangent, atol=1e-9)


@pytest.mark.parametrize("pushed", [False, True])
def test_a_door_that_swings_away_turns_about_the_reversed_axis(pushed: bool) -> None:
    mech = Revolute((0.0, 0.0, 1.0), (0.8, -0.2, 1.0), 0.4, 2.0, pushed=pushed)
    model, data, names = build(mech)
    truth = articulation_truth(model, data, names)
    np.testing.assert_allclose(truth.axis, (0.0, 0.0, -1.0 if pushed else 1.0), atol=1e-12)
    np.testing.assert_allclose(truth.centre_m, (0.8, -0.2, 1.0), atol=1e-9)


@FEW
@given(mech=prismatics())
def test_a_slide_is_prismatic_along_its_opening_direction(mech: Prismatic) -> None:
    model, data, names = build(mech)
    truth = articulation_truth(model, data, names)
    assert truth.type == "prismatic" and truth.centre_m is None and truth.radius_m is None
    np.testing.assert_allclose(truth.axis, mech.axis, atol=1e-9)


# --- start_force_n ---------------------------------------------------------------------------


def test_start_force_of_a_latched_drawer_is_its_break_away() -> None:
    assert start_force_n(drawer(20.0)) == pytest.approx(20.0, abs=1e-9)  # level: no weight


def test_start_force_adds_a_preloaded_spring_to_the_friction() -> None:
    mech = dataclasses.replace(
        drawer(0.0), friction_n=1.5, closing_spring_n_m=10.0, closing_spring_preload_n=5.0
    )
    assert start_force_n(mech) == pytest.approx(6.5, abs=1e-9)


def test_start_force_of_a_lid_adds_its_weight_at_the_lip() -> None:
    lid = HorizontalHingeFamily("lid", kind="lid").draw(np.random.default_rng(3))
    width = lid.leaf_size_m[1]
    weight = lid.mass_kg * 9.81 * (width / 2.0) / lid.handle_radius_m  # level leaf
    hold = max(lid.friction_nm, lid.latch.breakaway_force_n * lid.handle_radius_m)
    expected = hold / lid.handle_radius_m + weight
    assert start_force_n(lid) == pytest.approx(expected, rel=0.02)


def test_start_force_of_an_oven_door_adds_little_of_its_weight() -> None:
    # At closed the leaf's centre is at most half its thickness behind the axis (the axis is on
    # the face or up to mid-leaf): its weight leans it on the stop by that lever only, and it
    # falls open a few degrees later.
    door = HorizontalHingeFamily("door_bottom", kind="bottom", spring_probability=0.0).draw(
        np.random.default_rng(5)
    )
    r = door.handle_radius_m
    hold = max(door.friction_nm, door.latch.breakaway_force_n * r) / r
    lean = door.mass_kg * 9.81 * (door.leaf_size_m[0] / 2.0 - door.hinge_offset_m) / r
    assert start_force_n(door) == pytest.approx(hold + lean, rel=0.02)


def test_a_gauge_read_again_and_again_gives_each_state_as_afresh() -> None:
    """Its ids and its Jacobian buffer are kept across reads: no read leaks into the next,
    and the arrays it returns are its own."""
    mech = Revolute(
        hinge_axis=(0.0, 0.0, 1.0),
        hinge_point_m=(0.8, 0.1, 1.2),
        handle_radius_m=0.37,
        opening_range_rad=2.5,
        front_normal=(-1.0, 0.0, 0.0),
    )
    model, data, names = build(mech)
    gauge = MechanismGauge(model, names)
    states, copies = [], []
    for q in (1.2, 0.0, 0.4, 2.5):
        data.qpos[0] = q
        data.qvel[0] = -q
        states.append(gauge.state(data))
        copies.append([np.array(value, copy=True) for value in states[-1]])
        fresh = MechanismGauge(model, names).state(data)
        for got, want in zip(states[-1], fresh, strict=True):
            assert np.asarray(got).tobytes() == np.asarray(want).tobytes()
        assert states[-1].q == q and states[-1].qdot == -q
    for state, copy in zip(states, copies, strict=True):  # later reads changed no earlier one
        for value, kept in zip(state, copy, strict=True):
            assert np.asarray(value).tobytes() == kept.tobytes()
