"""Cost of the articulation identifier's tick (:class:`pliant.control.ArticulationIdentifier`).

The identifier runs beside the 1 kHz controller. Its tick is a few float operations; the tick
that ends a piece of path refits both models on at most ``capacity`` points. This times
:meth:`~pliant.control.ArticulationIdentifier.step` over whole openings replayed at 1 kHz: the
paper's cupboard door (0.40 m, to 80°) and drawer (0.36 m), at v_d = 1, 3 and 5 cm/s, with
0.3 mm of position noise per tick and the force of a grasp correction (the trials'
configuration), and reports per tick the median, p99 and maximum, the mean (the cost amortised
over the refits), and the refit ticks' median and maximum, with the numpy reference workload
of ``control_step.py`` measured in the same run (the machine's speed).

Usage::

    python benchmarks/identification.py            # table
    python benchmarks/identification.py --json     # one JSON object
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import control_step  # the yardstick

from pliant.control.identification import ArticulationIdentifierParams

DT_S = 1e-3
SPEEDS_M_S = (0.01, 0.03, 0.05)
NOISE_M = 3e-4
COMPLIANCE_M_N = 1e-4  # the simulated grasp's, 1 / 10⁴ N/m


def _paths(speed_m_s: float) -> dict[str, np.ndarray]:
    """The door's and the drawer's handle paths at ``speed_m_s``, one position a tick (n, 3)."""
    rng = np.random.default_rng(0)
    door_ticks = round(0.40 * math.radians(80.0) / speed_m_s / DT_S)
    th = np.linspace(0.0, math.radians(80.0), door_ticks)
    door = np.column_stack((0.8 - 0.4 * np.sin(th), -0.2 + 0.4 * np.cos(th), np.ones_like(th)))
    s = np.linspace(0.0, 0.36, round(0.36 / speed_m_s / DT_S))
    drawer = np.column_stack((0.8 - s, np.zeros_like(s), np.full_like(s, 0.75)))
    return {
        name: path + rng.normal(0.0, NOISE_M, path.shape)
        for name, path in (("door", door), ("drawer", drawer))
    }


def tick_costs_us(path: np.ndarray) -> tuple[list[float], list[float]]:
    """Times of every tick over ``path`` [µs]: those that stored no point, and the refits."""
    identifier = ArticulationIdentifierParams(grasp_compliance_m_n=COMPLIANCE_M_N).build()
    force = np.array([5.0, 0.0, -2.0])
    plain, refits = [], []
    clock = time.perf_counter_ns
    for p in path:
        fits = identifier.fits
        start = clock()
        identifier.step(DT_S, p, force)
        elapsed = (clock() - start) / 1e3
        (refits if identifier.fits != fits else plain).append(elapsed)
    return plain, refits


def measure() -> dict[str, Any]:
    """Every path at every speed: per-tick statistics [µs] and the reference workload [µs].

    One door opening first, untimed: the first refit of a process pays numpy's first calls.
    A maximum far above the refits' is the machine's (a tick preempted by another process),
    not the identifier's."""
    tick_costs_us(_paths(0.05)["door"])
    runs = []
    for speed in SPEEDS_M_S:
        for name, path in _paths(speed).items():
            plain, refits = tick_costs_us(path)
            every = plain + refits
            runs.append(
                {
                    "path": name,
                    "v_m_s": speed,
                    "ticks": len(every),
                    "refits": len(refits),
                    "median_us": statistics.median(every),
                    "p99_us": float(np.percentile(every, 99.0)),
                    "max_us": max(every),
                    "mean_us": statistics.fmean(every),
                    "refit_median_us": statistics.median(refits),
                    "refit_max_us": max(refits),
                }
            )
    return {"reference_us": control_step.reference_workload_us(), "runs": runs}


def _table(result: dict[str, Any]) -> str:
    lines = [
        f"reference workload {result['reference_us']:.1f} µs",
        "| path | v [m/s] | ticks | refits | median | p99 | max | mean | refit median "
        "| refit max |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run in result["runs"]:
        lines.append(
            f"| {run['path']} | {run['v_m_s']:.2f} | {run['ticks']} | {run['refits']} "
            f"| {run['median_us']:.1f} | {run['p99_us']:.1f} | {run['max_us']:.0f} "
            f"| {run['mean_us']:.1f} | {run['refit_median_us']:.0f} | {run['refit_max_us']:.0f} |"
        )
    return "\n".join(lines) + "\n(times per tick in µs)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    result = measure()
    print(json.dumps(result) if args.json else _table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
