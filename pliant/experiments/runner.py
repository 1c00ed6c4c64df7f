"""Run named trials in parallel into a resumable journal: local processes or a Dask cluster.

:func:`run_trials` takes any named trials (:class:`Job`), skips those already journaled, runs the
rest on spawned worker processes (or the tasks of a Dask scheduler) and journals each finished
trial at once (:mod:`pliant.experiments.journal`), so an interrupted run loses no finished trial.
The paper's protocol (:mod:`pliant.experiments.protocol`) and the benchmark
(:mod:`pliant.experiments.bench`) run on it.
"""

from __future__ import annotations

import os
import signal
import threading
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from datetime import timedelta
from multiprocessing import get_context
from pathlib import Path
from typing import Any, NamedTuple

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
)
from rich.text import Text

from pliant.control import checks
from pliant.errors import ParameterError, PliantError
from pliant.experiments import journal
from pliant.experiments.statistics import plural
from pliant.experiments.trial import TrialResult, TrialSpec, run_trial

SCHEDULER_TIMEOUT_S = 10.0
"""Time allowed to connect to a Dask scheduler [s]."""

PARENT_POLL_S = 0.5
"""How often a worker process checks that the process that started it is alive [s]."""


class RunnerError(PliantError):
    """The worker processes or the cluster failed; every trial finished so far is journaled."""


@dataclass(frozen=True, eq=False)
class Job:
    """One trial to run and journal as ``<folder>/<name>.json`` (and ``.npz``).

    Attributes:
        name: the journal name, ``/``-separated file names without suffix (``drawer-3``,
            ``gated/drawer-0007``).
        spec: the trial.
        description: what identifies the trial, JSON-ready: the record's ``"spec"``. A record
            under the same name with another description belongs to another run (refused).
        tags: more fields of the record, JSON-ready (``device``, ``index``, ``method``...).
    """

    name: str
    spec: TrialSpec
    description: Mapping[str, Any]
    tags: Mapping[str, Any]


class Executed(NamedTuple):
    """What running one trial gave: its result, or the error it raised (picklable)."""

    result: TrialResult | None
    error: str | None  # "Type: message" of the exception, None if it ran
    traceback: str | None
    wall_time_s: float


class Plan(NamedTuple):
    """A run's plan, written to ``path`` once the journal is known to belong to the run."""

    path: Path
    content: Mapping[str, Any]


def execute_trial(spec: TrialSpec) -> Executed:
    """Run one trial, catching what it raises. The entry point of worker processes and tasks.

    Any exception of set-up or run (a PlacementError above all) is returned, not raised: the
    trial stays visible in the journal and the summary as outcome ``"error"``, and a resumed
    run tries it again.
    """
    started = time.perf_counter()
    try:
        result = run_trial(spec)
    except Exception as error:  # journaled, never lost: see the docstring
        return Executed(
            None,
            f"{type(error).__name__}: {error}",
            traceback.format_exc(),
            time.perf_counter() - started,
        )
    return Executed(result, None, None, time.perf_counter() - started)


def _journal(folder: Path, job: Job, executed: Executed) -> str:
    """Write the record (and the series) of ``job``; returns its outcome."""
    record: dict[str, Any] = {**job.tags, "spec": job.description}
    if executed.result is None:
        record["result"] = {
            "outcome": journal.ERROR,
            "reason": executed.error,
            "opening": None,
            "goal": job.spec.goal,
            "time_to_open_s": None,
            "sim_time_s": None,
            "wall_time_s": executed.wall_time_s,
            "metrics": {},
        }
        record["traceback"] = executed.traceback
        record["series"] = None
    else:
        series = executed.result.save_series(journal.series_file(folder, job.name))
        record["result"] = executed.result.summary()
        record["series"] = series.name
    journal.write_json(journal.record_file(folder, job.name), record)
    return str(record["result"]["outcome"])


def _finished(folder: Path, job: Job) -> bool:
    """Whether ``job`` has a record (other than an error) for this very trial, whole.

    A record of another trial under the same name means the folder belongs to another run:
    ParameterError, rather than mixing the two. A record whose series file is missing or
    damaged (:func:`pliant.experiments.journal.series_intact`) is not trusted: the trial runs
    again.
    """
    path = journal.record_file(folder, job.name)
    if not path.is_file():
        return False
    record = journal.read_json(path)
    if record.get("spec") != journal.json_ready(job.description):
        raise ParameterError(
            f"{path} holds a different trial than {job.name} of this run; use another "
            "output directory or delete it"
        )
    if record.get("result", {}).get("outcome") == journal.ERROR:
        return False
    return journal.series_intact(journal.series_file(folder, job.name))


def run_trials(
    jobs: Sequence[Job],
    out_dir: str | os.PathLike[str],
    workers: int | None = os.cpu_count(),
    progress: bool = True,
    label: str = "trials",
    scheduler: str | None = None,
    plan: Plan | None = None,
) -> dict[str, Any]:
    """Run ``jobs`` into the journal folder ``out_dir``, resumably, in parallel.

    Each finished trial is journaled at once, by this process, as ``out_dir/<name>.json`` (its
    description, result summary and tags) and ``out_dir/<name>.npz`` (its time series), each
    written atomically. Trials already journaled (with a result, not an error, and a whole
    series file) are skipped, so an interrupted run loses no finished trial: run it again to
    resume. The folder is locked
    for the run (:func:`pliant.experiments.journal.locked`): a second run on it is refused.

    Args:
        jobs: the trials, with unique names.
        out_dir: the journal folder (created if needed).
        workers: local worker processes (spawned), >= 1; 1 runs the trials in this process.
            Ignored with ``scheduler``.
        progress: show a rich progress bar on stderr (a line per finished trial where
            stderr is not a terminal).
        label: the progress bar's text.
        scheduler: address of a Dask distributed scheduler (``tcp://host:8786``) to run the
            trials on its workers instead (needs the ``cluster`` extra); journaled here.
        plan: written after the journal has been checked, before any trial runs.

    Returns:
        ``{"ran": [names], "skipped": [names], "outcomes": {name: outcome of those that ran},
        "wall_time_s": ...}``.

    Raises:
        ParameterError: bad arguments, a journal of another run in ``out_dir``, or another
            run using ``out_dir`` now.
        RunnerError: a worker process died or the cluster failed (the journal is kept).
    """
    started = time.perf_counter()
    folder = Path(out_dir)
    count = checks.positive_int("workers", workers if workers is not None else 1)
    names = [journal.check_name(job.name) for job in jobs]
    if len(set(names)) != len(names):
        raise ParameterError("trial names must be unique")
    with journal.locked(folder):
        pending, skipped = [], []
        for job in jobs:
            if _finished(folder, job):
                skipped.append(job.name)
            else:
                pending.append(job)
        if plan is not None:
            journal.write_json(plan.path, plan.content)
        outcomes: dict[str, str] = {}
        with progress_bar(progress) as bar:
            text = f"{label}: {plural(len(pending), 'trial')}" + (
                f" ({len(skipped)} already done)" if skipped else ""
            )
            task = bar.add_task(text, total=len(pending))
            lines = progress and not bar.console.is_terminal  # a log, not a live bar

            def done(job: Job, executed: Executed) -> None:
                outcomes[job.name] = _journal(folder, job, executed)
                failed = sum(value != "opened" for value in outcomes.values())
                bar.update(task, advance=1, description=f"{text}, {failed} not opened")
                if lines:
                    bar.console.print(_log_line(bar.tasks[task], job, outcomes), markup=False)

            if scheduler is not None:
                _run_dask(pending, scheduler, done)
            elif count == 1 or len(pending) <= 1:
                for job in pending:
                    done(job, execute_trial(job.spec))
            else:
                _run_pool(pending, min(count, len(pending)), done)
        return {
            "ran": [job.name for job in pending],
            "skipped": skipped,
            "outcomes": outcomes,
            "wall_time_s": time.perf_counter() - started,
        }


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes that never outlive the process that made it.

    Ctrl-C ends a worker at once and quietly (its trial is lost, the journal is not). Each
    worker also watches its parent and ends itself once orphaned, within
    :data:`PARENT_POLL_S`: a parent killed outright (SIGKILL, the OOM killer) has no time to
    stop its workers, which would otherwise run on for minutes. The multiprocessing resource
    tracker then ends too, its last client gone.
    """
    return ProcessPoolExecutor(
        workers,
        mp_context=get_context("spawn"),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )


class MeanTimeRemainingColumn(ProgressColumn):
    """Time left at the mean pace since the start (:func:`remaining_s`), or ``-:--:--``.

    Rich's own TimeRemainingColumn extrapolates the pace of the last updates, which jumps by
    minutes with parallel workers: two trials that end together look like a burst of speed,
    a long trial after them like a stall.
    """

    def render(self, task: Task) -> Text:
        """The estimate as ``h:mm:ss``."""
        return Text(_duration(remaining_s(task.elapsed, task.completed, task.total)))


def remaining_s(elapsed_s: float | None, completed: float, total: float | None) -> float | None:
    """Seconds left at the mean pace so far (elapsed / completed × left); None before the
    first completion."""
    if not elapsed_s or not completed or total is None:
        return None
    return elapsed_s / completed * max(total - completed, 0.0)


def _duration(seconds: float | None) -> str:
    """``h:mm:ss``, or ``-:--:--`` for None."""
    return "-:--:--" if seconds is None else str(timedelta(seconds=round(seconds)))


def progress_bar(shown: bool) -> Progress:
    """The progress display of a run, on stderr: text, bar, done/total, elapsed, time left."""
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        MeanTimeRemainingColumn(),
    )
    return Progress(*columns, console=Console(stderr=True), disable=not shown)


def _log_line(task: Task, job: Job, outcomes: Mapping[str, str]) -> str:
    """One line per finished trial where the display is not a terminal (a CI log)."""
    left = _duration(remaining_s(task.elapsed, task.completed, task.total))
    return (
        f"[{int(task.completed)}/{int(task.total or 0)}] {job.name}: {outcomes[job.name]}, "
        f"{left} left"
    )


def _worker_init(parent: int) -> None:
    """In a worker: default Ctrl-C, and a daemon thread that ends it when ``parent`` has gone."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _exit_with_parent(parent: int) -> None:
    """Wait while the worker's parent is ``parent``; once orphaned, end the worker at once."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def _run_pool(jobs: list[Job], workers: int, done: Callable[[Job, Executed], None]) -> None:
    """Run ``jobs`` on ``workers`` spawned processes, calling ``done(job, executed)`` each."""
    with worker_pool(workers) as pool:
        futures: dict[Future[Executed], Job] = {
            pool.submit(execute_trial, job.spec): job for job in jobs
        }
        try:
            while futures:
                finished, _ = wait(futures, return_when=FIRST_COMPLETED)
                for future in finished:
                    done(futures.pop(future), future.result())
        except BrokenProcessPool as error:  # Ctrl-C (workers often die first), the OOM killer
            pool.shutdown(wait=True, cancel_futures=True)
            raise RunnerError("a worker process died") from error
        except BaseException:  # Ctrl-C: stop queued trials, keep the journal
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def _run_dask(jobs: list[Job], address: str, done: Callable[[Job, Executed], None]) -> None:
    """Run ``jobs`` as tasks of the Dask scheduler at ``address``; ``done(job, executed)`` each.

    Tasks run :func:`execute_trial` (importable on the workers: they need pliant installed,
    with the ``sim`` extra); results come back here and are journaled as they complete. On
    Ctrl-C or a failure the remaining tasks are cancelled.
    """
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ParameterError(
            "a scheduler needs the 'distributed' package: pip install 'pliant[cluster]'"
        ) from None
    try:
        client = Client(address, timeout=f"{SCHEDULER_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as error:
        raise RunnerError(f"cannot connect to the Dask scheduler at {address!r}: {error}") from None
    with client:
        futures = {client.submit(execute_trial, job.spec, pure=False): job for job in jobs}
        try:
            for future in as_completed(futures):
                job = futures.pop(future)
                try:
                    executed = future.result()
                except Exception as error:  # a lost worker, a dropped connection...
                    raise RunnerError(
                        f"the cluster failed on {job.name}: {type(error).__name__}: {error}"
                    ) from error
                done(job, executed)
        except BaseException:
            client.cancel(list(futures))
            raise
