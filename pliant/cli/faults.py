"""``pliant faults``: the fault-injection suite (:mod:`pliant.experiments.faults`) and its
table (``docs/faults.md``)."""

from __future__ import annotations

import time
from typing import Annotated

import typer

from pliant.cli.common import INTERRUPTED, JsonOutput, fail, print_json, progress, say
from pliant.errors import ParameterError
from pliant.experiments.faults import FAULTS, fault_spec, fault_table, run_fault
from pliant.sim.mechanisms import PRESETS

FAULT_FAILED = 3
"""Exit code of ``pliant faults`` when a fault did not end as documented."""


def faults(
    preset: Annotated[
        str, typer.Option(help=f"The device the faults strike: {', '.join(PRESETS)}.")
    ] = "drawer",
    fault: Annotated[
        list[str] | None,
        typer.Option(
            "--fault",
            help="Run only this fault (repeatable; `pliant list` names them). Default: all.",
            show_default=False,
        ),
    ] = None,
    seed: Annotated[int, typer.Option(help="Sensor noise seed of the trial.", min=0)] = 1,
    json_output: JsonOutput = False,
) -> None:
    """Inject each fault of the suite into one opening and print what the robot did.

    One trial per fault, one process (about a minute for all on the drawer). Exits 0 when
    every fault ended as documented in docs/faults.md, 3 when one did not.
    """
    chosen = fault or list(FAULTS)
    unknown = [name for name in chosen if name not in FAULTS]
    if unknown:
        fail(f"--fault: unknown fault {unknown[0]!r}; choose among {', '.join(FAULTS)}", 2)
    try:
        spec = fault_spec(preset, seed)
    except ParameterError as error:
        fail(f"--preset: {error}", 2)
    started = time.perf_counter()
    results = []
    try:
        for i, name in enumerate(chosen, 1):
            result = run_fault(FAULTS[name], spec)
            results.append(result)
            progress(
                f"[{i}/{len(chosen)}] {name}: {result.verdict}"
                f"{'' if result.passed else ' (expected ' + result.expected + ')'}"
                f", {result.wall_s:.1f} s"
            )
    except KeyboardInterrupt:
        fail("interrupted", INTERRUPTED)
    if json_output:
        print_json({"preset": preset, "seed": seed, "faults": [r._asdict() for r in results]})
    else:
        say(fault_table(results))
    progress(f"{len(results)} faults on {preset}: {time.perf_counter() - started:.0f} s wall")
    failed = [r.name for r in results if not r.passed]
    if failed:
        fail(f"not as documented: {', '.join(failed)}", FAULT_FAILED)
