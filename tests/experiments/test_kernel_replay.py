"""The inputs of the IK, of the Cartesian tick (operator and supervisor) and of the joint PD,
recorded from closed-loop trials, replayed through the numpy and the compiled path
(``pliant/control/kernels.py``, ``pliant/control/tick_kernels.py``): every method of
:data:`pliant.experiments.methods.METHODS` on the first trial of every family of a suite, and a
drawer with a fixed base (the arm's 7 joints). The first second of a trial holds no joint at a
limit and enforces no row: those branches are covered by ``tests/control/test_kernels.py``."""

import dataclasses
from typing import NamedTuple

import numpy as np
import pytest

from pliant.control.cartesian import CartesianController, CartesianParams
from pliant.control.ik import KERNELS_ENV, WholeBodyIK, WholeBodyIKParams
from pliant.control.joint_pd import JointPD, JointPDParams
from pliant.control.kinematics import Distances, HandKinematics
from pliant.experiments.families import FAMILIES
from pliant.experiments.methods import METHODS
from pliant.experiments.suites import draw_trial
from pliant.experiments.trial import TrialSpec, build_world, run_trial
from pliant.sim.mechanisms import PRESETS
from pliant.sim.world import World
from tests.control.test_kernels import assert_agree
from tests.control.test_tick_kernels import assert_close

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


class Recording(NamedTuple):
    """What one trial's controller was given: the IK's ticks, the Cartesian tick's reset and
    ticks, the joint PD's reset and ticks (each tick's arguments, copied)."""

    ik: WholeBodyIKParams
    ik_ticks: list[Tick]
    cartesian: CartesianParams
    cartesian_reset: tuple
    cartesian_ticks: list[tuple]
    joint_pd: JointPDParams
    joint_pd_reset: np.ndarray
    joint_pd_ticks: list[tuple]


def _copied(args: tuple) -> tuple:
    return tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)


def record(spec: TrialSpec, world: World, monkeypatch: pytest.MonkeyPatch) -> Recording:
    """The controller's inputs of ``spec`` run on ``world`` (reset first) for :data:`SIM_S`."""
    ticks: list[Tick] = []
    params: list = []
    cartesian: list = []
    joint_pd: list = []
    solve = WholeBodyIK.solve
    cartesian_reset, cartesian_advance = CartesianController.reset, CartesianController.advance
    pd_reset, pd_step = JointPD.reset, JointPD.step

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

    def recording_reset(controller, *args):
        cartesian.append((controller.params, _copied(args), []))
        return cartesian_reset(controller, *args)

    def recording_advance(controller, *args):
        cartesian[-1][2].append(_copied(args))
        return cartesian_advance(controller, *args)

    def recording_pd_reset(pd, q):
        joint_pd.append((pd.params, q.copy(), []))
        return pd_reset(pd, q)

    def recording_pd_step(pd, *args):
        joint_pd[-1][2].append(_copied(args))
        return pd_step(pd, *args)

    world.reset()
    with monkeypatch.context() as patch:
        patch.setattr(WholeBodyIK, "solve", recording)
        patch.setattr(CartesianController, "reset", recording_reset)
        patch.setattr(CartesianController, "advance", recording_advance)
        patch.setattr(JointPD, "reset", recording_pd_reset)
        patch.setattr(JointPD, "step", recording_pd_step)
        run_trial(dataclasses.replace(spec, time_limit_s=SIM_S), world)
    assert len(set(map(id, params))) == 1  # one IK per trial
    assert len(cartesian) == len(joint_pd) == 1  # reset once
    return Recording(params[0], ticks, *cartesian[0], *joint_pd[0])


def replay_cartesian(recording: Recording) -> None:
    """The Cartesian tick (conditioning, estimate, eq. 1–4, supervisor) on both paths, from the
    same reset: every output of every tick agrees."""
    paths = [CartesianController(recording.cartesian, compiled=c) for c in (True, False)]
    for controller in paths:
        controller.reset(*recording.cartesian_reset)
    assert paths[0].operator.compiled and not paths[1].operator.compiled
    for args in recording.cartesian_ticks:
        (op, state), (op_ref, state_ref) = (c.advance(*args) for c in paths)
        assert state == state_ref
        for name in op_ref._fields:
            assert_close(getattr(op, name), getattr(op_ref, name))


def replay_joint_pd(recording: Recording) -> None:
    """The joint PD on both paths from the same reset: τ, q_d and the filter agree."""
    paths = [JointPD(recording.joint_pd, compiled=c) for c in (True, False)]
    for pd in paths:
        pd.reset(recording.joint_pd_reset)
    for args in recording.joint_pd_ticks:
        assert_close(paths[0].step(*args), paths[1].step(*args))
        assert_close(paths[0].q_d, paths[1].q_d)
        assert_close(paths[0].qdot_filtered, paths[1].qdot_filtered)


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
        recording = record(dataclasses.replace(spec, method=method), world, monkeypatch)
        assert len(recording.ik_ticks) >= 0.9 * SIM_S / world.control_dt_s  # it ran its time
        assert len(recording.cartesian_ticks) == len(recording.joint_pd_ticks)
        replay(recording.ik, recording.ik_ticks)
        replay_cartesian(recording)
        replay_joint_pd(recording)
    if index == 0:  # a drawer: the arm alone (7 joints, no base follow)
        fixed = dataclasses.replace(spec, fixed_base=True)
        recording = record(fixed, build_world(fixed), monkeypatch)
        ticks = recording.ik_ticks
        assert recording.ik.n_base == 0 and len(ticks) >= 0.9 * SIM_S / world.control_dt_s
        replay(recording.ik, ticks)
        replay_cartesian(recording)
        replay_joint_pd(recording)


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
