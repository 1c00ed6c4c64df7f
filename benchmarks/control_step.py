"""Latency of one full 1 kHz control tick of pliant.control.

One tick = supervisor input checks + kinematics (MuJoCo, 10 DoF) + wrench conditioning +
direction estimate + admittance (eq. 1–3) + force-follow (eq. 4) + whole-body IK (10 DoF) +
joint PD (7 DoF): :meth:`pliant.control.WholeBodyController.step` on the simulated robot.
Two settings: the controller alone against an ideal robot holding a drawer (``median_us``,
``p99_us``: the figure for a real robot, whose controller runs in its own process), and inside
the MuJoCo closed loop (``in_loop_*``, caches shared with the physics).

Usage::

    python benchmarks/control_step.py            # table
    python benchmarks/control_step.py --json     # one JSON object
    python benchmarks/control_step.py --check    # compare with benchmarks/baseline.json

Timings on a shared machine are noisy, so the check compares a ratio measured in the same run:
the tick's median divided by the median of a fixed numpy reference workload (a 6×6 inverse and
a few small products, the kind of work the tick does). Targets (issues 2 and 5): median ≤ 50 µs,
p99 ≤ 150 µs on the 2-core development machine.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

from pliant.control.controller import WholeBodyController
from pliant.control.ik import KERNELS_ENV
from pliant.experiments.methods import METHODS
from pliant.experiments.params import controller_params
from pliant.experiments.trial import initial_direction
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.mechanisms import cupboard_door, drawer
from pliant.sim.robot import GRASP_SITE, JOINTS, robot_model, tool_conditioning
from pliant.sim.world import World

BASELINE = Path(__file__).with_name("baseline.json")


@contextlib.contextmanager
def kernels_environment(compiled: bool) -> Iterator[None]:
    """Inside the block, ``PLIANT_KERNELS`` picks the compiled path or the numpy one: a
    controller built there (by the caller or by ``run_trial``) takes that path."""
    saved = os.environ.get(KERNELS_ENV)
    os.environ[KERNELS_ENV] = "numba" if compiled else "numpy"
    try:
        yield
    finally:
        if saved is None:
            del os.environ[KERNELS_ENV]
        else:
            os.environ[KERNELS_ENV] = saved


TARGET_MEDIAN_US = 50.0
TARGET_P99_US = 150.0


def percentile(samples: list[float], q: float) -> float:
    """The ``q`` quantile (0 < q ≤ 1) of ``samples``: the smallest sample with at least a
    fraction ``q`` of the samples at or below it."""
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, math.ceil(q * len(ordered)) - 1)]


def reference_workload_us(repeats: int = 20000) -> float:
    """Median time of a fixed numpy workload [µs]: the machine-speed yardstick."""
    rng = np.random.default_rng(0)
    A = rng.standard_normal((6, 10))
    M = A @ A.T + np.eye(6)
    v = rng.standard_normal(10)
    samples = []
    for _ in range(repeats):
        start = time.perf_counter_ns()
        inv = np.linalg.inv(M)
        x = A.T @ (inv @ (A @ v))
        x = np.minimum(np.maximum(x, -1.0), 1.0)
        samples.append((time.perf_counter_ns() - start) / 1e3)
    return statistics.median(samples)


def gated_controller(
    world: World, v_d: float, compiled: bool
) -> tuple[WholeBodyController, MujocoKinematics, np.ndarray]:
    """The gated method's controller on ``world`` at ``v_d`` [m/s], reset, on the compiled
    path or not (``PLIANT_KERNELS`` while it is built); its kinematics and the handle's
    initial tangent (3,)."""
    t0 = world.truth().mechanism.t_world_handle
    d0 = initial_direction(t0, math.pi / 4, 0.0)
    params = controller_params(world.model, v_d, METHODS["gated"].direction(v_d, 0.5, d0))
    kinematics = MujocoKinematics(robot_model(), GRASP_SITE, JOINTS)
    with kernels_environment(compiled):
        controller = WholeBodyController(params, kinematics)
    m = world.measure()
    controller.reset(m.q, m.wrench_sensor)
    return controller, kinematics, t0


def tick_latencies_us(ticks: int = 20000, compiled: bool = False) -> list[float]:
    """Latency of each of ``ticks`` ticks of the controller alone [µs].

    The robot tracks the commanded joint velocities exactly (no physics between ticks) and
    holds a drawer handle: the hand is pulled back onto the drawer's axis by a 2000 N/m spring
    and feels 5 N of friction along it; the F/T reading is that contact plus the tool's weight
    and 0.1 N of noise, in sensor coordinates. Everything the real tick does runs: kinematics
    (MuJoCo, 10 DoF), conditioning, estimate, admittance, force-follow, supervisor, 10-DoF IK,
    7-DoF PD.
    """
    world = World(drawer(breakaway_force_n=0.0))
    controller, _, axis = gated_controller(world, 0.03, compiled)
    kinematics = MujocoKinematics(world.model, GRASP_SITE, JOINTS)  # the "robot"
    mass, com, _ = tool_conditioning(world.model)
    weight = mass * np.array([0.0, 0.0, -9.81])
    rng = np.random.default_rng(1)
    q = world.measure().q.copy()
    qdot = np.zeros_like(q)
    tau_ff = world.gravity_torque(q)
    p0 = kinematics.evaluate(q).p_world_hand
    dt = world.control_dt_s
    samples = []
    for _ in range(ticks):
        hand = kinematics.evaluate(q)
        offset = hand.p_world_hand - p0
        along = float(offset @ axis)
        v_along = float((hand.J_world[:3] @ qdot) @ axis)
        f = -2000.0 * (offset - along * axis) - 5.0 * math.tanh(v_along / 1e-3) * axis
        R = hand.R_world_hand
        raw = np.r_[R.T @ (f + weight), R.T @ np.cross(R @ com, weight)]
        raw += rng.normal(0.0, 0.1, 6)
        start = time.perf_counter_ns()
        out = controller.step(dt, q, qdot, raw, tau_ff)
        samples.append((time.perf_counter_ns() - start) / 1e3)
        qdot = out.qdot_d
        q = q + dt * qdot
    return samples[ticks // 10 :]  # drop the warm-up


def in_loop_latencies_us(ticks: int = 20000, compiled: bool = False) -> list[float]:
    """Latency of each tick inside a MuJoCo closed-loop trial (cupboard door) [µs].

    Only :meth:`WholeBodyController.step` is timed; the physics step between ticks evicts the
    caches, so this is slower than :func:`tick_latencies_us`. As in
    :func:`pliant.experiments.trial.run_trial`, the gravity feed-forward comes from the
    controller's kinematics at the measured q, which the tick then finds already evaluated.
    """
    world = World(cupboard_door(), seed=1)
    controller, kinematics, _ = gated_controller(world, 0.05, compiled)
    dt = world.control_dt_s
    samples = []
    for _ in range(ticks):
        m = world.measure()
        tau_ff = kinematics.gravity_torque(m.q)[3:]
        start = time.perf_counter_ns()
        out = controller.step(dt, m.q, m.qdot, m.wrench_sensor, tau_ff)
        samples.append((time.perf_counter_ns() - start) / 1e3)
        world.step(out.tau_arm, out.qdot_base)
    return samples[ticks // 10 :]


def mj_step_latencies_us(ticks: int = 20000) -> list[float]:
    """Latency of each of ``ticks`` bare ``mj_step`` calls of the cupboard-door world of
    :func:`in_loop_latencies_us` [µs], from its start with the arm's motors holding it: the
    physics of one tick, the yardstick of ``tick_over_mj_step``."""
    world = World(cupboard_door(), seed=1)
    model, data = world.model, world.data
    samples = []
    for _ in range(ticks):
        start = time.perf_counter_ns()
        mujoco.mj_step(model, data)
        samples.append((time.perf_counter_ns() - start) / 1e3)
    return samples[ticks // 10 :]


def measure(ticks: int) -> dict[str, float]:
    """Tick median and p99 [µs] alone and in the closed loop, the reference and the ratio."""
    samples = tick_latencies_us(ticks)
    in_loop = in_loop_latencies_us(ticks)
    reference = reference_workload_us()
    median = statistics.median(samples)
    return {
        "median_us": median,
        "p99_us": percentile(samples, 0.99),
        "in_loop_median_us": statistics.median(in_loop),
        "in_loop_p99_us": percentile(in_loop, 0.99),
        "ticks": len(samples),
        "reference_us": reference,
        "median_over_reference": median / reference,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--ticks", type=int, default=20000, help="ticks to time")
    parser.add_argument(
        "--check", action="store_true", help="fail if the ratio is 1.5× the baseline's"
    )
    parser.add_argument("--write-baseline", action="store_true", help="store this run")
    args = parser.parse_args(argv)
    if args.ticks < 100:
        parser.error("--ticks must be at least 100")
    result = measure(args.ticks)
    if args.write_baseline:  # keep the other entries (benchmarks/run.py writes "run")
        baseline = json.loads(BASELINE.read_text()) if BASELINE.exists() else {}
        baseline["control_step"] = result
        BASELINE.write_text(json.dumps(baseline, indent=2) + "\n")
    if args.json:
        print(json.dumps(result))
    else:
        rows = [
            ("tick median", f"{result['median_us']:.1f} µs", f"≤ {TARGET_MEDIAN_US:.0f} µs"),
            ("tick p99", f"{result['p99_us']:.1f} µs", f"≤ {TARGET_P99_US:.0f} µs"),
            ("in-loop median", f"{result['in_loop_median_us']:.1f} µs", ""),
            ("in-loop p99", f"{result['in_loop_p99_us']:.1f} µs", ""),
            ("numpy reference", f"{result['reference_us']:.1f} µs", ""),
            ("median / reference", f"{result['median_over_reference']:.2f}", ""),
        ]
        print(f"{'quantity':<20} {'measured':>12} {'target':>10}")
        for name, value, target in rows:
            print(f"{name:<20} {value:>12} {target:>10}")
    if args.check:
        baseline = json.loads(BASELINE.read_text())["control_step"]["median_over_reference"]
        ratio = result["median_over_reference"] / baseline
        print(f"ratio against baseline: {ratio:.2f} (fails above 1.5)", file=sys.stderr)
        return 0 if ratio <= 1.5 else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
