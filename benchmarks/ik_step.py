"""Latency of the whole-body IK alone: the numpy path, the compiled path (numba) and mink.

The IK's inputs of every tick of a closed-loop trial (the cupboard door of
:func:`control_step.in_loop_latencies_us`, numpy path) are recorded, then replayed through
:meth:`pliant.control.WholeBodyIK.solve` on each path (``compiled=False`` and ``True``): the
median of each, their ratio, and the largest difference of ``q̇`` between the two over the
recorded ticks. The peer is mink's ``solve_ik`` (a frame task on the grasp site and a posture
task, its configuration limits, the daqp solver) on the same 11-DoF robot at the recorded
configurations, if mink is installed (extra ``pliant[bench]``). mink's time includes its own
Jacobians (``mj_jacSite``), pliant's does not (the controller evaluates the kinematics before
the IK, and times them in the tick).

Usage::

    python benchmarks/ik_step.py            # table
    python benchmarks/ik_step.py --json     # one JSON object
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

import control_step  # the sibling benchmark: the closed-loop controller
import numpy as np

from pliant.control.ik import WholeBodyIK
from pliant.sim.mechanisms import cupboard_door
from pliant.sim.robot import GRASP_SITE, JOINTS, robot_model
from pliant.sim.world import World

REPEATS = 3  # passes over the recorded ticks per path (the first warms caches and compiles)


def record_ik_ticks(ticks: int) -> tuple[WholeBodyIK, list[tuple[Any, ...]]]:
    """The IK of a closed-loop cupboard-door trial and the arguments of its ``ticks`` solves."""
    world = World(cupboard_door(), seed=1)
    controller, kinematics, _ = control_step.gated_controller(world, 0.05, compiled=False)
    ik = controller.ik
    solve = ik.solve
    recorded: list[tuple[Any, ...]] = []

    def recording(kin, q, twist, dt, distances=None, obstacles=None, heading=None, arm=None):
        recorded.append((kin, q.copy(), twist.copy(), dt, distances, obstacles, heading, arm))
        return solve(kin, q, twist, dt, distances, obstacles, heading, arm)

    ik.solve = recording  # the benchmark's probe: the controller calls it as its IK
    dt = world.control_dt_s
    for _ in range(ticks):
        m = world.measure()
        tau_ff = kinematics.gravity_torque(m.q)[3:]
        out = controller.step(dt, m.q, m.qdot, m.wrench_sensor, tau_ff)
        world.step(out.tau_arm, out.qdot_base)
    del ik.solve
    return ik, recorded


def ik_latencies_us(
    ik: WholeBodyIK, recorded: list[tuple[Any, ...]]
) -> tuple[dict[bool, list[float]], float]:
    """Latency of each solve of ``recorded`` on each path [µs], by ``compiled``, the two paths
    timed alternately tick by tick (so a change of the machine's load falls on both), on the
    last of :data:`REPEATS` passes; and the largest |Δq̇| between the paths."""
    paths = {compiled: WholeBodyIK(ik.params, compiled=compiled) for compiled in (False, True)}
    for _ in range(REPEATS):
        samples: dict[bool, list[float]] = {False: [], True: []}
        difference = 0.0
        for args in recorded:
            qdot = []
            for compiled, path in paths.items():
                start = time.perf_counter_ns()
                solution = path.solve(*args)
                samples[compiled].append((time.perf_counter_ns() - start) / 1e3)
                qdot.append(solution.qdot)
            difference = max(difference, float(np.abs(qdot[1] - qdot[0]).max()))
    return samples, difference


def mink_latencies_us(recorded: list[tuple[Any, ...]]) -> list[float] | None:
    """Latency of mink's ``solve_ik`` at each recorded configuration [µs]; None without mink."""
    try:
        import mink
    except ImportError:
        return None
    model = robot_model()
    adr = [model.joint(name).qposadr[0] for name in JOINTS]
    q_full = model.qpos0.copy()
    q_full[adr] = recorded[0][1]
    configuration = mink.Configuration(model, q_full)
    frame = mink.FrameTask(GRASP_SITE, "site", position_cost=1.0, orientation_cost=1.0)
    posture = mink.PostureTask(model, cost=1e-2)
    posture.set_target(q_full)
    tasks = [frame, posture]
    samples = []
    for _ in range(REPEATS):
        samples = []
        for _, q, twist, dt, *_ in recorded:
            q_full[adr] = q
            configuration.update(q_full)
            # the hand's pose moved by the recorded twist (world frame) over dt
            hand = configuration.get_transform_frame_to_world(GRASP_SITE, "site")
            frame.set_target(mink.SE3.exp(twist * dt).multiply(hand))
            start = time.perf_counter_ns()
            mink.solve_ik(configuration, tasks, dt, "daqp", damping=1e-3)
            samples.append((time.perf_counter_ns() - start) / 1e3)
    return samples


def measure(ticks: int) -> dict[str, Any]:
    """The IK medians of both paths [µs], their ratio, their largest difference, and mink's."""
    ik, recorded = record_ik_ticks(ticks)
    samples, difference = ik_latencies_us(ik, recorded)
    mink_us = mink_latencies_us(recorded)
    numpy_median = statistics.median(samples[False])
    numba_median = statistics.median(samples[True])
    mink_median = None if mink_us is None else statistics.median(mink_us)
    return {
        "ik_median_us_numpy": numpy_median,
        "ik_median_us_numba": numba_median,
        "ik_numpy_over_numba": numpy_median / numba_median,
        "ik_max_abs_difference": difference,
        "ik_ticks": len(recorded),
        "mink_solve_ik_median_us": mink_median,
        "mink_over_ik_numpy": None if mink_median is None else mink_median / numpy_median,
        "mink_over_ik_numba": None if mink_median is None else mink_median / numba_median,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--ticks", type=int, default=5000, help="closed-loop ticks to record")
    args = parser.parse_args(argv)
    if args.ticks < 100:
        parser.error("--ticks must be at least 100")
    result = measure(args.ticks)
    if args.json:
        print(json.dumps(result))
    else:
        for name, value in result.items():
            print(f"{name:<28} {'—' if value is None else f'{value:.4g}':>12}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
