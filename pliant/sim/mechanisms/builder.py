"""Build a mechanism spec into a ``mujoco.MjSpec``: carcass, plinth, moving part, handle.

The model is compiled in the closed, latched state; :class:`pliant.sim.mechanisms.latch.
LatchController` releases the latch outside its zone at every step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from pliant.errors import ParameterError
from pliant.sim.mechanisms.spec import (
    ORTHOGONAL_TOL,
    PANEL_M,
    Mechanism,
    Prismatic,
    Revolute,
    closing_spring,
    latched_friction,
)

ARMATURE = 0.01
"""Armature of the mechanism joint: reflected inertia [kg] (slide) or [kg m²] (hinge)."""

FURNITURE_CONTYPE = 2
FURNITURE_CONAFFINITY = 1
"""Collision bits of carcass and moving-part geoms: they collide with default geoms (robot,
floor: contype = conaffinity = 1) but not with each other. Handle geoms are visual only."""

_SOLREF_FRICTION = (0.002, 1.0)  # stiff dry friction: creep ~1e-5 m/s below the hold force
_SOLIMP_FRICTION = (0.999, 0.999, 0.001, 0.5, 2.0)
_SOLREF_LIMIT = (0.005, 1.0)  # firm end stops
_GAP_M = 0.002  # clearance between the moving part and its carcass [m]
_MIN_PLINTH_M = 0.01  # a carcass whose bottom is lower than this stands on the floor [m]

_RGBA_CARCASS = (0.72, 0.62, 0.48, 1.0)
_RGBA_MOVING = (0.86, 0.80, 0.68, 1.0)
_RGBA_HANDLE = (0.55, 0.56, 0.60, 1.0)


class MechanismNames(NamedTuple):
    """Names of the elements :func:`add_mechanism` creates."""

    joint: str  # the slide or hinge joint
    handle_site: str  # the handle frame (weld target)
    moving_body: str  # drawer or leaf
    static_body: str  # carcass and plinth, fixed to the world


class _Box(NamedTuple):
    center: np.ndarray  # (3,) in the frame of the body it is added to [m]
    half: np.ndarray  # (3,) half sizes along that frame's axes [m]


class _Layout(NamedTuple):
    """A mechanism reduced to what the builder needs; local = moving-body frame."""

    joint_type: mujoco.mjtJoint
    joint_axis: np.ndarray  # (3,) local
    limit: float  # upper end stop [m] or [rad]
    friction: float  # dry friction when closed, i.e. latched [N] or [N m]
    damping: float
    stiffness: float  # closing spring [N/m] or [N m/rad]
    spring_ref: float  # its rest position, behind closed by preload / stiffness [m] or [rad]
    p_world_body: np.ndarray  # (3,)
    R_world_body: np.ndarray  # (3, 3)
    p_body_handle: np.ndarray  # (3,)
    R_body_handle: np.ndarray  # (3, 3)
    bar_body: np.ndarray  # (3,) unit direction of the handle bar, local
    panels: list[_Box]  # moving geoms, local
    solid: _Box  # the box whose uniform mass gives the inertia, local
    carcass_center: np.ndarray  # (3,) world
    carcass_size: np.ndarray  # (3,) along the device frame axes


def _spring(mech: Mechanism) -> dict[str, float]:
    """The closing spring as MuJoCo's joint spring: its stiffness and rest position."""
    stiffness, preload = closing_spring(mech)
    return {"stiffness": stiffness, "spring_ref": -preload / stiffness if preload else 0.0}


def _frame_xy(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Rotation matrix with columns x, y, x × y (x ⟂ y, unit)."""
    return np.column_stack([x, y, np.cross(x, y)])  # (3, 3)


def _quat(R: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).ravel())
    return quat


def _handle_boxes(layout: _Layout, length: float, thickness: float, standoff: float) -> list[_Box]:
    """The bar at the handle point and two posts back to the front face (+x local)."""
    bar, x = layout.bar_body, np.array([1.0, 0.0, 0.0])
    half_t, reach = thickness / 2.0, (length - thickness) / 2.0
    boxes = [_Box(layout.p_body_handle, half_t + reach * np.abs(bar))]
    for side in (-1.0, 1.0):
        center = layout.p_body_handle + (standoff / 2.0) * x + side * reach * bar
        boxes.append(_Box(center, half_t + (standoff / 2.0 - half_t) * x))
    return boxes


def _prismatic_layout(mech: Prismatic) -> _Layout:
    depth, width, height = mech.box_size_m
    s, p = mech.handle_standoff_m, PANEL_M
    R = _frame_xy(-mech.front_normal, mech.handle_bar_axis)
    inner = depth - p  # length of sides and bottom behind the front panel
    pushed_in = max(0.0, -float(mech.axis @ mech.front_normal)) * mech.travel_m
    panels = [
        _Box(np.array([s + p / 2.0, 0.0, 0.0]), np.array([p, width, height]) / 2.0),
        _Box(np.array([s + depth - p / 2.0, 0.0, 0.0]), np.array([p, width, height]) / 2.0),
        _Box(
            np.array([s + p + inner / 2.0, 0.0, (p - height) / 2.0]),
            np.array([inner, width, p]) / 2.0,
        ),
    ]
    for side in (-1.0, 1.0):
        center = np.array([s + p + inner / 2.0, side * (width - p) / 2.0, 0.0])
        panels.append(_Box(center, np.array([inner, p, height]) / 2.0))
    # fitted carcass: its front just behind the drawer front, _GAP_M clearance all round, deep
    # enough for a drawer pushed in
    size = np.array(
        [depth + _GAP_M + pushed_in, width + 2 * (p + _GAP_M), height + 2 * (p + _GAP_M)]
    )
    center_local = np.array([s + p + _GAP_M + size[0] / 2.0, 0.0, 0.0])
    return _Layout(
        joint_type=mujoco.mjtJoint.mjJNT_SLIDE,
        joint_axis=R.T @ mech.axis,
        limit=mech.travel_m,
        friction=latched_friction(mech),
        damping=mech.damping_n_s_m,
        **_spring(mech),
        p_world_body=mech.handle_position_m,
        R_world_body=R,
        p_body_handle=np.zeros(3),
        # handle x = x_d, z = bar = y_d, y = z × x = -z_d
        R_body_handle=np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
        bar_body=np.array([0.0, 1.0, 0.0]),
        panels=panels,
        solid=_Box(np.array([s + depth / 2.0, 0.0, 0.0]), np.array([depth, width, height]) / 2.0),
        carcass_center=(
            mech.carcass_center_m
            if mech.carcass_center_m is not None
            else mech.handle_position_m + R @ center_local
        ),
        carcass_size=mech.carcass_size_m if mech.carcass_size_m is not None else size,
    )


def _revolute_layout(mech: Revolute) -> _Layout:
    thickness, width, height = mech.leaf_size_m
    s, r, p = mech.handle_standoff_m, mech.handle_radius_m, PANEL_M
    o = mech.hinge_offset_m  # the axis behind the leaf's front face [m]
    R = _frame_xy(-mech.front_normal, mech.handle_direction)  # z = hinge_axis
    leaf = _Box(
        np.array([thickness / 2.0 - o, width / 2.0, mech.leaf_axial_offset_m]),
        np.array([thickness, width, height]) / 2.0,
    )
    # handle z along the bar, the sign making it point up (as given when the axis is horizontal)
    up = -1.0 if mech.hinge_axis[2] < -ORTHOGONAL_TOL else 1.0
    # fitted carcass: as deep as the leaf is wide, its front just behind the leaf
    size = np.array([width, width + 2.0 * p, height + 2.0 * p])
    center_local = leaf.center + np.array([thickness / 2.0 + _GAP_M + width / 2.0, 0.0, 0.0])
    return _Layout(
        joint_type=mujoco.mjtJoint.mjJNT_HINGE,
        joint_axis=np.array([0.0, 0.0, -1.0 if mech.pushed else 1.0]),
        limit=mech.opening_range_rad,
        friction=latched_friction(mech),
        damping=mech.damping_nm_s_rad,
        **_spring(mech),
        p_world_body=mech.hinge_point_m,
        R_world_body=R,
        p_body_handle=np.array([-o - s, r, 0.0]),
        R_body_handle=np.diag([1.0, up, up]),
        bar_body=np.array([0.0, 0.0, 1.0]),
        panels=[leaf],
        solid=leaf,
        carcass_center=(
            mech.carcass_center_m
            if mech.carcass_center_m is not None
            else mech.hinge_point_m + R @ center_local
        ),
        carcass_size=mech.carcass_size_m if mech.carcass_size_m is not None else size,
    )


def _add_box(
    body: mujoco.MjsBody,
    name: str,
    box: _Box,
    rgba: tuple[float, float, float, float],
    collides: bool,
    quat: np.ndarray | None = None,
) -> None:
    geom = body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=box.half,
        pos=box.center,
        rgba=rgba,
        contype=FURNITURE_CONTYPE if collides else 0,
        conaffinity=FURNITURE_CONAFFINITY if collides else 0,
    )
    if quat is not None:
        geom.quat = quat


def _add_static(body: mujoco.MjsBody, prefix: str, layout: _Layout, plinth: bool) -> None:
    """Carcass: a box open towards -x_d, world placed; plinth: floor-to-carcass block."""
    d, w, h = layout.carcass_size
    p, R, c = PANEL_M, layout.R_world_body, layout.carcass_center
    quat = _quat(R)
    walls = {
        "back": _Box(np.array([(d - p) / 2.0, 0.0, 0.0]), np.array([p, w, h]) / 2.0),
        "y_pos": _Box(np.array([0.0, (w - p) / 2.0, 0.0]), np.array([d, p, h]) / 2.0),
        "y_neg": _Box(np.array([0.0, (p - w) / 2.0, 0.0]), np.array([d, p, h]) / 2.0),
        "z_pos": _Box(np.array([0.0, 0.0, (h - p) / 2.0]), np.array([d, w - 2 * p, p]) / 2.0),
        "z_neg": _Box(np.array([0.0, 0.0, (p - h) / 2.0]), np.array([d, w - 2 * p, p]) / 2.0),
    }
    for wall, box in walls.items():
        _add_box(
            body,
            f"{prefix}carcass_{wall}",
            _Box(c + R @ box.center, box.half),
            _RGBA_CARCASS,
            True,
            quat,
        )
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
    corners = c + (signs * layout.carcass_size / 2.0) @ R.T  # (8, 3)
    low, high = corners.min(axis=0), corners.max(axis=0)
    if plinth and low[2] > _MIN_PLINTH_M:
        top = np.array([high[0], high[1], low[2]])
        bottom = np.array([low[0], low[1], 0.0])
        box = _Box((top + bottom) / 2.0, (top - bottom) / 2.0)
        _add_box(body, f"{prefix}plinth", box, _RGBA_CARCASS, True)


def add_mechanism(spec: mujoco.MjSpec, mech: Mechanism, name: str = "mech") -> MechanismNames:
    """Add ``mech`` to ``spec.worldbody``: static carcass (and plinth), moving part, handle.

    Element names are prefixed ``f"{name}/"``. The joint has q = 0 closed, ``range`` [0, travel]
    or [0, opening_range], damping, Coulomb ``frictionloss``, the closing spring as
    ``stiffness`` with the rest position ``springref`` that gives its preload at closed, and
    armature :data:`ARMATURE`. The model is compiled in the closed, latched state: the joint's
    frictionloss is the latch's hold force; a :class:`LatchController` must update it before
    every step to release the latch outside the zone. Furniture geoms use
    :data:`FURNITURE_CONTYPE`/:data:`FURNITURE_CONAFFINITY`; handle geoms are visual only (the
    gripper is held to the handle site by the grasp spring).
    """
    if not name or "/" in name:
        raise ParameterError(f"name must be a non-empty string without '/', got {name!r}")
    if isinstance(mech, Prismatic):
        layout = _prismatic_layout(mech)
    elif isinstance(mech, Revolute):
        layout = _revolute_layout(mech)
    else:
        raise ParameterError(f"mech must be a Prismatic or a Revolute, got {mech!r}")
    names = MechanismNames(f"{name}/joint", f"{name}/handle", f"{name}/moving", f"{name}/static")

    static = spec.worldbody.add_body(name=names.static_body)
    _add_static(static, f"{name}/", layout, mech.plinth)

    moving = spec.worldbody.add_body(
        name=names.moving_body, pos=layout.p_world_body, quat=_quat(layout.R_world_body)
    )
    a, b, c = 2.0 * layout.solid.half
    moving.explicitinertial = True
    moving.mass = mech.mass_kg
    moving.ipos = layout.solid.center
    moving.inertia = mech.mass_kg / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    limit, spring_ref = layout.limit, layout.spring_ref
    if layout.joint_type == mujoco.mjtJoint.mjJNT_HINGE and spec.compiler.degree:
        limit, spring_ref = math.degrees(limit), math.degrees(spring_ref)  # MJCF degrees
    joint = moving.add_joint(
        name=names.joint,
        type=layout.joint_type,
        axis=layout.joint_axis,
        range=[0.0, limit],
        damping=layout.damping,
        frictionloss=layout.friction,
        armature=ARMATURE,
    )
    joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    joint.stiffness = [layout.stiffness, 0.0, 0.0]
    joint.springref = spring_ref
    joint.solref_friction = _SOLREF_FRICTION
    joint.solimp_friction = _SOLIMP_FRICTION
    joint.solref_limit = _SOLREF_LIMIT
    for i, panel in enumerate(layout.panels):
        _add_box(moving, f"{name}/panel{i}", panel, _RGBA_MOVING, True)
    handle = _handle_boxes(
        layout, mech.handle_length_m, mech.handle_thickness_m, mech.handle_standoff_m
    )
    for i, box in enumerate(handle):
        _add_box(moving, f"{name}/handle{i}", box, _RGBA_HANDLE, False)
    moving.add_site(
        name=names.handle_site, pos=layout.p_body_handle, quat=_quat(layout.R_body_handle)
    )
    return names
