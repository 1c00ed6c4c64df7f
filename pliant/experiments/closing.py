"""Closing after opening: a trial's second operation, the same method reversed.

Once a trial has opened its mechanism, :func:`close_trial` halts the attractor for
:data:`SETTLE_S`, then reverses the controller (:meth:`pliant.control.controller.
WholeBodyController.reverse`: ``d0`` = minus the last estimated direction, the speed along
``d`` capped at :data:`CLOSING_SPEED_FACTOR` × v_d, the end stop detected from the force
rising while the hand stops) and runs until the controller stops. The controller knows
nothing of where closed is; ground truth judges the result only: ``closed`` when the mechanism
ends within :data:`CLOSED_TOLERANCE_M` or :data:`CLOSED_TOLERANCE_RAD` of closed, the
handle's speed when it first came that close (``impact_speed_m_s``), the true grasp force's
peak.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from pliant.control.closing import ClosingParams
from pliant.control.supervisor import Status
from pliant.experiments.recording import Recorder
from pliant.sim.mechanisms import Mechanism, Prismatic
from pliant.sim.robot import N_BASE
from pliant.sim.world import World

if TYPE_CHECKING:  # trial.py imports this module
    from pliant.experiments.trial import TrialController, TrialSpec

SETTLE_S = 0.5  # the attractor halted at the goal this long before the reversal [s]
CLOSING_SPEED_FACTOR = 1.5  # the closing's speed cap along d, in units of v_d
CLOSED_TOLERANCE_M = 0.005  # a slide within this of closed counts as closed [m]
CLOSED_TOLERANCE_RAD = math.radians(1.0)  # a hinge within this of closed counts as closed

CLOSING_OUTCOMES = (
    "closed",
    "stopped_open",
    "timeout",
    "force_limit",
    "grasp_lost",
    "joint_limit",
    "collision",
    "self_collision",
    "stalled",
    "unstable",
)
"""Every outcome of a closing; only ``closed`` is a success (``stopped_open``: the controller
found an end stop short of closed)."""


def closed_tolerance(mechanism: Mechanism) -> float:
    """The opening within which ``mechanism`` counts as closed [m or rad]."""
    return CLOSED_TOLERANCE_M if isinstance(mechanism, Prismatic) else CLOSED_TOLERANCE_RAD


def close_trial(
    spec: TrialSpec,
    trial: TrialController,
    world: World,
    recorder: Recorder,
    direction: np.ndarray,
    first_tick: int,
    check: Callable[[], tuple[str, str] | None],
    outcome_of: Callable[[Status], str],
    on_tick: Callable[[int, World], None] | None = None,
) -> dict[str, Any]:
    """Close the mechanism a trial has just opened; the closing's record (JSON-ready).

    Args:
        spec: the trial.
        trial: its controller and what the loop needs beside it, mid-run.
        world: its world, the mechanism open.
        recorder: the trial's recorder (it goes on recording the closing).
        direction: the last direction estimate of the opening (3,), unit, world.
        first_tick: the index of the closing's first control tick in the trial.
        check: the trial's fault check after a step (an outcome and a reason, or None).
        outcome_of: the trial outcome of a supervisor stop.
        on_tick: as :func:`pliant.experiments.trial.run_trial`'s.

    Returns:
        ``closed``, ``outcome``, ``reason``, ``opening`` and ``opening_start`` (m or rad),
        ``tolerance``, ``peak_force_n``, ``impact_speed_m_s`` (None if never within the
        tolerance), ``time_to_close_s`` (from the reversal to within the tolerance, None if
        never), ``duration_s`` (from the reversal to the end), ``max_speed_m_s`` (the cap).
    """
    controller, robot, first = trial.controller, trial.robot, trial.first
    dt = world.control_dt_s
    mechanism = spec.mechanism
    tolerance = closed_tolerance(mechanism)
    radius = 1.0 if isinstance(mechanism, Prismatic) else mechanism.path_radius_m
    joint = world.model.joint(world.names.joint)
    dof = int(joint.dofadr[0])
    qvel = world.data.qvel
    cap = CLOSING_SPEED_FACTOR * spec.v_d_m_s
    base_command = np.zeros(N_BASE)
    settle = round(SETTLE_S / dt)
    limit = round(spec.time_limit_s / dt)
    opening_start = recorder.opening
    controller.operator.halt()
    peak = 0.0
    started_s = impact = time_to_close = None
    outcome, reason = "timeout", f"{spec.time_limit_s:.1f} s elapsed closing"
    for i in range(settle + limit):
        if i == settle:
            controller.reverse(-direction, ClosingParams(max_speed_m_s=cap))
            started_s = world.time_s
        m = world.measure()
        out = controller.step(
            dt,
            m.q[first:],
            m.qdot[first:],
            m.wrench_sensor,
            robot.gravity_torque(m.q)[N_BASE:],
            base_proximity=m.base_proximity,
            arm_proximity=m.arm_proximity,
        )
        world.step(out.tau_arm, base_command if spec.fixed_base else out.qdot_base)
        recorder.tick(first_tick + i, out)
        if on_tick is not None:
            on_tick(first_tick + i, world)
        f = world.grasp_wrench[:3]
        if started_s is not None:
            peak = max(peak, math.sqrt(f.dot(f)))
            if impact is None and recorder.opening <= tolerance:
                impact = abs(qvel.item(dof)) * radius
                time_to_close = world.time_s - started_s
        fault = check()
        if fault is not None:
            outcome, reason = fault
            break
        status = out.supervisor.status
        if status is Status.GOAL_REACHED and started_s is not None:
            closed = recorder.opening <= tolerance
            outcome = "closed" if closed else "stopped_open"
            reason = out.supervisor.reason
            break
        if status is not Status.RUNNING:
            outcome, reason = outcome_of(status), out.supervisor.reason
            break
    return {
        "closed": recorder.opening <= tolerance,
        "outcome": outcome,
        "reason": reason,
        "opening": recorder.opening,
        "opening_start": opening_start,
        "tolerance": tolerance,
        "peak_force_n": peak,
        "impact_speed_m_s": impact,
        "time_to_close_s": time_to_close,
        "duration_s": None if started_s is None else world.time_s - started_s,
        "max_speed_m_s": cap,
    }
