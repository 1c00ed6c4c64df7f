"""Tests of eq. (1)–(3): projection, step response, free motion, the Fig. 1 situation."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.control.admittance import (
    TranslationalAdmittance,
    TranslationalAdmittanceParams,
    project_onto,
    stable_dt_bound,
)

finite = st.floats(-1e3, 1e3, allow_nan=False)
vectors = arrays(np.float64, 3, elements=finite)
directions = vectors.filter(lambda v: np.linalg.norm(v) > 1e-3)


@given(directions, vectors)
def test_projection_matches_eq3_and_is_idempotent(d, x):
    p = project_onto(d, x)
    expected = (d @ x) / (d @ d) * d
    np.testing.assert_allclose(p, expected, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(project_onto(d, p), p, rtol=1e-9, atol=1e-9)
    # The residual is orthogonal to d.
    assert abs((x - p) @ d) <= 1e-9 * max(1.0, np.linalg.norm(x) * np.linalg.norm(d))


@given(directions, vectors, st.floats(0.1, 10.0))
def test_projection_ignores_the_length_of_d(d, x, scale):
    np.testing.assert_allclose(project_onto(scale * d, x), project_onto(d, x), atol=1e-8)


def _closed_form_step(t, force, m, d, k):
    """Δp(t) of m ẍ + d ẋ + k x = F from rest (under- or over-damped)."""
    wn = math.sqrt(k / m)
    zeta = d / (2.0 * math.sqrt(k * m))
    x_inf = force / k
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta**2)
        return x_inf * (
            1.0
            - np.exp(-zeta * wn * t)
            * (np.cos(wd * t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(wd * t))
        )
    r1 = -wn * (zeta - math.sqrt(zeta**2 - 1.0))
    r2 = -wn * (zeta + math.sqrt(zeta**2 - 1.0))
    return x_inf * (1.0 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2))


@pytest.mark.parametrize("project", [False, True])
def test_step_response_matches_closed_form_for_diagonal_mdk(project):
    m, d, k = (
        np.array([2.0, 5.0, 1.0]),
        np.array([10.0, 150.0, 30.0]),
        np.array([200.0, 300.0, 50.0]),
    )
    params = TranslationalAdmittanceParams(m, d, k, project=project)
    adm = TranslationalAdmittance(params)
    force = np.array([4.0, -6.0, 2.0])
    dt, steps = 1e-4, 20000
    trace = np.empty((steps, 3))
    for i in range(steps):
        direction = np.array([1.0, 0.0, 0.0]) if project else np.array([0.0, 1.0, 0.0])
        trace[i] = adm.step(dt, force, direction, 0.0).delta_p
    t = dt * np.arange(1, steps + 1)
    axes = [0] if project else [0, 1, 2]
    for axis in axes:
        exact = _closed_form_step(t, force[axis], m[axis], d[axis], k[axis])
        err = np.abs(trace[:, axis] - exact).max()
        assert err < 5e-3 * abs(force[axis] / k[axis]), (axis, err)
    if project:
        # Across d there is no spring: the deviation drifts at f / d instead of settling.
        for axis in (1, 2):
            assert trace[-1, axis] == pytest.approx(force[axis] / d[axis] * t[-1], rel=0.05)


@given(directions, st.floats(0.0, 0.5), st.booleans())
def test_zero_force_keeps_compliant_equal_to_desired(d, v_d, project):
    d = d / np.linalg.norm(d)
    adm = TranslationalAdmittance(TranslationalAdmittanceParams(project=project))
    for _ in range(50):
        out = adm.step(1e-3, np.zeros(3), d, v_d)
    np.testing.assert_array_equal(out.delta_p, np.zeros(3))
    np.testing.assert_array_equal(out.pdot_c, out.pdot_d)
    np.testing.assert_allclose(out.pdot_d, v_d * d)


def _run_fig1(project, k_env=2e4, offset=0.05, seconds=6.0, dt=1e-3):
    """Hand on a line along x, held by a stiff spring in y; attractor offset by ``offset``.

    The direction estimate is already correct (d = x), as in Fig. 1. The hand is assumed to
    track the compliant command exactly (ideal inner loop). Returns the final f_y and the
    stiffness used.
    """
    params = TranslationalAdmittanceParams(
        mass_kg=5.0, damping_n_s_m=150.0, stiffness_n_m=300.0, project=project
    )
    adm = TranslationalAdmittance(params)
    d = np.array([1.0, 0.0, 0.0])
    p_d = np.array([0.0, offset, 0.0])  # attractor across the constraint
    f = np.zeros(3)
    for _ in range(int(seconds / dt)):
        out = adm.step(dt, f, d, 0.02)
        p_d = p_d + dt * out.pdot_d
        p_c = p_d + out.delta_p
        f = np.array([0.0, -k_env * p_c[1], 0.0])
    return f[1], 300.0, k_env, offset


def test_fig1_persistent_perpendicular_force_without_projection():
    f_y, k, k_env, offset = _run_fig1(project=False)
    expected = -k * k_env / (k + k_env) * offset  # springs in series, ≈ −K · offset
    assert f_y == pytest.approx(expected, rel=0.02)
    assert abs(f_y) > 0.9 * k * offset


def test_fig1_perpendicular_force_decays_with_projection():
    f_y, _, _, _ = _run_fig1(project=True)
    assert abs(f_y) < 0.01


def test_rejects_bad_parameters_and_dt():
    with pytest.raises(ValueError, match="mass_kg"):
        TranslationalAdmittanceParams(mass_kg=-1.0)
    with pytest.raises(ValueError, match="damping_n_s_m"):
        TranslationalAdmittanceParams(
            damping_n_s_m=[[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        )
    with pytest.raises(ValueError, match="stiffness_n_m"):
        TranslationalAdmittanceParams(stiffness_n_m=[1.0, 2.0])
    with pytest.raises(ValueError, match="project"):
        TranslationalAdmittanceParams(project="yes")
    # Zero stiffness is allowed and keeps the damping it was given.
    p = TranslationalAdmittanceParams(stiffness_n_m=0.0, damping_n_s_m=80.0)
    assert p.damping_n_s_m[0, 0] == 80.0
    adm = TranslationalAdmittance(TranslationalAdmittanceParams())
    with pytest.raises(ValueError, match="dt"):
        adm.step(0.0, np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.01)
    with pytest.raises(ValueError, match="dt"):
        adm.step(10.0, np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.01)


@given(st.floats(1e-2, 1e3), st.floats(1e-3, 1e5))
def test_stable_dt_bound_is_the_jury_boundary(a, b):
    h = stable_dt_bound(a, b)
    assert h * h * b + 2 * h * a == pytest.approx(4.0, rel=1e-9)
    # Just inside the bound the scalar update matrix has spectral radius < 1.
    h *= 0.999
    A = np.array([[1 - h * h * b, h * (1 - h * a)], [-h * b, 1 - h * a]])
    assert np.abs(np.linalg.eigvals(A)).max() < 1.0


@given(vectors, directions, st.floats(0.0, 0.1))
def test_advance_on_floats_is_step(f, d, v_d):
    d = d / np.linalg.norm(d)
    params = TranslationalAdmittanceParams()
    array_form, float_form = TranslationalAdmittance(params), TranslationalAdmittance(params)
    for _ in range(3):
        out = array_form.step(1e-3, f, d, v_d)
        pdot_c, pdot_d = float_form.advance(1e-3, f.tolist(), d.tolist(), v_d)
        assert pdot_c == tuple(out.pdot_c.tolist())
        assert pdot_d == tuple(out.pdot_d.tolist())
        assert float_form.delta_p.tolist() == out.delta_p.tolist()
        assert float_form.delta_pdot.tolist() == out.delta_pdot.tolist()


def test_step_takes_lists_and_names_a_wrong_shape():
    from pliant.errors import ParameterError

    a = TranslationalAdmittance(TranslationalAdmittanceParams())
    b = TranslationalAdmittance(TranslationalAdmittanceParams())
    for _ in range(10):
        x = a.step(1e-3, np.array([1.0, 2.0, 0.0]), np.array([1.0, 0.0, 0.0]), 0.03)
        y = b.step(1e-3, [1, 2, 0], (1, 0, 0), 0.03)
        np.testing.assert_array_equal(x.pdot_c, y.pdot_c)
    with pytest.raises(ParameterError, match="f_world"):
        a.step(1e-3, np.zeros((3, 1)), np.array([1.0, 0.0, 0.0]), 0.03)
    with pytest.raises(ParameterError, match="direction"):
        a.step(1e-3, np.zeros(3), [1.0, 0.0], 0.03)
