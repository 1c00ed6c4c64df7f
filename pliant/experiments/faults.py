"""Fault injection (issue 14): what the robot does when a sensor, its control loop or the world
fails in the middle of an opening, measured in the simulated world.

Each fault of :data:`FAULTS` strikes one closed-loop trial (by default the paper's drawer, the
set-up of :func:`fault_spec`) once, when its trigger fires on ground truth: ``start`` (0.5 s
in, the latch being loaded), ``loaded`` (the true grasp force past :data:`LOADED_N` while the
latch holds), ``moving`` (the mechanism at 30 % of its goal) or ``half`` (at 50 %). The run goes
on for :data:`HOLD_S` after the controller stops or the grasp is lost, so what the robot does
*after* the fault is measured too, and ends there, at the goal, at a collision or at the time
limit. Every tick's commands are checked finite.

The verdict is ``collision`` if the robot touched anything, else the controller's status if it
stopped (``invalid_input``, ``stale_input``, ``force_limit``...), else ``opened``,
``grasp_lost`` (the controller ran on without the handle) or ``timeout``. A fault **passes**
when its verdict is the one documented for it (``expected``), the true grasp force (ground
truth, never seen by the controller) stayed under the supervisor's force limit over the whole
run (the limit applies to the conditioned force, which reads its deadband, 0.5 N, under the true
one; 1 % more is allowed for the noise, the filter's lag and the tool's inertia), no command was
ever non-finite and, for a fault of the robot's own sensors or loop, the grasp was kept.

``pliant faults`` runs them and prints the table of ``docs/faults.md``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pliant.control.supervisor import Status
from pliant.errors import ParameterError
from pliant.experiments.trial import TrialSpec, build_world, runaway, trial_controller
from pliant.sim.mechanisms import PRESETS
from pliant.sim.mechanisms import goal as mechanism_goal
from pliant.sim.robot import N_ARM, N_BASE
from pliant.sim.stance import Placement
from pliant.sim.world import Measurement, Obstacle, World

HOLD_S = 2.0
"""How long a run goes on after the controller stops or the grasp is lost [s]."""
LOADED_N = 12.0
"""True grasp force at which a ``loaded`` fault strikes [N] (the latches hold 15–20 N)."""
START_S = 0.5
"""When a ``start`` fault strikes [s]."""
TRIGGERS = ("start", "loaded", "moving", "half")
KINDS = ("sensor", "loop", "world")  # the grasp must be kept through a sensor or loop fault
WORLD_ACTIONS = ("lock", "release", "weaken")  # what a WorldEvent does


@dataclass(frozen=True)
class Fault:
    """One fault: what it is, when it strikes and what the run must end in.

    The base class injects nothing: subclasses change the readings (:meth:`reading`), skip
    control ticks (:attr:`pause_ticks`), act on the world (:meth:`begin`) or add obstacles.

    Attributes:
        name: short name (the table's first column).
        description: what happens, in a few words.
        kind: ``sensor`` (the F/T sensor or the encoders), ``loop`` (the control loop's
            timing) or ``world`` (the grasp, the mechanism, the surroundings).
        trigger: one of :data:`TRIGGERS`.
        expected: the verdict the run must end in (module docstring), or several joined by
            " or " where it depends on the device.
    """

    name: str
    description: str
    kind: str
    trigger: str
    expected: str

    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ParameterError(f"kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.trigger not in TRIGGERS:
            raise ParameterError(
                f"trigger must be one of {', '.join(TRIGGERS)}, got {self.trigger!r}"
            )

    @property
    def pause_ticks(self) -> int:
        """Control ticks the loop misses when the fault strikes (none by default)."""
        return 0

    def begin(self, world: World) -> None:
        """Act on the world when the fault strikes (nothing by default)."""

    def reading(
        self, k: int, m: Measurement, before: Measurement, dt: float
    ) -> tuple[Measurement, float]:
        """The measurement the controller gets ``k`` ticks after the fault struck, and the
        input age it is told [s] (``before``: the last measurement before the fault)."""
        return m, 0.0


@dataclass(frozen=True)
class WrenchOffset(Fault):
    """``offset`` (6,) [N, N·m] added to the raw F/T reading for ``ticks`` samples (None: for
    good): a spike, or a step in the sensor's bias."""

    offset: tuple[float, ...] = (0.0,) * 6
    ticks: int | None = 1

    def reading(self, k, m, before, dt):
        if self.ticks is not None and k >= self.ticks:
            return m, 0.0
        return m._replace(wrench_sensor=m.wrench_sensor + np.array(self.offset)), 0.0


@dataclass(frozen=True)
class WrenchNaN(Fault):
    """The F/T reading is NaN on every axis for ``ticks`` samples (a corrupted packet)."""

    ticks: int = 5

    def reading(self, k, m, before, dt):
        if k >= self.ticks:
            return m, 0.0
        return m._replace(wrench_sensor=np.full(6, math.nan)), 0.0


@dataclass(frozen=True)
class WrenchHeld(Fault):
    """The F/T stream drops out for ``ticks`` samples (None: for good): the driver repeats
    the last reading, and reports its age if ``report_age``."""

    ticks: int | None = 3
    report_age: bool = True

    def reading(self, k, m, before, dt):
        if self.ticks is not None and k >= self.ticks:
            return m, 0.0
        age = (k + 1) * dt if self.report_age else 0.0
        return m._replace(wrench_sensor=before.wrench_sensor.copy()), age


@dataclass(frozen=True)
class EncoderGlitch(Fault):
    """One sample of joint ``joint`` (index in q) reads ``offset`` off, the finite-difference
    velocity jumping with it (+offset/dt, then −offset/dt on the next sample)."""

    joint: int = 6
    offset: float = 0.2

    def reading(self, k, m, before, dt):
        if k > 1:
            return m, 0.0
        q, qdot = m.q.copy(), m.qdot.copy()
        if k == 0:
            q[self.joint] += self.offset
        qdot[self.joint] += self.offset / dt if k == 0 else -self.offset / dt
        return m._replace(q=q, qdot=qdot), 0.0


@dataclass(frozen=True)
class LoopPause(Fault):
    """The control loop misses ``pause`` ticks (the drives hold the last commands), then
    ticks with the whole gap as its dt."""

    pause: int = 99

    @property
    def pause_ticks(self) -> int:
        return self.pause


@dataclass(frozen=True)
class WorldEvent(Fault):
    """Something happens to the world: the grip weakens to ``release_force_n`` (``weaken``),
    the handle comes off (``release``) or the mechanism jams (``lock``)."""

    action: str = "lock"
    release_force_n: float = 12.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.action not in WORLD_ACTIONS:
            raise ParameterError(
                f"action must be one of {', '.join(WORLD_ACTIONS)}, got {self.action!r}"
            )

    def begin(self, world):
        if self.action == "lock":
            world.lock_mechanism()
        elif self.action == "release":
            world.release_grasp()
        else:
            world.weaken_grasp(self.release_force_n)


# A wall across the room behind the robot, which backs up as it pulls a drawer (0.35 m) or
# follows a door (the presets' fronts are at x = 0.80 m, the robot stands at x ≈ 0.27 m).
WALL = Obstacle(center_m=(-0.30, 0.0, 0.40), half_size_m=(0.05, 1.50, 0.40))

FAULTS: dict[str, Fault] = {
    fault.name: fault
    for fault in (
        WrenchOffset("spike 1e3 N", "one F/T sample +1e3 N", "sensor", "moving",
                     "invalid_input", offset=(1e3, 0, 0, 0, 0, 0)),
        WrenchOffset("spike 1e5 N", "one F/T sample +1e5 N (issue 14)", "sensor", "moving",
                     "invalid_input", offset=(1e5, 0, 0, 0, 0, 0)),
        WrenchOffset("spike 1e9 N", "one F/T sample −1e9 N", "sensor", "moving",
                     "invalid_input", offset=(0, 0, -1e9, 0, 0, 0)),
        WrenchOffset("spike 100 N", "one F/T sample +100 N: in range, too sudden", "sensor",
                     "moving", "invalid_input", offset=(0, 100, 0, 0, 0, 0)),
        WrenchOffset("moment spike", "one F/T sample +1e4 N·m", "sensor", "moving",
                     "invalid_input", offset=(0, 0, 0, 0, 1e4, 0)),
        WrenchNaN("NaN burst", "5 F/T samples NaN", "sensor", "moving", "invalid_input"),
        WrenchHeld("dropout 3 ms", "3 F/T samples repeated, age reported", "sensor",
                   "moving", "opened", ticks=3),
        WrenchHeld("dropout 50 ms", "50 F/T samples repeated, age reported", "sensor",
                   "moving", "stale_input", ticks=50),
        WrenchHeld("frozen stream", "F/T repeated for good, age not reported", "sensor",
                   "moving", "invalid_input", ticks=None, report_age=False),
        WrenchOffset("bias step 60 N", "F/T bias +60 N for good", "sensor", "moving",
                     "invalid_input", offset=(60, 0, 0, 0, 0, 0), ticks=None),
        WrenchOffset("bias step 20 N", "F/T bias +20 N for good: within the jump limit",
                     "sensor", "moving", "opened", offset=(0, 0, 20, 0, 0, 0), ticks=None),
        EncoderGlitch("encoder glitch", "elbow reads 0.2 rad off for one sample", "sensor",
                      "moving", "invalid_input"),
        LoopPause("hiccup 100 ms", "no tick for 100 ms, then dt = 0.1 s", "loop", "moving",
                  "invalid_input", pause=99),
        LoopPause("hiccup 5 ms", "no tick for 5 ms, then dt = 6 ms", "loop", "moving",
                  "opened", pause=5),
        WorldEvent("grasp slips", "the grip weakens to 12 N: it slips off the loaded latch",
                   "world", "start", "grasp_lost", action="weaken"),
        WorldEvent("handle off under load", "the handle comes off at 12 N", "world", "loaded",
                   "grasp_lost", action="release"),
        WorldEvent("handle off in motion", "the handle comes off in motion", "world", "moving",
                   "grasp_lost", action="release"),
        WorldEvent("locks half-way", "the mechanism jams at half its goal", "world", "half",
                   "force_limit", action="lock"),
        Fault("wall behind", "a wall across the room 1.05 m from the device's front, behind "
              "the robot", "world", "start", "opened or timeout", obstacles=(WALL,)),
    )
}  # fmt: skip
"""The fault suite, by name."""

SMOKE = ("spike 1e5 N", "NaN burst", "encoder glitch", "hiccup 100 ms", "locks half-way")
"""The faults the CI test runs (``tests/experiments/test_faults.py``)."""


def fault_spec(preset: str = "drawer", seed: int = 1) -> TrialSpec:
    """The trial a fault strikes: a preset at the nominal stance with the paper's d0 45° off,
    v_d = 0.03 m/s and T_MA = 0.5 s (the set-up of the issue's report)."""
    if preset not in PRESETS:
        raise ParameterError(f"preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    return TrialSpec(PRESETS[preset](), Placement(), v_d_m_s=0.03, window_s=0.5, seed=seed)


class FaultResult(NamedTuple):
    """What one fault did (forces and motions are ground truth)."""

    name: str
    kind: str
    trigger: str
    expected: str
    verdict: str  # the controller's stop, else opened or running; collision
    reason: str  # the controller's reason for its stop ("" if none)
    passed: bool
    struck_s: float | None  # when the fault struck [s] (None: its trigger never fired)
    stop_after_ms: float | None  # from the fault to the controller's stop [ms]
    peak_force_n: float  # the largest true grasp force of the run [N]
    peak_after_n: float  # ... from the fault on [N]
    force_limit_n: float  # the supervisor's [N]
    grasp_kept: bool
    non_finite_commands: int  # ticks with a NaN or inf in any command
    moved_after_mm: float | None  # how far the hand went after the stop or the grasp loss [mm]
    opening: float  # the mechanism's final opening, a fraction of its goal
    sim_s: float
    wall_s: float


def _struck(trigger: str, world: World, goal: float, opening: float, force: float) -> bool:
    if trigger == "start":
        return world.time_s >= START_S
    if trigger == "loaded":
        return force >= LOADED_N
    return opening >= (0.3 if trigger == "moving" else 0.5) * goal


def run_fault(fault: Fault, spec: TrialSpec | None = None) -> FaultResult:
    """Run one fault on ``spec`` (:func:`fault_spec` when None); module docstring."""
    started = time.perf_counter()
    spec = fault_spec() if spec is None else spec
    world = build_world(spec, fault.obstacles)
    controller, robot, first = trial_controller(spec, world)
    dt = world.control_dt_s
    limit = controller.params.supervisor.force_limit_n
    goal = mechanism_goal(spec.mechanism) if spec.goal is None else spec.goal
    qadr = int(world.model.joint(world.names.joint).qposadr[0])
    commands = (np.zeros(N_ARM), np.zeros(N_BASE))  # the last commands sent
    peak = peak_after = opening = 0.0
    struck = stop = end = None  # ticks
    hand_at_event = None  # where the hand was when the controller stopped or the grasp went
    moved = 0.0
    non_finite = 0
    verdict = None
    before: Measurement | None = None  # the last measurement before the fault
    state = controller.supervisor.state
    # The limit applies to the conditioned force: its deadband under the true one, and 1 % for
    # what else it cannot see (noise, the filter's lag, the tool's inertia).
    bound = limit + controller.params.operator.conditioning.force_deadband_n + 0.01 * limit
    for tick in range(round(spec.time_limit_s / dt)):
        if end is not None and tick >= end:
            break
        m, age, step_dt = world.measure(), 0.0, dt
        if struck is None and _struck(fault.trigger, world, goal, opening, peak):
            struck = tick
            fault.begin(world)
        if struck is not None:
            if tick == struck:
                for _ in range(fault.pause_ticks):  # the drives hold the last commands
                    world.step(*commands)
                    peak_after = max(peak_after, float(np.linalg.norm(world.grasp_wrench[:3])))
                    m = world.measure()
                peak = max(peak, peak_after)
                step_dt = (fault.pause_ticks + 1) * dt
            m, age = fault.reading(tick - struck, m, before, dt)
        else:
            before = m
        out = controller.step(
            step_dt,
            m.q[first:],
            m.qdot[first:],
            m.wrench_sensor,
            robot.gravity_torque(m.q)[N_BASE:],
            age,
            m.base_proximity,
            m.arm_proximity,
        )
        sent = (out.tau_arm, np.zeros(N_BASE) if spec.fixed_base else out.qdot_base)
        if not all(np.isfinite(c).all() for c in (*sent, out.qdot_d)):
            non_finite += 1
        else:
            commands = sent
        world.step(*commands)
        force = float(np.linalg.norm(world.grasp_wrench[:3]))
        peak = max(peak, force)
        if struck is not None:
            peak_after = max(peak_after, force)
        opening = float(world.data.qpos[qadr])
        state = out.supervisor
        if stop is None and state.status is not Status.RUNNING:
            stop = tick
        hand = world.sensor_pose()[0]
        if hand_at_event is None and (stop is not None or not world.grasp_held):
            hand_at_event = hand
            end = tick + round(HOLD_S / dt)
        if hand_at_event is not None:
            moved = max(moved, float(np.linalg.norm(hand - hand_at_event)))
        if world.collisions():
            verdict = "collision"
            break
        if runaway(world.data.qvel.tolist()):
            verdict = "unstable"
            break
        if stop is None and opening >= goal:
            verdict = "opened"
            break
    if verdict is None:
        if state.status is not Status.RUNNING:
            verdict = state.status.value
        else:
            verdict = "timeout" if world.grasp_held else "grasp_lost"
    grasp_kept = world.grasp_held
    passed = (
        verdict in fault.expected.split(" or ")
        and peak <= bound
        and non_finite == 0
        and (grasp_kept or fault.kind == "world")
    )
    return FaultResult(
        name=fault.name,
        kind=fault.kind,
        trigger=fault.trigger,
        expected=fault.expected,
        verdict=verdict,
        reason=state.reason,
        passed=passed,
        struck_s=None if struck is None else struck * dt,
        stop_after_ms=None if stop is None or struck is None else (stop - struck) * dt * 1e3,
        peak_force_n=peak,
        peak_after_n=peak_after,
        force_limit_n=limit,
        grasp_kept=grasp_kept,
        non_finite_commands=non_finite,
        moved_after_mm=None if hand_at_event is None else moved * 1e3,
        opening=opening / goal,
        sim_s=world.time_s,
        wall_s=time.perf_counter() - started,
    )


def fault_table(results: list[FaultResult]) -> str:
    """The results as the markdown table of ``docs/faults.md``."""
    lines = [
        "| fault | kind | strikes | expected | verdict | stop after [ms] | peak true force, "
        "run / after the fault [N] | grasp kept | hand moved after the stop or loss [mm] "
        "| non-finite commands | opening | pass |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        stop = "–" if r.stop_after_ms is None else f"{r.stop_after_ms:.0f}"
        moved = "–" if r.moved_after_mm is None else f"{r.moved_after_mm:.1f}"
        lines.append(
            f"| {r.name} | {r.kind} | {r.trigger} | {r.expected} | {r.verdict} | {stop} "
            f"| {r.peak_force_n:.1f} / {r.peak_after_n:.1f} | {'yes' if r.grasp_kept else 'no'} "
            f"| {moved} | {r.non_finite_commands} | {100 * r.opening:.0f} % "
            f"| {'yes' if r.passed else '**no**'} |"
        )
    return "\n".join(lines)
