"""Where the microseconds of a closed-loop tick go: one trial, a timer around each part.

Runs :func:`pliant.experiments.trial.run_trial` unchanged, with the parts of its loop wrapped
in timers (instance attributes and module names replaced for the run): the controller's
blocks, the world's per-step Python and MuJoCo calls, the trial's bookkeeping. Prints the
mean µs per control tick of each part (inclusive of what is indented under it) and what is
left of the loop outside them. Each timer costs about a few tenths of a µs (printed as
``timer overhead``, measured on an empty call); the parts are read as differences of a few
µs, so repeat and compare in one run.

Usage::

    python benchmarks/tick_split.py [PRESET] [--compiled] [--json]

The numpy reference workload of :mod:`control_step` is printed beside the figures: on a shared
machine compare parts measured in one sitting, or their ratios to it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import control_step  # the sibling benchmark: the machine-speed yardstick

import pliant.control.controller as controller_module
import pliant.experiments.trial as trial_module
import pliant.sim.world as world_module
from pliant.control.ik import KERNELS_ENV
from pliant.sim.mechanisms import PRESETS

_clock = time.perf_counter_ns
TOTALS: dict[str, int] = {}
CALLS: dict[str, int] = {}


def timed(name: str, function: Callable[..., Any]) -> Callable[..., Any]:
    """``function`` with its time added to ``TOTALS[name]`` [ns]."""
    TOTALS.setdefault(name, 0)
    CALLS.setdefault(name, 0)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = _clock()
        try:
            return function(*args, **kwargs)
        finally:
            TOTALS[name] += _clock() - start
            CALLS[name] += 1

    return wrapper


def wrap(obj: Any, attribute: str, name: str) -> None:
    """Time ``obj.attribute`` as ``name`` (if it has one: an older tree may not)."""
    if hasattr(obj, attribute):
        setattr(obj, attribute, timed(name, getattr(obj, attribute)))


class _TimedMujoco:
    """The ``mujoco`` module as pliant.sim.world sees it, with mj_step1 and mj_step2 timed."""

    def __init__(self, module: Any) -> None:
        self._module = module
        self.mj_step1 = timed("  mj_step1", module.mj_step1)
        self.mj_step2 = timed("  mj_step2", module.mj_step2)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._module, name)


def instrument() -> None:
    """Wrap the parts of the loop (build_world and trial_controller instrument their results)."""
    build_world = trial_module.build_world
    trial_controller = trial_module.trial_controller

    def built(*args: Any, **kwargs: Any) -> Any:
        world = build_world(*args, **kwargs)
        wrap(world, "measure", "world.measure")
        wrap(world.encoders, "read", "  encoders")
        wrap(world._proximity, "read", "  proximity")
        wrap(world, "step", "world.step")
        wrap(world.latch, "update", "  latch")
        wrap(world, "_apply_external_wrenches", "  external wrenches")
        wrap(world._spring, "wrench", "    grasp spring")
        wrap(world, "collisions", "trial: collisions")
        wrap(world, "truth", "  world.truth")
        return world

    def controlled(spec: Any, world: Any) -> Any:
        result = trial_controller(spec, world)
        wrap(world._ft, "read", "  F/T model")  # the sensor is made at the world's reset
        wrap(result.robot, "gravity_torque", "trial: gravity + kinematics")
        kinematics = result.robot
        wrap(kinematics, "evaluate", "  kinematics.evaluate (all calls)")
        c = result.controller
        wrap(c, "step", "controller.step")
        wrap(c.supervisor, "check_inputs", "  supervisor.check_inputs")
        wrap(c.cartesian, "advance", "  cartesian.advance")
        wrap(c.operator.conditioner, "step", "    wrench conditioner")
        wrap(c.operator, "advance_sensor", "    operator.advance_sensor")
        wrap(c.operator, "advance", "    operator.advance")
        wrap(c.operator.estimator, "step", "      estimator")
        wrap(c.operator.translation, "advance", "      admittance")
        wrap(c.operator.rotation, "advance", "      force-follow")
        wrap(c.supervisor, "step", "    supervisor.step")
        if c.kinematics is not kinematics:
            wrap(c.kinematics, "evaluate", "  kinematics.evaluate (controller)")
        wrap(c.kinematics, "distances", "  kinematics.distances")
        wrap(c.ik, "solve", "  ik.solve")
        wrap(c.joint_pd, "step", "  joint PD")
        wrap(c.supervisor, "check_outputs", "  supervisor.check_outputs")
        return result

    trial_module.build_world = timed("set-up: build world", built)
    trial_module.trial_controller = timed("set-up: controller", controlled)
    trial_module.trial_metrics = timed("wrap-up: metrics", trial_module.trial_metrics)
    trial_module.runaway = timed("trial: runaway", trial_module.runaway)
    trial_module._outside = timed("trial: joint limits", trial_module._outside)
    recorder = trial_module.Recorder

    class TimedRecorder(recorder):  # type: ignore[misc, valid-type]
        tick = timed("trial: recorder.tick", recorder.tick)
        series = timed("wrap-up: series", recorder.series)

    trial_module.Recorder = TimedRecorder
    controller_module.base_obstacle_distances = timed(
        "  base obstacle rows", controller_module.base_obstacle_distances
    )
    controller_module.arm_obstacle_distances = timed(
        "  arm obstacle rows", controller_module.arm_obstacle_distances
    )
    world_module.mujoco = _TimedMujoco(world_module.mujoco)


ORDER = (
    "controller.step",
    "  supervisor.check_inputs",
    "  cartesian.advance",
    "    operator.advance_sensor",
    "    wrench conditioner",
    "    operator.advance",
    "      estimator",
    "      admittance",
    "      force-follow",
    "    supervisor.step",
    "  kinematics.evaluate (controller)",
    "  kinematics.distances",
    "  base obstacle rows",
    "  arm obstacle rows",
    "  ik.solve",
    "  joint PD",
    "  supervisor.check_outputs",
    "trial: gravity + kinematics",
    "  kinematics.evaluate (all calls)",
    "world.measure",
    "  encoders",
    "  F/T model",
    "  proximity",
    "world.step",
    "  latch",
    "  mj_step1",
    "  external wrenches",
    "    grasp spring",
    "  mj_step2",
    "trial: recorder.tick",
    "  world.truth",
    "trial: collisions",
    "trial: runaway",
    "trial: joint limits",
)
"""The rows of the table: a part's indented rows are inside it."""


def overhead_ns(repeats: int = 100000) -> float:
    """The cost of one timer around an empty call [ns]."""
    empty = timed("_empty", lambda: None)
    start = _clock()
    for _ in range(repeats):
        empty()
    bare = _clock()
    for _ in range(repeats):
        (lambda: None)()
    end = _clock()
    del TOTALS["_empty"], CALLS["_empty"]
    return ((bare - start) - (end - bare)) / repeats


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("preset", nargs="?", default="cupboard_door", choices=sorted(PRESETS))
    parser.add_argument("--compiled", action="store_true", help=f"{KERNELS_ENV}=numba")
    parser.add_argument("--v-d", type=float, default=0.03, help="attractor speed [m/s]")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    os.environ[KERNELS_ENV] = "numba" if args.compiled else "numpy"
    if args.compiled:  # load (or compile) the kernels outside the timed trial
        trial_module.run_trial(
            trial_module.TrialSpec(PRESETS[args.preset](), v_d_m_s=args.v_d, time_limit_s=0.01)
        )
    overhead = overhead_ns()
    reference = control_step.reference_workload_us()
    instrument()
    started = _clock()
    result = trial_module.run_trial(
        trial_module.TrialSpec(PRESETS[args.preset](), v_d_m_s=args.v_d)
    )
    total = _clock() - started
    ticks = CALLS["controller.step"]
    fixed = sum(v for k, v in TOTALS.items() if k.startswith(("set-up", "wrap-up")))
    loop = total - fixed
    top = sum(v for k, v in TOTALS.items() if not k.startswith((" ", "set-up", "wrap-up")))
    rows = {name: TOTALS[name] / ticks / 1e3 for name in ORDER if name in TOTALS}
    out = {
        "preset": args.preset,
        "compiled": args.compiled,
        "outcome": result.outcome,
        "ticks": ticks,
        "loop_tick_us": loop / ticks / 1e3,
        "parts_us": rows,
        "loop_rest_us": (loop - top) / ticks / 1e3,
        "fixed_ms": {k: v / 1e6 for k, v in TOTALS.items() if k.startswith(("set", "wrap"))},
        "timer_overhead_us": overhead / 1e3,
        "reference_us": reference,
        "calls_per_tick": {k: CALLS[k] / ticks for k in CALLS},
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"{args.preset}, {'numba' if args.compiled else 'numpy'}: {result.outcome}, "
        f"{ticks} ticks, loop {out['loop_tick_us']:.1f} µs a tick "
        f"(timer overhead {out['timer_overhead_us']:.2f} µs a call; numpy reference workload "
        f"{reference:.2f} µs, benchmarks/control_step.py)"
    )
    for name, us in rows.items():
        print(f"  {name:<40} {us:7.2f} µs  ({CALLS[name] / ticks:.2f} calls)")
    print(f"  {'loop rest (outside the timers)':<40} {out['loop_rest_us']:7.2f} µs")
    for name, ms in out["fixed_ms"].items():
        print(f"  {name:<40} {ms:7.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
