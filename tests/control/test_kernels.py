"""The compiled IK (``pliant/control/kernels.py``) against its numpy reference (ik.py, dls.py).

Both paths must agree to 1e-9 (relative to the size of ``q̇``, floor 1) on well- and
ill-conditioned Jacobians, on ticks where joints cross their position limits and on ticks with
active collision rows; the closed-loop replay is ``tests/experiments/test_kernel_replay.py``.
"""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.control import kernels
from pliant.control.dls import Damping, weighted_dls
from pliant.control.ik import KERNELS_ENV, IKSolution, WholeBodyIK, compiled_by_default
from pliant.errors import ParameterError
from tests.control.serial_chain import ARM_COMFORT, ARM_LOWER, ARM_UPPER
from tests.control.test_ik import (
    COLLISION,
    DT,
    HAND_IN_BASE,
    PARAMS,
    ROBOT,
    fake_pairs,
    near_comfort,
)

TOLERANCE = 1e-9  # relative to max(1, max |q̇|)
N = 10


def assert_agree(compiled: IKSolution, reference: IKSolution) -> None:
    """The two solutions agree: q̇ and the twist error to TOLERANCE, the rest exactly."""
    size = max(1.0, float(np.abs(reference.qdot).max()))
    np.testing.assert_allclose(compiled.qdot, reference.qdot, rtol=0.0, atol=TOLERANCE * size)
    np.testing.assert_allclose(
        compiled.twist_error, reference.twist_error, rtol=0.0, atol=TOLERANCE * size
    )
    assert compiled.scale == pytest.approx(reference.scale, rel=TOLERANCE)
    np.testing.assert_array_equal(compiled.saturated, reference.saturated)
    assert compiled.active_rows == reference.active_rows


@st.composite
def jacobians(draw: st.DrawFn) -> np.ndarray:
    """(6, N) Jacobians with singular values in [0.05, 3], the last ``6 − rank`` of them
    replaced by a tiny one (0 included): near and at singularities."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    rank = draw(st.integers(0, 6))
    U = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    V = np.linalg.qr(rng.normal(size=(N, N)))[0][:6]  # (6, N) orthonormal rows
    sigma = rng.uniform(0.05, 3.0, 6)
    sigma[rank:] = draw(st.sampled_from((0.0, 1e-12, 1e-6, 1e-3, 0.02)))
    return (U * sigma) @ V


@st.composite
def dampings(draw: st.DrawFn) -> Damping:
    """λ₀, ε and λ_max ∈ [ε/2, 2ε]: the damping bounds the condition of the 6×6 solve (the IK's
    defaults: λ₀ = 1e-4, ε = λ_max = 0.05)."""
    threshold = draw(st.floats(0.01, 0.2))
    damping_max = draw(st.floats(0.5 * threshold, 2.0 * threshold))
    return Damping.of(draw(st.floats(1e-6, 1e-2)), damping_max, threshold)


@settings(max_examples=300, deadline=None)
@given(
    jacobians(),
    arrays(np.float64, N, elements=st.floats(0.1, 2.0)),
    st.sets(st.integers(0, N - 1), max_size=N),
    arrays(np.float64, N, elements=st.floats(-2.0, 2.0)),
    arrays(np.float64, 6, elements=st.floats(-1.0, 1.0)),
    dampings(),
)
def test_the_dls_kernel_is_the_numpy_solve(J, weight_inv, held, qdot_0, twist, damping):
    weight_inv[list(held)] = 0.0  # held joints, as step 4 holds them (all of them included)
    reference = weighted_dls(J, weight_inv, qdot_0, twist, damping)
    constants = np.array((damping.damping_sq, damping.damping_max_sq, damping.threshold_sq))
    qdot = np.full(N, np.nan)
    kernels.weighted_dls(
        J, weight_inv, qdot_0, twist, constants, qdot, np.empty((2, 6, 6)), np.empty(6)
    )
    size = max(1.0, float(np.abs(reference).max()))
    np.testing.assert_allclose(qdot, reference, rtol=0.0, atol=TOLERANCE * size)
    np.testing.assert_array_equal(qdot[list(held)], qdot_0[list(held)])


def test_the_cholesky_inverse_inverts_and_gives_the_trace_of_the_inverse():
    rng = np.random.default_rng(3)
    B = rng.normal(size=(6, 6))
    A = B @ B.T + 0.1 * np.eye(6)
    L_inv = np.empty((6, 6))
    trace = kernels._inverse_cholesky_factor(A, L_inv)
    np.testing.assert_allclose(L_inv.T @ L_inv, np.linalg.inv(A), rtol=1e-12, atol=1e-12)
    assert trace == pytest.approx(np.trace(np.linalg.inv(A)), rel=1e-12)
    np.testing.assert_array_equal(np.triu(L_inv, 1), 0.0)


def test_a_matrix_that_is_not_positive_definite_gives_nan():
    L_inv = np.empty((6, 6))
    assert np.isnan(kernels._inverse_cholesky_factor(-np.eye(6), L_inv))
    assert np.isnan(L_inv).all()


FOLLOW = dataclasses.replace(PARAMS, hand_in_base_m=HAND_IN_BASE, collision=COLLISION)
LIMITED = dataclasses.replace(PARAMS, collision=COLLISION, limit_margin_rad=0.3)
IKS = {
    name: (WholeBodyIK(params, compiled=False), WholeBodyIK(params, compiled=True))
    for name, params in (("plain", PARAMS), ("follow", FOLLOW), ("limited", LIMITED))
}


def _case(rng: np.random.Generator, near_limits: bool):
    """A configuration (near the arm's limits or anywhere near comfort), a twist of up to 1 m/s
    and 3 rad/s, and 0–3 collision pairs inside the detection distance."""
    base = rng.uniform(-2.0, 2.0, 3)
    if near_limits:
        inside = rng.uniform(0.0, 0.003, 7)  # [rad] from the limit: q̇ dt reaches it
        arm = np.where(rng.random(7) < 0.5, ARM_LOWER + inside, ARM_UPPER - inside)
        q = np.concatenate([base, arm])
    else:
        q = near_comfort(base, rng.uniform(-1.0, 1.0, 7))
    twist = np.concatenate([rng.uniform(-1.0, 1.0, 3), rng.uniform(-3.0, 3.0, 3)])
    k = int(rng.integers(0, 4))
    pairs = fake_pairs(rng.uniform(0.0, 0.05, k), rng.normal(size=(k, N)))
    return q, twist, pairs


def test_the_compiled_solve_is_the_numpy_solve_across_limits_and_rows():
    rng = np.random.default_rng(2010)
    saturated = rows = scaled = 0
    for i in range(600):
        name = ("plain", "follow", "limited")[i % 3]
        reference_ik, compiled_ik = IKS[name]
        q, twist, pairs = _case(rng, near_limits=i % 2 == 0)
        kin = ROBOT.evaluate(q)
        heading = float(rng.uniform(-3.0, 3.0)) if name == "follow" else None
        reference = reference_ik.solve(kin, q, twist, DT, pairs, base_heading_rad=heading)
        compiled = compiled_ik.solve(kin, q, twist, DT, pairs, base_heading_rad=heading)
        assert_agree(compiled, reference)
        saturated += bool(reference.saturated.any())
        rows += reference.active_rows > 0
        scaled += reference.scale < 1.0
    # The sample reaches every branch of the solve, many times.
    assert saturated > 100 and rows > 100 and scaled > 100, (saturated, rows, scaled)


@settings(max_examples=200, deadline=None)
@given(
    arrays(np.float64, 3, elements=st.floats(-3.0, 3.0)),
    arrays(np.float64, 7, elements=st.floats(-3.0, 3.0)),
    arrays(np.float64, 6, elements=st.floats(-1.0, 1.0)),
    st.sampled_from(("plain", "follow", "limited")),
    st.floats(1e-4, 0.02),
)
def test_the_compiled_solve_is_the_numpy_solve_anywhere(base, arm, twist, name, dt):
    q = np.concatenate([base, np.clip(ARM_COMFORT + arm, ARM_LOWER, ARM_UPPER)])
    kin = ROBOT.evaluate(q)
    reference_ik, compiled_ik = IKS[name]
    pairs = fake_pairs([0.02], [np.linspace(-1.0, 1.0, N)])
    heading = 0.5 if name == "follow" else None
    assert_agree(
        compiled_ik.solve(kin, q, twist, dt, pairs, base_heading_rad=heading),
        reference_ik.solve(kin, q, twist, dt, pairs, base_heading_rad=heading),
    )


def test_the_compiled_flag_and_the_environment_choose_the_path(monkeypatch):
    assert WholeBodyIK(PARAMS, compiled=True).compiled
    assert not WholeBodyIK(PARAMS, compiled=False).compiled
    monkeypatch.delenv(KERNELS_ENV, raising=False)
    assert not compiled_by_default() and not WholeBodyIK(PARAMS).compiled
    monkeypatch.setenv(KERNELS_ENV, "numba")
    assert compiled_by_default() and WholeBodyIK(PARAMS).compiled
    monkeypatch.setenv(KERNELS_ENV, "NumPy")
    assert not WholeBodyIK(PARAMS).compiled
    monkeypatch.setenv(KERNELS_ENV, "fortran")
    with pytest.raises(ParameterError, match=KERNELS_ENV):
        WholeBodyIK(PARAMS)
    with pytest.raises(ParameterError, match="compiled"):
        WholeBodyIK(PARAMS, compiled=1)


def test_without_numba_the_package_imports_and_the_compiled_path_says_what_to_install():
    code = (
        "import sys; sys.modules['numba'] = None; "
        "from pliant.control import WholeBodyIK; from tests.control.test_ik import PARAMS; "
        "assert not WholeBodyIK(PARAMS).compiled; "
        "WholeBodyIK(PARAMS, compiled=True)"
    )
    root = Path(__file__).parents[2]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root)
    assert out.returncode == 1
    assert "ParameterError" in out.stderr and "pliant[fast]" in out.stderr, out.stderr
