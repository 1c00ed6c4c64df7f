"""The paper's devices (Sec. III-C) as presets, and a kitchen front that holds several.

The paper's robot opens a drawer, a cupboard door and a microwave door; the doors (and the drawer
of Fig. 6/7) need a break-away force of 20 N and 15 N "before they start moving without any
noteworthy resistance". ``assets/mechanisms/*.toml`` hold the same values as TOML files.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from pliant.control.checks import ArrayLike
from pliant.sim.mechanisms.spec import Latch, Mechanism, Prismatic, Revolute, vector3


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
        hinge_point_m=(0.80, -0.20, 1.0),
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
        hinge_point_m=(0.80, 0.20, 1.10),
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
    offset = vector3("offset_m", offset_m)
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
