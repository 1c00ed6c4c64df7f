"""Shared builders and hypothesis strategies of the mechanism tests."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import pliant.sim
from pliant.sim.mechanisms import (
    Latch,
    LatchController,
    Mechanism,
    MechanismNames,
    MechanismState,
    Prismatic,
    Revolute,
    add_mechanism,
    mechanism_state,
)

ASSETS = Path(pliant.sim.__file__).parent / "assets" / "mechanisms"
DT = 0.001


def build(mech: Mechanism) -> tuple[mujoco.MjModel, mujoco.MjData, MechanismNames]:
    """The mechanism alone in an empty world with a floor (dt 1 ms, implicitfast)."""
    spec = mujoco.MjSpec()
    spec.option.timestep = DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5.0, 5.0, 0.1])
    names = add_mechanism(spec, mech)
    model = spec.compile()
    return model, mujoco.MjData(model), names


def joint_range(mech: Mechanism) -> float:
    return mech.travel_m if isinstance(mech, Prismatic) else mech.opening_range_rad


def same(a: Mechanism, b: Mechanism) -> bool:
    """Field-by-field equality (specs hold numpy arrays, so they have no ==)."""
    if type(a) is not type(b):
        return False
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if x is None or y is None or not np.allclose(x, y, rtol=0.0, atol=1e-12):
                return False
        elif x != y:
            return False
    return True


def simulate_passive(mech: Mechanism, q0: float, qdot0: float, seconds: float = 10.0) -> None:
    """Run unforced from (q0, qdot0) with the latch active; check finite and bounded."""
    model, data, names = build(mech)
    latch = LatchController(model, mech, names)
    qadr = model.joint(names.joint).qposadr[0]
    data.qpos[qadr], data.qvel[0] = q0, qdot0
    limit, q_low, q_high, speed = joint_range(mech), 0.0, 0.0, 0.0
    for _ in range(round(seconds / DT)):
        latch.update(model, data)
        mujoco.mj_step(model, data)
        q_low, q_high = min(q_low, data.qpos[qadr]), max(q_high, data.qpos[qadr])
        speed = max(speed, abs(data.qvel[0]))
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert q_low >= -0.05 and q_high <= limit + 0.05, (q_low, q_high, limit)
    assert speed < 50.0


def push_at_handle(mech: Mechanism, factor: float, seconds: float = 1.0) -> np.ndarray:
    """q over time under a constant world force of factor × break-away at the handle point.

    The force points along the handle path's tangent at closed; it is applied at the current
    handle position (mj_applyFT into qfrc_applied), as a gripper pulling steadily would.
    """
    model, data, names = build(mech)
    latch = LatchController(model, mech, names)
    site, body = model.site(names.handle_site).id, model.body(names.moving_body).id
    force = (
        factor * mech.latch.breakaway_force_n * mechanism_state(model, data, names).t_world_handle
    )
    q = np.zeros(round(seconds / DT))
    for i in range(q.size):
        latch.update(model, data)
        data.qfrc_applied[:] = 0.0
        mujoco.mj_applyFT(
            model, data, force, np.zeros(3), data.site_xpos[site], body, data.qfrc_applied
        )
        mujoco.mj_step(model, data)
        q[i] = data.qpos[0]
    return q


# ------------------------------------------------------------------------ strategies


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


_vec = (
    st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array).filter(lambda v: np.linalg.norm(v) > 0.3)
)


@st.composite
def axis_and_perpendicular(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    axis = unit(draw(_vec))
    other = draw(_vec.filter(lambda v: np.linalg.norm(v - (v @ axis) * axis) > 0.3))
    return axis, unit(other - (other @ axis) * axis)


@st.composite
def revolutes(draw: st.DrawFn) -> Revolute:
    axis, normal = draw(axis_and_perpendicular())
    radius = draw(st.floats(0.1, 0.5))
    friction = draw(st.floats(0.0, 0.5))
    force = draw(st.one_of(st.just(0.0), st.floats(max(5.0, friction / radius), 30.0)))
    height = draw(st.floats(0.1, 0.6))
    return Revolute(
        hinge_axis=axis,
        hinge_point_m=(0.8, draw(st.floats(-0.3, 0.3)), 1.3),
        handle_radius_m=radius,
        opening_range_rad=draw(st.floats(0.5, math.pi)),
        front_normal=normal,
        mass_kg=draw(st.floats(0.5, 5.0)),
        friction_nm=friction,
        damping_nm_s_rad=draw(st.floats(0.0, 1.0)),
        closing_spring_nm_rad=draw(st.floats(0.0, 2.0)),
        latch=Latch(force, draw(st.floats(0.01, 0.1))),
        leaf_size_m=(draw(st.floats(0.01, 0.04)), radius + draw(st.floats(0.0, 0.1)), height),
        leaf_axial_offset_m=draw(st.floats(-height / 2.0, height / 2.0)),
    )


@st.composite
def prismatics(draw: st.DrawFn) -> Prismatic:
    axis, bar = draw(axis_and_perpendicular())
    friction = draw(st.floats(0.0, 5.0))
    return Prismatic(
        axis=axis,
        handle_position_m=(0.8, draw(st.floats(-0.3, 0.3)), 1.3),
        travel_m=draw(st.floats(0.05, 0.5)),
        mass_kg=draw(st.floats(0.5, 5.0)),
        friction_n=friction,
        damping_n_s_m=draw(st.floats(0.0, 5.0)),
        latch=Latch(
            draw(st.one_of(st.just(0.0), st.floats(max(5.0, friction), 30.0))),
            draw(st.floats(0.005, 0.04)),
        ),
        handle_bar_axis=bar,
        box_size_m=(
            draw(st.floats(0.1, 0.5)),
            draw(st.floats(0.1, 0.6)),
            draw(st.floats(0.1, 0.3)),
        ),
    )


FEW = settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])


TILTED = unit(np.array([1.0, 1.0, 1.0]))
AXES = {
    "vertical up": ((0.0, 0.0, 1.0), (-1.0, 0.0, 0.0)),
    "vertical down": ((0.0, 0.0, -1.0), (-1.0, 0.0, 0.0)),
    "horizontal (oven door)": ((0.0, -1.0, 0.0), (-1.0, 0.0, 0.0)),
    "horizontal (top flap)": ((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)),
    "tilted": (TILTED, unit(np.array([-1.0, 1.0, 0.0]))),
}


def handle_path(
    mech: Mechanism, samples: int = 9
) -> Iterator[tuple[float, MechanismState, np.ndarray]]:
    """(q, state, R_world_handle) at evenly spaced openings over the joint range."""
    model, data, names = build(mech)
    for q in np.linspace(0.0, joint_range(mech), samples):
        data.qpos[0] = q
        yield (
            q,
            mechanism_state(model, data, names),
            data.site_xmat[model.site(names.handle_site).id].reshape(3, 3),
        )
