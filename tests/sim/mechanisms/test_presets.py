"""Tests of pliant.sim.mechanisms.presets: The paper's presets and the kitchen front."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from pliant.sim.mechanisms import (
    PRESETS,
    LatchController,
    Prismatic,
    add_mechanism,
    drawer,
    kitchen,
    mechanism_state,
    microwave_door,
    translated,
)
from tests.sim.mechanisms.helpers import (
    build,
    handle_path,
)


def test_presets_take_a_breakaway_force_and_fitted_carcass_follows_the_mechanism() -> None:
    assert drawer(0.0).latch.breakaway_force_n == 0.0
    assert microwave_door().latch.breakaway_force_n == 15.0
    moved = dataclasses.replace(drawer(), handle_position_m=(0.765, -1.0, 0.75))
    model, data, names = build(moved)
    mujoco.mj_forward(model, data)
    carcass = model.geom("mech/carcass_back").id
    assert data.geom_xpos[carcass][1] == pytest.approx(-1.0)
    assert model.body(names.static_body).id > 0


def test_a_kitchen_holds_several_mechanisms() -> None:
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.001
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.05])
    devices = kitchen()
    names = {name: add_mechanism(spec, mech, name) for name, mech in devices.items()}
    model = spec.compile()
    data = mujoco.MjData(model)
    latches = [LatchController(model, devices[n], names[n]) for n in names]
    for _ in range(2000):
        for latch in latches:
            latch.update(model, data)
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
    handles = [mechanism_state(model, data, n).p_world_handle for n in names.values()]
    assert min(np.linalg.norm(a - b) for i, a in enumerate(handles) for b in handles[i + 1 :]) > 0.4
    # Moving a device moves its handle by exactly the offset.
    moved = translated(drawer(), (0.0, 0.3, 0.1))
    np.testing.assert_allclose(moved.handle_position_m - drawer().handle_position_m, [0, 0.3, 0.1])


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_preset_handles_face_the_robot(preset: str) -> None:
    mech = PRESETS[preset]()
    _, state, R = next(handle_path(mech, 1))
    np.testing.assert_allclose(R[:, 0], [1.0, 0.0, 0.0], atol=1e-12)  # approach along +x
    bar = [0.0, 1.0, 0.0] if isinstance(mech, Prismatic) else [0.0, 0.0, 1.0]
    np.testing.assert_allclose(R[:, 2], bar, atol=1e-12)  # drawer bar along y, door bars up
    assert 0.75 <= state.p_world_handle[0] <= 0.8
    np.testing.assert_allclose(state.p_world_handle, mech.handle_position_m, atol=1e-12)
    if isinstance(mech, Prismatic):
        np.testing.assert_allclose(state.t_world_handle, [-1.0, 0.0, 0.0], atol=1e-12)
    else:
        # the hinge on the leaf front (x = 0.80), the bar the standoff in front of it: the
        # handle starts towards the robot, a few degrees towards the hinge side
        assert mech.hinge_point_m[0] == pytest.approx(0.80)
        assert mech.hinge_offset_m == 0.0
        radial = state.p_world_handle - mech.hinge_point_m
        tangent = np.cross(mech.hinge_axis, radial) / np.linalg.norm(radial)
        np.testing.assert_allclose(state.t_world_handle, tangent, atol=1e-12)
        assert state.t_world_handle[0] < -0.99
