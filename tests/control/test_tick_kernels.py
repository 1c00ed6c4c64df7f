"""The compiled blocks of the tick (``pliant/control/tick_kernels.py``) against their references.

One test per kernel: the SMA and its exact sum, the direction estimate, the conditioning, the
admittance (eq. 1–3), the force-follow (eq. 4), the operator's fused tick and the joint PD, each
block built with ``compiled=True`` and ``compiled=False`` and stepped with the same inputs. They
must agree to ``TOLERANCE`` (the kernels repeat the reference's operations in order, so in
practice they agree to the bit; only the operator's ``f_parallel_n`` is a BLAS dot in the
reference). The closed-loop replay is ``tests/experiments/test_kernel_replay.py``.
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.control import check_kernels, defaults, tick_kernels
from pliant.control.admittance import TranslationalAdmittance, TranslationalAdmittanceParams
from pliant.control.estimator import DirectionEstimator, DirectionEstimatorParams
from pliant.control.ik import KERNELS_ENV
from pliant.control.joint_pd import JointPD, JointPDParams
from pliant.control.operator import MechanismOperator, OperatorParams
from pliant.control.rotation import RotationalFollower, RotationalFollowerParams
from pliant.control.sma import MovingAverage, MovingAverageParams
from pliant.control.strategies import FixedDirectionParams
from pliant.control.supervisor import Supervisor, SupervisorParams
from pliant.control.wrench import WrenchConditioner, WrenchConditioningParams
from pliant.errors import ParameterError

TOLERANCE = 1e-12  # relative to max(1, the largest value compared)
DT = 1e-3


def assert_close(compiled, reference) -> None:
    compiled, reference = np.asarray(compiled, float), np.asarray(reference, float)
    size = max(1.0, float(np.abs(reference).max(initial=0.0)))
    np.testing.assert_allclose(compiled, reference, rtol=0.0, atol=TOLERANCE * size)


def both(make):
    """The block ``make(compiled)`` on the compiled and on the reference path."""
    compiled, reference = make(True), make(False)
    assert compiled.compiled and not reference.compiled
    return compiled, reference


def rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _spd(seed: int) -> np.ndarray:
    A = np.random.default_rng(seed).normal(size=(3, 3))
    return A @ A.T + 0.5 * np.eye(3)


spd = st.integers(0, 2**31).map(_spd)
vectors = arrays(np.float64, 3, elements=st.floats(-50.0, 50.0))
wrenches = arrays(np.float64, 6, elements=st.floats(-50.0, 50.0))


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(
            st.floats(-1e300, 1e300),
            st.floats(-1e-300, 1e-300),
            st.sampled_from([0.0, -0.0, 1.0, 1e16, -1e16, 1e-16, 2.0**-1074]),
        ),
        max_size=60,
    )
)
def test_the_exact_sum_is_math_fsum(values):
    assert tick_kernels.fsum(np.array(values, dtype=float)) == math.fsum(values)


@settings(max_examples=60, deadline=None)
@given(
    window_s=st.floats(0.002, 0.05),
    size=st.integers(1, 4),
    steps=st.lists(
        st.tuples(st.floats(2e-4, 3e-3), st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)),
        min_size=1,
        max_size=400,
    ),
)
def test_the_sma_kernel_is_the_moving_average(window_s, size, steps):
    """Periods shorter than the nominal one fill the ring: it doubles on both paths."""
    params = MovingAverageParams(window_s, size=size, nominal_dt_s=1e-3)
    compiled, reference = both(lambda c: MovingAverage(params, compiled=c))
    for dt, value in steps:
        assert_close(compiled.step(dt, value[:size]), reference.step(dt, value[:size]))
        assert compiled.count == reference.count
        assert compiled.duration_s == pytest.approx(reference.duration_s, rel=TOLERANCE)
    compiled.reset()
    reference.reset()
    assert compiled.count == reference.count == 0


def velocities(draw_size: int = 300):
    """Hand velocities: steady motion, a turn, jitter, stops under the deadzone."""
    moving = arrays(np.float64, 3, elements=st.floats(-0.06, 0.06))
    still = st.sampled_from([np.zeros(3), np.array([1e-4, 0.0, -1e-4])])
    return st.lists(st.one_of(moving, still), min_size=1, max_size=draw_size)


@settings(max_examples=120, deadline=None)
@given(
    preset=st.sampled_from(("gated", "quick", "paper", "robust")),
    window_s=st.floats(0.01, 0.6),  # quick's rule judges min(T_MA, 0.3 s): both cases
    d0=arrays(np.float64, 3, elements=st.floats(-1.0, 1.0)).filter(
        lambda v: np.linalg.norm(v) > 1e-3
    ),
    drift=arrays(np.float64, 3, elements=st.floats(-0.05, 0.05)),
    noise=velocities(),
    push=st.one_of(st.none(), arrays(np.float64, 3, elements=st.floats(-60.0, 60.0))),
)
def test_the_estimator_kernel_is_the_direction_estimator(preset, window_s, d0, drift, noise, push):
    """Every preset, ``quick``'s coherence rule too (a force against the drift, or along it,
    or none; above 40 N it turns the rule off)."""
    if preset in ("gated", "quick"):
        params = getattr(DirectionEstimatorParams, preset)(window_s, d0, 0.03)
    else:
        params = getattr(DirectionEstimatorParams, preset)(window_s, d0)
    compiled, reference = both(lambda c: DirectionEstimator(params, compiled=c))
    for v in noise:
        for _ in range(3):  # a steady drift with the noise: the gates open and the SMA turns
            a = compiled.step(DT, v + drift, None, push)
            b = reference.step(DT, v + drift, None, push)
            assert_close(a.direction, b.direction)
            assert_close(a.v_filtered, b.v_filtered)
            assert a.trusted == b.trusted
            assert not a.direction.flags.writeable
            assert compiled.coherence == pytest.approx(reference.coherence, abs=TOLERANCE)
            assert_close(compiled.judged_velocity_m_s, reference.judged_velocity_m_s)
    assert_close(compiled.displacement_m, reference.displacement_m)


@pytest.mark.parametrize("push_n", [5.0, 45.0])
def test_the_estimator_kernel_follows_the_coherence_rule(push_n):
    """A straight motion against a resisting force: trusted by the rule once 0.3 s have passed
    (below 40 N of push), or only at gated's 10 mm (above), on both paths alike."""
    u = np.array([0.6, 0.0, -0.8])
    params = DirectionEstimatorParams.quick(0.3, [1.0, 0.0, -1.0], 0.03)
    compiled, reference = both(lambda c: DirectionEstimator(params, compiled=c))
    f, v = -push_n * u, 0.02 * u
    first = None
    for k in range(700):
        a, b = compiled.step(DT, v, None, f), reference.step(DT, v, None, f)
        assert_close(a.direction, b.direction)
        assert a.trusted == b.trusted
        assert compiled.coherence == pytest.approx(reference.coherence, abs=TOLERANCE)
        if a.trusted and first is None:
            first = k
    # the 300th step fills the window (6 mm); the 500th reaches 10 mm (up to round-off)
    assert first == 299 if push_n < 40.0 else 499 <= first <= 500


@settings(max_examples=100, deadline=None)
@given(
    st.sampled_from((True, False)),
    spd,
    spd,
    spd,
    st.lists(st.tuples(vectors, vectors.filter(lambda v: np.linalg.norm(v) > 1e-3)), max_size=50),
    st.floats(0.0, 0.05),
)
def test_the_admittance_kernel_is_eq_1_to_3(project, M, D, K, steps, v_d):
    params = TranslationalAdmittanceParams(M, D, K, project=project)
    dt = min(DT, 0.9 * params.max_stable_dt_s)
    compiled, reference = both(lambda c: TranslationalAdmittance(params, compiled=c))
    for f, d in steps:
        d = d / np.linalg.norm(d)
        a, b = compiled.step(dt, f, d, v_d), reference.step(dt, f, d, v_d)
        for x, y in zip(a, b, strict=True):
            assert_close(x, y)
    assert_close(compiled.delta_pdot, reference.delta_pdot)
    with pytest.raises(ParameterError, match="stable admittance"):
        compiled.step(2.0 * params.max_stable_dt_s, np.zeros(3), np.array([1.0, 0, 0]), v_d)


@settings(max_examples=100, deadline=None)
@given(spd, spd, st.lists(vectors, max_size=50))
def test_the_force_follow_kernel_is_eq_4(M, D, moments):
    params = RotationalFollowerParams(M, D)
    dt = min(DT, 0.9 * params.max_stable_dt_s)
    compiled, reference = both(lambda c: RotationalFollower(params, compiled=c))
    for m in moments:
        assert_close(compiled.step(dt, m), reference.step(dt, m))
        assert_close(compiled.omega, reference.omega)


@settings(max_examples=100, deadline=None)
@given(
    st.floats(0.0, 2.0),
    vectors.map(lambda v: v / 100.0),
    vectors.map(lambda v: v / 100.0),
    st.sampled_from((None, 15.0, 100.0)),
    st.floats(0.0, 2.0),
    st.floats(0.0, 0.2),
    st.integers(0, 1000),
    st.lists(st.tuples(wrenches, st.sampled_from((DT, 2e-3))), max_size=40),
)
def test_the_conditioning_kernel_is_the_wrench_conditioner(
    mass, com, grasp, cutoff, df, dm, seed, readings
):
    params = WrenchConditioningParams(mass, com, grasp, (0.0, 0.0, -9.81), cutoff, df, dm)
    compiled, reference = both(lambda c: WrenchConditioner(params, compiled=c))
    R = rotation(seed)
    for block in (compiled, reference):
        block.tare(np.arange(6.0), R)
    assert_close(compiled.bias, reference.bias)
    for k, (reading, dt) in enumerate(readings):
        R_k = rotation(seed + k)
        assert_close(compiled.step(dt, reading, R_k), reference.step(dt, reading, R_k))
        state = compiled.filter_state
        assert (state is None) == (reference.filter_state is None)
        if state is not None:
            assert_close(state, reference.filter_state)
    compiled.reset()
    assert compiled.filter_state is None


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(("gated", "quick", "fixed")),
    st.sampled_from((True, False)),
    st.integers(0, 1000),
    st.lists(st.tuples(wrenches, vectors.map(lambda v: v / 1000.0)), min_size=1, max_size=60),
)
def test_the_operator_kernels_are_the_operator(source, project, seed, steps):
    """The fused tick (the paper's estimator: conditioning to twist in one kernel) and the tail
    behind another direction source."""
    d0 = np.array([-1.0, 0.2, -1.0])
    estimator = {
        # gated but without the displacement gate: trusted within the few steps drawn
        "gated": DirectionEstimatorParams(
            0.05, d0, min_displacement_m=0.0, max_turn_rate_rad_s=1.0
        ),
        # the coherence rule with a window that fills within the steps drawn
        "quick": DirectionEstimatorParams.quick(0.02, d0, 0.03),
        "fixed": FixedDirectionParams(0.05, d0),
    }[source]
    conditioning = WrenchConditioningParams(0.5, (0.0, 0.0, 0.05), (0.0, 0.0, 0.1))
    params = OperatorParams(
        0.03,
        estimator,
        TranslationalAdmittanceParams(project=project),
        conditioning=conditioning,
    )
    compiled, reference = both(lambda c: MechanismOperator(params, compiled=c))
    for block in (compiled, reference):
        block.reset(d0)
        block.conditioner.tare(np.zeros(6), rotation(seed))
    p = np.array([0.8, 0.0, 0.7])
    for k, (wrench, v) in enumerate(steps):
        R = rotation(seed + k)
        v = v + np.array([-0.03, 0.0, 0.0])
        p = p + DT * v
        a, b = compiled.step(DT, wrench, R, v, p), reference.step(DT, wrench, R, v, p)
        for name in b._fields:
            assert_close(getattr(a, name), getattr(b, name))
        a = compiled.step_wrench(DT, wrench, v, p)
        b = reference.step_wrench(DT, wrench, v, p)
        for name in b._fields:
            assert_close(getattr(a, name), getattr(b, name))
    assert compiled.fused == (source != "fixed") and not reference.fused


@settings(max_examples=100, deadline=None)
@given(
    n=st.integers(1, 8),
    cutoff=st.sampled_from((None, 20.0)),
    seed=st.integers(0, 1000),
    ticks=st.integers(1, 40),
)
def test_the_joint_pd_kernel_is_the_joint_pd(n, cutoff, seed, ticks):
    rng = np.random.default_rng(seed)
    params = JointPDParams(
        rng.uniform(0.0, 1500.0, n), rng.uniform(0.0, 30.0, n), rng.uniform(1.0, 50.0, n), cutoff
    )
    compiled, reference = both(lambda c: JointPD(params, compiled=c))
    q0 = rng.normal(size=n)
    for block in (compiled, reference):
        block.reset(q0)
    for _ in range(ticks):
        args = (rng.normal(size=n), rng.normal(size=n), 10.0 * rng.normal(size=n))
        tau_ff = rng.normal(size=n)
        if rng.random() < 0.1:
            tau_ff[rng.integers(n)] = math.nan  # a NaN passes through the clip on both paths
        a, b = compiled.step(DT, *args, tau_ff), reference.step(DT, *args, tau_ff)
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
        assert_close(np.nan_to_num(a), np.nan_to_num(b))
        assert np.all(np.abs(a[~np.isnan(a)]) <= params.torque_max[~np.isnan(a)])
        assert_close(compiled.q_d, reference.q_d)
        assert_close(compiled.qdot_filtered, reference.qdot_filtered)


FAULTS = ("none", "nan", "dt", "age", "speed", "force", "moment", "jump", "frozen", "stale")


def _faulty(kind: str, rng: np.random.Generator, last: np.ndarray) -> tuple:
    """One tick's supervisor inputs (dt, age, reading, q, qdot, tau_ff) with one fault."""
    dt, age = 1e-3, 0.0
    reading = last + rng.normal(0.0, 1.0, 6)
    q, qdot, tau_ff = rng.normal(size=10), rng.normal(size=10), rng.normal(size=7)
    if kind == "nan":
        (reading, q, qdot, tau_ff)[rng.integers(4)][0] = math.nan
    elif kind == "dt":
        dt = float(rng.choice([0.0, -1e-3, 0.02, math.inf]))
    elif kind == "age":
        age = -1e-3
    elif kind == "speed":
        qdot[rng.integers(10)] = 20.0 * rng.choice([-1.0, 1.0])
    elif kind == "force":
        reading[rng.integers(3)] = 500.0
    elif kind == "moment":
        reading[3 + rng.integers(3)] = -50.0
    elif kind == "jump":
        reading[rng.integers(6)] += 60.0
    elif kind == "frozen":
        reading = last.copy()
    elif kind == "stale":
        age = 0.01
    return dt, age, reading, q, qdot, tau_ff


@settings(max_examples=150, deadline=None)
@given(
    st.integers(0, 10_000),
    st.lists(st.sampled_from(FAULTS), min_size=1, max_size=30),
    st.sampled_from((None, 2)),
    st.booleans(),
)
def test_the_supervisor_kernels_are_its_checks(seed, faults, repeats, compliant):
    """Every verdict and reason agree: passing ticks go through the kernel, the others
    through the reference on the same state (a frozen stream needs three repeats)."""
    params = SupervisorParams(max_repeated_readings=repeats)
    compiled, reference = both(lambda c: Supervisor(params, compiled=c))
    rng = np.random.default_rng(seed)
    last = rng.normal(0.0, 5.0, 6)
    for block in (compiled, reference):
        block.reset(last)
        if compliant:  # a compliant stop: the input checks still run
            block.step(DT, np.array([100.0, 0, 0, 0, 0, 0]), np.zeros(3))
    for kind in faults:
        for _ in range(3 if kind == "frozen" else 1):
            args = _faulty(kind, rng, last)
            latched = compiled.state.status.value.endswith(("input", "output"))
            passes = check_kernels.inputs_pass(*args, compiled._limits, compiled._last.copy())
            before = reference.state
            a, b = compiled.check_inputs(*args), reference.check_inputs(*args)
            assert a == b
            if not latched:  # the kernel passes exactly the ticks the reference passes
                assert passes == (b is before)
            if kind != "frozen":
                last = args[2]
        outputs = (rng.normal(size=6), rng.normal(size=10), rng.normal(size=7))
        if kind == "nan":
            outputs[rng.integers(3)][-1] = math.inf
        assert compiled.check_outputs(*outputs) == reference.check_outputs(*outputs)


def test_the_environment_chooses_the_path_of_every_block(monkeypatch):
    params = defaults.operator(defaults.estimator(d0=[-1.0, 0.0, -1.0]))
    monkeypatch.setenv(KERNELS_ENV, "numba")
    operator = MechanismOperator(params)
    assert operator.compiled and operator.estimator.compiled and operator.conditioner.compiled
    assert MechanismOperator(params, compiled=False).translation.compiled is False
    monkeypatch.setenv(KERNELS_ENV, "numpy")
    assert not MechanismOperator(params).compiled
    assert MechanismOperator(params, compiled=True).rotation.compiled
    monkeypatch.setenv(KERNELS_ENV, "fortran")
    with pytest.raises(ParameterError, match="numba or numpy"):
        JointPD(JointPDParams([1.0], [1.0], [1.0]))
    with pytest.raises(ParameterError, match="compiled must be a bool"):
        JointPD(JointPDParams([1.0], [1.0], [1.0]), compiled=1)


def test_without_numba_every_block_imports_and_the_compiled_path_says_what_to_install():
    code = (
        "import sys; sys.modules['numba'] = None; "
        "from pliant.control import MechanismOperator, JointPD, JointPDParams, defaults; "
        "params = defaults.operator(defaults.estimator(d0=[-1.0, 0.0, -1.0])); "
        "assert not MechanismOperator(params).compiled; "
        "assert not JointPD(JointPDParams([1.0], [1.0], [1.0])).compiled; "
        "MechanismOperator(params, compiled=True)"
    )
    root = Path(__file__).parents[2]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root)
    assert out.returncode == 1
    assert "ParameterError" in out.stderr and "pliant[fast]" in out.stderr, out.stderr
