"""The gain study: how the dampings of eq. (1) and eq. (4) trade force against stability.

The paper gives no gains ("chosen heuristically so that no contact instability occurred",
Sec. III-A). This study measures, in closed loop, what the two dampings that shape the hand's
yielding do (``docs/controller.md`` §3–4 derives the trends and chooses the defaults from it):

- ``translation``: the admittance damping D of eq. (1) [N·s/m] (M and K at their defaults),
  for three grasp stiffnesses, on a drawer without a catch (the force across the path before
  the estimate converges) and on the paper's 20 N cupboard door (the force a circle leaves
  after convergence, as the estimate lags the tangent);
- ``rotation``: the force-follow damping D_rot of eq. (4) [N·m·s/rad] (M_rot at its default),
  for three rotational grasp stiffnesses, on the cupboard door.

Every case is one trial at the fastest attractor speed of the paper (v_d = 0.05 m/s: the forces
grow with it), T_MA = 0.5 s, d0 45° below the true direction, sensor seed 1, method ``gated``.
Layout of a study directory::

    out/<study>/<case>.json, .npz   one record per case (:mod:`pliant.experiments.runner`)
    out/gains.json, gains.md        per case: outcome, forces, moments, ripple
    out/gains.png                   the four panels of docs/controller.md §3–4

The ripple of a signal is the RMS of its deviation from its own 0.11 s centred moving average
over the motion (from break-away on): near zero for a smooth opening, large when the hand and
the grasp oscillate (a contact limit cycle).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.figure import Figure

from pliant import files
from pliant.control import defaults
from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.experiments import journal
from pliant.experiments.recording import MOTION_START_M
from pliant.experiments.runner import Job, run_trials
from pliant.experiments.trial import TrialSpec
from pliant.sim.grasp import GraspParams
from pliant.sim.mechanisms.presets import cupboard_door, drawer
from pliant.sim.mechanisms.spec import Mechanism

TRANSLATIONAL_DAMPINGS_N_S_M = (10.0, 15.0, 20.0, 40.0, 75.0, 150.0, 300.0, 600.0)
"""The dampings D of eq. (1) the study runs [N·s/m]; the default is 150."""

GRASP_STIFFNESSES_N_M = (2.0e3, 1.0e4, 5.0e4)
"""Translational grasp stiffnesses [N/m]: softer than, as and stiffer than the simulated
rubber-lined fingers (:class:`pliant.sim.grasp.GraspParams`, 10⁴)."""

ROTATIONAL_DAMPINGS_NM_S_RAD = (0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
"""The dampings D_rot of eq. (4) the study runs [N·m·s/rad]; the default is 2."""

GRASP_ROT_STIFFNESSES_NM_RAD = (10.0, 30.0, 100.0)
"""Rotational grasp stiffnesses [N·m/rad] (the simulated grasp's: 30)."""

V_D_M_S = 0.05
"""The attractor speed of every case [m/s]: the fastest of the paper's range."""

WINDOW_S = defaults.T_MA_S
"""The SMA window T_MA of every case [s]."""

D0_ERROR_RAD = math.pi / 4
"""The initial direction error of every case [rad] (45° below the true direction)."""

SEED = 1
"""The sensor noise seed of every case."""

RIPPLE_WINDOW_S = 0.1
"""The centred moving average a ripple is measured against [s] (11 samples at 100 Hz)."""

MECHANISMS: dict[str, Mechanism] = {
    "drawer": drawer(breakaway_force_n=0.0),
    "door": cupboard_door(),
}
"""The devices of the study: the paper's drawer without its catch, and its 20 N cupboard door."""

STUDIES = ("translation", "rotation")

SUMMARY_JSON = "gains.json"
SUMMARY_MD = "gains.md"
FIGURE_PNG = "gains.png"
DPI = 120


class GainCase(NamedTuple):
    """One trial of the study.

    Attributes:
        study: ``translation`` (D of eq. 1 varies) or ``rotation`` (D_rot of eq. 4 varies).
        device: a key of :data:`MECHANISMS`.
        damping: D [N·s/m] or D_rot [N·m·s/rad].
        grasp_stiffness: the grasp's translational [N/m] or rotational [N·m/rad] stiffness.
    """

    study: str
    device: str
    damping: float
    grasp_stiffness: float

    @property
    def name(self) -> str:
        """The case's journal name, ``<study>/<device>-D<damping>-k<stiffness>``."""
        return f"{self.study}/{self.device}-D{self.damping:g}-k{self.grasp_stiffness:g}"


def cases() -> list[GainCase]:
    """Every case of the study, translation first."""
    translation = [
        GainCase("translation", device, damping, stiffness)
        for device in MECHANISMS
        for stiffness in GRASP_STIFFNESSES_N_M
        for damping in TRANSLATIONAL_DAMPINGS_N_S_M
    ]
    rotation = [
        GainCase("rotation", "door", damping, stiffness)
        for stiffness in GRASP_ROT_STIFFNESSES_NM_RAD
        for damping in ROTATIONAL_DAMPINGS_NM_S_RAD
    ]
    return translation + rotation


def case_spec(case: GainCase) -> TrialSpec:
    """The trial of ``case``: the documented controller but for the one damping, the
    simulated grasp but for the one stiffness."""
    if case.study == "translation":
        translation = TranslationalAdmittanceParams(
            mass_kg=defaults.MASS_KG,
            damping_n_s_m=case.damping,
            stiffness_n_m=defaults.STIFFNESS_N_M,
        )
        rotation = None
        grasp = GraspParams(stiffness_n_m=case.grasp_stiffness)
    else:
        translation = None
        rotation = RotationalFollowerParams(
            inertia_kg_m2=defaults.INERTIA_KG_M2, damping_nm_s_rad=case.damping
        )
        grasp = GraspParams(rot_stiffness_nm_rad=case.grasp_stiffness)
    return TrialSpec(
        MECHANISMS[case.device],
        v_d_m_s=V_D_M_S,
        window_s=WINDOW_S,
        d0_error_rad=D0_ERROR_RAD,
        seed=SEED,
        translation=translation,
        rotation=rotation,
        grasp=grasp,
    )


def ripple(signal: np.ndarray, window: int) -> float | None:
    """RMS of ``signal`` about its centred moving average over ``window`` samples (one more
    when even, so that the average is centred on a sample), where the average is whole (None
    when the signal is shorter than three windows)."""
    width = 2 * (window // 2) + 1
    if window < 1 or len(signal) < 3 * width:
        return None
    average = np.convolve(signal, np.ones(width) / width, mode="valid")  # (n - width + 1,)
    centred = signal[width // 2 : width // 2 + len(average)]
    return float(np.sqrt(np.mean((centred - average) ** 2)))


def case_numbers(series: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The moments and ripples of one case from its time series (``TrialResult.series``):
    peak and persistent (mean over the last quarter of the motion) grasp moment [N·m], the
    ripple of the grasp force [N] and moment [N·m] over the motion."""
    t, arc = series["t_s"], series["arc_length_m"]
    moving = np.flatnonzero(arc > MOTION_START_M)
    start = int(moving[0]) if moving.size else len(arc)
    force = series["f_norm_n"][start:]
    moment = series["m_norm_nm"][start:]
    period = float(np.median(np.diff(t))) if len(t) > 1 else math.inf  # [s]
    window = round(RIPPLE_WINDOW_S / period)
    tail = moment[int(0.75 * len(moment)) :]
    return {
        "peak_moment_nm": float(series["m_norm_nm"].max(initial=0.0)),
        "persistent_moment_nm": float(tail.mean()) if len(tail) >= 4 else None,
        "force_ripple_n": ripple(force, window),
        "moment_ripple_nm": ripple(moment, window),
    }


def run_gains(
    out_dir: str | os.PathLike[str], workers: int | None = 1, progress: bool = True
) -> dict[str, Any]:
    """Run every case into ``out_dir`` (resumable: cases already journaled are kept), then
    write ``gains.json``, ``gains.md`` and ``gains.png``; returns the summary."""
    out = Path(out_dir)
    jobs = [
        Job(
            case.name,
            spec,
            spec.describe(),
            {"case": case._asdict()},
        )
        for case, spec in ((case, case_spec(case)) for case in cases())
    ]
    run_trials(jobs, out, workers=workers, progress=progress, label="gains")
    summary = summarize(out)
    journal.write_json(out / SUMMARY_JSON, summary)
    journal.write_text(out / SUMMARY_MD, markdown(summary))
    _save(figure(summary), out / FIGURE_PNG)
    return summary


def summarize(out_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """One row per case journaled in ``out_dir``, in the order of :func:`cases`: the numbers
    the trial gave (outcome, peak and persistent f⊥ [N], convergence [s]) and
    :func:`case_numbers` of its series."""
    out = Path(out_dir)
    rows = []
    for case in cases():
        path = journal.record_file(out, case.name)
        if not path.is_file():
            continue
        record = journal.read_json(path)
        result = record["result"]
        metrics = result.get("metrics", {})
        numbers: dict[str, Any] = {}
        series_path = journal.series_file(out, case.name)
        if record.get("series") and journal.series_intact(series_path):
            with np.load(series_path) as data:
                numbers = case_numbers({key: data[key] for key in data.files})
        rows.append(
            {
                **case._asdict(),
                "outcome": result["outcome"],
                "peak_f_perp_n": metrics.get("peak_f_perp_n"),
                "persistent_f_perp_n": metrics.get("persistent_f_perp_n"),
                "direction_convergence_s": metrics.get("direction_convergence_s"),
                **numbers,
            }
        )
    return {
        "v_d_m_s": V_D_M_S,
        "window_s": WINDOW_S,
        "d0_error_deg": math.degrees(D0_ERROR_RAD),
        "cases": rows,
    }


def _cell(value: Any, digits: int = 2) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def markdown(summary: Mapping[str, Any]) -> str:
    """The summary as two Markdown tables (translation, rotation)."""
    lines = [
        f"Gain study: v_d = {summary['v_d_m_s']} m/s, T_MA = {summary['window_s']} s, "
        f"d0 {summary['d0_error_deg']:.0f}° off.",
        "",
        "| device | grasp k [N/m] | D [N·s/m] | outcome | peak f⊥ [N] | persistent f⊥ [N] "
        "| force ripple [N] | convergence [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    rows = summary["cases"]
    for row in (r for r in rows if r["study"] == "translation"):
        lines.append(
            f"| {row['device']} | {row['grasp_stiffness']:g} | {row['damping']:g} "
            f"| {row['outcome']} | {_cell(row['peak_f_perp_n'])} "
            f"| {_cell(row['persistent_f_perp_n'])} | {_cell(row.get('force_ripple_n'), 3)} "
            f"| {_cell(row['direction_convergence_s'])} |"
        )
    lines += [
        "",
        "| device | grasp k_rot [N·m/rad] | D_rot [N·m·s/rad] | outcome | peak moment [N·m] "
        "| persistent moment [N·m] | moment ripple [N·m] | persistent f⊥ [N] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in (r for r in rows if r["study"] == "rotation"):
        lines.append(
            f"| {row['device']} | {row['grasp_stiffness']:g} | {row['damping']:g} "
            f"| {row['outcome']} | {_cell(row.get('peak_moment_nm'))} "
            f"| {_cell(row.get('persistent_moment_nm'), 3)} "
            f"| {_cell(row.get('moment_ripple_nm'), 4)} | {_cell(row['persistent_f_perp_n'])} |"
        )
    return "\n".join(lines) + "\n"


def _series(
    rows: Sequence[Mapping[str, Any]], study: str, device: str, stiffness: float, key: str
) -> tuple[list[float], list[float], list[bool]]:
    """(dampings, values, opened) of one curve, cases without the value left out."""
    chosen = [
        r
        for r in rows
        if r["study"] == study
        and r["device"] == device
        and r["grasp_stiffness"] == stiffness
        and r.get(key) is not None
    ]
    return (
        [r["damping"] for r in chosen],
        [r[key] for r in chosen],
        [r["outcome"] == "opened" for r in chosen],
    )


def figure(summary: Mapping[str, Any]) -> Figure:
    """Four panels against the damping (log scales), one curve per grasp stiffness, not
    opened cases crossed: (a) peak f⊥ on the drawer without a catch, (b) persistent f⊥ on the
    door, (c) the force ripple on the drawer, (d) the persistent moment on the door against
    D_rot. Dashed: the trends of docs/controller.md §3–4 (:func:`predicted_peak_f_perp_n`,
    :func:`predicted_persistent_f_perp_n`, :func:`predicted_moment_nm`)."""
    rows = summary["cases"]
    fig = Figure(figsize=(11.0, 8.0))
    axes = fig.subplots(2, 2)
    panels = (
        (axes[0, 0], "translation", "drawer", "peak_f_perp_n", "peak f⊥, drawer without catch [N]"),
        (axes[0, 1], "translation", "door", "persistent_f_perp_n", "persistent f⊥, door [N]"),
        (axes[1, 0], "translation", "drawer", "force_ripple_n", "force ripple, drawer [N]"),
        (axes[1, 1], "rotation", "door", "persistent_moment_nm", "persistent moment, door [N·m]"),
    )
    for ax, study, device, key, label in panels:
        stiffnesses = (
            GRASP_STIFFNESSES_N_M if study == "translation" else GRASP_ROT_STIFFNESSES_NM_RAD
        )
        unit = "N/m" if study == "translation" else "N·m/rad"
        for stiffness in stiffnesses:
            x, y, opened = _series(rows, study, device, stiffness, key)
            if not x:
                continue
            (line,) = ax.plot(x, y, marker="o", label=f"grasp {stiffness:g} {unit}")
            failed = [(xi, yi) for xi, yi, ok in zip(x, y, opened, strict=True) if not ok]
            if failed:
                ax.scatter(*zip(*failed, strict=True), marker="x", s=80, color=line.get_color())
        trend = _trend(key)
        if trend is not None:
            ax.plot(*trend[:2], "k--", label=trend[2])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("D_rot [N·m·s/rad]" if study == "rotation" else "D [N·s/m]")
        ax.set_ylabel(label)
        default = (
            defaults.DAMPING_N_S_M
            if study == "translation"
            else defaults.ROTATIONAL_DAMPING_NM_S_RAD
        )
        ax.axvline(default, color="0.6", linewidth=0.8)
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle(
        f"Gain study (v_d = {summary['v_d_m_s']} m/s, T_MA = {summary['window_s']} s, "
        f"d0 {summary['d0_error_deg']:.0f}° off; grey: the default; x: not opened)"
    )
    fig.tight_layout()
    return fig


def _trend(key: str) -> tuple[np.ndarray, np.ndarray, str] | None:
    """The dashed trend of a panel's ``key``: (dampings, values, label), or None."""
    radius = MECHANISMS["door"].path_radius_m
    dampings = np.geomspace(TRANSLATIONAL_DAMPINGS_N_S_M[0], TRANSLATIONAL_DAMPINGS_N_S_M[-1])
    if key == "peak_f_perp_n":
        return dampings, predicted_peak_f_perp_n(dampings), "D v_d sinθ/cos²θ (d0 held for good)"
    if key == "persistent_f_perp_n":
        values = predicted_persistent_f_perp_n(dampings, radius)
        return dampings, values, "D v_d φ, φ = v_d T_MA / 2r"
    if key == "persistent_moment_nm":
        rot = np.geomspace(ROTATIONAL_DAMPINGS_NM_S_RAD[0], ROTATIONAL_DAMPINGS_NM_S_RAD[-1])
        return rot, predicted_moment_nm(rot, radius), "D_rot v_d / r"
    return None


def predicted_peak_f_perp_n(damping_n_s_m: np.ndarray) -> np.ndarray:
    """The force across a free straight path once the attractor's spring has settled, the
    estimate still at d0 (``docs/controller.md`` §3): ``D v_d sin θ / cos² θ`` [N]."""
    theta = D0_ERROR_RAD
    return damping_n_s_m * V_D_M_S * math.sin(theta) / math.cos(theta) ** 2


def predicted_persistent_f_perp_n(damping_n_s_m: np.ndarray, radius_m: float) -> np.ndarray:
    """The force across a circle of ``radius_m`` [m] that the SMA's lag ``φ = v_d T_MA / 2r``
    leaves (``docs/controller.md`` §3): ``D v_d sin φ / cos² φ`` [N]."""
    lag = V_D_M_S * WINDOW_S / (2.0 * radius_m)
    return damping_n_s_m * V_D_M_S * math.sin(lag) / math.cos(lag) ** 2


def predicted_moment_nm(damping_nm_s_rad: np.ndarray, radius_m: float) -> np.ndarray:
    """The moment eq. (4) needs to turn the hand with a door of ``radius_m`` [m] opened at
    v_d (``docs/controller.md`` §4): ``D_rot v_d / r`` [N·m]."""
    return damping_nm_s_rad * V_D_M_S / radius_m


def _save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically."""
    with files.atomic(path) as partial:
        fig.savefig(partial, format="png", dpi=DPI)
    return path
