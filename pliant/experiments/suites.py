"""Randomized benchmark suites: kitchen-like drawers and doors the robot has never seen.

A suite is a seeded list of trials, each a mechanism, a placement of the robot and the
controller's inputs (v_d, T_MA, the initial direction d0, the sensor seed), drawn from ranges
around the paper's devices (Sec. III-C) and wider than its protocol. Trial i is drawn from its
own generator ``default_rng((suite_seed, i))``, so it is the same whatever the suite's size.

Families, assigned round robin (trial i is ``FAMILIES[i % 3]``, so they are balanced):

- ``drawer``: a slide whose opening axis points towards the robot (-x), tilted by up to 15° in
  any direction (uniform over that cone), its horizontal bar perpendicular to the axis;
- ``door_left`` / ``door_right``: a leaf on a vertical hinge on the robot's left (+y) / right
  (-y), the handle near the free edge, the leaf as tall as its width suggests.

Every front faces the robot as in the presets: the handle bar ``handle_standoff_m`` in front of
the front plane x = :data:`FRONT_X_M`. Horizontal hinges (lids, flaps) are left out: with the
robot of ``pliant.sim.robot`` a top-hinged flap gets stuck at 50–60° with the arm on its joint
limits and a bottom-hinged one runs the elbow into the torso at 45–55°, short of the 80° a door
must open.

**Reachability redraw.** Each trial's World is built once at generation time. When the arm
cannot be posed on the handle (:class:`pliant.sim.stance.PlacementError`), the robot starts in
contact with the furniture, or the arm starts closer than :data:`START_CLEARANCE_M` to the
robot's own base or torso, the placement is drawn again from the same stream, up to
:data:`PLACEMENT_ATTEMPTS` times, then the mechanism with new placements, up to
:data:`MECHANISM_ATTEMPTS` times. This keeps every trial a fair test of the controller, but it
biases the suite towards set-ups the robot can reach (fewer low drawers, fewer close stances
than the ranges alone would give); a suite is therefore a function of the seed *and* of the
robot's set-up IK (``pliant.sim.world``).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from pliant.control import checks
from pliant.errors import ParameterError
from pliant.experiments.trial import TrialSpec
from pliant.sim.mechanisms import Latch, Mechanism, Prismatic, Revolute
from pliant.sim.stance import Placement, PlacementError
from pliant.sim.world import World

FAMILIES = ("drawer", "door_left", "door_right")
"""The mechanism families, in the round-robin order of a suite."""

FRONT_X_M = 0.80
"""x of every device's front plane [m] (the presets'); fronts face -x, the robot."""

# --- drawers
DRAWER_TILT_MAX_RAD = math.radians(15.0)  # opening axis within this cone about -x [rad]
DRAWER_TRAVEL_M = (0.25, 0.50)
DRAWER_HANDLE_Z_M = (0.60, 1.10)  # handle height [m]
DRAWER_MASS_KG = (1.0, 4.0)
DRAWER_FRICTION_N = (0.5, 5.0)  # Coulomb [N]
DRAWER_DAMPING_N_S_M = (0.2, 3.0)
DRAWER_DEPTH_EXTRA_M = (0.03, 0.10)  # box depth = travel + this [m]
DRAWER_WIDTH_M = (0.30, 0.80)
DRAWER_HEIGHT_M = (0.10, 0.30)
DRAWER_LATCH_ZONE_M = (0.005, 0.015)

# --- doors (vertical hinge)
DOOR_RADIUS_M = (0.25, 0.90)  # hinge to handle [m]
DOOR_EDGE_M = (0.03, 0.08)  # leaf width = radius + this: the handle near the free edge [m]
DOOR_ASPECT = (1.2, 2.5)  # leaf height / width, then clipped to DOOR_HEIGHT_M
DOOR_HEIGHT_M = (0.40, 2.00)
DOOR_HANDLE_Z_M = (0.80, 1.20)
DOOR_FLOOR_GAP_M = 0.05  # the leaf's bottom at least this far above the floor [m]
DOOR_HANDLE_MARGIN_M = 0.08  # the handle at least this far from the leaf's top and bottom [m]
DOOR_AREAL_DENSITY_KG_M2 = (6.0, 12.0)  # leaf mass per area (18 mm board: ~12) [kg/m²]
DOOR_THICKNESS_M = (0.016, 0.030)
DOOR_FRICTION_NM = (0.05, 0.5)  # Coulomb [N m]
DOOR_DAMPING_NM_S_RAD = (0.05, 0.5)
DOOR_SPRING_PROBABILITY = 0.5  # doors with a closing spring
DOOR_SPRING_NM_RAD = (0.0, 1.0)  # its stiffness [N m/rad]
DOOR_RANGE_RAD = (1.6, 2.2)  # end stop (the goal is 80° = 1.40 rad)
DOOR_LATCH_ZONE_RAD = (0.02, 0.04)

# --- both
START_CLEARANCE_M = 0.02
"""Least distance between the arm and the robot's base or torso at the start [m]. The
whole-body IK does not avoid self-collision (nor does the paper's), and set-ups that started
with the elbow 9–10 mm from the torso touched it within 0.13 s, whatever the method (`standard`
drawer-0081 and drawer-0150 before this rule): a test of the stance, not of the controllers."""

LATCH_PROBABILITY = 0.75  # mechanisms with a break-away latch; the others have none
BREAKAWAY_N = (5.0, 40.0)  # its break-away force at the handle [N]
HANDLE_STANDOFF_M = (0.025, 0.045)  # bar centre to the front face [m]
HANDLE_LENGTH_M = (0.10, 0.22)

# --- robot and controller
FORWARD_M = 0.10  # placement offsets ~ U[-0.10, 0.10] m, forward and lateral
LATERAL_M = 0.10
YAW_RAD = math.radians(15.0)  # extra heading ~ U[-15°, 15°]
D0_ERROR_RAD = (0.0, math.radians(60.0))  # d0 off the true initial tangent [rad]
V_D_M_S = (0.01, 0.05)  # Sec. III-C
WINDOW_S = (0.3, 1.0)  # T_MA, Sec. III-C

PLACEMENT_ATTEMPTS = 4
"""Placements drawn for one mechanism before it is drawn again."""

MECHANISM_ATTEMPTS = 5
"""Mechanisms drawn for one trial before generation gives up (PlacementError)."""


class SuiteDef(NamedTuple):
    """A named suite: its seed and its number of trials."""

    seed: int
    trials: int


SUITES: dict[str, SuiteDef] = {
    "smoke": SuiteDef(seed=7, trials=21),
    "standard": SuiteDef(seed=2010, trials=1000),
}
"""The named suites: ``smoke`` (7 trials per family, minutes) and ``standard`` (1000)."""


class SuiteTrial(NamedTuple):
    """One drawn trial and how many draws its reachability took."""

    name: str  # "<family>-<index:04d>"
    family: str
    index: int
    spec: TrialSpec
    mechanism_draws: int  # mechanisms drawn (1 = the first was reachable)
    placement_draws: int  # placements drawn for the kept mechanism


# ------------------------------------------------------------------------------ drawing


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(*bounds))


def _latch(rng: np.random.Generator, zone: tuple[float, float]) -> Latch:
    """A latch with probability :data:`LATCH_PROBABILITY`, else none (the same draws)."""
    latched = rng.uniform() < LATCH_PROBABILITY
    force = _uniform(rng, BREAKAWAY_N)
    return Latch(breakaway_force_n=force if latched else 0.0, zone=_uniform(rng, zone))


def _drawer(rng: np.random.Generator) -> Prismatic:
    cos_tilt = rng.uniform(math.cos(DRAWER_TILT_MAX_RAD), 1.0)  # uniform over the cone
    azimuth = rng.uniform(0.0, 2.0 * math.pi)
    sin_tilt = math.sqrt(1.0 - cos_tilt * cos_tilt)
    axis = np.array([-cos_tilt, sin_tilt * math.cos(azimuth), sin_tilt * math.sin(azimuth)])
    bar = np.array([0.0, 1.0, 0.0]) - axis[1] * axis  # the y axis made perpendicular
    travel = _uniform(rng, DRAWER_TRAVEL_M)
    standoff = _uniform(rng, HANDLE_STANDOFF_M)
    height_z = _uniform(rng, DRAWER_HANDLE_Z_M)
    return Prismatic(
        axis=axis,
        handle_position_m=(FRONT_X_M - standoff, 0.0, height_z),
        travel_m=travel,
        mass_kg=_uniform(rng, DRAWER_MASS_KG),
        friction_n=_uniform(rng, DRAWER_FRICTION_N),
        damping_n_s_m=_uniform(rng, DRAWER_DAMPING_N_S_M),
        latch=_latch(rng, DRAWER_LATCH_ZONE_M),
        handle_bar_axis=bar / np.linalg.norm(bar),
        box_size_m=(
            travel + _uniform(rng, DRAWER_DEPTH_EXTRA_M),
            _uniform(rng, DRAWER_WIDTH_M),
            _uniform(rng, DRAWER_HEIGHT_M),
        ),
        handle_length_m=_uniform(rng, HANDLE_LENGTH_M),
        handle_standoff_m=standoff,
    )


def _door(rng: np.random.Generator, left: bool) -> Revolute:
    """A door hinged on the robot's left (+y, axis -z) or right (-y, axis +z)."""
    axis = np.array([0.0, 0.0, -1.0 if left else 1.0])
    front_normal = np.array([-1.0, 0.0, 0.0])
    u = np.cross(front_normal, axis)  # hinge to handle: -y for a left hinge
    radius = _uniform(rng, DOOR_RADIUS_M)
    width = radius + _uniform(rng, DOOR_EDGE_M)
    height = float(np.clip(width * _uniform(rng, DOOR_ASPECT), *DOOR_HEIGHT_M))
    handle_z = _uniform(rng, DOOR_HANDLE_Z_M)
    bottom = _uniform(
        rng,
        (
            max(DOOR_FLOOR_GAP_M, handle_z - height + DOOR_HANDLE_MARGIN_M),
            handle_z - DOOR_HANDLE_MARGIN_M,
        ),
    )
    standoff = _uniform(rng, HANDLE_STANDOFF_M)
    handle = np.array([FRONT_X_M - standoff, 0.0, handle_z])
    thickness = _uniform(rng, DOOR_THICKNESS_M)
    mass = width * height * _uniform(rng, DOOR_AREAL_DENSITY_KG_M2)
    sprung = rng.uniform() < DOOR_SPRING_PROBABILITY
    spring = _uniform(rng, DOOR_SPRING_NM_RAD)
    # the leaf's centre relative to the handle, along the axis (-z for a left door)
    offset = float((bottom + height / 2.0 - handle_z) * axis[2])
    return Revolute(
        hinge_axis=axis,
        hinge_point_m=handle - radius * u,
        handle_radius_m=radius,
        opening_range_rad=_uniform(rng, DOOR_RANGE_RAD),
        front_normal=front_normal,
        mass_kg=mass,
        friction_nm=_uniform(rng, DOOR_FRICTION_NM),
        damping_nm_s_rad=_uniform(rng, DOOR_DAMPING_NM_S_RAD),
        closing_spring_nm_rad=spring if sprung else 0.0,
        latch=_latch(rng, DOOR_LATCH_ZONE_RAD),
        leaf_size_m=(thickness, width, height),
        leaf_axial_offset_m=offset,
        handle_length_m=_uniform(rng, HANDLE_LENGTH_M),
        handle_standoff_m=standoff,
    )


def draw_mechanism(rng: np.random.Generator, family: str) -> Mechanism:
    """A mechanism of ``family`` (one of :data:`FAMILIES`) from the ranges of this module."""
    if family == "drawer":
        return _drawer(rng)
    if family in ("door_left", "door_right"):
        return _door(rng, left=family == "door_left")
    raise ParameterError(f"family must be one of {', '.join(FAMILIES)}, got {family!r}")


def draw_placement(rng: np.random.Generator) -> Placement:
    """Offsets ~ U[±:data:`FORWARD_M`], U[±:data:`LATERAL_M`] [m], yaw ~ U[±:data:`YAW_RAD`]."""
    return Placement(
        forward_m=float(rng.uniform(-FORWARD_M, FORWARD_M)),
        lateral_m=float(rng.uniform(-LATERAL_M, LATERAL_M)),
        yaw_rad=float(rng.uniform(-YAW_RAD, YAW_RAD)),
    )


def reachable(mechanism: Mechanism, placement: Placement) -> bool:
    """Whether the arm can be posed on the handle from ``placement``, touching nothing, with
    the arm at least :data:`START_CLEARANCE_M` from the robot's base and torso."""
    try:
        world = World(mechanism, placement)
    except PlacementError:
        return False
    return not world.collisions() and world.self_clearance_m() >= START_CLEARANCE_M


def draw_trial(seed: int, index: int) -> SuiteTrial:
    """Trial ``index`` of the suite of ``seed``, from its own ``default_rng((seed, index))``.

    Draw order: the controller's inputs (v_d ~ U[0.01, 0.05] m/s, T_MA ~ U[0.3, 1.0] s, the d0
    error ~ U[0°, 60°] about the true initial tangent with a roll ~ U[−π, π) about it, so d0
    stays in the opening hemisphere, the sensor seed), then the mechanism, then placements
    until :func:`reachable` (see the module's reachability redraw).

    Raises:
        PlacementError: no reachable set-up in :data:`MECHANISM_ATTEMPTS` mechanisms ×
            :data:`PLACEMENT_ATTEMPTS` placements.
    """
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ParameterError(f"index must be an integer >= 0, got {index!r}")
    family = FAMILIES[index % len(FAMILIES)]
    name = f"{family}-{index:04d}"
    rng = np.random.default_rng((seed, index))
    v_d = _uniform(rng, V_D_M_S)
    window = _uniform(rng, WINDOW_S)
    error = _uniform(rng, D0_ERROR_RAD)
    roll = float(rng.uniform(-math.pi, math.pi))
    sensor_seed = int(rng.integers(0, 2**31 - 1))
    for mechanism_draw in range(1, MECHANISM_ATTEMPTS + 1):
        mechanism = draw_mechanism(rng, family)
        for placement_draw in range(1, PLACEMENT_ATTEMPTS + 1):
            placement = draw_placement(rng)
            if reachable(mechanism, placement):
                spec = TrialSpec(
                    mechanism,
                    placement=placement,
                    v_d_m_s=v_d,
                    window_s=window,
                    d0_error_rad=error,
                    d0_roll_rad=roll,
                    seed=sensor_seed,
                )
                return SuiteTrial(name, family, index, spec, mechanism_draw, placement_draw)
    raise PlacementError(
        f"{name} (seed {seed}): no reachable set-up in {MECHANISM_ATTEMPTS} mechanisms × "
        f"{PLACEMENT_ATTEMPTS} placements"
    )


def suite_def(name: str) -> SuiteDef:
    """The named suite ``name``; ParameterError listing the known ones otherwise."""
    try:
        return SUITES[name]
    except (KeyError, TypeError):
        raise ParameterError(f"suite must be one of {', '.join(SUITES)}, got {name!r}") from None


def generate(seed: int, trials: int) -> list[SuiteTrial]:
    """Trials 0 … ``trials`` − 1 of the suite of ``seed`` (see :func:`draw_trial`)."""
    return [draw_trial(seed, index) for index in range(checks.positive_int("trials", trials))]


def suite(name: str, trials: int | None = None) -> list[tuple[str, TrialSpec]]:
    """The named suite as (trial name, spec) pairs, e.g. ``("drawer-0007", spec)``.

    Args:
        name: one of :data:`SUITES`.
        trials: only the first ``trials`` (1 … the suite's size); None = all. A prefix is the
            same trials as in the whole suite.
    """
    definition = suite_def(name)
    count = definition.trials if trials is None else checks.positive_int("trials", trials)
    if count > definition.trials:
        raise ParameterError(
            f"trials must be <= {definition.trials}, the size of suite {name!r}, got {count}"
        )
    return [(trial.name, trial.spec) for trial in generate(definition.seed, count)]


def family_of(name: str) -> str:
    """The family of a suite trial name: ``"door_left-0004"`` → ``"door_left"``."""
    family, _, index = name.rpartition("-")
    if family not in FAMILIES or not index.isdigit():
        raise ParameterError(
            f"trial names must be '<family>-<index>' with a family of {', '.join(FAMILIES)}, "
            f"got {name!r}"
        )
    return family


# ------------------------------------------------------------------------------ describing


def suite_description(name: str, trials: int | None = None) -> dict[str, Any]:
    """The seed, size and ranges of the named suite, JSON-ready (for ``summary.json``)."""
    definition = suite_def(name)
    return {
        "name": name,
        "seed": definition.seed,
        "trials": definition.trials if trials is None else trials,
        "families": list(FAMILIES),
        "front_x_m": FRONT_X_M,
        "drawer": {
            "tilt_max_deg": math.degrees(DRAWER_TILT_MAX_RAD),
            "travel_m": DRAWER_TRAVEL_M,
            "handle_z_m": DRAWER_HANDLE_Z_M,
            "mass_kg": DRAWER_MASS_KG,
            "friction_n": DRAWER_FRICTION_N,
            "damping_n_s_m": DRAWER_DAMPING_N_S_M,
        },
        "door": {
            "radius_m": DOOR_RADIUS_M,
            "handle_z_m": DOOR_HANDLE_Z_M,
            "height_m": DOOR_HEIGHT_M,
            "areal_density_kg_m2": DOOR_AREAL_DENSITY_KG_M2,
            "friction_nm": DOOR_FRICTION_NM,
            "damping_nm_s_rad": DOOR_DAMPING_NM_S_RAD,
            "spring_probability": DOOR_SPRING_PROBABILITY,
            "spring_nm_rad": DOOR_SPRING_NM_RAD,
            "range_rad": DOOR_RANGE_RAD,
        },
        "latch_probability": LATCH_PROBABILITY,
        "breakaway_n": BREAKAWAY_N,
        "forward_m": [-FORWARD_M, FORWARD_M],
        "lateral_m": [-LATERAL_M, LATERAL_M],
        "yaw_deg": [-math.degrees(YAW_RAD), math.degrees(YAW_RAD)],
        "d0_error_deg": [math.degrees(bound) for bound in D0_ERROR_RAD],
        "d0_roll_deg": [-180.0, 180.0],
        "v_d_m_s": V_D_M_S,
        "window_s": WINDOW_S,
        "placement_attempts": PLACEMENT_ATTEMPTS,
        "mechanism_attempts": MECHANISM_ATTEMPTS,
    }
