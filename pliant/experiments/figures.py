"""The paper's Fig. 5, 6 and 7 (Sec. III-C), redrawn from simulated trials.

* **Fig. 5** — cupboard door, fixed base, d0 45° off: the direction estimate for two SMA windows
  T_MA. Claim: a larger T_MA gives a smoother estimate with more phase lag.
* **Fig. 6** — drawer with a 20 N break-away force, d0 45° down, *without* the projection of
  eq. (3). Claim: f∥ and f⊥ rise with about the same slope; after break-away f∥ vanishes while
  f⊥ stays near 20 N although the estimate has converged.
* **Fig. 7** — the same trial *with* eq. (3). Claim: f⊥ disappears after break-away.

Forces are ground truth: the force the mechanism exerts on the hand, split along and across the
true path tangent (:func:`pliant.experiments.trial.run_trial`). The trials are run by
:func:`make_figures`; the plotting and the numbers are separate functions of a :class:`Run`
so that they can be checked on synthetic data.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from pliant import files
from pliant.experiments.recording import CONVERGED_DEG
from pliant.experiments.runner import worker_pool
from pliant.experiments.trial import TrialResult, TrialSpec, run_trial
from pliant.sim.mechanisms import cupboard_door, drawer

V_D_M_S = 0.03  # attractor speed v_d of every figure [m/s]
D0_ERROR_RAD = math.pi / 4  # d0 45° below the true initial direction (Sec. III-C)
FIG5_WINDOWS_S = (0.3, 1.0)  # the two SMA windows T_MA of Fig. 5 [s], the paper's range
FIG5_GOAL_RAD = 0.3  # the fixed-base arm reaches its joint limits near 0.35 rad of opening
DRAWER_BREAKAWAY_N = 20.0  # break-away force of the Fig. 6/7 drawer [N]
DRAWER_WINDOW_S = 0.5  # T_MA of Fig. 6/7 [s]
TAIL_FRACTION = 0.5  # Fig. 5 noise and lag are measured over this last fraction of the motion
MAX_LAG_S = 2.0  # longest phase lag searched for [s]
FIG5_LEAD_S = 0.6  # Fig. 5 starts this long before break-away [s]

FIGSIZE_IN = (8.0, 8.0)  # width, height of every figure [in]
DPI = 120  # so every PNG is 960 × 960 pixels

FIG5_PNG = "fig5_direction_estimate.png"
FIG6_PNG = "fig6_drawer_no_projection.png"
FIG7_PNG = "fig7_drawer_projection.png"
COMPARISON_PNG = "fig6_fig7_comparison.png"
FIG5_JSON = "fig5_numbers.json"
PROJECTION_JSON = "figures_numbers.json"

_WINDOW_COLOURS = ("tab:blue", "tab:orange")
_COMPONENT_COLOURS = ("tab:red", "tab:green", "tab:blue")
_COMPONENT_STYLES = ("-", "-.", "--")  # x, y, z: d0's equal x and z stay distinguishable


class Run(NamedTuple):
    """A trial's spec and its result."""

    spec: TrialSpec
    result: TrialResult


def fig5_specs() -> list[TrialSpec]:
    """The Fig. 5 trials: cupboard door, fixed base, one per T_MA of :data:`FIG5_WINDOWS_S`."""
    return [
        TrialSpec(
            cupboard_door(),
            v_d_m_s=V_D_M_S,
            window_s=window,
            d0_error_rad=D0_ERROR_RAD,
            goal=FIG5_GOAL_RAD,
            fixed_base=True,
        )
        for window in FIG5_WINDOWS_S
    ]


def drawer_spec(project: bool) -> TrialSpec:
    """The Fig. 6 (``project=False``) or Fig. 7 (``project=True``) trial: the 20 N drawer."""
    return TrialSpec(
        drawer(breakaway_force_n=DRAWER_BREAKAWAY_N),
        v_d_m_s=V_D_M_S,
        window_s=DRAWER_WINDOW_S,
        d0_error_rad=D0_ERROR_RAD,
        project=project,
    )


# --- numbers -------------------------------------------------------------------------------


def heading_deg(direction: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Heading of each direction in the horizontal plane relative to ``reference`` [deg].

    Args:
        direction: unit vectors (T, 3), world frame.
        reference: a horizontal direction (3,), world frame; its heading is 0.

    Returns:
        (T,) angles about world +z from ``reference`` to the horizontal part of each
        direction, in (−180, 180] [deg].
    """
    az = np.arctan2(direction[:, 1], direction[:, 0]) - math.atan2(reference[1], reference[0])
    return np.degrees(np.angle(np.exp(1j * az)))


def elevation_deg(direction: np.ndarray) -> np.ndarray:
    """Elevation of each unit direction (T, 3) above the horizontal plane, (T,) [deg]."""
    return np.degrees(np.arcsin(np.clip(direction[:, 2], -1.0, 1.0)))


def _tail_start(result: TrialResult) -> int:
    """Index from which the last :data:`TAIL_FRACTION` of the motion runs."""
    t = result.series["t_s"]
    start = result.metrics["motion_start_s"]
    first = 0 if start is None else int(np.searchsorted(t, start))
    return first + int((1.0 - TAIL_FRACTION) * (len(t) - first))


def direction_lag_s(result: TrialResult) -> float | None:
    """Phase lag of the direction estimate behind the true tangent [s].

    The shift τ in [0, :data:`MAX_LAG_S`] that minimises the RMS difference between the
    estimate's heading at t and the true tangent's heading at t − τ, t over the last
    :data:`TAIL_FRACTION` of the motion. For an SMA of window T_MA on a steady turn, τ ≈ T_MA/2.
    None when the tail has fewer than two samples.
    """
    s = result.series
    t = s["t_s"]
    tail = np.arange(_tail_start(result), len(t))
    if tail.size < 2:
        return None
    reference = s["tangent"][0]
    estimate = heading_deg(s["direction"][tail], reference)
    truth = heading_deg(s["tangent"], reference)
    dt = float(np.median(np.diff(t)))
    shifts = range(min(round(MAX_LAG_S / dt), int(tail[0])) + 1)
    rms = [float(np.sqrt(np.mean((estimate - truth[tail - k]) ** 2))) for k in shifts]
    return int(np.argmin(rms)) * dt


def direction_jitter_deg(result: TrialResult) -> float | None:
    """High-frequency noise of the direction estimate over the tail of the motion [deg].

    The RMS of ``|d̂[i+1] − 2 d̂[i] + d̂[i−1]|`` over successive samples (10 ms apart): a second
    difference, blind to a steady turn of the estimate (and so to its lag), sensitive to its
    sample-to-sample roughness. None when the tail has fewer than three samples.
    """
    d = result.series["direction"][_tail_start(result) :]
    if len(d) < 3:
        return None
    second = np.linalg.norm(d[2:] - 2.0 * d[1:-1] + d[:-2], axis=1)
    return math.degrees(float(np.sqrt(np.mean(second**2))))


def fig5_numbers(runs: Sequence[Run]) -> dict[str, Any]:
    """Convergence, noise and lag of the direction estimate for each Fig. 5 trial.

    Returns:
        ``{"T_MA=<T_MA>s": {...}}`` with, per trial: ``spec`` (:meth:`TrialSpec.describe`),
        ``outcome``,
        ``motion_start_s`` (break-away [s]), ``convergence_s`` (after break-away until the error
        stays below 5° [s], from the trial metrics), ``tail_error_mean_deg`` and
        ``tail_error_std_deg`` (mean and standard deviation of the error angle over the last
        half of the motion [deg]; the standard deviation includes the slow drift of the lag),
        ``jitter_deg`` (:func:`direction_jitter_deg`) and ``lag_s`` (:func:`direction_lag_s`).
    """
    numbers: dict[str, Any] = {}
    for spec, result in runs:
        err = result.series["direction_error_deg"][_tail_start(result) :]
        numbers[f"T_MA={spec.window_s:g}s"] = {
            "spec": spec.describe(),
            "outcome": result.outcome,
            "motion_start_s": result.metrics["motion_start_s"],
            "convergence_s": result.metrics["direction_convergence_s"],
            "tail_error_mean_deg": float(np.mean(err)) if err.size else None,
            "tail_error_std_deg": float(np.std(err)) if err.size else None,
            "jitter_deg": direction_jitter_deg(result),
            "lag_s": direction_lag_s(result),
        }
    return numbers


def projection_numbers(without: Run, with_: Run) -> dict[str, Any]:
    """Break-away time and persistent f⊥ of the Fig. 6 (``without``) and Fig. 7 (``with_``) runs.

    Returns:
        ``{"fig6_no_projection": {...}, "fig7_projection": {...}}`` with, per trial:
        ``spec`` (:meth:`TrialSpec.describe`), ``outcome``, ``motion_start_s`` (break-away [s]),
        ``persistent_f_perp_n`` (mean f⊥ over the last quarter of the motion [N]),
        ``peak_f_perp_n`` [N], ``peak_f_par_n`` [N] and ``direction_convergence_s`` [s].
    """
    numbers: dict[str, Any] = {}
    for key, (spec, result) in (("fig6_no_projection", without), ("fig7_projection", with_)):
        m = result.metrics
        numbers[key] = {
            "spec": spec.describe(),
            "outcome": result.outcome,
            "motion_start_s": m["motion_start_s"],
            "persistent_f_perp_n": m["persistent_f_perp_n"],
            "peak_f_perp_n": m["peak_f_perp_n"],
            "peak_f_par_n": m["peak_f_par_n"],
            "direction_convergence_s": m["direction_convergence_s"],
        }
    return numbers


# --- plots ---------------------------------------------------------------------------------


def _new_figure(rows: int) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=FIGSIZE_IN, dpi=DPI, layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _mark_breakaway(ax: Axes, result: TrialResult, label: bool) -> None:
    start = result.metrics["motion_start_s"]
    if start is not None:
        text = "break-away (handle moved 2 mm)" if label else None
        ax.axvline(start, color="0.4", ls=":", lw=1.2, label=text)


def _save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically (temporary name, then rename)."""
    with files.atomic(path) as partial:
        fig.savefig(partial, format="png", dpi=DPI)
    return path


def _write_json(numbers: dict[str, Any], path: Path) -> Path:
    """Write ``numbers`` as indented JSON at ``path`` atomically."""
    with files.atomic(path) as partial:
        partial.write_text(json.dumps(numbers, indent=2) + "\n", encoding="utf-8")
    return path


def _parameters(spec: TrialSpec) -> str:
    return (
        f"v_d = {spec.v_d_m_s:g} m/s, T_MA = {spec.window_s:g} s, "
        f"d0 {math.degrees(spec.d0_error_rad):.0f}° off"
    )


def plot_fig5(runs: Sequence[Run], path: Path) -> Path:
    """Fig. 5: direction estimate against the true tangent for two T_MA (fixed-base door).

    Three panels over time [s], from :data:`FIG5_LEAD_S` before break-away: heading in the
    horizontal plane and elevation of the estimate (solid, one colour per T_MA) and of the true
    tangent (dashed) [deg], with :func:`direction_lag_s` and :func:`direction_jitter_deg` in
    the legend, and the error angle between them [deg, log scale, floored at 0.01°]. Writes a
    PNG at ``path``; returns ``path``.
    """
    fig, (ax_head, ax_elev, ax_err) = _new_figure(3)
    first = runs[0].result
    t, tangent = first.series["t_s"], first.series["tangent"]
    reference = tangent[0]
    true = dict(color="k", ls="--", lw=1.2, label="true tangent")
    ax_head.plot(t, heading_deg(tangent, reference), **true)
    ax_elev.plot(t, elevation_deg(tangent), **true)
    ax_err.axhline(CONVERGED_DEG, color="0.5", ls="--", lw=1.0, label="5° (converged)")
    for ax in (ax_head, ax_elev, ax_err):
        _mark_breakaway(ax, first, label=ax is ax_head)
    for i, (spec, result) in enumerate(runs):
        s = result.series
        colour = _WINDOW_COLOURS[i % len(_WINDOW_COLOURS)]
        label = f"estimate, T_MA = {spec.window_s:g} s"
        lag, jitter = direction_lag_s(result), direction_jitter_deg(result)
        measured = label
        if lag is not None and jitter is not None:
            measured += f" (lag {lag:.2f} s, jitter {jitter:.3f}°)"
        ax_head.plot(s["t_s"], heading_deg(s["direction"], reference), color=colour, label=measured)
        ax_elev.plot(s["t_s"], elevation_deg(s["direction"]), color=colour, label=label)
        error = np.maximum(s["direction_error_deg"], 1e-2)
        ax_err.semilogy(s["t_s"], error, color=colour, label=label)
    ax_head.set_ylabel("heading from closed-door\ntangent [deg]")
    ax_elev.set_ylabel("elevation [deg]")
    ax_err.set_ylabel("error angle [deg]")
    starts = [r.result.metrics["motion_start_s"] for r in runs]
    starts = [start for start in starts if start is not None]
    if starts:  # before, the door is latched and every estimate holds d0
        ax_err.set_xlim(left=max(0.0, min(starts) - FIG5_LEAD_S))
    ax_err.set_xlabel("time t [s] (earlier: door latched, d0 held)")
    ax_head.set_title("direction in the horizontal plane (door turns about a vertical hinge)")
    ax_elev.set_title("direction out of the horizontal plane (d0 tilted 45° down)")
    ax_err.set_title("angle between estimate and true tangent")
    for ax in (ax_head, ax_elev, ax_err):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    spec = runs[0].spec
    fig.suptitle(
        "Fig. 5 analogue: effect of the SMA window T_MA on the direction estimate\n"
        f"cupboard door, fixed base, v_d = {spec.v_d_m_s:g} m/s, "
        f"d0 {math.degrees(spec.d0_error_rad):.0f}° off, T_MA = "
        + " s / ".join(f"{r.spec.window_s:g}" for r in runs)
        + " s"
    )
    return _save(fig, path)


def plot_drawer(run: Run, path: Path) -> Path:
    """Fig. 6 (``run.spec.project`` False) or Fig. 7 (True): forces and direction estimate.

    Three panels over time [s]: −f∥ (the mechanism's force on the hand against the true
    tangent) and |f⊥| (across it) [N]; the components of the direction estimate (thin) over
    those of the true tangent (wide, pale), world frame [-]; the error angle between them
    [deg]. Writes a PNG at ``path``; returns ``path``.
    """
    spec, result = run
    fig, (ax_f, ax_d, ax_err) = _new_figure(3)
    s = result.series
    t = s["t_s"]
    ax_f.plot(t, -s["f_par_n"], color="tab:blue", label="−f∥ (resisting the path)")
    ax_f.plot(t, s["f_perp_n"], color="tab:red", label="|f⊥| (across the path)")
    ax_f.axhline(DRAWER_BREAKAWAY_N, color="0.5", ls="--", lw=1.0, label="break-away force")
    for k, name in enumerate("xyz"):  # estimates first: the legend's first column
        style = dict(color=_COMPONENT_COLOURS[k], ls=_COMPONENT_STYLES[k])
        ax_d.plot(t, s["direction"][:, k], **style, label=f"estimate d̂_{name}")
    for ax in (ax_f, ax_d, ax_err):
        _mark_breakaway(ax, result, label=True)
        ax.grid(True, alpha=0.3)
    for k, name in enumerate("xyz"):  # wide and pale, under the estimates
        style = dict(color=_COMPONENT_COLOURS[k], lw=5.0, alpha=0.3, zorder=1)
        ax_d.plot(t, s["tangent"][:, k], **style, label=f"true t_{name}")
    ax_err.plot(t, s["direction_error_deg"], color="k", lw=1.2, label="error angle")
    ax_f.legend(loc="center right", fontsize="small")
    ax_d.legend(loc="upper right", fontsize="small", ncol=2)
    ax_err.legend(loc="upper right", fontsize="small")
    ax_f.set_ylabel("force on the hand [N]")
    ax_f.set_title("contact force split along / across the true path tangent")
    ax_d.set_ylabel("direction component [-]")
    ax_d.set_ylim(-1.1, 1.1)
    ax_d.set_title("direction estimate d̂ and true tangent t, world frame")
    ax_err.set_ylabel("error angle [deg]")
    ax_err.set_title("angle between d̂ and t")
    ax_err.set_xlabel("time t [s]")
    if spec.project:
        figure, method = "Fig. 7", "with projection, eq. (3)"
    else:
        figure, method = "Fig. 6", "without projection, eq. (1)"
    fig.suptitle(
        f"{figure}: drawer with {DRAWER_BREAKAWAY_N:g} N break-away, {method}\n{_parameters(spec)}"
    )
    return _save(fig, path)


def plot_projection_comparison(without: Run, with_: Run, path: Path) -> Path:
    """Fig. 6 against Fig. 7: |f⊥| (top) and −f∥ (bottom) [N] of both runs over time [s].

    Writes a PNG at ``path``; returns ``path``.
    """
    fig, (ax_perp, ax_par) = _new_figure(2)
    for (spec, result), colour in ((without, "tab:red"), (with_, "tab:green")):
        s = result.series
        label = "with projection (Fig. 7)" if spec.project else "without projection (Fig. 6)"
        ax_perp.plot(s["t_s"], s["f_perp_n"], color=colour, label=label)
        ax_par.plot(s["t_s"], -s["f_par_n"], color=colour, label=label)
        start = result.metrics["motion_start_s"]
        if start is not None:
            for ax in (ax_perp, ax_par):
                ax.axvline(start, color=colour, ls=":", lw=1.2, label=f"break-away, {label}")
    ax_perp.set_ylabel("|f⊥| [N]")
    ax_perp.set_title("force across the true path tangent")
    ax_par.set_ylabel("−f∥ [N]")
    ax_par.set_title("force against the true path tangent (resistance)")
    ax_par.set_xlabel("time t [s]")
    for ax in (ax_perp, ax_par):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center right", fontsize="small")
    fig.suptitle(
        f"Projection eq. (3) off vs on: drawer with {DRAWER_BREAKAWAY_N:g} N break-away\n"
        f"{_parameters(without.spec)}"
    )
    return _save(fig, path)


# --- running -------------------------------------------------------------------------------


def _run_all(specs: list[TrialSpec], workers: int) -> list[TrialResult]:
    if workers == 1:
        return [run_trial(spec) for spec in specs]
    with worker_pool(workers) as pool:
        return list(pool.map(run_trial, specs))


def make_figures(
    out_dir: Path,
    progress: Callable[[str], None] | None = None,
    workers: int = 4,
) -> list[Path]:
    """Run the four trials and write Fig. 5, 6, 7, their comparison and the numbers.

    Args:
        out_dir: directory for the PNGs and JSON files (created if missing).
        progress: called with a one-line message after the trials and after each file.
        workers: trials run in parallel processes; 1 runs them here, one after the other.

    Returns:
        The written paths: :data:`FIG5_PNG`, :data:`FIG6_PNG`, :data:`FIG7_PNG`,
        :data:`COMPARISON_PNG`, :data:`FIG5_JSON` (:func:`fig5_numbers`) and
        :data:`PROJECTION_JSON` (:func:`projection_numbers`), in ``out_dir``.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    say = progress if progress is not None else (lambda _message: None)
    out_dir = Path(out_dir)
    specs = [*fig5_specs(), drawer_spec(project=False), drawer_spec(project=True)]
    say(f"figures: running {len(specs)} trials ({workers} worker(s))")
    runs = [Run(spec, result) for spec, result in zip(specs, _run_all(specs, workers), strict=True)]
    for spec, result in runs:
        say(
            f"figures: {type(spec.mechanism).__name__.lower()} T_MA={spec.window_s:g}s "
            f"project={spec.project} fixed_base={spec.fixed_base}: {result.outcome} "
            f"({result.reason}) in {result.sim_time_s:.1f} s simulated, "
            f"{result.wall_time_s:.1f} s wall"
        )
    fig5, without, with_ = runs[: len(FIG5_WINDOWS_S)], runs[-2], runs[-1]
    written = [
        plot_fig5(fig5, out_dir / FIG5_PNG),
        plot_drawer(without, out_dir / FIG6_PNG),
        plot_drawer(with_, out_dir / FIG7_PNG),
        plot_projection_comparison(without, with_, out_dir / COMPARISON_PNG),
        _write_json(fig5_numbers(fig5), out_dir / FIG5_JSON),
        _write_json(projection_numbers(without, with_), out_dir / PROJECTION_JSON),
    ]
    for path in written:
        say(f"figures: wrote {path}")
    return written
