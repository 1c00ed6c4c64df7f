"""The mechanism families of the suites: every one-DoF device a person opens with one hand.

A family draws mechanisms from ranges around a kind of kitchen or household device. Every front
faces the robot, which stands near the origin facing +x: the front plane (a drawer or leaf
face, a chest's front) is at x = :data:`FRONT_X_M`, and handles stand ``handle_standoff_m`` in
front of their face. Each family is a frozen dataclass of its ranges (what it draws, reported in
``summary.json``) with a ``draw(rng)`` method; :data:`FAMILIES` lists them in the round-robin
order of a suite.

- ``drawer``: pulled towards the robot along an axis tilted up to 15° from -x, the handle 0.2 to
  1.5 m above the floor;
- ``drawer_pushed``: pushed away from the robot into its cabinet (a push-to-open front);
- ``door_left`` / ``door_right``: a leaf on a vertical hinge on the robot's left / right;
- ``door_pushed``: a vertical-hinge leaf that swings away from the robot, hinged on either side;
- ``door_bottom``: an oven door, hinged at knee height, that opens downward towards the robot;
  heavy (2–8 kg); without a spring gravity pulls it open a few degrees past closed, half of them
  have a spring that balances 30–90 % of the weight's torque, so that some fall open and others
  close themselves;
- ``lid``: the lid of a chest, hinged at its back, grasped on its front lip from above and
  lifted against gravity;
- ``flap``: a wall-cabinet flap hinged at its top edge, lifted up and out against gravity;
- ``sliding_door``: a panel that slides sideways across the front.

Latches (break-away 5–40 N, 75 % of the mechanisms), friction and damping are drawn for every
family.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pliant.errors import ParameterError
from pliant.sim.mechanisms import PANEL_M, Latch, Mechanism, Prismatic, Revolute

FRONT_X_M = 0.80
"""x of every device's front plane [m] (the presets'); fronts face -x, the robot."""

GRAVITY_M_S2 = 9.81

PUSHED_CLEARANCE_M = 0.12
"""Room a pushed device leaves around the moving part inside its carcass, on the sides the hand
passes [m]: the hand follows the handle in, and a carcass fitted to the drawer or leaf would
leave it no room (the gripper is 9 cm wide)."""

Range = tuple[float, float]


def _uniform(rng: np.random.Generator, bounds: Range) -> float:
    return float(rng.uniform(*bounds))


@dataclass(frozen=True)
class Common:
    """What every family draws the same way.

    Attributes:
        latch_probability: share of mechanisms with a break-away latch (the others have none).
        breakaway_n: its break-away force at the handle [N].
        handle_standoff_m: bar centre to the front face [m].
        handle_length_m: length of the bar [m].
        thickness_m: thickness of a leaf or panel [m].
        areal_density_kg_m2: a leaf's mass per area (18 mm board: ~12) [kg/m²].
    """

    latch_probability: float = 0.75
    breakaway_n: Range = (5.0, 40.0)
    handle_standoff_m: Range = (0.025, 0.045)
    handle_length_m: Range = (0.10, 0.22)
    thickness_m: Range = (0.016, 0.030)
    areal_density_kg_m2: Range = (6.0, 12.0)

    def latch(self, rng: np.random.Generator, zone: Range) -> Latch:
        """A latch with probability ``latch_probability``, else none (the same draws)."""
        latched = rng.uniform() < self.latch_probability
        force = _uniform(rng, self.breakaway_n)
        return Latch(breakaway_force_n=force if latched else 0.0, zone=_uniform(rng, zone))


COMMON = Common()


@dataclass(frozen=True)
class DrawerFamily:
    """Drawers in a fitted carcass on a plinth, pulled or pushed; a pushed one slides into a
    recess of a wall unit (no plinth: the arm follows it in, the elbow below the hand).

    The opening axis is within ``tilt_max_deg`` of -x (pulled; +x when pushed), uniform over
    that cone; the bar is horizontal-ish, perpendicular to the axis; the box is travel +
    ``depth_extra_m`` deep. Heights reach down to 0.2 m, where the robot needs its lift.
    """

    name: str
    pushed: bool = False
    tilt_max_deg: float = 15.0
    travel_m: Range = (0.25, 0.50)
    handle_z_m: Range = (0.20, 1.50)
    mass_kg: Range = (1.0, 4.0)
    friction_n: Range = (0.5, 5.0)
    damping_n_s_m: Range = (0.2, 3.0)
    depth_extra_m: Range = (0.03, 0.10)
    width_m: Range = (0.30, 0.80)
    height_m: Range = (0.10, 0.30)
    latch_zone_m: Range = (0.005, 0.015)

    def draw(self, rng: np.random.Generator) -> Prismatic:
        """One drawer."""
        cos_tilt = rng.uniform(math.cos(math.radians(self.tilt_max_deg)), 1.0)
        azimuth = rng.uniform(0.0, 2.0 * math.pi)
        sin_tilt = math.sqrt(1.0 - cos_tilt * cos_tilt)
        out = np.array([-cos_tilt, sin_tilt * math.cos(azimuth), sin_tilt * math.sin(azimuth)])
        bar = np.array([0.0, 1.0, 0.0]) - out[1] * out  # the y axis made perpendicular
        bar /= np.linalg.norm(bar)
        travel = _uniform(rng, self.travel_m)
        standoff = _uniform(rng, COMMON.handle_standoff_m)
        handle_z = _uniform(rng, self.handle_z_m)
        # the box's bottom at least 3 cm above the floor
        height = min(_uniform(rng, self.height_m), 2.0 * (handle_z - 0.03) - 0.04)
        handle = np.array([FRONT_X_M - standoff, 0.0, handle_z])
        depth, width = travel + _uniform(rng, self.depth_extra_m), _uniform(rng, self.width_m)
        carcass: dict[str, Any] = {}
        if self.pushed:  # a recess around the drawer, as deep as the drawer goes in
            c, gap = PUSHED_CLEARANCE_M, 0.002
            size = np.array(
                [depth + travel + gap, width + 2 * (PANEL_M + c), height + 2 * (PANEL_M + c)]
            )
            R = np.column_stack([-out, bar, np.cross(-out, bar)])
            carcass = {
                "carcass_size_m": size,
                "carcass_center_m": handle
                + R @ np.array([standoff + PANEL_M + gap + size[0] / 2, 0, 0]),
            }
        return Prismatic(
            axis=-out if self.pushed else out,
            front_normal=out,
            handle_position_m=handle,
            travel_m=travel,
            mass_kg=_uniform(rng, self.mass_kg),
            friction_n=_uniform(rng, self.friction_n),
            damping_n_s_m=_uniform(rng, self.damping_n_s_m),
            latch=COMMON.latch(rng, self.latch_zone_m),
            handle_bar_axis=bar,
            box_size_m=(depth, width, height),
            handle_length_m=_uniform(rng, COMMON.handle_length_m),
            handle_standoff_m=standoff,
            plinth=not self.pushed,
            **carcass,
        )


@dataclass(frozen=True)
class DoorFamily:
    """Leaves on a vertical hinge, the handle near the free edge.

    ``side`` is where the hinge is, seen from the robot: ``left`` (+y, axis -z), ``right``
    (-y, axis +z) or ``either`` (drawn); ``pushed`` leaves swing away from the robot. The
    leaf is as tall as its width times ``aspect`` (clipped to ``height_m``), its bottom at
    least 5 cm above the floor, the handle 8 cm from its top and bottom; the axis is on the
    leaf's front face or up to half its thickness behind it. ``goal_deg`` is the opening that
    counts as opened: a pushed leaf swings into its cupboard, where a robot that stays outside
    follows its handle to about 60°.
    """

    name: str
    side: str = "left"
    pushed: bool = False
    radius_m: Range = (0.25, 0.90)
    edge_m: Range = (0.03, 0.08)
    aspect: Range = (1.2, 2.5)
    height_m: Range = (0.40, 2.00)
    handle_z_m: Range = (0.80, 1.20)
    friction_nm: Range = (0.05, 0.5)
    damping_nm_s_rad: Range = (0.05, 0.5)
    spring_probability: float = 0.5
    spring_nm_rad: Range = (0.0, 1.0)
    range_rad: Range = (1.6, 2.2)
    latch_zone_rad: Range = (0.02, 0.04)
    goal_deg: float = 80.0

    def draw(self, rng: np.random.Generator) -> Revolute:
        """One door."""
        left = rng.uniform() < 0.5 if self.side == "either" else self.side == "left"
        axis = np.array([0.0, 0.0, -1.0 if left else 1.0])
        front_normal = np.array([-1.0, 0.0, 0.0])
        u = np.cross(front_normal, axis)  # hinge to handle: -y for a left hinge
        radius = _uniform(rng, self.radius_m)
        width = radius + _uniform(rng, self.edge_m)
        height = float(np.clip(width * _uniform(rng, self.aspect), *self.height_m))
        handle_z = _uniform(rng, self.handle_z_m)
        bottom = _uniform(rng, (max(0.05, handle_z - height + 0.08), handle_z - 0.08))
        standoff = _uniform(rng, COMMON.handle_standoff_m)
        thickness = _uniform(rng, COMMON.thickness_m)
        offset = float(rng.uniform(0.0, thickness / 2.0))
        mass = width * height * _uniform(rng, COMMON.areal_density_kg_m2)
        sprung = rng.uniform() < self.spring_probability
        spring = _uniform(rng, self.spring_nm_rad)
        # the leaf's centre relative to the handle, along the axis (-z for a left door)
        axial = float((bottom + height / 2.0 - handle_z) * axis[2])
        hinge = np.array([FRONT_X_M, 0.0, handle_z]) - radius * u
        carcass: dict[str, Any] = {}
        if self.pushed:  # a cupboard wider than the leaf on the handle side, deep for the swing
            c = 2.0 * PUSHED_CLEARANCE_M  # the forearm follows the handle in, not only the hand
            size = np.array([width + c, width + 2 * PANEL_M + c, height + 2 * PANEL_M])
            R = np.column_stack([-front_normal, u, axis])
            centre = np.array([thickness - offset + 0.002 + size[0] / 2, width / 2 + c / 2, axial])
            carcass = {"carcass_size_m": size, "carcass_center_m": hinge + R @ centre}
        return Revolute(
            hinge_axis=axis,
            hinge_point_m=hinge,
            handle_radius_m=radius,
            opening_range_rad=_uniform(rng, self.range_rad),
            front_normal=front_normal,
            mass_kg=mass,
            friction_nm=_uniform(rng, self.friction_nm),
            damping_nm_s_rad=_uniform(rng, self.damping_nm_s_rad),
            closing_spring_nm_rad=spring if sprung else 0.0,
            latch=COMMON.latch(rng, self.latch_zone_rad),
            pushed=self.pushed,
            hinge_offset_m=offset,
            goal_rad=math.radians(self.goal_deg),
            leaf_size_m=(thickness, width, height),
            leaf_axial_offset_m=axial,
            handle_length_m=_uniform(rng, COMMON.handle_length_m),
            handle_standoff_m=standoff,
            **carcass,
        )


@dataclass(frozen=True)
class HorizontalHingeFamily:
    """Leaves on a horizontal hinge (along y) that open against or with gravity.

    ``kind``: ``bottom`` (an oven door: the hinge at ``hinge_z_m`` at the bottom of a vertical
    leaf that opens downward towards the robot; gravity pulls it open a few degrees past closed,
    a spring may balance ``balance`` of its weight's torque per radian), ``top`` (a wall-cabinet
    flap: the hinge at the top edge of a vertical leaf, lifted up and out) or ``lid`` (a chest's
    lid: the hinge at the back of a horizontal leaf, its front lip at the front plane, lifted).
    The leaf spans ``length_m`` along the hinge; the bar is parallel to the hinge near the free
    edge. ``goal_deg`` is the opening that counts as opened.
    """

    name: str
    kind: str = "bottom"
    hinge_z_m: Range = (0.30, 0.60)
    radius_m: Range = (0.30, 0.50)
    edge_m: Range = (0.03, 0.06)
    length_m: Range = (0.40, 0.70)
    mass_kg: Range | None = (2.0, 8.0)  # None: areal density × area
    friction_nm: Range = (0.05, 0.5)
    damping_nm_s_rad: Range = (0.1, 1.0)
    spring_probability: float = 0.5
    balance: Range = (0.3, 0.9)  # share of the weight's torque per radian a spring balances
    range_rad: Range = (1.6, 1.9)
    goal_deg: float = 80.0
    latch_zone_rad: Range = (0.02, 0.04)

    def draw(self, rng: np.random.Generator) -> Revolute:
        """One leaf."""
        radius = _uniform(rng, self.radius_m)
        width = radius + _uniform(rng, self.edge_m)
        length = _uniform(rng, self.length_m)
        hinge_z = _uniform(rng, self.hinge_z_m)
        standoff = _uniform(rng, COMMON.handle_standoff_m)
        thickness = _uniform(rng, COMMON.thickness_m)
        offset = float(rng.uniform(0.0, thickness / 2.0))
        if self.mass_kg is None:
            mass = width * length * _uniform(rng, COMMON.areal_density_kg_m2)
        else:
            mass = _uniform(rng, self.mass_kg)
        sprung = rng.uniform() < self.spring_probability
        balance = _uniform(rng, self.balance)
        if self.kind == "bottom":  # u up: axis -y; the leaf's face at the front plane
            axis, normal = (0.0, -1.0, 0.0), (-1.0, 0.0, 0.0)
            hinge = (FRONT_X_M, 0.0, hinge_z)
        elif self.kind == "top":  # u down: axis +y
            axis, normal = (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)
            hinge = (FRONT_X_M, 0.0, hinge_z)
        elif self.kind == "lid":  # u towards the robot (-x), face up: axis +y
            axis, normal = (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
            hinge = (FRONT_X_M + radius, 0.0, hinge_z)
        else:
            raise ParameterError(f"kind must be bottom, top or lid, got {self.kind!r}")
        weight_torque = mass * GRAVITY_M_S2 * width / 2.0  # [N m] at a horizontal leaf
        spring = balance * weight_torque if sprung and self.kind == "bottom" else 0.0
        carcass: dict[str, Any] = {}
        if self.kind == "lid":  # the chest below the lid, as deep as it is wide, above the floor
            depth = min(width, hinge_z - thickness - 0.02)
            centre = np.array(
                [FRONT_X_M + radius - width / 2.0, 0.0, hinge_z - thickness - 0.002 - depth / 2.0]
            )
            carcass = {
                "carcass_size_m": (depth, width + 2 * PANEL_M, length + 2 * PANEL_M),
                "carcass_center_m": centre,
            }
        return Revolute(
            hinge_axis=axis,
            hinge_point_m=hinge,
            handle_radius_m=radius,
            opening_range_rad=_uniform(rng, self.range_rad),
            front_normal=normal,
            mass_kg=mass,
            friction_nm=_uniform(rng, self.friction_nm),
            damping_nm_s_rad=_uniform(rng, self.damping_nm_s_rad),
            closing_spring_nm_rad=spring,
            latch=COMMON.latch(rng, self.latch_zone_rad),
            hinge_offset_m=offset,
            goal_rad=math.radians(self.goal_deg),
            leaf_size_m=(thickness, width, length),
            handle_length_m=min(_uniform(rng, COMMON.handle_length_m), length - 0.02),
            handle_standoff_m=standoff,
            **carcass,
        )


@dataclass(frozen=True)
class SlidingDoorFamily:
    """Panels that slide sideways across the front (a wardrobe or cabinet door).

    The panel slides along ±y (drawn), its vertical bar at the middle of its face, in front of
    a fitted carcass.
    """

    name: str
    travel_m: Range = (0.25, 0.55)
    handle_z_m: Range = (0.80, 1.30)
    panel_width_m: Range = (0.35, 0.70)
    panel_height_m: Range = (0.50, 1.20)
    mass_kg: Range = (2.0, 8.0)
    friction_n: Range = (1.0, 4.0)  # below the weakest latch (5 N), as a spec requires
    damping_n_s_m: Range = (0.5, 5.0)
    latch_zone_m: Range = (0.005, 0.015)

    def draw(self, rng: np.random.Generator) -> Prismatic:
        """One sliding door."""
        direction = 1.0 if rng.uniform() < 0.5 else -1.0
        standoff = _uniform(rng, COMMON.handle_standoff_m)
        handle_z = _uniform(rng, self.handle_z_m)
        height = min(_uniform(rng, self.panel_height_m), 2.0 * (handle_z - 0.05))
        return Prismatic(
            axis=(0.0, direction, 0.0),
            front_normal=(-1.0, 0.0, 0.0),
            handle_position_m=(FRONT_X_M - standoff, 0.0, handle_z),
            travel_m=_uniform(rng, self.travel_m),
            mass_kg=_uniform(rng, self.mass_kg),
            friction_n=_uniform(rng, self.friction_n),
            damping_n_s_m=_uniform(rng, self.damping_n_s_m),
            latch=COMMON.latch(rng, self.latch_zone_m),
            handle_bar_axis=(0.0, 0.0, 1.0),
            box_size_m=(0.04, height, _uniform(rng, self.panel_width_m)),
            handle_length_m=_uniform(rng, COMMON.handle_length_m),
            handle_standoff_m=standoff,
        )


Family = DrawerFamily | DoorFamily | HorizontalHingeFamily | SlidingDoorFamily

FAMILIES: dict[str, Family] = {
    family.name: family
    for family in (
        DrawerFamily("drawer"),
        DoorFamily("door_left", side="left"),
        DoorFamily("door_right", side="right"),
        HorizontalHingeFamily("door_bottom", kind="bottom"),
        HorizontalHingeFamily(
            "lid",
            kind="lid",
            hinge_z_m=(0.45, 0.85),
            mass_kg=None,
            length_m=(0.40, 0.90),
            goal_deg=70.0,
        ),
        HorizontalHingeFamily(
            "flap",
            kind="top",
            hinge_z_m=(0.90, 1.35),
            radius_m=(0.25, 0.45),
            mass_kg=None,
            length_m=(0.40, 0.90),
        ),
        SlidingDoorFamily("sliding_door"),
        DrawerFamily("drawer_pushed", pushed=True, handle_z_m=(0.70, 1.30), travel_m=(0.10, 0.25)),
        DoorFamily("door_pushed", side="either", pushed=True, radius_m=(0.25, 0.60), goal_deg=60.0),
    )
}
"""The families, by name, in the round-robin order of a suite."""


def family(name: str) -> Family:
    """The family called ``name``; ParameterError listing the known ones otherwise."""
    try:
        return FAMILIES[name]
    except (KeyError, TypeError):
        raise ParameterError(f"family must be one of {', '.join(FAMILIES)}, got {name!r}") from None


def describe_family(chosen: Family) -> dict[str, Any]:
    """The ranges a family draws from, JSON-ready."""
    return {"class": type(chosen).__name__, **dataclasses.asdict(chosen)}


def draw_mechanism(rng: np.random.Generator, name: str) -> Mechanism:
    """A mechanism of the family ``name`` (one of :data:`FAMILIES`)."""
    return family(name).draw(rng)
