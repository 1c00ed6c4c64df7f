"""What a trial records of the ground truth, and the metrics computed from it.

Every tick the cheap signals (the mechanism's opening, the true grasp force's peak), every
:data:`SAMPLE_EVERY` ticks the rest (:class:`Sample`): forces along and across the true path
tangent, the grasp moment, the direction estimate's error, the base pose. The controller
never sees any of it.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from pliant.sim.robot import N_BASE
from pliant.sim.world import World

SAMPLE_EVERY = 10  # ticks between stored samples of the time series (100 Hz at 1 kHz)
MOTION_START_M = 0.002  # handle travel that marks break-away, the start of the motion [m]
CONVERGED_DEG = 5.0  # direction error counted as converged below this [deg]
CONVERGED_HOLD_S = 1.0  # ... if it stays there for this long [s]


class Sample(NamedTuple):
    """One stored sample of a trial's time series: ground truth, world frame."""

    t_s: float  # simulated time [s]
    opening: float  # the mechanism's opening q [m or rad]
    arc_length_m: float  # handle travel along its path [m]
    f_par_n: float  # grasp force along the true path tangent [N]
    f_perp_n: float  # ... and its norm across it [N]
    f_norm_n: float  # the grasp force's norm [N]
    m_norm_nm: float  # the grasp moment's norm about the grasp point [N·m]
    direction_error_deg: float  # angle between the estimate d and the tangent (NaN: no d) [deg]
    direction: tuple[float, float, float]  # the controller's d (NaN: invalid input)
    tangent: tuple[float, float, float]  # the true unit tangent of the handle path
    base: tuple[float, float, float]  # the base pose (x [m], y [m], yaw [rad])


SERIES_SHAPES: dict[str, tuple[int, ...]] = {
    name: (3,) if name in ("direction", "tangent", "base") else () for name in Sample._fields
}
"""The arrays of :attr:`TrialResult.series`: one per :class:`Sample` field, shape (n, *this)."""


class Recorder:
    """Ground-truth signals every tick (cheap ones) and every SAMPLE_EVERY ticks (the rest)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self._qadr = int(world.model.joint(world.names.joint).qposadr[0])
        self._qpos = world.data.qpos  # a live view (MjData buffers never move)
        self.opening = 0.0
        self.peak_force_n = 0.0
        self.min_margin_rad = math.inf
        self._samples: list[Sample] = []
        self._lower = world.robot.q_lower[N_BASE:]
        self._upper = world.robot.q_upper[N_BASE:]

    def tick(self, tick: int, out: Any) -> None:
        world = self.world
        self.opening = self._qpos.item(self._qadr)
        f = world.grasp_wrench[:3]
        force = math.sqrt(f.dot(f))
        if force > self.peak_force_n:
            self.peak_force_n = force
        if tick % SAMPLE_EVERY:
            return
        truth = world.truth()
        q_arm = truth.q[N_BASE:]
        margin = float(min((q_arm - self._lower).min(), (self._upper - q_arm).min()))
        self.min_margin_rad = min(self.min_margin_rad, margin)
        tangent = truth.mechanism.t_world_handle
        f_true = truth.wrench_world[:3]
        m_true = truth.wrench_world[3:]
        f_par = float(f_true @ tangent)
        across = f_true - f_par * tangent
        # |x| as sqrt(x·x): what np.linalg.norm computes for a vector, without its overhead
        f_perp = math.sqrt(across.dot(across))
        if out.operator is not None:
            direction = out.operator.direction
            d = tuple(direction.tolist())
            err = math.degrees(math.acos(max(-1.0, min(1.0, float(direction @ tangent)))))
        else:
            d, err = (math.nan,) * 3, math.nan
        self._samples.append(
            Sample(
                t_s=world.time_s,
                opening=truth.mechanism.q,
                arc_length_m=truth.mechanism.arc_length_m,
                f_par_n=f_par,
                f_perp_n=f_perp,
                f_norm_n=math.sqrt(f_true.dot(f_true)),
                m_norm_nm=math.sqrt(m_true.dot(m_true)),
                direction_error_deg=err,
                direction=d,
                tangent=tuple(tangent.tolist()),
                base=tuple(truth.q[:N_BASE].tolist()),
            )
        )

    def series(self) -> dict[str, np.ndarray]:
        """The samples as one array per field (:data:`SERIES_SHAPES`)."""
        columns = zip(*self._samples, strict=True) if self._samples else [()] * len(Sample._fields)
        return {
            name: np.array(column, dtype=float).reshape(-1, *SERIES_SHAPES[name])
            for name, column in zip(Sample._fields, columns, strict=True)
        }


def first_lasting(ok: np.ndarray, hold: int) -> int | None:
    """First index from which ``ok`` stays true for ``hold`` samples (or to the end)."""
    run = 0  # length of the run of True starting at i, built backwards
    first = None
    for i in range(len(ok) - 1, -1, -1):
        run = run + 1 if ok[i] else 0
        if ok[i] and run >= min(hold, len(ok) - i):
            first = i
    return first


def trial_metrics(
    series: dict[str, np.ndarray], recorder: Recorder, world: World
) -> dict[str, Any]:
    """The metrics of a trial (ground truth): forces across and along the true path, the
    direction estimate's convergence, the base's travel, the joints' margin."""
    t = series["t_s"]
    f_perp, f_par = series["f_perp_n"], series["f_par_n"]
    arc = series["arc_length_m"]
    moving = np.flatnonzero(arc > MOTION_START_M)  # the mechanism has broken away
    start = int(moving[0]) if moving.size else len(t)
    motion = slice(start, None)
    tail = slice(start + int(0.75 * (len(t) - start)), None)
    persistent = float(np.mean(f_perp[tail])) if len(t) - start >= 4 else None
    err = series["direction_error_deg"]
    hold = round(CONVERGED_HOLD_S / (SAMPLE_EVERY * world.control_dt_s))
    convergence = None
    if moving.size:
        first = first_lasting(err[start:] < CONVERGED_DEG, hold)
        convergence = None if first is None else float(t[start + first] - t[start])
    base = series["base"][:, :2]
    return {
        "peak_f_perp_n": float(f_perp.max(initial=0.0)),
        "rms_f_perp_n": float(np.sqrt(np.mean(f_perp[motion] ** 2))) if moving.size else None,
        "peak_f_par_n": float(np.abs(f_par).max(initial=0.0)),
        "rms_f_par_n": float(np.sqrt(np.mean(f_par[motion] ** 2))) if moving.size else None,
        "persistent_f_perp_n": persistent,
        "peak_force_n": recorder.peak_force_n,
        "direction_convergence_s": convergence,
        "final_direction_error_deg": float(err[-1]) if len(err) else None,
        "motion_start_s": float(t[start]) if moving.size else None,
        "base_travel_m": float(np.linalg.norm(np.diff(base, axis=0), axis=1).sum()),
        "min_joint_margin_rad": recorder.min_margin_rad,
    }
