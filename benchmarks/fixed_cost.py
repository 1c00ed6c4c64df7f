"""What a trial costs before and after its loop: draw, build the world, the controller, save.

For trials of a suite (by default the first of each family of ``smoke``), one after the other
in this process, times [ms]:

- ``draw``: :func:`pliant.experiments.suites.draw_trial` (its reachability check: whether a
  start exists, :func:`pliant.sim.world.start_failure`; a whole World in an older tree), with
  nothing remembered from before;
- ``build``: :func:`pliant.experiments.trial.build_world` of the drawn spec right after, in
  the same process, as with ``pliant bench --workers 1`` (the draw's compiled model is
  remembered, :data:`pliant.sim.world.MODEL_CACHE_SIZE`; an older tree remembers nothing);
- ``build_cold``: the same with nothing remembered (a worker process that did not draw it);
- ``build_again``: the spec built once more (a worker's next method's trial of the spec);
- ``controller``: :func:`pliant.experiments.trial.trial_controller` on that world;
- ``save``: :meth:`pliant.experiments.trial.TrialResult.save_series` of a 10 s series (1000
  samples of every field of :data:`pliant.experiments.recording.SERIES_SHAPES`, smooth
  signals, compressing like a trial's).

``trial_fixed_cost_ms`` is draw + build + save (issue 11's measure), ``..._cold`` with
build_cold, ``repeat_fixed_cost_ms`` build_again + controller + save (what each further
method's trial of a drawn spec costs besides its loop). Medians over the trials; each trial's
figures with ``--json``.

Usage::

    python benchmarks/fixed_cost.py [--suite smoke] [--trials 0,1,2] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import pliant.sim.world as world_module
from pliant.experiments.recording import SERIES_SHAPES
from pliant.experiments.suites import FAMILIES, draw_trial, suite_def
from pliant.experiments.trial import TrialResult, build_world, trial_controller

SERIES_SAMPLES = 1000
"""Samples of the saved series (10 s at the recorder's 100 Hz)."""


def forget() -> None:
    """Drop what the world remembers across builds (an older tree remembers nothing)."""
    for name in ("_MODELS", "_STANCES"):
        getattr(world_module, name, {}).clear()


def timed_ms(call: Callable[[], Any]) -> tuple[Any, float]:
    """``call()``'s result and its wall time [ms]."""
    started = time.perf_counter()
    result = call()
    return result, (time.perf_counter() - started) * 1e3


def series(samples: int = SERIES_SAMPLES) -> dict[str, np.ndarray]:
    """A trial-like series: smooth signals of ``samples`` samples in every field."""
    t = np.arange(samples) * 0.01
    out = {}
    for i, (name, shape) in enumerate(SERIES_SHAPES.items()):
        columns = [
            np.sin(0.3 * (i + j + 1) * t) * (1 + j) + 0.01 * t for j in range(max(shape, default=1))
        ]
        out[name] = np.stack(columns, axis=-1).reshape(samples, *shape)
    return out


def save_ms(folder: Path) -> float:
    """Wall time of one save_series of :func:`series` into ``folder`` [ms]."""
    result = TrialResult("opened", "", 0.0, 0.0, None, 0.0, 0.0, {}, series())
    return timed_ms(lambda: result.save_series(folder / "series.npz"))[1]


def measure(seed: int, index: int, folder: Path) -> dict[str, float]:
    """The fixed costs of trial ``index`` of the suite of ``seed`` [ms]."""
    forget()
    drawn, draw = timed_ms(lambda: draw_trial(seed, index))
    world, build = timed_ms(lambda: build_world(drawn.spec))
    _, controller = timed_ms(lambda: trial_controller(drawn.spec, world))
    forget()
    _, build_cold = timed_ms(lambda: build_world(drawn.spec))
    _, build_again = timed_ms(lambda: build_world(drawn.spec))
    save = save_ms(folder)
    return {
        "draw": draw,
        "build": build,
        "build_cold": build_cold,
        "build_again": build_again,
        "controller": controller,
        "save": save,
        "trial_fixed_cost_ms": draw + build + save,
        "trial_fixed_cost_cold_ms": draw + build_cold + save,
        "repeat_fixed_cost_ms": build_again + controller + save,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suite", default="smoke")
    parser.add_argument(
        "--trials", default=None, help="comma-separated indices (default: one per family)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    seed = suite_def(args.suite).seed
    indices = (
        [int(i) for i in args.trials.split(",")] if args.trials else list(range(len(FAMILIES)))
    )
    build_world(draw_trial(seed, indices[0]).spec)  # imports and first compiles, untimed
    with tempfile.TemporaryDirectory() as folder:
        trials = {index: measure(seed, index, Path(folder)) for index in indices}
    keys = next(iter(trials.values())).keys()
    medians = {key: statistics.median(t[key] for t in trials.values()) for key in keys}
    if args.json:
        print(json.dumps({"suite": args.suite, "median_ms": medians, "trials": trials}))
        return 0
    print(f"{args.suite}, trials {','.join(map(str, indices))}: median [ms]")
    for key, value in medians.items():
        print(f"  {key:<28} {value:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
