"""Constrained one-DoF mechanisms for the MuJoCo world: drawers, doors, lids (paper Sec. III-C).

The paper's robot opens a drawer, a cupboard door and a microwave door; the doors (and the drawer
of Fig. 6/7) need a break-away force of 20 N and 15 N "before they start moving without any
noteworthy resistance". This module describes such devices as validated specs
(:class:`Prismatic`, :class:`Revolute`, with a :class:`Latch`), loads them from TOML, builds them
into an ``mujoco.MjSpec`` and gives the ground truth an evaluation needs (:class:`MechanismState`).

World convention: z up; the robot stands near the origin facing +x; device fronts face -x at about
x = 0.8 m. The joint coordinate q is the opening from closed (q = 0 closed, q > 0 open), in metres
for a drawer and radians for a door. See ``docs/mechanisms.md`` for frames, the TOML schema and
the latch model.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from pliant.control.checks import (
    ArrayLike,
    flag,
    non_negative,
    positive,
    positive_vector,
    real,
    unit_vector,
    vector,
)
from pliant.errors import ParameterError

PANEL_M = 0.018
"""Thickness of every furniture panel (carcass walls, drawer box) [m]."""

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
_ORTHOGONAL_TOL = 1e-6  # |cos| below which two unit vectors count as perpendicular

_RGBA_CARCASS = (0.72, 0.62, 0.48, 1.0)
_RGBA_MOVING = (0.86, 0.80, 0.68, 1.0)
_RGBA_HANDLE = (0.55, 0.56, 0.60, 1.0)


# --------------------------------------------------------------------------------------- specs


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


def _vector3(name: str, value: ArrayLike) -> np.ndarray:
    """A finite vector of exactly 3 numbers (no scalar broadcast), read-only float64."""
    try:
        ndim = np.ndim(value)
    except ValueError:  # a ragged nested list
        ndim = -1
    if ndim != 1:
        raise ParameterError(f"{name} must be a list of 3 numbers, got {value!r}")
    return vector(name, value, 3)


def _unit3(name: str, value: ArrayLike) -> np.ndarray:
    return unit_vector(name, _vector3(name, value), 3)


def _perpendicular(name: str, value: np.ndarray, other_name: str, other: np.ndarray) -> np.ndarray:
    """``value`` (unit) checked perpendicular to ``other`` (unit) and made exactly so."""
    cos = float(value @ other)
    if abs(cos) > _ORTHOGONAL_TOL:
        raise ParameterError(
            f"{name} must be perpendicular to {other_name}, got {name}·{other_name} = {cos:.3g}"
        )
    return unit_vector(name, value - cos * other, 3)


def _optional_size(name: str, value: ArrayLike | None) -> np.ndarray | None:
    if value is None:
        return None
    size = positive_vector(name, _vector3(name, value), 3)
    if np.any(size <= 2.0 * PANEL_M):
        raise ParameterError(
            f"{name} must be > {2.0 * PANEL_M} m (two panels) in every entry, got {size.tolist()}"
        )
    return size


def _optional_point(name: str, value: ArrayLike | None) -> np.ndarray | None:
    return None if value is None else _vector3(name, value)


def _latch(value: object) -> Latch:
    if not isinstance(value, Latch):
        raise ParameterError(f"latch must be a Latch, got {value!r}")
    return value


@dataclass(frozen=True)
class Latch:
    """A catch or magnet that holds a mechanism near closed until a break-away force.

    ``breakaway_force_n``: force [N] along the opening direction at the handle that releases the
    latch; 0 means no latch. ``zone``: extent from closed in which the latch acts, in the joint's
    units ([m] for a drawer, [rad] for a door), > 0. The catch is symmetric: pushing a mechanism
    back into the zone needs the same force (like a ball catch).
    """

    breakaway_force_n: float = 0.0
    zone: float = 0.01

    def __post_init__(self) -> None:
        _set(self, "breakaway_force_n", non_negative("breakaway_force_n", self.breakaway_force_n))
        _set(self, "zone", positive("zone", self.zone))


@dataclass(frozen=True, eq=False)
class Prismatic:
    """A drawer (or any sliding part) in a static carcass; vectors in world coordinates.

    The device frame is ``x_d = -axis`` (into the device), ``y_d = handle_bar_axis``,
    ``z_d = x_d × y_d``; box and carcass sizes are (depth along x_d, width along y_d, height
    along z_d). The drawer box is centred on the handle in y_d and z_d; its front face lies
    ``handle_standoff_m`` behind the handle bar.

    Fields: ``axis`` unit opening direction, e.g. (-1, 0, 0) for a drawer pulled towards the
    robot; ``handle_position_m`` the handle point (centre of the bar) when closed [m];
    ``travel_m`` (> 0) end stop [m]; ``mass_kg`` moving mass; ``friction_n`` Coulomb friction [N];
    ``damping_n_s_m`` viscous damping [N s/m]; ``latch`` its catch; ``handle_bar_axis`` unit
    direction of the bar, perpendicular to ``axis``; ``box_size_m`` outer drawer size [m];
    ``handle_length_m``, ``handle_thickness_m`` (bar diameter), ``handle_standoff_m`` (bar centre
    to the front face) [m]; ``carcass_size_m`` (device frame) and ``carcass_center_m`` (world)
    [m], ``None`` for a carcass fitted around the closed drawer; ``plinth``: fill the space from
    the floor (z = 0) up to the carcass with a static block.
    """

    axis: ArrayLike
    handle_position_m: ArrayLike
    travel_m: float
    mass_kg: float = 2.0
    friction_n: float = 2.0
    damping_n_s_m: float = 1.0
    latch: Latch = Latch()
    handle_bar_axis: ArrayLike = (0.0, 1.0, 0.0)
    box_size_m: ArrayLike = (0.45, 0.50, 0.16)
    handle_length_m: float = 0.16
    handle_thickness_m: float = 0.012
    handle_standoff_m: float = 0.035
    carcass_size_m: ArrayLike | None = None
    carcass_center_m: ArrayLike | None = None
    plinth: bool = True

    def __post_init__(self) -> None:
        axis = _unit3("axis", self.axis)
        _set(self, "axis", axis)
        _set(self, "handle_position_m", _vector3("handle_position_m", self.handle_position_m))
        _set(self, "travel_m", positive("travel_m", self.travel_m))
        _set(self, "mass_kg", positive("mass_kg", self.mass_kg))
        _set(self, "friction_n", non_negative("friction_n", self.friction_n))
        _set(self, "damping_n_s_m", non_negative("damping_n_s_m", self.damping_n_s_m))
        latch = _latch(self.latch)
        bar = _unit3("handle_bar_axis", self.handle_bar_axis)
        _set(self, "handle_bar_axis", _perpendicular("handle_bar_axis", bar, "axis", axis))
        box = positive_vector("box_size_m", _vector3("box_size_m", self.box_size_m), 3)
        if np.any(box <= 2.0 * PANEL_M):
            raise ParameterError(f"box_size_m must be > {2.0 * PANEL_M} m in every entry")
        _set(self, "box_size_m", box)
        _set(self, "handle_length_m", positive("handle_length_m", self.handle_length_m))
        _set(self, "handle_thickness_m", positive("handle_thickness_m", self.handle_thickness_m))
        _set(self, "handle_standoff_m", positive("handle_standoff_m", self.handle_standoff_m))
        _set(self, "carcass_size_m", _optional_size("carcass_size_m", self.carcass_size_m))
        _set(self, "carcass_center_m", _optional_point("carcass_center_m", self.carcass_center_m))
        _set(self, "plinth", flag("plinth", self.plinth))
        if latch.zone >= self.travel_m:
            raise ParameterError(f"latch.zone must be < travel_m = {self.travel_m}")
        if 0.0 < latch.breakaway_force_n < self.friction_n:
            raise ParameterError(
                f"latch.breakaway_force_n must be 0 or >= friction_n = {self.friction_n}"
            )


@dataclass(frozen=True, eq=False)
class Revolute:
    """A door, flap or lid on a hinge of any orientation; vectors in world coordinates.

    The direction from the hinge to the handle is ``u = front_normal × hinge_axis``, so a positive
    rotation about ``hinge_axis`` first moves the handle along ``+front_normal`` (towards the
    robot); the sign of the axis picks a left- or right-hinged door. The handle point (centre of
    the bar, parallel to the axis) is ``hinge_point_m + handle_radius_m · u``. The device frame
    is ``(x_d, y_d, z_d) = (-front_normal, u, hinge_axis)``; the leaf spans ``[0, width]`` along
    u from the axis, its front face lies ``handle_standoff_m`` behind the bar, and its centre is
    ``leaf_axial_offset_m`` from the handle along the axis.

    Fields: ``hinge_axis`` unit; ``hinge_point_m`` a point of the axis [m] (it sets the handle's
    position along the axis); ``handle_radius_m`` (> 0, <= leaf width) hinge-to-handle distance
    [m]; ``opening_range_rad`` end stop in (0, π]; ``front_normal`` unit outward normal of the
    closed leaf, perpendicular to the axis; ``mass_kg``; ``friction_nm`` Coulomb friction [N m];
    ``damping_nm_s_rad`` [N m s/rad]; ``closing_spring_nm_rad`` stiffness towards closed
    [N m/rad]; ``latch`` (its break-away is a force at the handle [N]); ``leaf_size_m``
    (thickness, width, height) [m]; handle bar and carcass as in :class:`Prismatic`, carcass
    sizes in the device frame.
    """

    hinge_axis: ArrayLike
    hinge_point_m: ArrayLike
    handle_radius_m: float
    opening_range_rad: float
    front_normal: ArrayLike = (-1.0, 0.0, 0.0)
    mass_kg: float = 3.0
    friction_nm: float = 0.2
    damping_nm_s_rad: float = 0.2
    closing_spring_nm_rad: float = 0.0
    latch: Latch = Latch()
    leaf_size_m: ArrayLike = (0.02, 0.45, 0.70)
    leaf_axial_offset_m: float = 0.0
    handle_length_m: float = 0.16
    handle_thickness_m: float = 0.012
    handle_standoff_m: float = 0.035
    carcass_size_m: ArrayLike | None = None
    carcass_center_m: ArrayLike | None = None
    plinth: bool = True

    def __post_init__(self) -> None:
        axis = _unit3("hinge_axis", self.hinge_axis)
        _set(self, "hinge_axis", axis)
        _set(self, "hinge_point_m", _vector3("hinge_point_m", self.hinge_point_m))
        _set(self, "handle_radius_m", positive("handle_radius_m", self.handle_radius_m))
        _set(
            self,
            "opening_range_rad",
            positive("opening_range_rad", self.opening_range_rad, math.pi),
        )
        normal = _unit3("front_normal", self.front_normal)
        _set(self, "front_normal", _perpendicular("front_normal", normal, "hinge_axis", axis))
        _set(self, "mass_kg", positive("mass_kg", self.mass_kg))
        _set(self, "friction_nm", non_negative("friction_nm", self.friction_nm))
        _set(self, "damping_nm_s_rad", non_negative("damping_nm_s_rad", self.damping_nm_s_rad))
        _set(
            self,
            "closing_spring_nm_rad",
            non_negative("closing_spring_nm_rad", self.closing_spring_nm_rad),
        )
        latch = _latch(self.latch)
        leaf = positive_vector("leaf_size_m", _vector3("leaf_size_m", self.leaf_size_m), 3)
        _set(self, "leaf_size_m", leaf)
        _set(
            self,
            "leaf_axial_offset_m",
            real("leaf_axial_offset_m", self.leaf_axial_offset_m, -leaf[2] / 2.0, leaf[2] / 2.0),
        )
        _set(self, "handle_length_m", positive("handle_length_m", self.handle_length_m))
        _set(self, "handle_thickness_m", positive("handle_thickness_m", self.handle_thickness_m))
        _set(self, "handle_standoff_m", positive("handle_standoff_m", self.handle_standoff_m))
        _set(self, "carcass_size_m", _optional_size("carcass_size_m", self.carcass_size_m))
        _set(self, "carcass_center_m", _optional_point("carcass_center_m", self.carcass_center_m))
        _set(self, "plinth", flag("plinth", self.plinth))
        if self.handle_radius_m > leaf[1]:
            raise ParameterError(
                f"handle_radius_m = {self.handle_radius_m} must be <= the leaf width "
                f"leaf_size_m[1] = {leaf[1]}"
            )
        if latch.zone >= self.opening_range_rad:
            raise ParameterError(
                f"latch.zone must be < opening_range_rad = {self.opening_range_rad}"
            )
        if 0.0 < latch.breakaway_force_n * self.handle_radius_m < self.friction_nm:
            raise ParameterError(
                "latch.breakaway_force_n · handle_radius_m must be 0 or >= friction_nm = "
                f"{self.friction_nm}"
            )

    @property
    def handle_direction(self) -> np.ndarray:
        """Unit vector u from the hinge to the handle, closed: ``front_normal × hinge_axis``."""
        return np.cross(self.front_normal, self.hinge_axis)  # (3,)


Mechanism = Prismatic | Revolute


# ------------------------------------------------------------------------------------- presets


def drawer(breakaway_force_n: float = 20.0) -> Prismatic:
    """Kitchen drawer pulled towards the robot; the paper's Fig. 6/7 drawer with a 20 N catch.

    0.45 × 0.50 × 0.16 m box, 2 kg, 0.40 m travel, handle bar 0.75 m high at y = 0, the front
    at x = 0.80 m; 2 N friction, 1 N s/m damping; catch within the first 10 mm.
    """
    return Prismatic(
        axis=(-1.0, 0.0, 0.0),
        handle_position_m=(0.765, 0.0, 0.75),
        travel_m=0.40,
        mass_kg=2.0,
        friction_n=2.0,
        damping_n_s_m=1.0,
        latch=Latch(breakaway_force_n=breakaway_force_n, zone=0.01),
        handle_bar_axis=(0.0, 1.0, 0.0),
        box_size_m=(0.45, 0.50, 0.16),
        handle_length_m=0.16,
        handle_thickness_m=0.012,
        handle_standoff_m=0.035,
    )


def cupboard_door(breakaway_force_n: float = 20.0) -> Revolute:
    """Cupboard door hinged on the robot's right (vertical axis at y = -0.20 m), 20 N catch.

    0.45 × 0.70 m leaf, 3 kg, handle 0.40 m from the hinge at 1.0 m height, front at
    x = 0.80 m; opens 1.9 rad; 0.2 N m friction, 0.3 N m s/rad damping and a weak self-closing
    spring of 0.3 N m/rad; catch within the first 0.03 rad (12 mm at the handle).
    """
    return Revolute(
        hinge_axis=(0.0, 0.0, 1.0),
        hinge_point_m=(0.765, -0.20, 1.0),
        handle_radius_m=0.40,
        opening_range_rad=1.9,
        front_normal=(-1.0, 0.0, 0.0),
        mass_kg=3.0,
        friction_nm=0.2,
        damping_nm_s_rad=0.3,
        closing_spring_nm_rad=0.3,
        latch=Latch(breakaway_force_n=breakaway_force_n, zone=0.03),
        leaf_size_m=(0.02, 0.45, 0.70),
        handle_length_m=0.16,
        handle_thickness_m=0.012,
        handle_standoff_m=0.035,
    )


def microwave_door(breakaway_force_n: float = 15.0) -> Revolute:
    """Microwave door hinged on the robot's left (axis pointing down at y = +0.20 m), 15 N catch.

    0.40 × 0.28 m leaf, 1.5 kg, handle 0.35 m from the hinge at 1.10 m height, front at
    x = 0.80 m, the oven on a counter 0.94 m high; opens 1.75 rad; 0.1 N m friction,
    0.1 N m s/rad damping, no spring; catch within the first 0.03 rad (10.5 mm at the handle).
    """
    return Revolute(
        hinge_axis=(0.0, 0.0, -1.0),
        hinge_point_m=(0.77, 0.20, 1.10),
        handle_radius_m=0.35,
        opening_range_rad=1.75,
        front_normal=(-1.0, 0.0, 0.0),
        mass_kg=1.5,
        friction_nm=0.1,
        damping_nm_s_rad=0.1,
        closing_spring_nm_rad=0.0,
        latch=Latch(breakaway_force_n=breakaway_force_n, zone=0.03),
        leaf_size_m=(0.03, 0.40, 0.28),
        handle_length_m=0.20,
        handle_thickness_m=0.014,
        handle_standoff_m=0.03,
    )


PRESETS: dict[str, Callable[[], Mechanism]] = {
    "drawer": drawer,
    "cupboard_door": cupboard_door,
    "microwave_door": microwave_door,
}


def translated(mech: Mechanism, offset_m: ArrayLike) -> Mechanism:
    """The same device moved by ``offset_m`` (world, shape (3,)) [m]."""
    offset = _vector3("offset_m", offset_m)
    if isinstance(mech, Prismatic):
        changes = {"handle_position_m": mech.handle_position_m + offset}
    else:
        changes = {"hinge_point_m": mech.hinge_point_m + offset}
    if mech.carcass_center_m is not None:
        changes["carcass_center_m"] = mech.carcass_center_m + offset
    return dataclasses.replace(mech, **changes)


KITCHEN: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("cupboard_door", (0.0, -0.75, 0.0)),
    ("drawer", (0.0, 0.0, 0.0)),
    ("microwave_door", (0.0, 0.75, 0.0)),
)
"""A kitchen front: the three presets side by side along the wall (name, offset [m])."""


def kitchen(
    layout: tuple[tuple[str, tuple[float, float, float]], ...] = KITCHEN,
) -> dict[str, Mechanism]:
    """Several presets in one scene, each moved by its offset; add each with
    :func:`add_mechanism` under its own name. A trial operates one of them."""
    return {name: translated(PRESETS[name](), offset) for name, offset in layout}


# ---------------------------------------------------------------------------------------- TOML

_TYPES: dict[str, type[Prismatic] | type[Revolute]] = {
    "prismatic": Prismatic,
    "revolute": Revolute,
}


def _required(cls: type[Prismatic] | type[Revolute]) -> list[str]:
    return [
        f.name
        for f in dataclasses.fields(cls)
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]


def _check_keys(source: str, table: str, keys: list[str], allowed: list[str]) -> None:
    for key in keys:
        if key not in allowed:
            raise ParameterError(
                f"{source}: unknown key '{table}{key}'; allowed keys: {', '.join(allowed)}"
            )


def mechanism_from_dict(data: Mapping[str, object], source: str = "mechanism") -> Mechanism:
    """A mechanism from the TOML schema of ``docs/mechanisms.md`` (parsed into a dict).

    ``type`` is ``"prismatic"`` or ``"revolute"``; the other keys are the spec's fields, the
    latch as a ``[latch]`` table. Unknown or missing keys and out-of-range values raise
    :class:`ParameterError` naming ``source`` and the key.
    """
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in _TYPES:
        raise ParameterError(
            f"{source}: type must be one of {', '.join(map(repr, _TYPES))}, got {kind!r}"
        )
    cls = _TYPES[kind]
    allowed = [f.name for f in dataclasses.fields(cls)]
    _check_keys(source, "", [key for key in data if key != "type"], ["type", *allowed])
    for key in _required(cls):
        if key not in data:
            raise ParameterError(f"{source}: missing required key '{key}' for type = '{kind}'")
    values = {key: value for key, value in data.items() if key not in ("type", "latch")}
    for key, value in values.items():
        if isinstance(value, bool) and key != "plinth":
            raise ParameterError(f"{source}: {key} must be a number, got {value!r}")
    if "latch" in data:
        table = data["latch"]
        if not isinstance(table, Mapping):
            raise ParameterError(f"{source}: latch must be a [latch] table, got {table!r}")
        latch_keys = [f.name for f in dataclasses.fields(Latch)]
        _check_keys(source, "latch.", list(table), latch_keys)
        try:
            values["latch"] = Latch(**table)
        except ParameterError as error:
            raise ParameterError(f"{source}: latch.{error}") from None
    try:
        return cls(**values)
    except ParameterError as error:
        raise ParameterError(f"{source}: {error}") from None


def load_mechanism(path: str | os.PathLike[str]) -> Mechanism:
    """Read a mechanism spec from a TOML file (schema in ``docs/mechanisms.md``)."""
    with open(path, "rb") as file:
        try:
            data = tomllib.load(file)
        except tomllib.TOMLDecodeError as error:
            raise ParameterError(f"{os.fspath(path)}: invalid TOML: {error}") from None
    return mechanism_from_dict(data, source=os.fspath(path))


# -------------------------------------------------------------------------------- MuJoCo build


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
    stiffness: float
    p_world_body: np.ndarray  # (3,)
    R_world_body: np.ndarray  # (3, 3)
    p_body_handle: np.ndarray  # (3,)
    R_body_handle: np.ndarray  # (3, 3)
    bar_body: np.ndarray  # (3,) unit direction of the handle bar, local
    panels: list[_Box]  # moving geoms, local
    solid: _Box  # the box whose uniform mass gives the inertia, local
    carcass_center: np.ndarray  # (3,) world
    carcass_size: np.ndarray  # (3,) along the device frame axes


def _frame_xy(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Rotation matrix with columns x, y, x × y (x ⟂ y, unit)."""
    return np.column_stack([x, y, np.cross(x, y)])  # (3, 3)


def _quat(R: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).ravel())
    return quat


def _latched_friction(mech: Mechanism) -> float:
    """Dry friction inside the latch zone, in joint units ([N] or [N m])."""
    if isinstance(mech, Prismatic):
        return max(mech.friction_n, mech.latch.breakaway_force_n)
    return max(mech.friction_nm, mech.latch.breakaway_force_n * mech.handle_radius_m)


def _free_friction(mech: Mechanism) -> float:
    """Dry friction outside the latch zone, in joint units ([N] or [N m])."""
    return mech.friction_n if isinstance(mech, Prismatic) else mech.friction_nm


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
    R = _frame_xy(-mech.axis, mech.handle_bar_axis)
    inner = depth - p  # length of sides and bottom behind the front panel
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
    # fitted carcass: its front just behind the drawer front, _GAP_M clearance all round
    size = np.array([depth + _GAP_M, width + 2 * (p + _GAP_M), height + 2 * (p + _GAP_M)])
    center_local = np.array([s + p + _GAP_M + size[0] / 2.0, 0.0, 0.0])
    return _Layout(
        joint_type=mujoco.mjtJoint.mjJNT_SLIDE,
        joint_axis=np.array([-1.0, 0.0, 0.0]),
        limit=mech.travel_m,
        friction=_latched_friction(mech),
        damping=mech.damping_n_s_m,
        stiffness=0.0,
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
    R = _frame_xy(-mech.front_normal, mech.handle_direction)  # z = hinge_axis
    leaf = _Box(
        np.array([s + thickness / 2.0, width / 2.0, mech.leaf_axial_offset_m]),
        np.array([thickness, width, height]) / 2.0,
    )
    # handle z along the bar, the sign making it point up (as given when the axis is horizontal)
    up = -1.0 if mech.hinge_axis[2] < -_ORTHOGONAL_TOL else 1.0
    # fitted carcass: as deep as the leaf is wide, its front just behind the leaf
    size = np.array([width, width + 2.0 * p, height + 2.0 * p])
    center_local = leaf.center + np.array([thickness / 2.0 + _GAP_M + width / 2.0, 0.0, 0.0])
    return _Layout(
        joint_type=mujoco.mjtJoint.mjJNT_HINGE,
        joint_axis=np.array([0.0, 0.0, 1.0]),
        limit=mech.opening_range_rad,
        friction=_latched_friction(mech),
        damping=mech.damping_nm_s_rad,
        stiffness=mech.closing_spring_nm_rad,
        p_world_body=mech.hinge_point_m,
        R_world_body=R,
        p_body_handle=np.array([0.0, r, 0.0]),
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
    ``stiffness`` with ``springref`` 0, and armature :data:`ARMATURE`. The model is compiled in
    the closed, latched state: the joint's frictionloss is the latch's hold force; a
    :class:`LatchController` must update it before every step to release the latch outside the
    zone. Furniture geoms use :data:`FURNITURE_CONTYPE`/:data:`FURNITURE_CONAFFINITY`; handle
    geoms are visual only (the gripper is welded to the handle site).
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
    limit = layout.limit  # MJCF angles are in degrees unless compiler.degree is off
    if layout.joint_type == mujoco.mjtJoint.mjJNT_HINGE and spec.compiler.degree:
        limit = math.degrees(limit)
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
    joint.springref = 0.0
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


# ------------------------------------------------------------------------------ latch, state


class LatchController:
    """Break-away latch as position-dependent Coulomb friction of the mechanism's joint.

    At closed the joint's ``dof_frictionloss`` is the hold force (``breakaway_force_n`` [N] for a
    slide, ``breakaway_force_n · handle_radius_m`` [N m] for a hinge); it fades linearly to the
    normal friction at ``latch.zone`` and stays there beyond. MuJoCo's dry friction is a
    constraint whose force is bounded by ``frictionloss``, so the mechanism holds below the
    break-away force and moves above it, with a clean threshold. Call :meth:`update` before
    every ``mj_step``. It writes the model: datas sharing one model share the latch state.
    """

    def __init__(self, model: mujoco.MjModel, mech: Mechanism, names: MechanismNames) -> None:
        joint = model.joint(names.joint)
        self._dof = int(joint.dofadr[0])
        self._qpos = int(joint.qposadr[0])
        self._zone = mech.latch.zone
        self._held = _latched_friction(mech)
        self._free = _free_friction(mech)
        self._latched = mech.latch.breakaway_force_n > 0.0

    def frictionloss(self, q: float) -> float:
        """Dry friction [N] or [N m] of the joint at opening q [m] or [rad].

        The hold force is full at closed and fades linearly to the normal friction across the
        zone, like a magnet whose pull drops with the gap: once the break-away force is
        exceeded the mechanism snaps free instead of dragging the full force along the zone.
        """
        if q <= 0.0:
            return self._held
        return max(self._free, self._held * (1.0 - q / self._zone))

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        """Set the joint's frictionloss for the current q; True while a latch holds."""
        q = float(data.qpos[self._qpos])
        model.dof_frictionloss[self._dof] = self.frictionloss(q)
        return self._latched and q <= self._zone


class MechanismState(NamedTuple):
    """Ground truth of a mechanism at one instant."""

    q: float  # opening from closed [m] or [rad]
    qdot: float  # opening rate [m/s] or [rad/s]
    p_world_handle: np.ndarray  # (3,) handle point [m]
    t_world_handle: np.ndarray  # (3,) unit tangent of the handle path, towards opening
    arc_length_m: float  # distance the handle travelled along its path from closed [m]


def mechanism_state(
    model: mujoco.MjModel, data: mujoco.MjData, names: MechanismNames
) -> MechanismState:
    """The mechanism's state from ``data.qpos``/``qvel``.

    Recomputes the kinematics of ``data`` (``mj_kinematics``, ``mj_comPos``; the simulation
    state is unchanged) so that the handle pose matches q. The tangent is the column of the
    handle site's Jacobian for the mechanism's dof, normalised; its norm (1 for a slide, the
    radius for a hinge) converts q into the arc length.
    """
    joint = model.joint(names.joint)
    dof, qadr = int(joint.dofadr[0]), int(joint.qposadr[0])
    site = model.site(names.handle_site).id
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    jacp = np.zeros((3, model.nv))  # (3, nv)
    mujoco.mj_jacSite(model, data, jacp, None, site)
    column = jacp[:, dof]  # (3,)
    scale = float(np.linalg.norm(column))
    q = float(data.qpos[qadr])
    return MechanismState(
        q=q,
        qdot=float(data.qvel[dof]),
        p_world_handle=data.site_xpos[site].copy(),
        t_world_handle=column / scale,
        arc_length_m=q * scale,
    )
