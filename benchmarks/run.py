"""The performance benchmarks of pliant in one table: control-tick latency and closed-loop speed.

Three figures (issue 5), all on one core of the machine it runs on:

- **control tick**: median and p99 of :meth:`pliant.control.WholeBodyController.step` alone
  against an ideal robot holding a drawer (:func:`control_step.tick_latencies_us`), and inside
  the MuJoCo closed loop (:func:`control_step.in_loop_latencies_us`). Targets: median ≤ 50 µs,
  p99 ≤ 150 µs.
- **real-time factor**: simulated seconds per wall second of whole trials
  (:func:`pliant.experiments.trial.run_trial`, world building included): the cupboard door and
  the drawer presets once each at v_d = 0.03 m/s, total simulated time over total wall time.
  Target: ≥ 15.
- **trials per minute**: the same trials, one process.
- **the compiled path** (issue 11): the tick, its ratio to one bare ``mj_step`` of the same
  world (``tick_over_mj_step``, target ≤ 1.5; :func:`control_step.mj_step_latencies_us`) and
  the real-time factor with the tick on the numpy and on the numba path (``PLIANT_KERNELS``:
  the IK, the operator, the joint PD and the supervisor's checks), and the IK alone on
  both paths over recorded closed-loop ticks, their largest difference, and mink's
  ``solve_ik`` over it (``mink_over_ik``, target ≥ 10; mink from the extra ``pliant[bench]``,
  None without it): :mod:`ik_step`. The first compiled controller of a run loads its kernels
  from numba's cache (or compiles them, once per machine), outside the timed ticks.

Usage::

    python benchmarks/run.py                   # table
    python benchmarks/run.py --json            # one JSON object
    python benchmarks/run.py --check           # exit 1 if a ratio is > 1.5× the baseline's
    python benchmarks/run.py --write-baseline  # store this run in benchmarks/baseline.json

Timings on a shared machine are noisy and machines differ, so ``--check`` compares ratios
measured in the same run: each time divided by the median of a fixed numpy reference workload
(:func:`control_step.reference_workload_us`, a 6×6 inverse and a few small products). It checks
the tick median and the closed-loop time per tick; the p99 is reported but not checked (one
busy neighbour moves it by 2×).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).parent))

import control_step  # the sibling benchmarks: tick latencies and the yardstick, the IK alone
import ik_step

from pliant.experiments.trial import TrialSpec, run_trial
from pliant.sim.mechanisms import PRESETS

BASELINE = control_step.BASELINE
TARGET_REALTIME_FACTOR = 15.0
TRIAL_PRESETS = ("cupboard_door", "drawer")
TRIAL_V_D_M_S = 0.03
FAIL_ABOVE = 1.5  # --check fails when a ratio is this many times the baseline's
CHECKED = ("tick_median_over_reference", "loop_tick_over_reference")


def closed_loop(compiled: bool = False) -> dict[str, Any]:
    """Run the benchmark trials on the numpy or the compiled path; real-time factor, trials
    per minute and each trial's times."""
    trials = []
    started = time.perf_counter()
    for name in TRIAL_PRESETS:
        with control_step.kernels_environment(compiled):
            result = run_trial(TrialSpec(PRESETS[name](), v_d_m_s=TRIAL_V_D_M_S))
        trials.append(
            {
                "preset": name,
                "outcome": result.outcome,
                "sim_time_s": result.sim_time_s,
                "wall_time_s": result.wall_time_s,
            }
        )
    wall = time.perf_counter() - started
    sim = sum(trial["sim_time_s"] for trial in trials)
    return {
        "realtime_factor": sim / wall,
        "trials_per_minute": 60.0 * len(trials) / wall,
        "loop_tick_wall_us": 1e6 * wall / (sim / 1e-3),  # wall time per 1 ms control period
        "trials": trials,
    }


def _abba(
    latencies: Callable[[int, bool], list[float]], ticks: int
) -> tuple[list[float], list[float]]:
    """``latencies(ticks, compiled)`` run numpy, numba, numba, numpy: the samples of each path."""
    numpy_first = latencies(ticks, False)
    numba = latencies(ticks, True) + latencies(ticks, True)
    return numpy_first + latencies(ticks, False), numba


def measure(ticks: int) -> dict[str, Any]:
    """Every figure of the table, the reference workload and the ratios to it."""
    reference_before = control_step.reference_workload_us()
    # Each on the numpy and the compiled path, in the order numpy, numba, numba, numpy, so that a
    # change of the machine's load falls on both paths alike.
    alone, alone_numba = _abba(control_step.tick_latencies_us, ticks // 2)
    in_loop, in_loop_numba = _abba(control_step.in_loop_latencies_us, ticks // 2)
    loop = closed_loop()
    loop_numba = closed_loop(compiled=True)
    mj_step = statistics.median(control_step.mj_step_latencies_us(ticks))
    ik = ik_step.measure(max(100, ticks // 4))
    # The yardstick before and after: the smaller is the machine's speed with least noise.
    reference = min(reference_before, control_step.reference_workload_us())
    median = statistics.median(alone)
    p99 = control_step.percentile(alone, 0.99)
    in_loop_median = statistics.median(in_loop)
    return {
        "control_tick_median_us": median,
        "control_tick_p99_us": p99,
        "control_tick_in_loop_median_us": in_loop_median,
        "control_tick_in_loop_p99_us": control_step.percentile(in_loop, 0.99),
        "realtime_factor": loop["realtime_factor"],
        "trials_per_minute": loop["trials_per_minute"],
        "loop_tick_wall_us": loop["loop_tick_wall_us"],
        "ticks": len(alone),
        "trials": loop["trials"],
        "reference_us": reference,
        "tick_median_over_reference": median / reference,
        "tick_p99_over_reference": p99 / reference,
        "loop_tick_over_reference": loop["loop_tick_wall_us"] / reference,
        "control_tick_median_us_numba": statistics.median(alone_numba),
        "control_tick_in_loop_median_us_numba": statistics.median(in_loop_numba),
        "realtime_factor_numba": loop_numba["realtime_factor"],
        "loop_tick_wall_us_numba": loop_numba["loop_tick_wall_us"],
        "trials_numba": loop_numba["trials"],
        "mj_step_median_us": mj_step,
        "tick_over_mj_step_numpy": in_loop_median / mj_step,
        "tick_over_mj_step_numba": statistics.median(in_loop_numba) / mj_step,
        **ik,
    }


def _table(result: dict[str, Any]) -> str:
    rows = [
        (
            "control tick median",
            f"{result['control_tick_median_us']:.1f} µs",
            f"≤ {control_step.TARGET_MEDIAN_US:.0f} µs",
        ),
        (
            "control tick p99",
            f"{result['control_tick_p99_us']:.1f} µs",
            f"≤ {control_step.TARGET_P99_US:.0f} µs",
        ),
        ("  in the loop, median", f"{result['control_tick_in_loop_median_us']:.1f} µs", ""),
        ("  in the loop, p99", f"{result['control_tick_in_loop_p99_us']:.1f} µs", ""),
        (
            "real-time factor",
            f"{result['realtime_factor']:.2f}",
            f"≥ {TARGET_REALTIME_FACTOR:.0f}",
        ),
        ("  wall time per tick", f"{result['loop_tick_wall_us']:.1f} µs", ""),
        ("trials per minute", f"{result['trials_per_minute']:.1f}", ""),
        ("numpy reference", f"{result['reference_us']:.2f} µs", ""),
        ("tick median / ref", f"{result['tick_median_over_reference']:.2f}", ""),
        ("tick p99 / ref", f"{result['tick_p99_over_reference']:.2f}", ""),
        ("loop tick / ref", f"{result['loop_tick_over_reference']:.2f}", ""),
        ("compiled path (numba):", "", ""),
        ("  control tick median", f"{result['control_tick_median_us_numba']:.1f} µs", ""),
        ("  in the loop, median", f"{result['control_tick_in_loop_median_us_numba']:.1f} µs", ""),
        ("  real-time factor", f"{result['realtime_factor_numba']:.2f}", ""),
        ("mj_step median", f"{result['mj_step_median_us']:.1f} µs", ""),
        ("tick / mj_step, numpy", f"{result['tick_over_mj_step_numpy']:.2f}", "≤ 1.5"),
        ("tick / mj_step, numba", f"{result['tick_over_mj_step_numba']:.2f}", "≤ 1.5"),
        ("IK median, numpy", f"{result['ik_median_us_numpy']:.2f} µs", ""),
        ("IK median, numba", f"{result['ik_median_us_numba']:.2f} µs", ""),
        ("IK numpy / numba", f"{result['ik_numpy_over_numba']:.2f}", ""),
        ("IK max |Δq̇|", f"{result['ik_max_abs_difference']:.1e}", "≤ 1e-9"),
        *(
            ()
            if result["mink_solve_ik_median_us"] is None
            else (
                ("mink solve_ik median", f"{result['mink_solve_ik_median_us']:.1f} µs", ""),
                ("mink / IK, numpy", f"{result['mink_over_ik_numpy']:.2f}", "≥ 10"),
                ("mink / IK, numba", f"{result['mink_over_ik_numba']:.2f}", "≥ 10"),
            )
        ),
    ]
    lines = [f"{'quantity':<24} {'measured':>12} {'target':>10}"]
    lines += [f"{name:<24} {value:>12} {target:>10}" for name, value, target in rows]
    trials = ", ".join(
        f"{t['preset']} {t['outcome']} {t['sim_time_s']:.1f} s in {t['wall_time_s']:.2f} s"
        for t in result["trials"]
    )
    lines.append(f"trials: {trials}")
    return "\n".join(lines)


def write_baseline(result: dict[str, Any]) -> None:
    """Store ``result`` as the baseline (also the entry ``control_step.py --check`` reads)."""
    baseline = json.loads(BASELINE.read_text()) if BASELINE.exists() else {}
    baseline["run"] = result
    baseline["control_step"] = {
        "median_us": result["control_tick_median_us"],
        "p99_us": result["control_tick_p99_us"],
        "in_loop_median_us": result["control_tick_in_loop_median_us"],
        "in_loop_p99_us": result["control_tick_in_loop_p99_us"],
        "ticks": result["ticks"],
        "reference_us": result["reference_us"],
        "median_over_reference": result["tick_median_over_reference"],
    }
    BASELINE.write_text(json.dumps(baseline, indent=2) + "\n")


def check(result: dict[str, Any]) -> bool:
    """Compare the checked ratios with the baseline's; print each; True if none is too slow."""
    baseline = json.loads(BASELINE.read_text())["run"]
    ok = True
    for name in CHECKED:
        ratio = result[name] / baseline[name]
        verdict = "ok" if ratio <= FAIL_ABOVE else "TOO SLOW"
        print(
            f"{name}: {ratio:.2f} × baseline ({verdict}, fails above {FAIL_ABOVE})", file=sys.stderr
        )
        ok &= ratio <= FAIL_ABOVE
    return ok


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--ticks", type=int, default=20000, help="control ticks to time")
    parser.add_argument(
        "--check", action="store_true", help=f"fail if a ratio is {FAIL_ABOVE}× the baseline's"
    )
    parser.add_argument("--write-baseline", action="store_true", help="store this run")
    args = parser.parse_args(argv)
    if args.ticks < 100:
        parser.error("--ticks must be at least 100")
    result = measure(args.ticks)
    if args.write_baseline:
        write_baseline(result)
    print(json.dumps(result) if args.json else _table(result))
    if args.check and not check(result):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
