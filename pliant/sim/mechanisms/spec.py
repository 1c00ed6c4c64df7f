"""Validated specs of one-DoF mechanisms: :class:`Prismatic`, :class:`Revolute`, :class:`Latch`.

World convention: z up; the robot stands near the origin facing +x; device fronts face -x at about
x = 0.8 m. The joint coordinate q is the opening from closed (q = 0 closed, q > 0 open), in metres
for a drawer and radians for a door. Frames and fields: ``docs/mechanisms.md``. Plain data: no
MuJoCo here (the builder is :mod:`pliant.sim.mechanisms.builder`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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

ORTHOGONAL_TOL = 1e-6
"""|cos| below which two unit vectors count as perpendicular."""


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


def vector3(name: str, value: ArrayLike) -> np.ndarray:
    """A finite vector of exactly 3 numbers (no scalar broadcast), read-only float64."""
    try:
        ndim = np.ndim(value)
    except ValueError:  # a ragged nested list
        ndim = -1
    if ndim != 1:
        raise ParameterError(f"{name} must be a list of 3 numbers, got {value!r}")
    return vector(name, value, 3)


def _unit3(name: str, value: ArrayLike) -> np.ndarray:
    return unit_vector(name, vector3(name, value), 3)


def _perpendicular(name: str, value: np.ndarray, other_name: str, other: np.ndarray) -> np.ndarray:
    """``value`` (unit) checked perpendicular to ``other`` (unit) and made exactly so."""
    cos = float(value @ other)
    if abs(cos) > ORTHOGONAL_TOL:
        raise ParameterError(
            f"{name} must be perpendicular to {other_name}, got {name}·{other_name} = {cos:.3g}"
        )
    return unit_vector(name, value - cos * other, 3)


def _optional_size(name: str, value: ArrayLike | None) -> np.ndarray | None:
    if value is None:
        return None
    size = positive_vector(name, vector3(name, value), 3)
    if np.any(size <= 2.0 * PANEL_M):
        raise ParameterError(
            f"{name} must be > {2.0 * PANEL_M} m (two panels) in every entry, got {size.tolist()}"
        )
    return size


def _optional_point(name: str, value: ArrayLike | None) -> np.ndarray | None:
    return None if value is None else vector3(name, value)


def _latch(value: object) -> Latch:
    if not isinstance(value, Latch):
        raise ParameterError(f"latch must be a Latch, got {value!r}")
    return value


def _check_spring(mech: Prismatic | Revolute, stiffness: str, preload: str) -> None:
    """The closing spring's stiffness and preload, >= 0, checked in place; a preload needs a
    stiffness (the spring is MuJoCo's joint spring, its rest position moved behind closed)."""
    k = non_negative(stiffness, getattr(mech, stiffness))
    f = non_negative(preload, getattr(mech, preload))
    if f > 0.0 and k == 0.0:
        raise ParameterError(f"{preload} needs {stiffness} > 0 (a preloaded spring), got 0")
    _set(mech, stiffness, k)
    _set(mech, preload, f)


def _goal(name: str, value: float | None, limit: float) -> float | None:
    """An opening goal in (0, limit] (the end stop), or None for the default."""
    return None if value is None else positive(name, value, limit)


def _check_handle_and_carcass(mech: Prismatic | Revolute) -> None:
    """The handle bar and carcass fields both kinds of mechanism have, checked in place."""
    _set(mech, "handle_length_m", positive("handle_length_m", mech.handle_length_m))
    _set(mech, "handle_thickness_m", positive("handle_thickness_m", mech.handle_thickness_m))
    _set(mech, "handle_standoff_m", positive("handle_standoff_m", mech.handle_standoff_m))
    _set(mech, "carcass_size_m", _optional_size("carcass_size_m", mech.carcass_size_m))
    _set(mech, "carcass_center_m", _optional_point("carcass_center_m", mech.carcass_center_m))
    _set(mech, "plinth", flag("plinth", mech.plinth))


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

    The device frame is ``x_d = -front_normal`` (into the device), ``y_d = handle_bar_axis``,
    ``z_d = x_d × y_d``; box and carcass sizes are (depth along x_d, width along y_d, height
    along z_d). The drawer box is centred on the handle in y_d and z_d; its front face lies
    ``handle_standoff_m`` behind the handle bar. The part slides along ``axis``: a drawer pulled
    towards the robot has ``axis = front_normal`` (the default), one pushed away
    ``axis = -front_normal``, a sliding door an axis across the front.

    Fields: ``axis`` unit opening direction, e.g. (-1, 0, 0) for a drawer pulled towards the
    robot; ``handle_position_m`` the handle point (centre of the bar) when closed [m];
    ``travel_m`` (> 0) end stop [m]; ``mass_kg`` moving mass; ``friction_n`` Coulomb friction [N];
    ``damping_n_s_m`` viscous damping [N s/m]; ``closing_spring_n_m`` stiffness towards closed
    [N/m] and ``closing_spring_preload_n`` its force at closed [N] (a soft-close; a preload needs
    a stiffness); ``latch`` its catch; ``handle_bar_axis`` unit direction of the bar,
    perpendicular to ``axis`` and to the front normal; ``front_normal`` unit outward normal of the
    front (where the handle is), None for ``axis``; ``goal_m`` the opening that counts as opened
    [m], in (0, travel_m], None for 90 % of the travel; ``box_size_m`` outer drawer size [m];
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
    closing_spring_n_m: float = 0.0
    closing_spring_preload_n: float = 0.0
    latch: Latch = Latch()
    handle_bar_axis: ArrayLike = (0.0, 1.0, 0.0)
    front_normal: ArrayLike | None = None
    goal_m: float | None = None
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
        _set(self, "handle_position_m", vector3("handle_position_m", self.handle_position_m))
        _set(self, "travel_m", positive("travel_m", self.travel_m))
        _set(self, "mass_kg", positive("mass_kg", self.mass_kg))
        _set(self, "friction_n", non_negative("friction_n", self.friction_n))
        _set(self, "damping_n_s_m", non_negative("damping_n_s_m", self.damping_n_s_m))
        _check_spring(self, "closing_spring_n_m", "closing_spring_preload_n")
        latch = _latch(self.latch)
        bar = _unit3("handle_bar_axis", self.handle_bar_axis)
        _set(self, "handle_bar_axis", _perpendicular("handle_bar_axis", bar, "axis", axis))
        if self.front_normal is None:
            _set(self, "front_normal", axis)
        else:
            normal = _unit3("front_normal", self.front_normal)
            _set(
                self,
                "front_normal",
                _perpendicular("front_normal", normal, "handle_bar_axis", self.handle_bar_axis),
            )
        _set(self, "goal_m", _goal("goal_m", self.goal_m, self.travel_m))
        box = positive_vector("box_size_m", vector3("box_size_m", self.box_size_m), 3)
        if np.any(box <= 2.0 * PANEL_M):
            raise ParameterError(f"box_size_m must be > {2.0 * PANEL_M} m in every entry")
        _set(self, "box_size_m", box)
        _check_handle_and_carcass(self)
        if latch.zone >= self.travel_m:
            raise ParameterError(f"latch.zone must be < travel_m = {self.travel_m}")
        if self.goal_m is not None and self.goal_m <= latch.zone:
            raise ParameterError(f"goal_m must be > latch.zone = {latch.zone}")
        if 0.0 < latch.breakaway_force_n < self.friction_n:
            raise ParameterError(
                f"latch.breakaway_force_n must be 0 or >= friction_n = {self.friction_n}"
            )


@dataclass(frozen=True, eq=False)
class Revolute:
    """A door, flap or lid on a hinge of any orientation; vectors in world coordinates.

    The direction from the hinge to the handle is ``u = front_normal × hinge_axis``, so a positive
    rotation about ``hinge_axis`` first moves the handle along ``+front_normal`` (towards the
    robot; ``pushed`` reverses the rotation, so the leaf swings away); the sign of the axis picks
    a left- or right-hinged door. The device frame is ``(x_d, y_d, z_d) = (-front_normal, u,
    hinge_axis)``. The axis lies at the leaf, ``hinge_offset_m`` behind its front face (0: the
    axis on the front face's edge, as a cabinet hinge; thickness / 2: through the leaf's middle;
    negative, in front of the face, for the unusual case). The leaf spans ``[0, width]`` along u
    from the axis, its centre is ``leaf_axial_offset_m`` from the handle along the axis. The
    handle bar, parallel to the axis, is ``handle_radius_m`` from the axis along u and
    ``handle_standoff_m`` in front of the face: ``hinge_point_m + handle_radius_m · u +
    (handle_standoff_m + hinge_offset_m) · front_normal``.

    Fields: ``hinge_axis`` unit; ``hinge_point_m`` a point of the axis [m] (it sets the handle's
    position along the axis); ``handle_radius_m`` (> 0, <= leaf width) hinge-to-handle distance
    [m]; ``opening_range_rad`` end stop in (0, π]; ``front_normal`` unit outward normal of the
    closed leaf, perpendicular to the axis; ``mass_kg``; ``friction_nm`` Coulomb friction [N m];
    ``damping_nm_s_rad`` [N m s/rad]; ``closing_spring_nm_rad`` stiffness towards closed
    [N m/rad] and ``closing_spring_preload_nm`` its torque at closed [N m] (a door closer or a
    balance spring; a preload needs a stiffness); ``latch`` (its break-away is a force at the
    handle [N]); ``pushed``; ``hinge_offset_m`` [m], in [−0.1, 0.1]; ``goal_rad`` the opening
    that counts as opened [rad], in (0, opening_range_rad], None for 80° (or 95 % of a smaller
    range); ``leaf_size_m`` (thickness, width, height) [m]; handle bar and carcass as in
    :class:`Prismatic`, carcass sizes in the device frame.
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
    closing_spring_preload_nm: float = 0.0
    latch: Latch = Latch()
    pushed: bool = False
    hinge_offset_m: float = 0.0
    goal_rad: float | None = None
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
        _set(self, "hinge_point_m", vector3("hinge_point_m", self.hinge_point_m))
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
        _check_spring(self, "closing_spring_nm_rad", "closing_spring_preload_nm")
        latch = _latch(self.latch)
        _set(self, "pushed", flag("pushed", self.pushed))
        _set(self, "hinge_offset_m", real("hinge_offset_m", self.hinge_offset_m, -0.1, 0.1))
        _set(self, "goal_rad", _goal("goal_rad", self.goal_rad, self.opening_range_rad))
        leaf = positive_vector("leaf_size_m", vector3("leaf_size_m", self.leaf_size_m), 3)
        _set(self, "leaf_size_m", leaf)
        _set(
            self,
            "leaf_axial_offset_m",
            real("leaf_axial_offset_m", self.leaf_axial_offset_m, -leaf[2] / 2.0, leaf[2] / 2.0),
        )
        _check_handle_and_carcass(self)
        if self.handle_radius_m > leaf[1]:
            raise ParameterError(
                f"handle_radius_m = {self.handle_radius_m} must be <= the leaf width "
                f"leaf_size_m[1] = {leaf[1]}"
            )
        if latch.zone >= self.opening_range_rad:
            raise ParameterError(
                f"latch.zone must be < opening_range_rad = {self.opening_range_rad}"
            )
        if self.goal_rad is not None and self.goal_rad <= latch.zone:
            raise ParameterError(f"goal_rad must be > latch.zone = {latch.zone}")
        if 0.0 < latch.breakaway_force_n * self.handle_radius_m < self.friction_nm:
            raise ParameterError(
                "latch.breakaway_force_n · handle_radius_m must be 0 or >= friction_nm = "
                f"{self.friction_nm}"
            )

    @property
    def handle_direction(self) -> np.ndarray:
        """Unit vector u from the hinge to the handle, closed: ``front_normal × hinge_axis``."""
        return np.cross(self.front_normal, self.hinge_axis)  # (3,)

    @property
    def handle_position_m(self) -> np.ndarray:
        """The handle point (centre of the bar) when closed, world [m], shape (3,)."""
        lever = self.handle_standoff_m + self.hinge_offset_m  # bar in front of the axis [m]
        return (
            self.hinge_point_m
            + self.handle_radius_m * self.handle_direction
            + lever * self.front_normal
        )

    @property
    def path_radius_m(self) -> float:
        """Radius of the handle's circle about the axis [m]."""
        return math.hypot(self.handle_radius_m, self.handle_standoff_m + self.hinge_offset_m)


Mechanism = Prismatic | Revolute


DOOR_GOAL_RAD = math.radians(80.0)
"""The default goal of a hinged mechanism: 80° (or 95 % of a smaller opening range)."""

DRAWER_GOAL_FRACTION = 0.9
"""The default goal of a sliding mechanism: 90 % of its travel."""


def goal(mech: Mechanism) -> float:
    """The opening that counts as opened [m or rad]: the spec's own, else the default."""
    if isinstance(mech, Prismatic):
        return mech.goal_m if mech.goal_m is not None else DRAWER_GOAL_FRACTION * mech.travel_m
    if mech.goal_rad is not None:
        return mech.goal_rad
    return min(DOOR_GOAL_RAD, 0.95 * mech.opening_range_rad)


def closing_spring(mech: Mechanism) -> tuple[float, float]:
    """(stiffness, preload) of the closing spring in joint units ([N/m, N] or [N m/rad, N m])."""
    if isinstance(mech, Prismatic):
        return mech.closing_spring_n_m, mech.closing_spring_preload_n
    return mech.closing_spring_nm_rad, mech.closing_spring_preload_nm


def latched_friction(mech: Mechanism) -> float:
    """Dry friction inside the latch zone, in joint units ([N] or [N m])."""
    if isinstance(mech, Prismatic):
        return max(mech.friction_n, mech.latch.breakaway_force_n)
    return max(mech.friction_nm, mech.latch.breakaway_force_n * mech.handle_radius_m)


def free_friction(mech: Mechanism) -> float:
    """Dry friction outside the latch zone, in joint units ([N] or [N m])."""
    return mech.friction_n if isinstance(mech, Prismatic) else mech.friction_nm
