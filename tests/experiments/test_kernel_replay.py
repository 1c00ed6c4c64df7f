"""The IK's inputs recorded from closed-loop trials, replayed through the numpy and the compiled
path (``pliant/control/kernels.py``): every method of :data:`pliant.experiments.methods.METHODS`
on the first trial of every family of a suite, and a drawer with a fixed base (the arm's 7
joints). The first second of a trial holds no joint at a limit and enforces no row: those
branches are covered by ``tests/control/test_kernels.py``."""

import dataclasses
from typing import NamedTuple

import numpy as np
import pytest

from pliant.control.ik import KERNELS_ENV, WholeBodyIK, WholeBodyIKParams
from pliant.control.kinematics import Distances, HandKinematics
from pliant.experiments.families import FAMILIES
from pliant.experiments.methods import METHODS
from pliant.experiments.suites import draw_trial
from pliant.experiments.trial import TrialSpec, build_world, run_trial
from pliant.sim.mechanisms import PRESETS
from pliant.sim.world import World
from tests.control.test_kernels import assert_agree

SUITE_SEED = 11  # the suite whose first trial of each family is replayed
SIM_S = 1.0  # simulated seconds recorded per trial


class Tick(NamedTuple):
    """The arguments of one :meth:`WholeBodyIK.solve` call, copied."""

    kin: HandKinematics
    q: np.ndarray
    twist: np.ndarray
    dt: float
    distances: Distances | None
    obstacles: Distances | None
    heading: float | None
    arm_obstacles: Distances | None


def _copy(distances: Distances | None) -> Distances | None:
    if distances is None:
        return None
    return Distances(distances.distance_m.copy(), distances.J.copy(), distances.pairs)


def record(
    spec: TrialSpec, world: World, monkeypatch: pytest.MonkeyPatch
) -> tuple[WholeBodyIKParams, list[Tick]]:
    """The IK's parameters and every tick's inputs of ``spec`` run on ``world`` (reset first)
    for :data:`SIM_S`."""
    ticks: list[Tick] = []
    params: list[WholeBodyIKParams] = []
    solve = WholeBodyIK.solve

    def recording(
        ik,
        kin,
        q,
        twist,
        dt,
        distances=None,
        obstacles=None,
        base_heading_rad=None,
        arm_obstacles=None,
    ):
        params.append(ik.params)
        ticks.append(
            Tick(
                HandKinematics(*(a.copy() for a in kin)),
                q.copy(),
                twist.copy(),
                dt,
                _copy(distances),
                _copy(obstacles),
                base_heading_rad,
                _copy(arm_obstacles),
            )
        )
        return solve(ik, kin, q, twist, dt, distances, obstacles, base_heading_rad, arm_obstacles)

    world.reset()
    with monkeypatch.context() as patch:
        patch.setattr(WholeBodyIK, "solve", recording)
        run_trial(dataclasses.replace(spec, time_limit_s=SIM_S), world)
    assert len(set(map(id, params))) == 1  # one IK per trial
    return params[0], ticks


def replay(params: WholeBodyIKParams, ticks: list[Tick]) -> tuple[int, int, float]:
    """Both paths on every tick; the ticks that held a joint, that enforced a row, and the
    largest |Δq̇|."""
    reference_ik = WholeBodyIK(params, compiled=False)
    compiled_ik = WholeBodyIK(params, compiled=True)
    held = rows = 0
    largest = 0.0
    for tick in ticks:
        reference = reference_ik.solve(*tick)
        compiled = compiled_ik.solve(*tick)
        assert_agree(compiled, reference)
        held += bool(reference.saturated.any())
        rows += reference.active_rows > 0
        largest = max(largest, float(np.abs(compiled.qdot - reference.qdot).max()))
    return held, rows, largest


@pytest.mark.parametrize("index", range(len(FAMILIES)), ids=list(FAMILIES))
def test_recorded_ticks_of_every_method_agree_on_both_paths(index, monkeypatch):
    spec = draw_trial(SUITE_SEED, index).spec
    world = build_world(spec)
    for method in METHODS:
        params, ticks = record(dataclasses.replace(spec, method=method), world, monkeypatch)
        assert len(ticks) >= 0.9 * SIM_S / world.control_dt_s  # the trial ran its time
        replay(params, ticks)
    if index == 0:  # a drawer: the arm alone (7 joints, no base follow)
        fixed = dataclasses.replace(spec, fixed_base=True)
        params, ticks = record(fixed, build_world(fixed), monkeypatch)
        assert params.n_base == 0 and len(ticks) >= 0.9 * SIM_S / world.control_dt_s
        replay(params, ticks)


def test_a_whole_trial_on_the_compiled_path_ends_as_on_the_numpy_path(monkeypatch):
    """The closed loop (PLIANT_KERNELS, as a user sets it): the same outcome at the same tick,
    and the force and travel metrics within 1e-3. Not to 1e-9: the paths differ by rounding
    (1e-15 in q̇) and the closed loop (contact, friction, encoders quantized to 4096 counts)
    carries the difference on (measured on the drawer: 1e-5–1e-3 relative, the final
    direction error 0.048° against 0.043°)."""
    spec = TrialSpec(PRESETS["drawer"](), v_d_m_s=0.03)
    results = {}
    for path in ("numpy", "numba"):
        monkeypatch.setenv(KERNELS_ENV, path)
        results[path] = run_trial(spec)
    reference, compiled = results["numpy"], results["numba"]
    assert compiled.outcome == reference.outcome == "opened"
    assert compiled.time_to_open_s == reference.time_to_open_s
    for name in ("peak_f_perp_n", "rms_f_perp_n", "peak_force_n", "base_travel_m"):
        assert compiled.metrics[name] == pytest.approx(reference.metrics[name], rel=1e-3), name
    assert (
        abs(
            compiled.metrics["final_direction_error_deg"]
            - reference.metrics["final_direction_error_deg"]
        )
        < 0.05
    )
