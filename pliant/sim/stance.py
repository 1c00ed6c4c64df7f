"""Where the robot stands at the start of a trial, and the arm posed on the handle.

Reaching and grasping are out of scope (as in the paper): a trial starts with the hand already
on the handle. :func:`stance` finds that start from a mechanism's handle pose and a
:class:`Placement`: first a nominal stance in front of the handle (whole-body pose IK with the
heading fixed), then the placement's offsets, then an arm-only pose IK back onto the handle.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from pliant.control import checks
from pliant.errors import PliantError
from pliant.sim.approaches import APPROACHES, approach_directions, grasp_frame
from pliant.sim.contacts import SELF_CLEARANCE_CAP_M, RobotContacts
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.pose_ik import pose_hand
from pliant.sim.proximity import ARM_PROXIMITY_LINKS
from pliant.sim.robot import GRASP_SITE, JOINTS, N_ARM, N_BASE, Q_READY, RobotIndices

NOMINAL_REACH_M = 0.76
"""Distance from the base centre to the handle, along the approach, of a nominal placement [m]:
that of the hand in the ready posture :data:`pliant.sim.robot.Q_READY`."""

PLACEMENT_MARGIN_RAD = 0.05
"""Joint-limit margin kept by the set-up pose [rad]."""

PLACEMENT_ATTEMPTS = 8
"""Initial guesses tried by the set-up IK: the ready posture, then seeded random ones."""

RESEEDS = 3
"""Other arm postures (seeded random starts of the set-up IK) tried for a grasp that cannot be
followed to the goal from its first posture: the arm holds a handle many ways, and the first
may start a wrist near its limit that the motion then drives onto it."""


START_CLEARANCE_M = 0.02
"""Least distance between the arm and the robot's base, column or torso at the start [m]."""

JOINT_LIMIT_RESIDUAL_M = 0.05
"""A set-up IK that ends within this of the handle with a joint on its limit failed on the
joint; farther, the handle is out of reach [m]."""

COMFORTABLE_MARGIN = 0.05
"""A grasp whose smallest joint margin (a share of the joint's range, at the start and along
the path to the goal) reaches this is comfortable: ``auto`` takes the first approach that has
one."""

FURNITURE_CLEARANCE_M = 0.01
"""At the start the robot keeps this far from the static furniture (carcass, plinth) [m]: a
palm a millimetre from a side panel touches it as soon as the hand moves."""

BASE_FURNITURE_CLEARANCE_M = 0.05
"""The nominal stance keeps the base, column and torso this far from the static furniture [m]
(the base's obstacle damper keeps 4 cm once it moves): a pose IK that knows only the hand
would stand the chassis in a chest's plinth to reach over its lid with a bent wrist."""

BACK_OFF_STEPS = 4
"""Times the nominal stance may back the base away from the furniture and re-pose the arm."""

PATH_ARM_CLEARANCE_M = 0.03
"""At the start and along the path the arm's watched links
(:data:`pliant.sim.proximity.ARM_PROXIMITY_LINKS`) keep this far from the static furniture
[m]: the controller's arm obstacle damper holds them 2 cm away
(``pliant.experiments.params.ARM_OBSTACLE_DAMPER``), and its path between the waypoints is not
the set-up IK's. A posture that needs them closer stalls the hand there: a forearm skimming a
cupboard's bottom panel with the leaf pushed in, or a wrist 2.6 cm from a wall flap's cabinet
at the start, where a closing ends (``smoke`` ``flap-0014`` stopped 4.3° open)."""

PATH_FRACTIONS = (0.25, 0.5, 0.75, 1.0)
"""Where along the way to the goal the stance poses the grasp again (shares of the goal)."""

PATH_ITERATIONS = 150
"""Iterations of the pose IK from one waypoint to the next (the step is short)."""

CONSTRAINTS = ("reach", "joint limit", "contact", "clearance", "approach")
"""What can make a start impossible (:attr:`PlacementError.constraint`)."""


class PlacementError(PliantError):
    """The robot cannot be posed on the handle: ``constraint`` (one of :data:`CONSTRAINTS`)
    says which requirement failed, the message how."""

    def __init__(self, constraint: str, message: str) -> None:
        super().__init__(f"{constraint}: {message}")
        self.constraint = constraint
        self.message = message

    def __reduce__(self) -> tuple[type[PlacementError], tuple[str, str]]:
        """Pickled with its two arguments (it crosses from a drawing worker to the parent)."""
        return (PlacementError, (self.constraint, self.message))


class Stance(NamedTuple):
    """The start of a trial: the robot's configuration and how the hand holds the handle."""

    q: np.ndarray  # (11,) base pose, lift and arm [m, rad]
    approach: str  # one of APPROACHES
    R_handle_grasp: np.ndarray  # (3, 3) the grasp frame in the handle frame


PLACEMENT_OFFSET_M = 0.3
"""The largest forward or lateral offset of a :class:`Placement` [m]."""

PLACEMENT_YAW_RAD = math.pi / 4
"""The largest extra heading of a :class:`Placement` [rad]."""


@dataclass(frozen=True, eq=False)
class Placement:
    """Where the robot stands, relative to the nominal stance in front of the handle.

    The nominal stance faces the handle's approach axis (its x axis projected on the floor) at
    :data:`NOMINAL_REACH_M` from the handle. The offsets are in that nominal base frame.

    Attributes:
        forward_m: offset towards the device [m], in [-0.3, 0.3].
        lateral_m: offset to the robot's left [m], in [-0.3, 0.3].
        yaw_rad: extra heading [rad], in [-π/4, π/4].
    """

    forward_m: float = 0.0
    lateral_m: float = 0.0
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        lim = PLACEMENT_OFFSET_M
        object.__setattr__(self, "forward_m", checks.real("forward_m", self.forward_m, -lim, lim))
        object.__setattr__(self, "lateral_m", checks.real("lateral_m", self.lateral_m, -lim, lim))
        lim = PLACEMENT_YAW_RAD
        object.__setattr__(self, "yaw_rad", checks.real("yaw_rad", self.yaw_rad, -lim, lim))


class _Candidate(NamedTuple):
    q: np.ndarray  # (11,)
    approach: str
    R_world_grasp: np.ndarray  # (3, 3)
    score: float  # the start's smallest margin: joint range fraction or clearance / cap
    failure: PlacementError | None  # why it is not a valid start (None: it is)
    follows: bool = True  # the grasp could be posed along the path to the goal, touching nothing
    waypoints: int = 0  # how many waypoints of that path it could be posed at, in turn


def stance(
    model: mujoco.MjModel,
    handle_site: int,
    placement: Placement,
    side: np.ndarray,
    approach: str = "auto",
    goal: tuple[int, float] | None = None,
) -> Stance:
    """The start of a trial: where the base stands and how the hand holds the handle.

    For the approach (or, with ``auto``, every one of :data:`APPROACHES`) and each of its
    directions and both grasp rolls (the grasp's z along ``+bar`` or ``−bar``),
    the nominal stance is found by whole-body pose IK with the base heading fixed (facing along
    the approach, or towards the device from ``side`` when the approach is steep): base
    (x, y), lift and arm move so that the hand is on the handle with the manipulator as close
    as possible to the ready posture. The placement's offsets then move the base, and a
    manipulator-only IK re-poses the hand. A start is valid if the hand reaches (reach), the
    joints keep :data:`PLACEMENT_MARGIN_RAD` from their limits (joint limit), nothing touches
    (contact) and the arm keeps :data:`START_CLEARANCE_M` from the robot's body (clearance).
    With ``goal``, the margin also counts the motion: the same grasp posed on the handle at
    :data:`PATH_FRACTIONS` of the goal in turn, touching nothing there (the set-up chooses the
    grasp a person would, knowing which way the handle will turn; the controller never learns
    it). Of the valid starts, :func:`_preference` chooses: the first approach that follows
    the handle comfortably, else the first that follows at all, each by its largest smallest
    margin (a rule continuous in the geometry within an approach, so a slightly tilted axis
    gets the same grasp as an exact one), else the start posed furthest along the path (of
    those, the first approach's). Later
    approaches are not tried once one follows comfortably.

    Args:
        model: the compiled world (robot and mechanism), in its initial (closed) state.
        handle_site: id of the handle site, the grasp target.
        placement: the offsets from the nominal stance.
        side: horizontal unit vector (3,) from the handle towards where the robot stands.
        approach: one of :data:`APPROACHES` or ``auto``.
        goal: (qpos address of the mechanism's joint, the opening the trial aims at [m or rad]),
            or None to judge the start alone.

    Raises:
        PlacementError: no valid start; ``constraint`` names what failed first for the best
            candidate (reach, joint limit, contact, clearance) or ``approach``.
    """
    data = mujoco.MjData(model)
    handle = _closed_handle(model, handle_site, data)
    p_handle, R_handle, static, moving = handle
    path = []
    if goal is not None:
        for fraction in PATH_FRACTIONS:
            data.qpos[goal[0]] = fraction * goal[1]
            mujoco.mj_kinematics(model, data)
            path.append(
                _Waypoint(
                    data.site_xpos[handle_site].copy(),
                    data.site_xmat[handle_site].reshape(3, 3).copy(),
                    data.qpos.copy(),
                )
            )
    names = APPROACHES if approach == "auto" else (approach,)
    tried, valid = [], []
    for name in names:
        for candidate in _first_poses(model, handle, name, placement, side):
            tried.append(candidate)
            if candidate.failure is None:
                R_grasp = candidate.R_world_grasp
                candidate = _along_the_path(model, candidate, R_handle, path, side, moving, static)
                seed = 0
                while not candidate.follows and seed < RESEEDS:
                    seed += 1
                    other = _candidate(model, p_handle, R_grasp, placement, side, static, seed)
                    if other.failure is None:
                        other = _along_the_path(
                            model,
                            other._replace(approach=name),
                            R_handle,
                            path,
                            side,
                            moving,
                            static,
                        )
                        candidate = max(candidate, other, key=_followed)  # ties: the first
                valid.append(candidate)
        if any(_comfortable(c) for c in valid):
            break  # a later approach cannot be preferred (see below)
    if valid:
        best = max(valid, key=lambda c: _preference(c, names))
        return Stance(best.q, best.approach, R_handle.T @ best.R_world_grasp)
    raise _no_start(tried, approach, R_handle)


def start_failure(
    model: mujoco.MjModel,
    handle_site: int,
    placement: Placement,
    side: np.ndarray,
    approach: str = "auto",
) -> PlacementError | None:
    """The error :func:`stance` would raise (no valid start), or None when it would find one.

    Whether a valid start exists does not depend on the goal: :func:`stance` follows valid
    starts along the path only to choose among them. So this poses the starts in the order of
    :func:`stance` up to the first valid one and stops there, without following it, reseeding
    or choosing (a suite's reachability check: a fraction of the cost of :func:`stance`). The
    arguments are those of :func:`stance`.
    """
    handle = _closed_handle(model, handle_site, mujoco.MjData(model))
    tried = []
    for name in APPROACHES if approach == "auto" else (approach,):
        for candidate in _first_poses(model, handle, name, placement, side):
            if candidate.failure is None:
                return None
            tried.append(candidate)
    return _no_start(tried, approach, handle.R_world)


class _Handle(NamedTuple):
    """The handle of a world in its initial (closed) state, and the furniture around it."""

    p_world: np.ndarray  # (3,) [m]
    R_world: np.ndarray  # (3, 3)
    static: frozenset[int]  # colliding bodies fixed to the world, not the robot's (ids)
    moving: frozenset[int]  # the body of the handle (id)


def _closed_handle(model: mujoco.MjModel, handle_site: int, data: mujoco.MjData) -> _Handle:
    """The handle and furniture of ``model`` (``data``: a fresh data, its kinematics computed
    here at the initial state)."""
    mujoco.mj_kinematics(model, data)
    moving = frozenset({int(model.site_bodyid[handle_site])})
    robot = RobotContacts(model).robot_bodies
    static = frozenset(
        int(b)
        for g, b in enumerate(model.geom_bodyid)
        if b != 0 and b not in robot and b not in moving and model.geom_contype[g]
    )
    return _Handle(
        data.site_xpos[handle_site].copy(),
        data.site_xmat[handle_site].reshape(3, 3).copy(),
        static,
        moving,
    )


def _first_poses(
    model: mujoco.MjModel, handle: _Handle, name: str, placement: Placement, side: np.ndarray
) -> Iterator[_Candidate]:
    """The starts of approach ``name``, as :func:`stance` poses them first (from the nominal
    stance's posture), direction by direction and roll by roll, each posed when asked for."""
    for a in approach_directions(handle.R_world, name):
        for sign in (1.0, -1.0):
            R_grasp = grasp_frame(a, sign * handle.R_world[:, 2])
            yield _candidate(
                model, handle.p_world, R_grasp, placement, side, handle.static
            )._replace(approach=name)


def _no_start(tried: list[_Candidate], approach: str, R_handle: np.ndarray) -> PlacementError:
    """Why none of the ``tried`` starts (all invalid) is a start: the failure of the best, or
    the lack of any ``approach`` to the bar of ``R_handle`` (3, 3)."""
    if not tried:
        return PlacementError(
            "approach", f"no {approach} approach to a bar along {R_handle[:, 2].round(2)}"
        )
    return max(tried, key=lambda c: c.score).failure  # all failed: each has its failure


def _followed(candidate: _Candidate) -> tuple[bool, int, float]:
    """How far ``candidate``'s posture follows the handle: to the goal, then through how many
    waypoints, then with what margin."""
    return (candidate.follows, candidate.waypoints, candidate.score)


def _comfortable(candidate: _Candidate) -> bool:
    """Whether ``candidate`` follows the handle to the goal with a comfortable margin."""
    return candidate.follows and candidate.score >= COMFORTABLE_MARGIN


def _preference(candidate: _Candidate, names: tuple[str, ...]) -> tuple[float, ...]:
    """The key by which :func:`stance` chooses among valid starts (the largest wins), as a
    person chooses a grasp: the first approach (in the order of ``names``) that follows the
    handle to the goal comfortably, its grasp with the largest margin; else the first approach
    that follows at all, its grasp with the largest margin (margins of 1–2 % of a joint's range
    are no reason to grasp an oven door obliquely rather than from the front); else the
    start posed furthest along the path, then by the order, then by its margin (a margin
    among grasps that do not follow says little: the controller's base will move)."""
    order = -float(names.index(candidate.approach))
    if _comfortable(candidate):
        return (2.0, order, candidate.score)
    if candidate.follows:
        return (1.0, order, candidate.score)
    return (0.0, float(candidate.waypoints), order, candidate.score)


class _Waypoint(NamedTuple):
    """The handle where a fraction of the goal puts it, and the world's qpos there (the robot's
    entries as in the initial state)."""

    p_world_handle: np.ndarray  # (3,) [m]
    R_world_handle: np.ndarray  # (3, 3)
    qpos: np.ndarray  # (nq,)


def _along_the_path(
    model: mujoco.MjModel,
    candidate: _Candidate,
    R_handle: np.ndarray,
    path: list[_Waypoint],
    side: np.ndarray,
    moving: frozenset[int],
    static: frozenset[int],
) -> _Candidate:
    """``candidate`` scored also along the motion (:func:`stance`): the same grasp is posed on
    the handle at each waypoint in turn, from the pose at the one before, as the controller's
    differential IK follows it — by the manipulator alone, or, where that leaves a joint or
    the arm's clearance under :data:`COMFORTABLE_MARGIN` or fails, with the base moving
    towards or away from the device along ``side`` as its follow law would (the larger margin
    wins). Its score becomes the smallest of its
    start's score and the waypoints' joint margins and clearances; it does not ``follow`` if
    a waypoint is out of reach or the robot touches something there, or its arm comes within
    :data:`PATH_ARM_CLEARANCE_M` of the static furniture (``static``, body ids) there or at the
    start (no waypoint passed): a wrist under a
    pushed drawer's handle meets the carcass's bottom panel as the drawer goes in, an arm
    reaching round a cupboard's side meets its panel as the door swings in. The moving part is
    left out (the base's obstacle damper backs away from a leaf swinging towards it)."""
    if not path:
        return candidate
    robot = RobotIndices.from_model(model)
    lower, upper = robot.q_lower[N_BASE:], robot.q_upper[N_BASE:]
    limits = (lower + PLACEMENT_MARGIN_RAD, upper - PLACEMENT_MARGIN_RAD)
    kinematics = MujocoKinematics(model, GRASP_SITE, JOINTS)
    contacts = RobotContacts(model)
    watched = tuple(model.geom(name).id for name in ARM_PROXIMITY_LINKS)
    data = mujoco.MjData(model)
    arm_only = np.r_[[False] * N_BASE, [True] * N_ARM]
    with_base = np.r_[True, True, False, [True] * N_ARM]
    R_handle_grasp = R_handle.T @ candidate.R_world_grasp
    q, score = candidate.q, candidate.score
    data.qpos[:] = model.qpos0  # the start: the closing ends here
    data.qpos[robot.qpos_adr] = q
    mujoco.mj_forward(model, data)
    cap = PATH_ARM_CLEARANCE_M
    if contacts.clearance_m(data, static, cap, geoms=watched) < cap:
        return candidate._replace(follows=False, waypoints=0)
    for passed, waypoint in enumerate(path):
        target = (waypoint.p_world_handle, waypoint.R_world_handle @ R_handle_grasp)
        data.qpos[:] = waypoint.qpos
        best: tuple[float, np.ndarray] | None = None  # (margin, pose)
        for free, line in ((arm_only, None), (with_base, side[:2])):
            posed, residual = pose_hand(
                kinematics, q, target, free, limits, q[N_BASE:], PATH_ITERATIONS, line
            )
            if residual[0] > 1e-3 or residual[1] > 1e-2:
                continue
            data.qpos[robot.qpos_adr] = posed
            mujoco.mj_forward(model, data)
            if contacts.contacts(data, ignored=moving):
                continue
            if contacts.clearance_m(data, static, cap, geoms=watched) < cap:
                continue
            margin = _margin(posed, lower, upper, contacts.self_clearance_m(data))
            if best is None or margin > best[0]:
                best = (margin, posed)
            if margin >= COMFORTABLE_MARGIN:
                break  # the arm alone follows comfortably: the base need not move
        if best is None:
            return candidate._replace(follows=False, waypoints=passed)
        score = min(score, best[0])
        q = best[1]
    return candidate._replace(score=score, waypoints=len(path))


def _margin(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, clearance_m: float) -> float:
    """A pose's smallest margin: of its manipulator joints ``q[N_BASE:]`` from their
    ``lower``/``upper`` (8,) limits as a share of each range, and of the arm's clearance from
    the robot's body ``clearance_m`` as a share of :data:`SELF_CLEARANCE_CAP_M`."""
    arm = q[N_BASE:]
    joints = float(np.min(np.minimum(arm - lower, upper - arm) / (upper - lower)))
    return min(joints, clearance_m / SELF_CLEARANCE_CAP_M)


def _unreached(
    q: np.ndarray, limits: tuple[np.ndarray, np.ndarray], residual_m: float, what: str
) -> PlacementError:
    """Why the pose IK fell short: a joint held on its limit a few centimetres from the handle
    (joint limit), or the handle out of reach (an arm stretched towards it has joints on their
    limits too)."""
    arm = q[N_BASE:]
    on_limit = [
        JOINTS[N_BASE + i]
        for i in np.flatnonzero((arm <= limits[0] + 1e-6) | (arm >= limits[1] - 1e-6))
    ]
    if on_limit and residual_m < JOINT_LIMIT_RESIDUAL_M:  # close, but a joint is in the way
        return PlacementError("joint limit", f"{what}: {', '.join(on_limit)} on its limit")
    return PlacementError("reach", what)


def _candidate(
    model: mujoco.MjModel,
    p_handle: np.ndarray,
    R_grasp: np.ndarray,
    placement: Placement,
    side: np.ndarray,
    static: frozenset[int],
    seed: int = 0,
) -> _Candidate:
    """The start that holds the handle with the grasp frame ``R_grasp``, and its checks: the
    arm posed from the nominal stance's posture first (``seed`` 0) or from postures drawn
    with ``seed`` alone."""
    heading = R_grasp[:2, 0]
    if np.linalg.norm(heading) < 0.5:  # a steep approach: face the device from the side
        heading = -side[:2]
    heading = heading / np.linalg.norm(heading)
    if heading @ side[:2] > 0.5:  # the hand would come from beyond the device
        what = f"the grasp along {R_grasp[:, 0].round(2)} faces the robot's own side"
        return _Candidate(
            np.r_[np.zeros(N_BASE), Q_READY],
            "",
            R_grasp,
            -math.inf,
            PlacementError("approach", what),
        )
    yaw0 = math.atan2(heading[1], heading[0])
    left = np.array([-heading[1], heading[0]])
    robot = RobotIndices.from_model(model)
    lower, upper = robot.q_lower[N_BASE:], robot.q_upper[N_BASE:]
    limits = (lower + PLACEMENT_MARGIN_RAD, upper - PLACEMENT_MARGIN_RAD)
    kinematics = MujocoKinematics(model, GRASP_SITE, JOINTS)
    target = (p_handle, R_grasp)
    q = np.r_[p_handle[:2] - NOMINAL_REACH_M * heading, yaw0, Q_READY]
    whole_body = np.r_[True, True, False, [True] * N_ARM]
    q, residual = pose_hand(
        kinematics, q, target, whole_body, limits, pull_to=Q_READY, base_line=heading
    )
    if residual[0] > 1e-3:
        what = f"no stance in front of the handle at {p_handle.round(3)} reaches it"
        return _Candidate(q, "", R_grasp, -math.inf, _unreached(q, limits, residual[0], what))
    contacts = RobotContacts(model)
    data = mujoco.MjData(model)
    q = _backed_off(model, kinematics, contacts, data, q, target, heading, limits, static)
    q[:2] += placement.forward_m * heading + placement.lateral_m * left
    q[2] += placement.yaw_rad
    arm_only = np.r_[[False] * N_BASE, [True] * N_ARM]
    nominal_arm = q[N_BASE:].copy()
    rng = np.random.default_rng(seed)
    best = (math.inf, math.inf)
    for attempt in range(PLACEMENT_ATTEMPTS):
        q[N_BASE:] = nominal_arm if attempt == seed == 0 else rng.uniform(*limits)
        q, residual = pose_hand(kinematics, q, target, arm_only, limits, pull_to=None)
        if residual[0] < 1e-5 and residual[1] < 1e-4:
            break
        best = min(best, residual)
    else:
        what = (
            f"the arm cannot hold the handle from placement {placement}: residual "
            f"{best[0] * 1e3:.1f} mm, {math.degrees(best[1]):.1f}° after "
            f"{PLACEMENT_ATTEMPTS} attempts"
        )
        return _Candidate(q, "", R_grasp, -math.inf, _unreached(q, limits, best[0], what))
    data.qpos[robot.qpos_adr] = q
    mujoco.mj_forward(model, data)
    touching = contacts.contacts(data)
    clearance = contacts.self_clearance_m(data)
    score = _margin(q, lower, upper, clearance)
    failure = None
    if touching:
        failure = PlacementError(
            "contact", "the robot starts touching " + ", ".join(f"{a}/{b}" for a, b in touching[:3])
        )
    elif (furniture := contacts.clearance_m(data, static, FURNITURE_CLEARANCE_M)) < (
        FURNITURE_CLEARANCE_M
    ):
        failure = PlacementError(
            "contact",
            f"the robot starts {furniture * 1e3:.0f} mm from the furniture "
            f"(at least {FURNITURE_CLEARANCE_M * 1e3:.0f} mm)",
        )
    elif clearance < START_CLEARANCE_M:
        failure = PlacementError(
            "clearance",
            f"the arm starts {clearance * 1e3:.0f} mm from the robot's body "
            f"(at least {START_CLEARANCE_M * 1e3:.0f} mm)",
        )
    return _Candidate(q, "", R_grasp, score, failure)


def _backed_off(
    model: mujoco.MjModel,
    kinematics: MujocoKinematics,
    contacts: RobotContacts,
    data: mujoco.MjData,
    q: np.ndarray,
    target: tuple[np.ndarray, np.ndarray],
    heading: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray],
    static: frozenset[int],
) -> np.ndarray:
    """The nominal stance ``q`` (11,), its base backed away from the device along ``heading``
    (2,) until its base, column and torso keep :data:`BASE_FURNITURE_CLEARANCE_M` from the
    ``static`` bodies, the lift and arm re-posed on the handle ``target`` after each step. A
    step after which the hand no longer reaches the handle, or the base is no clearer (the
    furniture is beside or behind it), is not taken. ``data`` is scratch."""
    qpos_adr = RobotIndices.from_model(model).qpos_adr
    lift_and_arm = np.r_[[False] * N_BASE, [True] * N_ARM]
    cap = BASE_FURNITURE_CLEARANCE_M

    def clearance(q: np.ndarray) -> float:
        data.qpos[qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        return contacts.clearance_m(data, static, cap, body_only=True)

    clear = clearance(q)
    for _ in range(BACK_OFF_STEPS):
        if clear >= cap - 1e-4:
            break
        backed = q.copy()
        backed[:2] -= (cap - clear + 0.005) * heading
        backed, residual = pose_hand(kinematics, backed, target, lift_and_arm, limits, Q_READY)
        backed_clear = clearance(backed)
        if residual[0] > 1e-3 or backed_clear <= clear:  # out of reach, or nearer behind
            break
        q, clear = backed, backed_clear
    return q
