"""Tests of the composed operator: free motion, the drawer with break-away (Fig. 6 and 7)."""

import math

import numpy as np
import pytest

import pliant.control
from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.estimator import DirectionEstimatorParams
from pliant.control.operator import MechanismOperator, OperatorParams
from pliant.control.wrench import WrenchConditioningParams
from pliant.errors import ParameterError
from tests.control.toy_drawer import run_toy_drawer

AXIS = np.array([-1.0, 0.0, 0.0])  # the drawer opens towards the robot
D0 = np.array([-math.sin(math.pi / 4), 0.0, -math.sin(math.pi / 4)])  # 45° off, downward


def make_operator(
    project: bool,
    paper_estimator: bool = False,
    conditioning: WrenchConditioningParams | None = None,
) -> MechanismOperator:
    estimator = (
        DirectionEstimatorParams.paper(0.5, D0)
        if paper_estimator
        else DirectionEstimatorParams(0.5, D0)
    )
    return MechanismOperator(
        OperatorParams(
            v_d_m_s=0.03,
            estimator=estimator,
            translation=TranslationalAdmittanceParams(project=project),
            conditioning=WrenchConditioningParams() if conditioning is None else conditioning,
        )
    )


def test_free_space_twist_is_the_attractor_velocity():
    op = make_operator(project=True)
    for _ in range(100):
        out = op.step(1e-3, np.zeros(6), np.eye(3), np.zeros(3))
    np.testing.assert_allclose(out.twist, np.concatenate((0.03 * D0, np.zeros(3))))
    assert not out.direction_trusted
    np.testing.assert_array_equal(out.delta_p, np.zeros(3))


def test_halt_stops_the_attractor_but_stays_compliant():
    op = make_operator(project=True)
    op.halt()
    assert op.halted
    out = op.step(1e-3, np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0]), np.eye(3), np.zeros(3))
    assert out.twist[0] > 0.0  # yields to the push
    op.reset()
    assert not op.halted


def test_f_parallel_and_perpendicular_are_relative_to_the_estimate():
    op = make_operator(project=True)
    f = np.array([3.0, 4.0, -2.0])
    out = op.step(1e-3, np.concatenate((f, np.zeros(3))), np.eye(3), np.zeros(3))
    assert out.f_parallel_n == pytest.approx(f @ D0)
    np.testing.assert_allclose(out.f_perp_n, f - (f @ D0) * D0)
    assert out.f_perp_n @ out.direction == pytest.approx(0.0, abs=1e-12)


def test_drawer_with_breakaway_opens_and_estimate_converges():
    trace = run_toy_drawer(make_operator(project=True), AXIS, seconds=10.0)
    assert trace.opening[-1] > 0.15
    assert trace.direction_error[-1] < math.radians(2.0)
    assert trace.direction_error[0] == pytest.approx(math.pi / 4)


def test_plain_sma_flips_against_a_stuck_latch_and_the_gates_hold():
    """Why the estimator has gates: against a latch that never breaks, the hand is pushed back
    and forth; the paper's plain SMA turns that jitter into direction reversals."""

    def reversals(paper_estimator):
        trace = run_toy_drawer(
            make_operator(True, paper_estimator), AXIS, seconds=5.0, breakaway_n=1e9
        )
        assert trace.opening[-1] == 0.0
        return int(np.sum(trace.direction_error > math.pi / 2))

    assert reversals(paper_estimator=True) > 100
    assert reversals(paper_estimator=False) == 0


def test_projection_removes_the_persistent_perpendicular_force():
    """Fig. 6 vs Fig. 7: without eq. (3) f⊥ stays near the break-away force; with it, ≈ 0."""
    tail = slice(-2000, None)  # the last 2 s of motion
    plain = run_toy_drawer(make_operator(project=False), AXIS, seconds=10.0)
    projected = run_toy_drawer(make_operator(project=True), AXIS, seconds=10.0)
    assert plain.opening[-1] > 0.15 and projected.opening[-1] > 0.15
    assert plain.f_perp[tail].mean() > 15.0
    assert projected.f_perp[tail].mean() < 1.0
    # Before break-away both push along d0: f∥ and f⊥ rise with about the same slope.
    rising = slice(100, 400)
    np.testing.assert_allclose(-plain.f_par[rising], plain.f_perp[rising], rtol=0.05)


def test_the_default_wrench_filter_keeps_a_stiff_contact_stable():
    """Why the default low-pass is 100 Hz and not lower: its lag costs the admittance phase on
    a stiff contact (M = 5 kg on 5·10⁴ N/m: a 16 Hz mode with ζ = 0.15). At 30 Hz the toy
    drawer diverges; at 100 Hz it opens as without a filter."""

    def opened(cutoff_hz):
        operator = make_operator(True, conditioning=WrenchConditioningParams(cutoff_hz=cutoff_hz))
        with np.errstate(all="ignore"):  # the diverging run overflows
            trace = run_toy_drawer(operator, AXIS, seconds=4.0, grasp_stiffness_n_m=5e4)
        return trace.opening[-1], float(np.abs(trace.f_perp[-1000:]).max())

    unfiltered, default = opened(None), opened(WrenchConditioningParams().cutoff_hz)
    assert 0.08 < unfiltered[0] < 0.1 and unfiltered[1] < 1.0
    assert default[0] == pytest.approx(unfiltered[0], abs=2e-3)
    assert default[1] < 3.0
    _, slow_f_perp = opened(30.0)
    assert not slow_f_perp < 1e3, f"at 30 Hz the contact must go unstable, got {slow_f_perp} N"


def test_rejects_bad_parameters():
    with pytest.raises(ValueError, match="v_d_m_s"):
        OperatorParams(v_d_m_s=0.0, estimator=DirectionEstimatorParams(0.5, D0))
    with pytest.raises(ValueError, match="estimator"):
        OperatorParams(v_d_m_s=0.02, estimator=None)


class _TowardsAxis:
    """A user's own direction source, written against the public protocols only: the known
    drawer axis, trusted from the first tick."""

    def __init__(self, axis: np.ndarray) -> None:
        self._axis = axis

    def reset(self, d0=None) -> None:
        pass

    def step(self, dt, v_world_hand, p_world_hand=None, f_world=None):
        return pliant.control.DirectionEstimate(self._axis, np.zeros(3), True)


class _TowardsAxisParams:
    def __init__(self, axis: np.ndarray) -> None:
        self.axis = axis

    def build(self) -> pliant.control.DirectionSource:
        return _TowardsAxis(self.axis)


def test_a_direction_source_of_ones_own_drives_the_operator_through_the_public_protocols():
    """Issue 12, item 9: DirectionSource and DirectionSourceParams are public names, and an
    object that follows them is all the operator needs for its direction."""
    assert {"DirectionSource", "DirectionSourceParams"} <= set(pliant.control.__all__)
    params: pliant.control.DirectionSourceParams = _TowardsAxisParams(AXIS)
    op = pliant.control.MechanismOperator(
        pliant.control.OperatorParams(v_d_m_s=0.03, estimator=params)
    )
    out = op.step(1e-3, np.zeros(6), np.eye(3), np.zeros(3))
    np.testing.assert_allclose(out.twist[:3], 0.03 * AXIS)
    assert out.direction_trusted


def test_lists_are_vectors_and_wrong_shapes_name_the_argument():
    """Issue 12, friction 8: a list passed to step() is a vector, not an AttributeError."""
    a, b = make_operator(project=True), make_operator(project=True)
    for _ in range(20):
        x = a.step(1e-3, np.ones(6), np.eye(3), np.array([0.01, 0.0, 0.0]), np.zeros(3))
        y = b.step(1e-3, [1] * 6, np.eye(3).tolist(), (0.01, 0, 0), [0, 0, 0])
        np.testing.assert_array_equal(x.twist, y.twist)
    z = b.step_wrench(1e-3, [0.0] * 6, [0.0, 0.0, 0.0])
    assert np.isfinite(z.twist).all()
    for call, match in (
        (lambda: a.step(1e-3, np.ones(5), np.eye(3), np.zeros(3)), r"wrench_sensor .* \(6,\)"),
        (lambda: a.step(1e-3, np.ones(6), np.eye(3).ravel(), np.zeros(3)), "R_world_sensor"),
        (lambda: a.step(1e-3, np.ones(6), np.eye(3), [[0.0, 0.0, 0.0]]), "v_world_hand"),
        (lambda: a.step(1e-3, np.ones(6), np.eye(3), np.zeros(3), "here"), "p_world_hand"),
        (lambda: a.step_wrench(1e-3, np.ones((6, 1)), np.zeros(3)), r"wrench .* \(6,\)"),
    ):
        with pytest.raises(ParameterError, match=match):
            call()


def test_a_conditioned_wrench_skips_the_conditioner():
    """Issue 12, friction 1: step_wrench takes the world wrench at the grasp point as it is."""
    tool = WrenchConditioningParams(tool_mass_kg=1.0, cutoff_hz=None)
    raw, world = make_operator(True, conditioning=tool), make_operator(True, conditioning=tool)
    reading = np.array([2.0, 1.0, -9.81 + 3.0, 0.1, 0.0, 0.0])  # the tool weighs 9.81 N
    out = raw.step(1e-3, reading, np.eye(3), np.zeros(3))
    same = world.step_wrench(1e-3, out.wrench.copy(), np.zeros(3))
    np.testing.assert_array_equal(out.twist, same.twist)
    np.testing.assert_allclose(out.wrench, [2.0, 1.0, 3.0, 0.1, 0.0, 0.0], atol=1e-12)
