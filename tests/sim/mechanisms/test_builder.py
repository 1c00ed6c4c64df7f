"""Tests of pliant.sim.mechanisms.builder.

add_mechanism: every spec compiles, stays bounded, and its furniture collides as documented.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pliant.sim.mechanisms import (
    PRESETS,
    Latch,
    Mechanism,
    add_mechanism,
    cupboard_door,
    drawer,
    mechanism_state,
)
from tests.sim.mechanisms.helpers import (
    FEW,
    joint_range,
    prismatics,
    revolutes,
    simulate_passive,
)


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_preset_compiles_and_stays_bounded(preset: str) -> None:
    mech = PRESETS[preset]()
    simulate_passive(mech, 0.0, 0.0)
    simulate_passive(mech, 0.5 * joint_range(mech), 1.0)


@FEW
@given(mech=st.one_of(revolutes(), prismatics()))
def test_random_spec_compiles_and_stays_bounded(mech: Mechanism) -> None:
    simulate_passive(mech, 0.5 * joint_range(mech), -0.5)


def test_closed_mechanisms_touch_nothing_and_furniture_collides_with_default_geoms() -> None:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5.0, 5.0, 0.1])
    for name, make in PRESETS.items():
        add_mechanism(spec, make(), name)
    probe = spec.worldbody.add_body(name="probe", pos=[1.0, 0.0, 0.7])  # inside drawer/carcass
    probe.add_freejoint()
    probe.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.3])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    probe_geom = model.body("probe").geomadr[0]
    pairs = {tuple(sorted((c.geom1, c.geom2))) for c in data.contact[: data.ncon]}
    assert pairs and all(probe_geom in pair for pair in pairs)


def test_hinge_range_honours_the_compiler_angleunit() -> None:
    for degree in (True, False):
        spec = mujoco.MjSpec()
        spec.compiler.degree = degree
        names = add_mechanism(spec, cupboard_door())
        model = spec.compile()
        np.testing.assert_allclose(model.joint(names.joint).range, [0.0, 1.9])


# ------------------------------------------------------------------ springs, pushed, offset


def _compiled(mech: Mechanism, degree: bool = False):
    spec = mujoco.MjSpec()
    spec.compiler.degree = degree
    names = add_mechanism(spec, mech)
    model = spec.compile()
    return model, mujoco.MjData(model), names


SPRUNG_DOOR = dataclasses.replace(
    cupboard_door(), closing_spring_nm_rad=2.0, closing_spring_preload_nm=0.7
)
SPRUNG_DRAWER = dataclasses.replace(drawer(), closing_spring_n_m=30.0, closing_spring_preload_n=4.0)


@pytest.mark.parametrize("degree", [True, False], ids=["degrees", "radians"])
@pytest.mark.parametrize(
    ("mech", "k", "preload"),
    [(SPRUNG_DOOR, 2.0, 0.7), (SPRUNG_DRAWER, 30.0, 4.0)],
    ids=["door", "drawer"],
)
def test_the_closing_spring_gives_its_preload_at_closed(mech, k, preload, degree) -> None:
    """qfrc_passive at rest is −preload at q = 0 and −(preload + k q) when open, whatever the
    compiler's angle unit (the spring's rest position behind closed is an angle for a hinge)."""
    model, data, names = _compiled(mech, degree)
    joint = model.joint(names.joint)
    for q in (0.0, 0.1, 0.3):
        data.qpos[joint.qposadr[0]] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        assert data.qfrc_passive[joint.dofadr[0]] == pytest.approx(-(preload + k * q), abs=1e-12)
    assert model.qpos_spring[joint.qposadr[0]] == pytest.approx(-preload / k, abs=1e-12)


@pytest.mark.parametrize("degree", [True, False], ids=["degrees", "radians"])
def test_an_unsprung_or_unpreloaded_spring_rests_at_closed(degree) -> None:
    for mech in (drawer(), dataclasses.replace(SPRUNG_DOOR, closing_spring_preload_nm=0.0)):
        model, data, names = _compiled(mech, degree)
        joint = model.joint(names.joint)
        mujoco.mj_forward(model, data)
        assert data.qfrc_passive[joint.dofadr[0]] == 0.0
        assert model.qpos_spring[joint.qposadr[0]] == 0.0


def test_a_preloaded_drawer_closes_itself_from_ajar() -> None:
    """A soft-close drawer left 10 cm open, unlatched, with 3.5 N of friction: the stiffness
    alone (3 N there) could not move it; with the 4 N preload it shuts."""
    mech = dataclasses.replace(SPRUNG_DRAWER, latch=Latch(0.0), friction_n=3.5)
    model, data, names = _compiled(mech)
    qadr = model.joint(names.joint).qposadr[0]
    data.qpos[qadr] = 0.1
    for _ in range(3000):
        mujoco.mj_step(model, data)
    assert data.qpos[qadr] < 0.01


def _handle_point(model, data, names, q):
    data.qpos[model.joint(names.joint).qposadr[0]] = q
    mujoco.mj_kinematics(model, data)
    return data.site_xpos[model.site(names.handle_site).id].copy()


def test_a_pushed_door_opens_away_from_its_front_normal() -> None:
    door = cupboard_door()
    pushed = dataclasses.replace(door, pushed=True)
    n = door.front_normal
    for mech, sign in ((door, 1.0), (pushed, -1.0)):
        model, data, names = _compiled(mech)
        closed = _handle_point(model, data, names, 0.0)
        state = mechanism_state(model, data, names)
        assert sign * (state.t_world_handle @ n) > 0.99  # pulled towards, pushed away
        for q in (0.2, 0.8, 1.5):
            opened = _handle_point(model, data, names, q)
            assert sign * ((opened - closed) @ n) > 0.0
            # the same circle about the same axis, either way
            radial = opened - mech.hinge_point_m
            assert np.linalg.norm(radial) == pytest.approx(mech.path_radius_m, abs=1e-9)
            assert radial @ mech.hinge_axis == pytest.approx(
                (closed - mech.hinge_point_m) @ mech.hinge_axis, abs=1e-9
            )
    # pulled turns the leaf by +q about the axis, pushed by −q: the bar (r along u, the lever
    # L = standoff + offset along n, closed) goes to r (u cos q ± n sin q) + L (n cos q ∓ u sin q)
    model, data, names = _compiled(door)
    model_p, data_p, names_p = _compiled(pushed)
    u, r = door.handle_direction, door.handle_radius_m
    lever = door.handle_standoff_m + door.hinge_offset_m
    for q in (0.3, 1.0):
        a = _handle_point(model, data, names, q) - door.hinge_point_m
        b = _handle_point(model_p, data_p, names_p, q) - door.hinge_point_m
        c, s = np.cos(q), np.sin(q)
        assert a @ n == pytest.approx(r * s + lever * c, abs=1e-9)
        assert b @ n == pytest.approx(-r * s + lever * c, abs=1e-9)
        assert a @ u == pytest.approx(r * c - lever * s, abs=1e-9)
        assert b @ u == pytest.approx(r * c + lever * s, abs=1e-9)


def test_a_pushed_drawer_slides_into_a_carcass_deep_enough_for_it() -> None:
    pulled = drawer()
    pushed = dataclasses.replace(pulled, axis=(1.0, 0.0, 0.0), front_normal=(-1.0, 0.0, 0.0))
    results = {}
    for name, mech in (("pulled", pulled), ("pushed", pushed)):
        model, data, names = _compiled(mech)
        mujoco.mj_forward(model, data)
        state = mechanism_state(model, data, names)
        np.testing.assert_allclose(state.t_world_handle, mech.axis, atol=1e-12)
        np.testing.assert_allclose(state.p_world_handle, mech.handle_position_m, atol=1e-12)
        back_panel = model.geom("mech/panel1").id  # the drawer's back
        carcass_back = model.geom("mech/carcass_back").id
        results[name] = data.geom_xpos[carcass_back][0]
        # at full travel (pushed in) the drawer's back stays clear of the carcass' back
        data.qpos[model.joint(names.joint).qposadr[0]] = mech.travel_m
        mujoco.mj_kinematics(model, data)
        panel_back = data.geom_xpos[back_panel][0] + model.geom_size[back_panel][0]
        carcass_inner = data.geom_xpos[carcass_back][0] - model.geom_size[carcass_back][0]
        if name == "pushed":
            assert panel_back < carcass_inner
            handle = data.site_xpos[model.site(names.handle_site).id]
            assert handle[0] == pytest.approx(mech.handle_position_m[0] + mech.travel_m)
        else:
            assert panel_back < mech.handle_position_m[0] + 0.5  # pulled out, far in front
    # the pushed drawer's carcass is deeper by its travel, the front where it was
    assert results["pushed"] - results["pulled"] == pytest.approx(pulled.travel_m, abs=1e-12)


@pytest.mark.parametrize("offset", [0.0, 0.01, -0.02, 0.009])
def test_hinge_offset_places_the_leaf_and_the_handle_as_documented(offset) -> None:
    """The axis lies hinge_offset_m behind the leaf's front face (0.009: half the 18 mm leaf,
    the axis through it; negative: in front of the face), the leaf spans [0, width] along u,
    the bar is handle_radius_m along u and handle_standoff_m in front of the face."""
    mech = dataclasses.replace(
        cupboard_door(), hinge_offset_m=offset, leaf_size_m=(0.018, 0.45, 0.70)
    )
    model, data, names = _compiled(mech)
    mujoco.mj_kinematics(model, data)
    n, u, hinge = mech.front_normal, mech.handle_direction, mech.hinge_point_m
    leaf = model.geom("mech/panel0").id
    center = data.geom_xpos[leaf] - hinge
    thickness, width, _ = mech.leaf_size_m
    assert center @ n + thickness / 2.0 == pytest.approx(offset, abs=1e-12)  # the front face
    assert center @ u == pytest.approx(width / 2.0, abs=1e-12)
    handle = data.site_xpos[model.site(names.handle_site).id]
    np.testing.assert_allclose(handle, mech.handle_position_m, atol=1e-12)
    np.testing.assert_allclose(
        handle, hinge + 0.40 * u + (mech.handle_standoff_m + offset) * n, atol=1e-12
    )
    assert (handle - hinge - center) @ n - thickness / 2.0 == pytest.approx(
        mech.handle_standoff_m, abs=1e-12
    )  # the bar stands the standoff in front of the face
