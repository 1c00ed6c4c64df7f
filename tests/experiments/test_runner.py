"""Tests of pliant.experiments.runner: jobs into a resumable journal, in this process, on a
worker pool or on a (stand-in) Dask scheduler; errors journaled, other runs refused."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import types
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.experiments import journal, runner
from pliant.experiments.runner import (
    SCHEDULER_TIMEOUT_S,
    Executed,
    Job,
    Plan,
    RunnerError,
    execute_trial,
    remaining_s,
    run_trials,
)
from pliant.experiments.trial import TrialResult, TrialSpec
from pliant.sim.mechanisms import Mechanism, Prismatic, cupboard_door, drawer

SHORT_S = 0.3  # simulated seconds of a journal-test trial


def short(mechanism: Mechanism | None = None, seed: int = 0) -> TrialSpec:
    return TrialSpec(drawer() if mechanism is None else mechanism, seed=seed, time_limit_s=SHORT_S)


def unreachable() -> TrialSpec:
    """A drawer whose handle is 2.5 m up: its World raises PlacementError."""
    mech = Prismatic(axis=(-1.0, 0.0, 0.0), handle_position_m=(0.765, 0.0, 2.5), travel_m=0.3)
    return TrialSpec(mech, time_limit_s=SHORT_S)


def job(name: str, spec: TrialSpec, **tags: object) -> Job:
    return Job(name, spec, spec.describe(), {"trial": name, **tags})


def stub_result(spec: TrialSpec) -> TrialResult:
    """A result without simulation, for tests of the journal rather than of the trial."""
    return TrialResult(
        outcome="timeout",
        reason="stub",
        opening=0.0,
        goal=float(spec.goal),
        time_to_open_s=None,
        sim_time_s=0.0,
        wall_time_s=0.0,
        metrics={"peak_force_n": 1.0},
        series={"t_s": np.arange(3.0)},
    )


@pytest.fixture
def stubbed(monkeypatch: pytest.MonkeyPatch) -> list[TrialSpec]:
    """run_trial replaced by :func:`stub_result` in this process; returns the specs it ran."""
    ran: list[TrialSpec] = []

    def run(spec: TrialSpec) -> TrialResult:
        ran.append(spec)
        return stub_result(spec)

    monkeypatch.setattr(runner, "run_trial", run)
    return ran


def read(folder: Path, name: str) -> dict:
    return json.loads(journal.record_file(folder, name).read_text())


def only_records(folder: Path) -> list[str]:
    return sorted(
        path.name for path in folder.rglob("*") if path.is_file() and path.name != journal.LOCK_FILE
    )


# ----------------------------------------------------------------------------- arguments


def test_bad_arguments_raise(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="workers"):
        run_trials([], tmp_path, workers=0)
    with pytest.raises(ParameterError, match="workers"):
        run_trials([], tmp_path, workers=True)
    spec = short()
    with pytest.raises(ParameterError, match="unique"):
        run_trials([job("a", spec), job("a", spec)], tmp_path, progress=False)
    with pytest.raises(ParameterError, match="trial names must be"):
        run_trials([job("../a", spec)], tmp_path, progress=False)
    assert not any(tmp_path.iterdir())  # nothing written, nothing ran


def test_one_worker_or_one_trial_runs_in_this_process(
    tmp_path: Path, stubbed: list[TrialSpec], monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_pool(*args: object, **kwargs: object) -> None:
        raise AssertionError("no worker pool expected")

    monkeypatch.setattr(runner, "ProcessPoolExecutor", no_pool)
    specs = [short(seed=seed) for seed in range(3)]
    report = run_trials([job(f"t{i}", s) for i, s in enumerate(specs)], tmp_path, 1, False)
    assert stubbed == specs  # in order, here (the stub exists in this process only)
    assert report["ran"] == ["t0", "t1", "t2"] and report["skipped"] == []
    assert report["outcomes"] == dict.fromkeys(["t0", "t1", "t2"], "timeout")
    run_trials([job("t3", short(seed=3))], tmp_path, workers=4, progress=False)
    run_trials([job("t4", short(seed=4))], tmp_path, workers=None, progress=False)
    assert len(stubbed) == 5


# ----------------------------------------------------------------------------- the journal


def test_trials_run_on_a_worker_pool_and_are_journaled(tmp_path: Path) -> None:
    jobs = [
        job("drawer-0", short(), device="drawer", index=0),
        job("door/cupboard-0", short(cupboard_door()), device="cupboard_door", index=0),
        job("drawer-1", unreachable(), device="drawer", index=1),
    ]
    report = run_trials(jobs, tmp_path, workers=2, progress=False)
    names = ["drawer-0", "door/cupboard-0", "drawer-1"]
    assert sorted(report["ran"]) == sorted(names) and report["skipped"] == []
    assert report["outcomes"] == {
        "drawer-0": "timeout",
        "door/cupboard-0": "timeout",
        "drawer-1": "error",
    }
    assert report["wall_time_s"] > 0.0
    records = {name: read(tmp_path, name) for name in names}
    first = records["drawer-0"]
    assert first["device"] == "drawer" and first["index"] == 0 and first["trial"] == "drawer-0"
    assert first["spec"] == journal.json_ready(jobs[0].description)
    assert first["result"]["outcome"] == "timeout"
    assert first["result"]["metrics"]["peak_force_n"] > 0.0
    assert first["series"] == "drawer-0.npz"
    with np.load(journal.series_file(tmp_path, "drawer-0")) as series:
        assert series["t_s"].shape == (30,)  # 0.3 s sampled every 10 ms
    assert (tmp_path / "door" / "cupboard-0.npz").is_file()
    failed = records["drawer-1"]
    assert "PlacementError" in failed["result"]["reason"]
    assert failed["series"] is None and "PlacementError" in failed["traceback"]
    assert only_records(tmp_path) == sorted(
        ["drawer-0.json", "drawer-0.npz", "cupboard-0.json", "cupboard-0.npz", "drawer-1.json"]
    )


def test_resume_runs_only_missing_and_failed_trials(tmp_path: Path) -> None:
    jobs = [
        job("drawer-0", short()),
        job("drawer-1", short(seed=1)),
        job("drawer-2", unreachable()),
    ]
    first = run_trials(jobs, tmp_path, workers=1, progress=False)
    assert first["outcomes"]["drawer-2"] == journal.ERROR
    kept = journal.record_file(tmp_path, "drawer-0")
    mtime = kept.stat().st_mtime_ns
    journal.record_file(tmp_path, "drawer-1").unlink()
    second = run_trials(jobs, tmp_path, workers=1, progress=False)
    # the deleted trial runs again, and so does the error; the finished one is kept
    assert sorted(second["ran"]) == ["drawer-1", "drawer-2"]
    assert second["skipped"] == ["drawer-0"]
    assert set(second["outcomes"]) == {"drawer-1", "drawer-2"}
    assert kept.stat().st_mtime_ns == mtime
    assert read(tmp_path, "drawer-1")["result"]["outcome"] == "timeout"


def test_a_damaged_or_missing_series_is_run_again(tmp_path: Path, stubbed: list[TrialSpec]) -> None:
    """Resume trusts a record only with its whole series: a truncated or missing .npz is a
    trial to run again, not one done."""
    jobs = [job(f"drawer-{k}", short(seed=k)) for k in range(3)]
    run_trials(jobs, tmp_path, workers=1, progress=False)
    truncated = journal.series_file(tmp_path, "drawer-1")
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])
    journal.series_file(tmp_path, "drawer-2").unlink()
    again = run_trials(jobs, tmp_path, workers=1, progress=False)
    assert again["skipped"] == ["drawer-0"]
    assert again["ran"] == ["drawer-1", "drawer-2"]
    for name in ("drawer-1", "drawer-2"):
        assert journal.series_intact(journal.series_file(tmp_path, name))


def test_an_error_in_a_trial_is_journaled_with_its_traceback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def explode(spec: TrialSpec) -> TrialResult:
        raise RuntimeError("boom in the set-up")

    monkeypatch.setattr(runner, "run_trial", explode)
    spec = short()
    report = run_trials([job("drawer-0", spec, device="drawer")], tmp_path, 1, False)
    assert report["outcomes"] == {"drawer-0": journal.ERROR}
    record = read(tmp_path, "drawer-0")
    assert record["device"] == "drawer" and record["spec"] == journal.json_ready(spec.describe())
    result = record["result"]
    assert result["outcome"] == journal.ERROR
    assert result["reason"] == "RuntimeError: boom in the set-up"
    assert result["goal"] == spec.goal and result["metrics"] == {}
    assert result["opening"] is None and result["time_to_open_s"] is None
    assert result["wall_time_s"] >= 0.0
    trace = record["traceback"]
    assert trace.startswith("Traceback (most recent call last)")
    assert "in explode" in trace and trace.rstrip().endswith("RuntimeError: boom in the set-up")
    assert record["series"] is None
    assert not journal.series_file(tmp_path, "drawer-0").exists()


def test_execute_trial_returns_what_a_trial_raised(monkeypatch: pytest.MonkeyPatch) -> None:
    executed = execute_trial(unreachable())  # the real PlacementError of the World
    assert isinstance(executed, Executed) and executed.result is None
    assert executed.error is not None and executed.error.startswith("PlacementError: ")
    assert executed.traceback is not None and "PlacementError" in executed.traceback
    assert executed.wall_time_s >= 0.0

    def explode(spec: TrialSpec) -> TrialResult:
        raise ValueError("no such handle")

    monkeypatch.setattr(runner, "run_trial", explode)
    executed = execute_trial(short())
    assert executed.result is None and executed.error == "ValueError: no such handle"
    assert "in explode" in executed.traceback

    monkeypatch.setattr(runner, "run_trial", stub_result)
    executed = execute_trial(short())
    assert executed.error is None and executed.traceback is None
    assert executed.result is not None and executed.result.reason == "stub"


def test_execute_trial_lets_an_interrupt_through(monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(spec: TrialSpec) -> TrialResult:
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_trial", interrupted)
    with pytest.raises(KeyboardInterrupt):
        execute_trial(short())


def test_a_journal_of_another_run_is_refused(tmp_path: Path, stubbed: list[TrialSpec]) -> None:
    run_trials([job("drawer-0", short())], tmp_path, workers=1, progress=False)
    before = journal.record_file(tmp_path, "drawer-0").read_bytes()
    other = job("drawer-0", short(seed=1))  # same name, another trial
    with pytest.raises(ParameterError, match="different trial"):
        run_trials([job("drawer-1", short()), other], tmp_path, workers=1, progress=False)
    assert len(stubbed) == 1  # neither job of the refused run ran
    assert journal.record_file(tmp_path, "drawer-0").read_bytes() == before
    assert not journal.record_file(tmp_path, "drawer-1").exists()
    # the same description with other tags is the same trial
    again = Job("drawer-0", short(), short().describe(), {"note": "resumed"})
    assert run_trials([again], tmp_path, workers=1, progress=False)["skipped"] == ["drawer-0"]


def test_a_second_run_on_a_folder_in_use_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """While a run works on a folder, another run on it is refused at once, naming the pid;
    it neither runs the trials again nor touches the journal."""
    refused: list[str] = []

    def run(spec: TrialSpec) -> TrialResult:
        with pytest.raises(ParameterError) as raised:
            run_trials([job("b", short(seed=1))], tmp_path, workers=1, progress=False)
        refused.append(str(raised.value))
        return stub_result(spec)

    monkeypatch.setattr(runner, "run_trial", run)
    run_trials([job("a", short())], tmp_path, workers=1, progress=False)
    assert len(refused) == 1
    assert f"is in use by another run (pid {os.getpid()})" in refused[0]
    assert not journal.record_file(tmp_path, "b").exists()
    assert read(tmp_path, "a")["result"]["outcome"] == "timeout"


def test_the_lock_of_a_killed_run_is_taken_over(tmp_path: Path, stubbed: list[TrialSpec]) -> None:
    """A run killed while holding the folder leaves its lock file; the next run takes it."""
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, pathlib; from pliant.experiments import journal\n"
            "with journal.locked(pathlib.Path(sys.argv[1])):\n"
            "    print('held', flush=True); sys.stdin.read()",
            str(tmp_path),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout is not None and holder.stdout.readline() == "held\n"
    with pytest.raises(ParameterError, match=f"pid {holder.pid}"):
        run_trials([job("a", short())], tmp_path, workers=1, progress=False)
    holder.kill()
    holder.wait()
    assert (tmp_path / journal.LOCK_FILE).read_text() == f"{holder.pid}\n"  # stale, left
    assert run_trials([job("a", short())], tmp_path, workers=1, progress=False)["ran"] == ["a"]


def test_the_plan_is_written_once_the_journal_is_known_to_belong_to_the_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "plan.json"
    folder = tmp_path / "trials"
    seen: list[dict | None] = []

    def spy(spec: TrialSpec) -> Executed:
        seen.append(journal.read_json(path) if path.is_file() else None)
        return Executed(stub_result(spec), None, None, 0.0)

    monkeypatch.setattr(runner, "execute_trial", spy)
    jobs = [job("a", short()), job("b", short(seed=1))]
    run_trials(jobs, folder, workers=1, progress=False, plan=Plan(path, {"run": 1}))
    assert seen == [{"run": 1}, {"run": 1}]  # written before the first trial ran

    other = [job("a", short(seed=2))]
    with pytest.raises(ParameterError, match="different trial"):
        run_trials(other, folder, workers=1, progress=False, plan=Plan(path, {"run": 2}))
    assert journal.read_json(path) == {"run": 1}  # the other run's plan never replaced it

    report = run_trials(jobs, folder, workers=1, progress=False, plan=Plan(path, {"run": 3}))
    assert report["ran"] == [] and len(seen) == 2
    assert journal.read_json(path) == {"run": 3}  # written even if nothing is left to run


# ----------------------------------------------------------------------------- progress


def test_where_stderr_is_not_a_terminal_each_finished_trial_is_a_line(
    tmp_path: Path, stubbed: list[TrialSpec], capsys: pytest.CaptureFixture
) -> None:
    run_trials([job("a", short())], tmp_path, workers=1, progress=True, label="smoke")
    captured = capsys.readouterr()
    assert captured.out == ""  # progress is not a result: stdout stays for those
    assert "[1/1] a: timeout, 0:00:00 left" in captured.err
    assert "smoke: 1 trial," in captured.err and "1 trials" not in captured.err
    run_trials([job(f"b{k}", short(seed=k)) for k in range(2)], tmp_path, 1, True, "smoke")
    assert "smoke: 2 trials," in capsys.readouterr().err


def test_the_time_left_is_the_mean_pace_and_does_not_jump() -> None:
    """Two workers, 20 trials of 10 s: pairs end 50 ms apart. From the second trial on, the
    predicted end stays within 40 % of the true one (100 s); the pace of the last updates
    (rich's own column) said 1 s left after the second trial, 85 s after the third."""
    ends = sorted([10.0 * k for k in range(1, 11)] + [10.0 * k + 0.05 for k in range(1, 11)])
    assert remaining_s(0.0, 0, 20) is None and remaining_s(5.0, 0, 20) is None
    predicted = [t + remaining_s(t, done, 20) for done, t in enumerate(ends, start=1)]
    assert all(0.75 * 100.05 <= end <= 1.4 * 100.05 for end in predicted[1:]), predicted
    assert predicted[-1] == ends[-1]  # nothing left at the end


# ----------------------------------------------------------------------------- worker pool


class BrokenPool:
    """A stand-in ProcessPoolExecutor whose workers have all died."""

    instances: ClassVar[list[BrokenPool]] = []

    def __init__(
        self,
        workers: int,
        mp_context: object = None,
        initializer: object = None,
        initargs: tuple = (),
    ) -> None:
        self.workers = workers
        self.shutdowns: list[dict] = []
        BrokenPool.instances.append(self)

    def __enter__(self) -> BrokenPool:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def submit(self, fn: object, *args: object) -> Future:
        future: Future = Future()
        future.set_exception(BrokenProcessPool("a child process terminated abruptly"))
        return future

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        self.shutdowns.append({"wait": wait, "cancel_futures": cancel_futures})


def test_a_dead_worker_process_raises_runner_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    BrokenPool.instances.clear()
    monkeypatch.setattr(runner, "ProcessPoolExecutor", BrokenPool)
    jobs = [job("a", short()), job("b", short(seed=1))]
    with pytest.raises(RunnerError, match="worker process died"):
        run_trials(jobs, tmp_path, workers=5, progress=False)
    (pool,) = BrokenPool.instances
    assert pool.workers == 2  # never more workers than trials
    assert pool.shutdowns == [{"wait": True, "cancel_futures": True}]
    assert not any(tmp_path.glob("*.json"))


# ----------------------------------------------------------------------------- Dask


class StandInFuture:
    def __init__(self, fn, args: tuple, error: Exception | None) -> None:
        self.fn, self.args, self.error = fn, args, error

    def result(self) -> Executed:
        if self.error is not None:
            raise self.error
        return self.fn(*self.args)


class StandInClient:
    """A distributed.Client that runs each task when its result is asked for."""

    instances: ClassVar[list[StandInClient]] = []
    failing: ClassVar[set[int]] = set()  # id() of the specs whose task fails

    def __init__(self, address: str, timeout: str | None = None) -> None:
        self.address, self.timeout = address, timeout
        self.submitted: list[tuple] = []
        self.cancelled: list[StandInFuture] = []
        self.closed = False
        StandInClient.instances.append(self)

    def __enter__(self) -> StandInClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.closed = True

    def submit(self, fn, *args, pure: bool = True) -> StandInFuture:
        self.submitted.append((fn, args, pure))
        error = ConnectionError("worker lost") if id(args[0]) in self.failing else None
        return StandInFuture(fn, args, error)

    def cancel(self, futures: list) -> None:
        self.cancelled.extend(futures)


@pytest.fixture
def dask(monkeypatch: pytest.MonkeyPatch, stubbed: list[TrialSpec]) -> type[StandInClient]:
    """A stand-in ``distributed`` module (no cluster); the trials are stubbed."""
    StandInClient.instances.clear()
    StandInClient.failing = set()
    module = types.ModuleType("distributed")
    module.Client = StandInClient
    module.as_completed = lambda futures: iter(list(futures))
    monkeypatch.setitem(sys.modules, "distributed", module)
    return StandInClient


def children(pid: int) -> list[int]:
    """The pids of the live (not zombie) children of ``pid``, from /proc."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rpartition(")")[2].split()
        except OSError:  # ended meanwhile
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for its new parent to reap it does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads processes from /proc")
def test_the_workers_end_when_their_parent_is_killed() -> None:
    """SIGKILL of the process running a pool (no time to clean up): its workers, busy on a
    long task, and the resource tracker end within seconds, not minutes."""
    script = (
        "import os, time\n"
        "from pliant.experiments.runner import worker_pool\n"
        "pool = worker_pool(2)\n"
        "print(pool.submit(os.getpid).result(), flush=True)\n"
        "busy = [pool.submit(time.sleep, 120) for _ in range(2)]\n"
        "time.sleep(120)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert parent.stdout is not None
        worker = int(parent.stdout.readline())
        deadline = time.monotonic() + 30.0
        while len(children(parent.pid)) < 3 and time.monotonic() < deadline:
            time.sleep(0.1)  # two workers and the resource tracker
        started = children(parent.pid)
        assert worker in started and len(started) >= 3
    finally:
        parent.kill()
        parent.wait()
    deadline = time.monotonic() + 10.0
    while any(alive(pid) for pid in started) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert [pid for pid in started if alive(pid)] == []


def test_a_scheduler_runs_the_trials_and_they_are_journaled_here(
    tmp_path: Path, dask: type[StandInClient], stubbed: list[TrialSpec]
) -> None:
    jobs = [job("a", short()), job("b", short(seed=1))]
    report = run_trials(jobs, tmp_path, workers=1, progress=False, scheduler="tcp://x:8786")
    (client,) = dask.instances
    assert client.address == "tcp://x:8786" and client.timeout == f"{SCHEDULER_TIMEOUT_S}s"
    assert [(fn, args, pure) for fn, args, pure in client.submitted] == [
        (execute_trial, (jobs[0].spec,), False),
        (execute_trial, (jobs[1].spec,), False),
    ]
    assert client.closed and client.cancelled == []
    assert report["ran"] == ["a", "b"] and report["outcomes"] == {"a": "timeout", "b": "timeout"}
    assert read(tmp_path, "b")["result"]["reason"] == "stub"
    assert journal.series_file(tmp_path, "b").is_file()
    # resumed on the scheduler: nothing left to submit
    again = run_trials(jobs, tmp_path, progress=False, scheduler="tcp://x:8786")
    assert again["skipped"] == ["a", "b"] and dask.instances[1].submitted == []


def test_a_cluster_failure_raises_runner_error_and_cancels_the_rest(
    tmp_path: Path, dask: type[StandInClient]
) -> None:
    jobs = [job("a", short()), job("b", short(seed=1)), job("c", short(seed=2))]
    dask.failing = {id(jobs[1].spec)}
    with pytest.raises(RunnerError, match="the cluster failed on b: ConnectionError: worker lost"):
        run_trials(jobs, tmp_path, progress=False, scheduler="tcp://x:8786")
    (client,) = dask.instances
    assert [future.args[0] for future in client.cancelled] == [jobs[2].spec]
    assert client.closed
    assert read(tmp_path, "a")["result"]["outcome"] == "timeout"  # finished: journaled
    assert not journal.record_file(tmp_path, "b").exists()
    assert not journal.record_file(tmp_path, "c").exists()


def test_a_scheduler_needs_distributed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed → ImportError
    with pytest.raises(ParameterError, match="distributed"):
        run_trials([job("a", short())], tmp_path, progress=False, scheduler="tcp://x:8786")
    assert not journal.record_file(tmp_path, "a").exists()


@pytest.mark.parametrize(
    "error", [OSError("refused"), TimeoutError("timed out"), ValueError("bad address")]
)
def test_a_scheduler_that_cannot_be_reached_raises_runner_error(
    tmp_path: Path, dask: type[StandInClient], monkeypatch: pytest.MonkeyPatch, error: Exception
) -> None:
    def unreachable_client(address: str, timeout: str | None = None) -> None:
        raise error

    monkeypatch.setattr(sys.modules["distributed"], "Client", unreachable_client)
    with pytest.raises(RunnerError, match=r"cannot connect to the Dask scheduler at 'tcp://x:1'"):
        run_trials([job("a", short())], tmp_path, progress=False, scheduler="tcp://x:1")
    assert not journal.record_file(tmp_path, "a").exists()


def test_an_unreachable_scheduler_raises_runner_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The real distributed.Client against a closed local port (no cluster is started)."""
    pytest.importorskip("distributed")
    monkeypatch.setattr(runner, "SCHEDULER_TIMEOUT_S", 0.5)
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    with pytest.raises(RunnerError, match="cannot connect to the Dask scheduler"):
        run_trials([job("a", short())], tmp_path, progress=False, scheduler=address)
    assert not journal.record_file(tmp_path, "a").exists()
