"""Tests of pliant.sim.mechanisms.builder.

add_mechanism: every spec compiles, stays bounded, and its furniture collides as documented.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pliant.sim.mechanisms import (
    PRESETS,
    Mechanism,
    add_mechanism,
    cupboard_door,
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
