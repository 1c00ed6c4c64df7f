"""One trial of the paper's experiment (Sec. III-C): a spec in, an outcome and metrics out.

The loop is Fig. 2 at 1 kHz::

    World.measure ──► WholeBodyController.step ──► World.step
    (encoders, F/T)     (conditioning → estimator → admittance → IK → joint PD)

Ground truth (:meth:`pliant.sim.world.World.truth`) is read only to judge the trial and to
compute the metrics; the controller never sees it.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from pliant import files
from pliant.control import checks, defaults
from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.checks import ArrayLike
from pliant.control.controller import WholeBodyController
from pliant.control.rotation import RotationalFollowerParams
from pliant.control.supervisor import Status
from pliant.errors import ParameterError
from pliant.experiments.closing import close_trial
from pliant.experiments.identification import IdentificationRecorder
from pliant.experiments.methods import method
from pliant.experiments.params import controller_params, identifier_params
from pliant.experiments.recording import Recorder, trial_metrics
from pliant.sim.approaches import APPROACHES
from pliant.sim.grasp import GraspParams
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.mechanisms import Mechanism, Prismatic, describe_mechanism
from pliant.sim.mechanisms import goal as mechanism_goal
from pliant.sim.robot import (
    GRASP_SITE,
    JOINTS,
    MANIPULATOR_JOINTS,
    N_BASE,
    SELF_COLLISION_PAIRS,
    robot_model,
)
from pliant.sim.stance import Placement
from pliant.sim.world import ENCODER_GEAR_RATIO, Obstacle, World

OUTCOMES = (
    "opened",
    "timeout",
    "force_limit",
    "grasp_lost",
    "joint_limit",
    "collision",
    "self_collision",
    "stalled",
    "unstable",
)
"""Every outcome a trial can have; only ``opened`` is a success."""

JOINT_LIMIT_TOLERANCE_RAD = 0.01  # a measured arm joint beyond its range by more is a failure
UNSTABLE_SPEED = 20.0  # any joint faster than this [m/s, rad/s] means the simulation blew up

V_D_RANGE_M_S = (0.001, 0.2)  # attractor speeds v_d a trial accepts [m/s]
WINDOW_RANGE_S = (0.05, 5.0)  # SMA windows T_MA a trial accepts [s]
TIME_LIMIT_MAX_S = 3600.0  # the longest simulated time a trial accepts [s]
ENCODER_GEAR_RANGE = (1.0, 1e4)  # encoder gear ratios a trial accepts


def initial_direction(tangent: np.ndarray, error_rad: float, roll_rad: float) -> np.ndarray:
    """d0 at ``error_rad`` from the true initial tangent, tilted towards ``roll_rad``.

    ``roll_rad = 0`` tilts downward (the paper's d0 = (0, sin(−π/4), sin(−π/4)) for a
    horizontal opening direction: 45° down); other rolls turn the tilt about the tangent.
    """
    t = tangent / np.linalg.norm(tangent)
    down = np.array([0.0, 0.0, -1.0]) - t * (-t[2])
    if np.linalg.norm(down) < 1e-6:  # a vertical tangent: tilt towards world x instead
        down = np.array([1.0, 0.0, 0.0]) - t * t[0]
    down /= np.linalg.norm(down)
    side = np.cross(t, down)
    tilt = math.cos(roll_rad) * down + math.sin(roll_rad) * side
    return math.cos(error_rad) * t + math.sin(error_rad) * tilt


@dataclass(frozen=True, eq=False)
class TrialSpec:
    """Everything that defines one trial.

    Attributes:
        mechanism: the device to open.
        placement: the robot's offset from the nominal stance.
        v_d_m_s: attractor speed v_d [m/s], in [0.001, 0.2].
        window_s: SMA window T_MA [s], in [0.05, 5].
        d0_error_rad: angle between d0 and the true initial opening direction [rad], [0, π/2).
        d0_roll_rad: direction of that error about the tangent (0 = downward) [rad].
        d0: an explicit initial direction (3,), world, non-zero (normalised); None: the
            error and roll above.
        method: a name in :data:`pliant.experiments.methods.METHODS` (default "gated", ours).
        project: eq. (3) on or off; None takes the method's own setting.
        seed: sensor noise seed, an integer >= 0.
        goal: opening that counts as opened [m or rad], up to the end stop; None = the
            mechanism's own (:func:`pliant.sim.mechanisms.goal`: 90 % of a drawer's travel,
            80° for a door, unless its spec says otherwise).
        time_limit_s: simulated time allowed [s]; None = 2 × path / v_d + 20 s.
        fixed_base: the arm alone does the work and the base stays put (Fig. 5).
        encoder_gear_ratio: motor turns per joint turn behind the arm's 4096-count encoders
            (1 = joint-side encoders); see :data:`pliant.sim.world.ENCODER_GEAR_RATIO`.
        approach: how the hand comes to the handle, one of
            :data:`pliant.sim.approaches.APPROACHES` or ``auto`` (the first with a valid start).
        then_close: once opened, close the mechanism again with the same method reversed
            (:mod:`pliant.experiments.closing`; the closing gets ``time_limit_s`` of its own);
            the result's ``closing`` records it.
        translation: the gains of eq. (1) (eq. 3 stays ``project``'s);
            None: :func:`pliant.control.defaults.translation`. For gain studies
            (:mod:`pliant.experiments.gains`).
        rotation: the force-follow of eq. (4); None: :func:`pliant.control.defaults.rotation`.
        grasp: the simulated grasp's spring (:class:`pliant.sim.grasp.GraspParams`); None: its
            defaults.
    """

    mechanism: Mechanism
    placement: Placement = field(default_factory=Placement)
    v_d_m_s: float = defaults.V_D_M_S
    window_s: float = defaults.T_MA_S
    d0_error_rad: float = math.pi / 4
    d0_roll_rad: float = 0.0
    d0: ArrayLike | None = None
    method: str = "gated"
    project: bool | None = None
    seed: int = 0
    goal: float | None = None
    time_limit_s: float | None = None
    fixed_base: bool = False
    encoder_gear_ratio: float = ENCODER_GEAR_RATIO
    approach: str = "auto"
    then_close: bool = False
    translation: TranslationalAdmittanceParams | None = None
    rotation: RotationalFollowerParams | None = None
    grasp: GraspParams | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "v_d_m_s", checks.real("v_d_m_s", self.v_d_m_s, *V_D_RANGE_M_S))
        set_(self, "window_s", checks.real("window_s", self.window_s, *WINDOW_RANGE_S))
        error = checks.real("d0_error_rad", self.d0_error_rad, 0.0, math.pi / 2)
        if error == math.pi / 2:  # d0 would be across the path, in neither hemisphere
            raise ParameterError(f"d0_error_rad must be in [0, π/2), got {self.d0_error_rad!r}")
        set_(self, "d0_error_rad", error)
        set_(self, "d0_roll_rad", checks.real("d0_roll_rad", self.d0_roll_rad))
        if self.d0 is not None:
            if np.ndim(self.d0) != 1:
                raise ParameterError(f"d0 must be a vector of 3 numbers, got {self.d0!r}")
            set_(self, "d0", checks.unit_vector("d0", self.d0))
        if self.approach not in (*APPROACHES, "auto"):
            raise ParameterError(
                f"approach must be one of {', '.join(APPROACHES)} or auto, got {self.approach!r}"
            )
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")
        chosen = method(self.method)
        if self.project is None:
            set_(self, "project", chosen.project)
        for name in ("project", "fixed_base", "then_close"):
            checks.flag(name, getattr(self, name))
        for name, kind in (
            ("translation", TranslationalAdmittanceParams),
            ("rotation", RotationalFollowerParams),
            ("grasp", GraspParams),
        ):
            value = getattr(self, name)
            if value is not None and not isinstance(value, kind):
                raise ParameterError(f"{name} must be {kind.__name__} or None, got {value!r}")
        prismatic = isinstance(self.mechanism, Prismatic)
        end = self.mechanism.travel_m if prismatic else self.mechanism.opening_range_rad
        goal = mechanism_goal(self.mechanism) if self.goal is None else self.goal
        set_(self, "goal", checks.positive("goal", goal, end))
        if self.time_limit_s is None:
            path = goal if prismatic else goal * self.mechanism.path_radius_m
            set_(self, "time_limit_s", 2.0 * path / self.v_d_m_s + 20.0)
        limit = checks.positive("time_limit_s", self.time_limit_s, TIME_LIMIT_MAX_S)
        set_(self, "time_limit_s", limit)
        gear = checks.real("encoder_gear_ratio", self.encoder_gear_ratio, *ENCODER_GEAR_RANGE)
        set_(self, "encoder_gear_ratio", gear)

    def describe(self) -> dict[str, Any]:
        """The spec as JSON-ready values, the mechanism with every field (what identifies the
        trial in a journal: :func:`pliant.sim.mechanisms.describe_mechanism`); ``then_close``
        only when true, the gains and the grasp only when set."""
        gains = {
            name: value
            for name, value in (
                ("translation", _translation_gains(self.translation)),
                ("rotation", _rotation_gains(self.rotation)),
                ("grasp", None if self.grasp is None else asdict(self.grasp)),
            )
            if value is not None
        }
        return {
            "mechanism": describe_mechanism(self.mechanism),
            "placement": asdict(self.placement),
            "v_d_m_s": self.v_d_m_s,
            "window_s": self.window_s,
            "d0_error_deg": math.degrees(self.d0_error_rad),
            "d0_roll_deg": math.degrees(self.d0_roll_rad),
            "d0": None if self.d0 is None else self.d0.tolist(),
            "method": self.method,
            "project": self.project,
            "seed": self.seed,
            "goal": self.goal,
            "time_limit_s": self.time_limit_s,
            "fixed_base": self.fixed_base,
            "encoder_gear_ratio": self.encoder_gear_ratio,
            "approach": self.approach,
            # only when set: a trial without closing keeps the identity it had in journals
            # written before closing existed
            **({"then_close": True} if self.then_close else {}),
            **gains,
        }


def _translation_gains(params: TranslationalAdmittanceParams | None) -> dict[str, Any] | None:
    """The set fields of eq. (1)'s gains as JSON-ready values (None for None)."""
    if params is None:
        return None
    return {
        "mass_kg": params.mass_kg.tolist(),
        "damping_n_s_m": params.damping_n_s_m.tolist(),
        "stiffness_n_m": params.stiffness_n_m.tolist(),
    }


def _rotation_gains(params: RotationalFollowerParams | None) -> dict[str, Any] | None:
    """The set fields of eq. (4)'s gains as JSON-ready values (None for None)."""
    if params is None:
        return None
    return {
        "inertia_kg_m2": params.inertia_kg_m2.tolist(),
        "damping_nm_s_rad": params.damping_nm_s_rad.tolist(),
    }


@dataclass
class TrialResult:
    """Outcome, metrics (from ground truth) and the time series of one trial, what the
    articulation identifier made of the mechanism (:meth:`pliant.experiments.identification.
    IdentificationRecorder.report`; None in results made without one) and, with
    ``TrialSpec.then_close``, the closing's record (:func:`pliant.experiments.closing.
    close_trial`; None without closing or when the opening failed)."""

    outcome: str
    reason: str
    opening: float  # final opening [m or rad]
    goal: float
    time_to_open_s: float | None
    sim_time_s: float
    wall_time_s: float
    metrics: dict[str, float | None]
    series: dict[str, np.ndarray] = field(repr=False)
    identified: dict[str, Any] | None = None
    closing: dict[str, Any] | None = None

    @property
    def success(self) -> bool:
        """Whether the mechanism was opened."""
        return self.outcome == "opened"

    def summary(self) -> dict[str, Any]:
        """Everything but the time series, JSON-ready."""
        return {
            "outcome": self.outcome,
            "reason": self.reason,
            "opening": self.opening,
            "goal": self.goal,
            "time_to_open_s": self.time_to_open_s,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "metrics": self.metrics,
            "identified": self.identified,
            "closing": self.closing,
        }

    def save_series(self, path: str | os.PathLike[str]) -> Path:
        """Write the time series as a compressed npz, atomically.

        Through a temporary file of this call in the same folder, renamed into place
        (:func:`pliant.files.atomic`); the temporary file is removed if the write fails.
        """
        with files.atomic(path, ".tmp.npz") as partial:
            np.savez_compressed(partial, **self.series)
        return Path(path)


def build_world(spec: TrialSpec, obstacles: Sequence[Obstacle] = ()) -> World:
    """The world of ``spec``, with ``obstacles`` besides the mechanism (raises PlacementError
    if the arm cannot reach the handle)."""
    return World(
        spec.mechanism,
        spec.placement,
        seed=spec.seed,
        encoder_gear_ratio=spec.encoder_gear_ratio,
        approach=spec.approach,
        obstacles=obstacles,
        grasp=spec.grasp,
    )


def _supervisor_outcome(status: Status) -> str:
    return {
        Status.FORCE_LIMIT: "force_limit",
        Status.TORQUE_LIMIT: "force_limit",
        Status.STALLED: "stalled",
        Status.INVALID_INPUT: "unstable",
        Status.STALE_INPUT: "unstable",
        Status.INVALID_OUTPUT: "unstable",
        Status.GOAL_REACHED: "opened",
    }[status]


class TrialController(NamedTuple):
    """The controller of a trial and what the loop needs beside it."""

    controller: WholeBodyController  # reset on the world's first measurement
    robot: MujocoKinematics  # the robot's own model: gravity feed-forward at the measured q
    first: int  # the controller's q is the measured q[first:] (N_BASE with a fixed base)


def trial_controller(spec: TrialSpec, world: World) -> TrialController:
    """The controller of ``spec`` on ``world``: the method's direction source from d0, the one
    parameter set (:func:`pliant.experiments.params.controller_params`), reset (and tared) on
    the world's first measurement."""
    t0 = world.truth().mechanism.t_world_handle
    d0 = initial_direction(t0, spec.d0_error_rad, spec.d0_roll_rad) if spec.d0 is None else spec.d0
    params = controller_params(
        world.model,
        spec.v_d_m_s,
        method(spec.method).direction(spec.v_d_m_s, spec.window_s, d0),
        project=bool(spec.project),
        fixed_base=spec.fixed_base,
        q_comfort_arm=world.q_start[N_BASE:],
        translation=spec.translation,
        rotation=spec.rotation,
    )
    first = N_BASE if spec.fixed_base else 0
    # The controller knows the robot, not the world: kinematics of the robot model alone. The
    # gravity feed-forward comes from the same model at the measured q; with the whole body
    # that is the controller's own kinematics, whose evaluation at q then serves the tick too.
    robot = MujocoKinematics(robot_model(), GRASP_SITE, JOINTS, SELF_COLLISION_PAIRS)
    kinematics = (
        MujocoKinematics(robot_model(), GRASP_SITE, MANIPULATOR_JOINTS, SELF_COLLISION_PAIRS)
        if spec.fixed_base
        else robot
    )
    controller = WholeBodyController(params, kinematics)
    m = world.measure()
    controller.reset(m.q[first:], m.wrench_sensor)
    return TrialController(controller, robot, first)


def run_trial(
    spec: TrialSpec,
    world: World | None = None,
    on_tick: Callable[[int, World], None] | None = None,
) -> TrialResult:
    """Run one trial to its outcome.

    Args:
        spec: the trial.
        world: a world built for ``spec`` (e.g. to record a video through its model); built
            here when None.
        on_tick: called as ``on_tick(tick, world)`` after every control period's
            :meth:`World.step` (e.g. to capture video frames); it must not change the world.
    """
    started = time.perf_counter()
    if world is None:
        world = build_world(spec)
    trial = trial_controller(spec, world)
    controller, robot, first = trial
    base_command = np.zeros(N_BASE)
    recorder = Recorder(world)
    identification = IdentificationRecorder(identifier_params(world.grasp), world)
    kinematics = controller.kinematics  # its last evaluation is the tick's: the hand at q
    dt = world.control_dt_s
    lower = (world.robot.q_lower[N_BASE:] - JOINT_LIMIT_TOLERANCE_RAD).tolist()
    upper = (world.robot.q_upper[N_BASE:] + JOINT_LIMIT_TOLERANCE_RAD).tolist()
    qvel = world.data.qvel  # live views of the exact state, for the checks
    q_arm = world.robot_qpos[N_BASE:]
    goal = spec.goal
    outcome, reason, time_to_open = "timeout", f"{spec.time_limit_s:.1f} s elapsed", None
    direction = None  # the last direction estimate
    tick = 0
    for tick in range(round(spec.time_limit_s / dt)):
        m = world.measure()
        q = m.q[first:]
        tau_ff = robot.gravity_torque(m.q)[N_BASE:]
        out = controller.step(
            dt,
            q,
            m.qdot[first:],
            m.wrench_sensor,
            tau_ff,
            base_proximity=m.base_proximity,
            arm_proximity=m.arm_proximity,
        )
        world.step(out.tau_arm, base_command if spec.fixed_base else out.qdot_base)
        recorder.tick(tick, out)
        if out.operator is not None:  # a valid tick: the identifier sees what the operator saw
            direction = out.operator.direction
            p_hand = kinematics.evaluate(q).p_world_hand
            identification.tick(dt, p_hand, out.operator.wrench[:3], world.time_s, recorder.opening)
        if on_tick is not None:
            on_tick(tick, world)
        fault = world_fault(world, qvel, q_arm, lower, upper)
        if fault is not None:
            outcome, reason = fault
            break
        if recorder.opening >= goal:
            outcome, reason = "opened", f"opening {recorder.opening:.3f} reached"
            time_to_open = world.time_s
            break
        status = out.supervisor.status
        if status is not Status.RUNNING:
            outcome, reason = _supervisor_outcome(status), out.supervisor.reason
            break
    opening = recorder.opening  # the opening's figures, before any closing
    metrics = trial_metrics(recorder.series(), recorder, world)
    closing = None
    if spec.then_close and outcome == "opened" and direction is not None:
        closing = close_trial(
            spec,
            trial,
            world,
            recorder,
            direction,
            tick + 1,
            lambda: world_fault(world, qvel, q_arm, lower, upper),
            _supervisor_outcome,
            on_tick,
        )
    series = recorder.series()
    return TrialResult(
        outcome=outcome,
        reason=reason,
        opening=opening,
        goal=float(spec.goal),
        time_to_open_s=time_to_open,
        sim_time_s=world.time_s,
        wall_time_s=time.perf_counter() - started,
        metrics=metrics,
        series=series,
        identified=identification.report(),
        closing=closing,
    )


def world_fault(
    world: World, qvel: np.ndarray, q_arm: np.ndarray, lower: list[float], upper: list[float]
) -> tuple[str, str] | None:
    """The failed outcome and its reason when the world shows a fault after a step (a
    runaway, a lost grasp, a contact, an arm joint beyond ``lower``/``upper`` [rad]), else
    None; ``qvel`` and ``q_arm`` are live views of the world's state."""
    if runaway(qvel.tolist()):
        return "unstable", "simulation diverged (non-finite or runaway velocity)"
    if not world.grasp_held:
        return "grasp_lost", "the grasp force exceeded its release threshold"
    collisions = world.collisions()
    if collisions:
        own = world.collisions(itself=True)
        reason = ("robot touches itself: " if own else "robot touches ") + ", ".join(
            f"{a}/{b}" for a, b in (own or collisions)[:3]
        )
        return ("self_collision" if own else "collision"), reason
    if _outside(q_arm.tolist(), lower, upper):
        return "joint_limit", "an arm joint left its range"
    return None


def runaway(speeds: list[float]) -> bool:
    """Whether any joint speed is non-finite or reaches :data:`UNSTABLE_SPEED` (Python floats:
    cheaper than numpy calls for 11 values, every tick; a plain loop is cheaper than any())."""
    for speed in speeds:  # noqa: SIM110
        if not abs(speed) < UNSTABLE_SPEED:  # False for NaN too
            return True
    return False


def _outside(values: list[float], lower: list[float], upper: list[float]) -> bool:
    """Whether any value is below its lower or above its upper bound (Python floats: cheaper
    than four numpy calls for 7 joints, every tick)."""
    for value, low, high in zip(values, lower, upper, strict=True):
        if value < low or value > high:
            return True
    return False
