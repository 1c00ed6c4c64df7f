"""The paper's experiment (Sec. III-C) as a reproducible set of trials, run in parallel.

"The robot is always placed roughly in front of the device. The initial movement direction is
set to d0 = (0, sin(−π/4), sin(−π/4)) [...]. The desired opening speed v_d is randomly varied
between 0.01 m/s and 0.05 m/s, the moving average window for the SMA is chosen out of the
interval T_MA ∈ [0.3, 1.0] s. [...] all of the performed tests (20 for each device) have been
successful." (Sec. III-C), and the projection ablation of Fig. 6/7: the drawer with its 20 N
break-away force opened with and without eq. (3).

:func:`paper_protocol` and :func:`projection_ablation` draw the trials, :func:`run_protocol`
runs them over processes into a resumable journal (:mod:`pliant.experiments.journal`), and
:func:`summarize` turns the journal into ``summary.json`` and ``summary.md``. The runner itself,
:func:`run_trials`, takes any named trials (:class:`Job`) and runs them on local processes or on
a Dask cluster; the benchmark (:mod:`pliant.experiments.bench`) uses it too.
"""

from __future__ import annotations

import math
import os
import signal
import statistics
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from pliant.errors import ParameterError, PliantError
from pliant.experiments import journal
from pliant.experiments.trial import OUTCOMES, TrialResult, TrialSpec, run_trial
from pliant.sim.mechanisms import PRESETS
from pliant.sim.stance import Placement

DEVICES = ("drawer", "cupboard_door", "microwave_door")
"""The paper's three devices, by their preset names."""

OFFSET_M = 0.05
"""Placement: forward and lateral offsets ~ U[−OFFSET_M, OFFSET_M] [m] ("roughly in front").
Every corner of the offset/yaw box places without PlacementError for all three presets."""

YAW_RAD = math.radians(10.0)
"""Placement: extra heading ~ U[−YAW_RAD, YAW_RAD] [rad]."""

V_D_RANGE_M_S = (0.01, 0.05)
"""v_d ~ U[0.01, 0.05] m/s (Sec. III-C)."""

WINDOW_RANGE_S = (0.3, 1.0)
"""T_MA ~ U[0.3, 1.0] s (Sec. III-C)."""

D0_ERROR_RAD = math.pi / 4
"""Angle between d0 and the true initial opening direction [rad] (Sec. III-C: "≈ 45°")."""

D0_ROLL_RAD = 0.0
"""d0 tilted downward from the opening direction (see :func:`paper_protocol`)."""

ABLATION_DEVICE = "drawer"
ABLATION_LABELS = ("with_projection", "without_projection")
"""Device names of the ablation's two arms: eq. (3) on, and the plain eq. (1)."""

ABLATION_DIR = "ablation"
"""Sub-directory of a reproduce run holding the projection ablation's journal."""

_ABLATION_STREAM = len(DEVICES)  # random stream of the ablation, after those of the devices

SCHEDULER_TIMEOUT_S = 10.0
"""Time allowed to connect to a Dask scheduler [s]."""

SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"


# ----------------------------------------------------------------------------- the trials


def _draw(seed: int, stream: int, index: int) -> tuple[Placement, float, float, int]:
    """Placement, v_d [m/s], T_MA [s] and sensor seed of trial ``index`` of ``stream``.

    Each trial has its own generator ``default_rng((seed, stream, index))``, so trial i of a
    device is the same whatever the number of trials per device (and a resumed run with more
    trials extends the journal consistently).
    """
    rng = np.random.default_rng((seed, stream, index))
    placement = Placement(
        forward_m=float(rng.uniform(-OFFSET_M, OFFSET_M)),
        lateral_m=float(rng.uniform(-OFFSET_M, OFFSET_M)),
        yaw_rad=float(rng.uniform(-YAW_RAD, YAW_RAD)),
    )
    v_d = float(rng.uniform(*V_D_RANGE_M_S))
    window = float(rng.uniform(*WINDOW_RANGE_S))
    return placement, v_d, window, int(rng.integers(0, 2**31 - 1))


def _check_count(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def paper_protocol(trials_per_device: int = 20, seed: int = 2010) -> list[tuple[str, TrialSpec]]:
    """The trials of Sec. III-C: ``trials_per_device`` for each of :data:`DEVICES`.

    Each trial: the preset device; a random placement (forward and lateral offsets
    ~ U[−0.05, 0.05] m, yaw ~ U[−10°, 10°]); v_d ~ U[0.01, 0.05] m/s; T_MA ~ U[0.3, 1.0] s;
    d0 at 45° from the true opening direction, tilted downward; its own sensor seed; the one
    parameter set of :mod:`pliant.experiments.params` (method "gated": eq. (3) on, gated estimator).

    Frames: the paper's robot frame has y along the robot's forward axis and z up, so its
    d0 = (0, sin(−π/4), sin(−π/4)) is 45° between −y, "towards the robot" (the opening
    direction of the drawer, and of a door at its handle when closed), and −z, "down". Here
    that is ``d0_error_rad = π/4`` about the true tangent with ``d0_roll_rad = 0`` (downward),
    see :func:`pliant.experiments.trial.initial_direction`.

    Args:
        trials_per_device: trials per device, >= 1 (the paper: 20).
        seed: seed of the draws; the list is a function of (trials_per_device, seed).

    Returns:
        (device name, spec) pairs, device by device, in index order.
    """
    count = _check_count("trials_per_device", trials_per_device)
    return [
        (device, _protocol_spec(device, seed, stream, index))
        for stream, device in enumerate(DEVICES)
        for index in range(count)
    ]


def _protocol_spec(
    device: str, seed: int, stream: int, index: int, project: bool | None = None
) -> TrialSpec:
    """Trial ``index`` of ``stream``: a preset with the protocol's draws and its fixed d0."""
    placement, v_d, window, sensor_seed = _draw(seed, stream, index)
    return TrialSpec(
        PRESETS[device](),
        placement=placement,
        v_d_m_s=v_d,
        window_s=window,
        d0_error_rad=D0_ERROR_RAD,
        d0_roll_rad=D0_ROLL_RAD,
        project=project,
        seed=sensor_seed,
    )


def protocol_description(trials_per_device: int = 20, seed: int = 2010) -> dict[str, Any]:
    """The ranges and seed of :func:`paper_protocol`, JSON-ready (for ``summary.json``)."""
    return {
        "name": "paper_protocol",
        "devices": list(DEVICES),
        "trials_per_device": trials_per_device,
        "seed": seed,
        "forward_m": [-OFFSET_M, OFFSET_M],
        "lateral_m": [-OFFSET_M, OFFSET_M],
        "yaw_deg": [-math.degrees(YAW_RAD), math.degrees(YAW_RAD)],
        "v_d_m_s": list(V_D_RANGE_M_S),
        "window_s": list(WINDOW_RANGE_S),
        "d0_error_deg": math.degrees(D0_ERROR_RAD),
        "d0_roll_deg": math.degrees(D0_ROLL_RAD),
        "project": True,
        "method": "gated",
    }


def projection_ablation(seed: int = 2010, trials: int = 5) -> list[tuple[str, TrialSpec]]:
    """The drawer with its 20 N break-away force, with and without eq. (3) (Fig. 6/7).

    ``trials`` pairs; both trials of a pair share placement, v_d, T_MA and sensor seed (drawn
    as in :func:`paper_protocol`, from a stream of their own), so they differ only in the
    projection. Device names are :data:`ABLATION_LABELS`.
    """
    count = _check_count("trials", trials)
    return [
        (label, _protocol_spec(ABLATION_DEVICE, seed, _ABLATION_STREAM, index, project))
        for label, project in zip(ABLATION_LABELS, (True, False), strict=True)
        for index in range(count)
    ]


def ablation_description(seed: int = 2010, trials: int = 5) -> dict[str, Any]:
    """The ranges and seed of :func:`projection_ablation`, JSON-ready."""
    return {
        **protocol_description(trials, seed),
        "name": "projection_ablation",
        "devices": list(ABLATION_LABELS),
        "mechanism": ABLATION_DEVICE,
        "project": {"with_projection": True, "without_projection": False},
    }


# ------------------------------------------------------------------------------ running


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
    """Whether ``job`` has a record (other than an error) for this very trial.

    A record of another trial under the same name means the folder belongs to another run:
    ParameterError, rather than mixing the two.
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
    return record.get("result", {}).get("outcome") != journal.ERROR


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
    written atomically. Trials already journaled (with a result, not an error) are skipped, so
    an interrupted run loses no finished trial: run it again to resume.

    Args:
        jobs: the trials, with unique names.
        out_dir: the journal folder (created if needed).
        workers: local worker processes (spawned), >= 1; 1 runs the trials in this process.
            Ignored with ``scheduler``.
        progress: show a rich progress bar.
        label: the progress bar's text.
        scheduler: address of a Dask distributed scheduler (``tcp://host:8786``) to run the
            trials on its workers instead (needs the ``cluster`` extra); journaled here.
        plan: written after the journal has been checked, before any trial runs.

    Returns:
        ``{"ran": [names], "skipped": [names], "outcomes": {name: outcome of those that ran},
        "wall_time_s": ...}``.

    Raises:
        ParameterError: bad arguments, or a journal of another run in ``out_dir``.
        RunnerError: a worker process died or the cluster failed (the journal is kept).
    """
    started = time.perf_counter()
    folder = Path(out_dir)
    count = _check_count("workers", workers if workers is not None else 1)
    names = [journal.check_name(job.name) for job in jobs]
    if len(set(names)) != len(names):
        raise ParameterError("trial names must be unique")
    pending, skipped = [], []
    for job in jobs:
        if _finished(folder, job):
            skipped.append(job.name)
        else:
            pending.append(job)
    if plan is not None:
        journal.write_json(plan.path, plan.content)
    outcomes: dict[str, str] = {}
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, disable=not progress) as bar:
        text = f"{label}: {len(pending)} trials" + (
            f" ({len(skipped)} already done)" if skipped else ""
        )
        task = bar.add_task(text, total=len(pending))

        def done(job: Job, executed: Executed) -> None:
            outcomes[job.name] = _journal(folder, job, executed)
            failed = sum(value != "opened" for value in outcomes.values())
            bar.update(task, advance=1, description=f"{text}, {failed} not opened")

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


def _worker_init() -> None:
    """Ctrl-C ends a worker at once and quietly (its trial is lost, the journal is not)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _run_pool(jobs: list[Job], workers: int, done: Callable[[Job, Executed], None]) -> None:
    """Run ``jobs`` on ``workers`` spawned processes, calling ``done(job, executed)`` each."""
    context = get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_worker_init) as pool:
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


def _protocol_jobs(trials: Sequence[tuple[str, TrialSpec]]) -> list[Job]:
    """Jobs named ``<device>-<k>``, k counted per device in list order."""
    counts: dict[str, int] = {}
    jobs = []
    for device, spec in trials:
        if not isinstance(device, str) or not device or "/" in device or os.sep in device:
            raise ParameterError(f"device names must be non-empty file names, got {device!r}")
        if not isinstance(spec, TrialSpec):
            raise ParameterError(f"trials must hold (device, TrialSpec) pairs, got {spec!r}")
        index = counts.get(device, 0)
        counts[device] = index + 1
        name = journal.trial_name(device, index)
        jobs.append(Job(name, spec, spec.describe(), {"device": device, "index": index}))
    return jobs


def run_protocol(
    trials: Sequence[tuple[str, TrialSpec]],
    out_dir: str | os.PathLike[str],
    workers: int | None = os.cpu_count(),
    progress: bool = True,
    description: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Run ``trials`` over worker processes into the journal of ``out_dir``, resumably.

    Trial k of a device is journaled as ``<device>-<k>`` (k counted in list order) in
    ``out_dir/trials`` by :func:`run_trials`: a JSON record (spec, result summary, device,
    index) and the time series. Trials already journaled (with a result, not an error) are
    skipped: run it again to resume. The plan (``description`` and the trial names) is written
    to ``out_dir/protocol.json`` for :func:`summarize`.

    Args:
        trials: (device name, spec) pairs, e.g. from :func:`paper_protocol`.
        out_dir: the run directory (created if needed).
        workers: worker processes (spawned), >= 1; 1 runs the trials in this process.
        progress: show a rich progress bar.
        description: what the trials are (ranges, seed), stored with the plan.

    Returns:
        As :func:`run_trials`.
    """
    out = Path(out_dir)
    jobs = _protocol_jobs(trials)
    plan = Plan(
        out / journal.PLAN_FILE,
        {"description": dict(description or {}), "trials": [job.name for job in jobs]},
    )
    return run_trials(jobs, out / journal.TRIALS_DIR, workers, progress, out.name, plan=plan)


# ----------------------------------------------------------------------------- summary

_ALL_OUTCOMES = (*OUTCOMES, journal.ERROR)


def metric_values(records: list[dict[str, Any]], key: str) -> list[float]:
    """The non-None values of ``key`` (a metric, or ``time_to_open_s``) over ``records``."""
    values = []
    for record in records:
        result = record["result"]
        value = result.get(key) if key == "time_to_open_s" else result["metrics"].get(key)
        if value is not None:
            values.append(float(value))
    return values


def median_or_none(values: list[float]) -> float | None:
    """The median of ``values``, None if there are none."""
    return statistics.median(values) if values else None


def outcome_counts(records: list[dict[str, Any]]) -> dict[str, int]:
    """How many of ``records`` ended in each outcome (every outcome and ``error`` listed)."""
    outcomes = dict.fromkeys(_ALL_OUTCOMES, 0)
    for record in records:
        outcome = record["result"]["outcome"]
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
    return outcomes


def _maximum(values: list[float]) -> float | None:
    return max(values) if values else None


def _stats(records: list[dict[str, Any]], missing: int) -> dict[str, Any]:
    """Counts and force/time statistics of ``records`` (None values ignored; None if none)."""
    outcomes = outcome_counts(records)
    peak_perp = metric_values(records, "peak_f_perp_n")
    persistent = metric_values(records, "persistent_f_perp_n")
    peak_force = metric_values(records, "peak_force_n")
    return {
        "trials": len(records),
        "successes": outcomes["opened"],
        "missing": missing,
        "outcomes": outcomes,
        "median_peak_f_perp_n": median_or_none(peak_perp),
        "max_peak_f_perp_n": _maximum(peak_perp),
        "median_persistent_f_perp_n": median_or_none(persistent),
        "max_persistent_f_perp_n": _maximum(persistent),
        "median_peak_force_n": median_or_none(peak_force),
        "max_peak_force_n": _maximum(peak_force),
        "median_time_to_open_s": median_or_none(metric_values(records, "time_to_open_s")),
        "median_direction_convergence_s": median_or_none(
            metric_values(records, "direction_convergence_s")
        ),
    }


def summarize(out_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """Summarize the journal of ``out_dir`` into ``summary.json`` and ``summary.md``.

    Statistics per device and in total, over every journaled trial, failures included (their
    forces count too; time to open counts only the opened ones). ``missing`` counts trials of
    the plan (``protocol.json``) without a record. A projection ablation journaled in
    ``out_dir/ablation`` is summarized under ``"projection_ablation"``.

    Returns:
        ``{"devices": {name: stats}, "total": stats, "protocol": description,
        "failures": [...], "projection_ablation": ... (if any)}``.
    """
    out = Path(out_dir)
    records = journal.read_records(out)
    plan_path = out / journal.PLAN_FILE
    plan = journal.read_json(plan_path) if plan_path.is_file() else {}
    planned: list[str] = list(plan.get("trials", []))
    journaled = {journal.trial_name(r["device"], r["index"]) for r in records}
    devices = list(dict.fromkeys([name.rsplit("-", 1)[0] for name in planned]))
    devices += sorted({r["device"] for r in records} - set(devices))

    def missing(device: str | None) -> int:
        return sum(
            name not in journaled and (device is None or name.rsplit("-", 1)[0] == device)
            for name in planned
        )

    summary: dict[str, Any] = {
        "devices": {
            device: _stats([r for r in records if r["device"] == device], missing(device))
            for device in devices
        },
        "total": _stats(records, missing(None)),
        "protocol": plan.get("description", {}),
        "failures": [
            {
                "trial": journal.trial_name(r["device"], r["index"]),
                "outcome": r["result"]["outcome"],
                "reason": r["result"]["reason"],
            }
            for device in devices
            for r in records
            if r["device"] == device and r["result"]["outcome"] != "opened"
        ],
    }
    if (out / ABLATION_DIR / journal.TRIALS_DIR).is_dir():
        summary["projection_ablation"] = summarize(out / ABLATION_DIR)
    journal.write_json(out / SUMMARY_JSON, summary)
    journal.write_text(out / SUMMARY_MD, markdown(summary))
    return journal.json_ready(summary)


def _number(value: float | None, digits: int = 1) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def markdown(summary: Mapping[str, Any]) -> str:
    """The summary as markdown: the results table, the failures, the ablation if any."""
    header = (
        "| device | successes/trials | peak f⊥ median / max [N] | persistent f⊥ median [N] "
        "| peak ‖f‖ median / max [N] | time to open median [s] |\n"
        "|---|---|---|---|---|---|\n"
    )
    rows = []
    for name, stats in [*summary["devices"].items(), ("**total**", summary["total"])]:
        count = f"{stats['successes']}/{stats['trials']}"
        if stats["missing"]:
            count += f" ({stats['missing']} missing)"
        rows.append(
            f"| {name} | {count} "
            f"| {_number(stats['median_peak_f_perp_n'])} / {_number(stats['max_peak_f_perp_n'])} "
            f"| {_number(stats['median_persistent_f_perp_n'])} "
            f"| {_number(stats['median_peak_force_n'])} / {_number(stats['max_peak_force_n'])} "
            f"| {_number(stats['median_time_to_open_s'])} |\n"
        )
    text = header + "".join(rows)
    if summary["failures"]:
        text += "\nNot opened:\n\n" + "".join(
            f"- {f['trial']}: {f['outcome']} ({f['reason']})\n" for f in summary["failures"]
        )
    ablation = summary.get("projection_ablation")
    if ablation:
        text += (
            "\nProjection ablation (drawer, 20 N break-away; Fig. 6/7):\n\n"
            "| eq. (3) | successes/trials | persistent f⊥ median / max [N] "
            "| peak f⊥ median [N] |\n|---|---|---|---|\n"
        )
        for name, stats in ablation["devices"].items():
            text += (
                f"| {name} | {stats['successes']}/{stats['trials']} "
                f"| {_number(stats['median_persistent_f_perp_n'])} / "
                f"{_number(stats['max_persistent_f_perp_n'])} "
                f"| {_number(stats['median_peak_f_perp_n'])} |\n"
            )
    return text
