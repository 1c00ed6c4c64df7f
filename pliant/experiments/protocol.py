"""The paper's experiment (Sec. III-C) as a reproducible set of trials, run in parallel.

"The robot is always placed roughly in front of the device. The initial movement direction is
set to d0 = (0, sin(−π/4), sin(−π/4)) [...]. The desired opening speed v_d is randomly varied
between 0.01 m/s and 0.05 m/s, the moving average window for the SMA is chosen out of the
interval T_MA ∈ [0.3, 1.0] s. [...] all of the performed tests (20 for each device) have been
successful." (Sec. III-C), and the projection ablation of Fig. 6/7: the drawer with its 20 N
break-away force opened with and without eq. (3).

:func:`paper_protocol` and :func:`projection_ablation` draw the trials, :func:`run_protocol`
runs them over processes into a resumable journal (the runner of
:mod:`pliant.experiments.runner`), and :func:`summarize` turns the journal into ``summary.json``
and ``summary.md``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pliant.control import checks, defaults
from pliant.errors import ParameterError
from pliant.experiments import journal
from pliant.experiments.runner import Job, Plan, run_trials
from pliant.experiments.statistics import (
    maximum_or_none,
    median_or_none,
    metric_values,
    number,
    outcome_counts,
)
from pliant.experiments.trial import TrialSpec
from pliant.sim.mechanisms import PRESETS
from pliant.sim.stance import Placement

DEVICES = ("drawer", "cupboard_door", "microwave_door")
"""The paper's three devices, by their preset names."""

OFFSET_M = 0.05
"""Placement: forward and lateral offsets ~ U[−OFFSET_M, OFFSET_M] [m] ("roughly in front").
Every corner of the offset/yaw box places without PlacementError for all three presets."""

YAW_RAD = math.radians(10.0)
"""Placement: extra heading ~ U[−YAW_RAD, YAW_RAD] [rad]."""

V_D_RANGE_M_S = defaults.PAPER_V_D_RANGE_M_S
"""v_d ~ U[0.01, 0.05] m/s (Sec. III-C)."""

WINDOW_RANGE_S = defaults.PAPER_T_MA_RANGE_S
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
    count = checks.positive_int("trials_per_device", trials_per_device)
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
    count = checks.positive_int("trials", trials)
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
        "max_peak_f_perp_n": maximum_or_none(peak_perp),
        "median_persistent_f_perp_n": median_or_none(persistent),
        "max_persistent_f_perp_n": maximum_or_none(persistent),
        "median_peak_force_n": median_or_none(peak_force),
        "max_peak_force_n": maximum_or_none(peak_force),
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
            f"| {number(stats['median_peak_f_perp_n'])} / {number(stats['max_peak_f_perp_n'])} "
            f"| {number(stats['median_persistent_f_perp_n'])} "
            f"| {number(stats['median_peak_force_n'])} / {number(stats['max_peak_force_n'])} "
            f"| {number(stats['median_time_to_open_s'])} |\n"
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
                f"| {number(stats['median_persistent_f_perp_n'])} / "
                f"{number(stats['max_persistent_f_perp_n'])} "
                f"| {number(stats['median_peak_f_perp_n'])} |\n"
            )
    return text
