"""``pliant reproduce``, ``bench``, ``figures`` and ``gains``: many trials into a resumable
folder, their summary and plots."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from pliant.cli import common
from pliant.cli.common import (
    CPUS,
    INTERRUPTED,
    JsonOutput,
    Workers,
    fail,
    print_json,
    progress,
    say,
    writable,
)
from pliant.errors import ParameterError
from pliant.experiments import journal
from pliant.experiments.families import FAMILIES
from pliant.experiments.methods import METHODS
from pliant.experiments.protocol import (
    ABLATION_DIR,
    SUMMARY_MD,
    ablation_description,
    paper_protocol,
    projection_ablation,
    protocol_description,
    run_protocol,
    summarize,
)
from pliant.experiments.runner import RunnerError
from pliant.experiments.statistics import plural
from pliant.experiments.suites import SUITES, suite_def, suite_description, suite_trials
from pliant.sim.stance import PlacementError


def _make_figures(out: Path, workers: int) -> list[Path]:
    """Fig. 5, 6, 7 (:func:`pliant.experiments.figures.make_figures`) into ``out``."""
    from pliant.experiments.figures import make_figures  # matplotlib only when needed

    return make_figures(out, progress=progress, workers=workers)


def reproduce(
    trials: Annotated[int, typer.Option(help="Trials per device (the paper: 20).", min=1)] = 20,
    out: Annotated[Path, typer.Option(help="Run directory.", file_okay=False)] = Path(
        "results/reproduce"
    ),
    workers: Workers = CPUS,
    seed: Annotated[int, typer.Option(help="Seed of the protocol's draws.", min=0)] = 2010,
    ablation: Annotated[
        bool,
        typer.Option("--ablation/--no-ablation", help="Also the projection ablation (Fig. 6/7)."),
    ] = True,
    figures: Annotated[
        bool, typer.Option("--figures/--no-figures", help="Make the figures at the end.")
    ] = True,
    json_output: JsonOutput = False,
) -> None:
    """The experiment of Sec. III-C: N trials per device, the summary, the figures.

    Resumable: trials already journaled in OUT/trials are skipped, so rerun the same command
    after an interruption.
    """
    started = time.perf_counter()
    try:
        protocol = paper_protocol(trials, seed)
        ablation_trials = projection_ablation(seed) if ablation else []
        writable("--out", out)  # once the input is known good, before the trials
        run_protocol(protocol, out, workers, description=protocol_description(trials, seed))
        if ablation_trials:
            run_protocol(
                ablation_trials, out / ABLATION_DIR, workers, description=ablation_description(seed)
            )
    except ParameterError as error:
        fail(str(error), 2)
    except KeyboardInterrupt:
        fail(f"interrupted; finished trials are kept in {out}: rerun to resume", INTERRUPTED)
    except RunnerError as error:  # a worker killed by Ctrl-C (often first), the OOM killer...
        fail(f"{error}; finished trials are kept in {out}: rerun to resume", 1)
    summary = summarize(out)
    if figures:
        _make_figures(out, workers)
    _summary(summary, out / SUMMARY_MD, json_output)
    progress(f"{out}: {time.perf_counter() - started:.0f} s wall")
    errors = summary["total"]["outcomes"][journal.ERROR]
    if errors:
        fail(f"{plural(errors, 'trial')} raised errors", 1)


def _summary(summary: dict[str, Any], table: Path, json_output: bool) -> None:
    """The summary on stdout: as JSON, or the markdown ``table`` written next to it."""
    if json_output:
        print_json(summary)
    else:
        common.console.print()
        say(table.read_text(encoding="utf-8"))


def bench(
    suite: Annotated[
        str,
        typer.Option(
            "--suite",
            help="A named suite: "
            + ", ".join(f"{name} ({spec.trials} trials)" for name, spec in SUITES.items())
            + ".",
            show_default=False,
        ),
    ],
    methods: Annotated[
        str | None,
        typer.Option(
            help=f"Comma-separated methods (docs/methods.md): {', '.join(METHODS)}.",
            show_default="all of them",
        ),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            help="Benchmark directory.", file_okay=False, show_default="results/bench/SUITE"
        ),
    ] = None,
    workers: Workers = CPUS,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Run the trials on the Dask scheduler at this address (`tcp://host:8786`).",
            show_default=False,
        ),
    ] = None,
    trials: Annotated[
        int | None,
        typer.Option(help="Only the suite's first N trials.", show_default="all", min=1),
    ] = None,
    families: Annotated[
        str | None,
        typer.Option(
            help=f"Comma-separated families (docs/benchmark.md): {', '.join(FAMILIES)}.",
            show_default="all of them",
        ),
    ] = None,
    unlatched: Annotated[
        bool,
        typer.Option(
            "--unlatched",
            help="Only the trials whose mechanism no latch holds (what an estimator's start "
            "costs where nothing resists it).",
        ),
    ] = False,
    json_output: JsonOutput = False,
) -> None:
    """Every method on a randomized suite of one-DoF mechanisms (docs/benchmark.md).

    Writes `OUT/METHOD/TRIAL.json` (and `.npz`) per trial, `OUT/summary.json`,
    `OUT/summary.md` and plots. Resumable: trials already journaled are skipped, so rerun the
    same command after an interruption.
    """
    import pliant.experiments.bench as benchmark  # matplotlib only when needed

    started = time.perf_counter()
    out = out if out is not None else Path("results/bench") / suite
    try:
        names = None if methods is None else [name.strip() for name in methods.split(",")]
        chosen = benchmark.method_names(names)
        picked = None if families is None else [name.strip() for name in families.split(",")]
        suite_def(suite)  # a bad name fails here, before any output
        writable("--out", out)  # once the input is known good, before drawing the suite
        drawing = f"drawing suite {suite} (checking that each trial has a start)"
        if not common.progress_console.is_terminal:
            progress(drawing)
        with common.progress_console.status(drawing):
            drawn = suite_trials(suite, trials, picked, workers)
        if unlatched:
            drawn = [trial for trial in drawn if not trial.spec.mechanism.latch.breakaway_force_n]
        described = suite_description(suite, len(drawn), picked)
        benchmark.run_bench(
            [(trial.name, trial.spec) for trial in drawn],
            out,
            chosen,
            workers,
            scheduler=scheduler,
            suite=described,
            redraws={trial.name: trial.redraws for trial in drawn},
        )
        summary = benchmark.summarize_bench(out)
    except ParameterError as error:
        fail(str(error), 2)
    except PlacementError as error:  # the suite's ranges and the robot's reach disagree
        fail(f"cannot draw suite {suite}: {error}", 1)
    except KeyboardInterrupt:
        fail(f"interrupted; finished trials are kept in {out}: rerun to resume", INTERRUPTED)
    except RunnerError as error:
        fail(f"{error}; finished trials are kept in {out}: rerun to resume", 1)
    _summary(summary, out / benchmark.SUMMARY_MD, json_output)
    progress(f"{out}: {time.perf_counter() - started:.0f} s wall")
    errors = sum(stats["outcomes"][journal.ERROR] for stats in summary["methods"].values())
    if errors:
        fail(f"{plural(errors, 'trial')} raised errors (tracebacks in their records)", 1)


def figures(
    out: Annotated[Path, typer.Option(help="Directory for the figures.", file_okay=False)] = Path(
        "results/reproduce"
    ),
    workers: Annotated[
        int,
        typer.Option(help="Worker processes for the four trials.", show_default="up to 4", min=1),
    ] = min(4, CPUS),
) -> None:
    """Make the figures (Fig. 5, 6, 7 and their numbers) into OUT, as at the end of reproduce."""
    writable("--out", out)
    _make_figures(out, workers)


def gains(
    out: Annotated[Path, typer.Option(help="Study directory.", file_okay=False)] = Path(
        "results/gains"
    ),
    workers: Workers = CPUS,
    json_output: JsonOutput = False,
) -> None:
    """The gain study of docs/controller.md §3–4: the dampings of eq. (1) and (4) against the
    grasp's stiffness, in closed loop.

    Writes a record per case under `OUT/translation/` and `OUT/rotation/`, `OUT/gains.json`,
    `OUT/gains.md` and `OUT/gains.png`. Resumable: rerun the same command after an
    interruption.
    """
    from pliant.experiments import gains as study  # matplotlib only when needed

    started = time.perf_counter()
    try:
        writable("--out", out)
        summary = study.run_gains(out, workers)
    except ParameterError as error:
        fail(str(error), 2)
    except KeyboardInterrupt:
        fail(f"interrupted; finished cases are kept in {out}: rerun to resume", INTERRUPTED)
    except RunnerError as error:
        fail(f"{error}; finished cases are kept in {out}: rerun to resume", 1)
    _summary(summary, out / study.SUMMARY_MD, json_output)
    progress(f"{out}: {time.perf_counter() - started:.0f} s wall")
    errors = sum(row["outcome"] == journal.ERROR for row in summary["cases"])
    if errors:
        fail(f"{plural(errors, 'case')} raised errors (tracebacks in their records)", 1)
