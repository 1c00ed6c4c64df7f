"""Tests of pliant.control.wrench: gravity/bias compensation, moment shift, low-pass, deadbands."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.control.wrench import WrenchConditioner, WrenchConditioningParams
from pliant.errors import ParameterError

G = np.array([0.0, 0.0, -9.81])  # (3,) [m/s²]


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def quat_to_rot(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def synth_reading(
    params: WrenchConditioningParams,
    R: np.ndarray,
    wrench_world: np.ndarray,
    bias: np.ndarray | None = None,
) -> np.ndarray:
    """Raw reading for a contact wrench (world frame, moment about the grasp point) at pose R."""
    weight_s = R.T @ (params.tool_mass_kg * params.gravity_world_m_s2)  # (3,)
    f_s = R.T @ wrench_world[:3]  # (3,)
    m_s = R.T @ wrench_world[3:]  # (3,)
    reading = np.concatenate(
        [
            weight_s + f_s,
            np.cross(params.tool_com_sensor_m, weight_s)
            + np.cross(params.p_sensor_grasp_m, f_s)
            + m_s,
        ]
    )
    return reading if bias is None else reading + bias


finite = st.floats(-100.0, 100.0, allow_nan=False)
vec3 = st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3).map(np.array)
wrench6 = st.lists(finite, min_size=6, max_size=6).map(np.array)
rotations = (
    st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)
    .map(np.array)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(quat_to_rot)
)


# --- hand-worked cases -------------------------------------------------------------------------


def test_identity_rotation_passes_reading_through() -> None:
    cond = WrenchConditioner(WrenchConditioningParams())
    reading = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    np.testing.assert_allclose(cond.step(1e-3, reading, np.eye(3)), reading)


def test_rotation_90_deg_about_z() -> None:
    cond = WrenchConditioner(WrenchConditioningParams())
    # Sensor x is world y, sensor y is world -x.
    out = cond.step(1e-3, np.array([1.0, 2.0, 3.0, 0.4, 0.0, 0.5]), rot_z(math.pi / 2))
    np.testing.assert_allclose(out, [-2.0, 1.0, 3.0, 0.0, 0.4, 0.5], atol=1e-15)


def test_tool_weight_with_com_offset_hand_worked() -> None:
    params = WrenchConditioningParams(tool_mass_kg=1.5, tool_com_sensor_m=(0.02, -0.01, 0.06))
    cond = WrenchConditioner(params)
    # Identity pose: weight (0, 0, -14.715) N at c gives c × w = (0.14715, 0.2943, 0) N·m.
    reading = np.array([0.0, 0.0, -14.715, 0.14715, 0.2943, 0.0])
    np.testing.assert_allclose(cond.step(1e-3, reading, np.eye(3)), np.zeros(6), atol=1e-12)
    np.testing.assert_allclose(cond.predicted_tool_wrench(np.eye(3)), reading, atol=1e-12)


@pytest.mark.parametrize(
    "R",
    [np.eye(3), rot_z(0.7), rot_x(math.pi / 2), rot_x(math.pi), rot_x(2.0) @ rot_z(-1.1)],
)
def test_tool_weight_compensated_at_several_orientations(R: np.ndarray) -> None:
    params = WrenchConditioningParams(
        tool_mass_kg=1.5, tool_com_sensor_m=(0.02, -0.01, 0.06), p_sensor_grasp_m=(0, 0, 0.12)
    )
    cond = WrenchConditioner(params)
    out = cond.step(1e-3, synth_reading(params, R, np.zeros(6)), R)
    np.testing.assert_allclose(out, np.zeros(6), atol=1e-12)


def test_force_at_grasp_point_shows_moment_at_sensor_and_none_after_shift() -> None:
    p = np.array([0.0, 0.0, 0.1])  # grasp 10 cm along sensor z
    f = np.array([10.0, 0.0, 0.0])  # pure force at the grasp point
    reading = np.concatenate([f, np.cross(p, f)])
    np.testing.assert_allclose(reading[3:], [0.0, 1.0, 0.0])  # r × f at the sensor
    unshifted = WrenchConditioner(WrenchConditioningParams())
    shifted = WrenchConditioner(WrenchConditioningParams(p_sensor_grasp_m=p))
    np.testing.assert_allclose(unshifted.step(1e-3, reading, np.eye(3)), reading)
    np.testing.assert_allclose(
        shifted.step(1e-3, reading, np.eye(3)), [10, 0, 0, 0, 0, 0], atol=1e-15
    )


def test_tare_then_zero_at_another_orientation() -> None:
    params = WrenchConditioningParams(tool_mass_kg=0.8, tool_com_sensor_m=(0.0, 0.03, 0.05))
    bias = np.array([1.0, -2.0, 0.5, 0.1, 0.05, -0.2])
    R1, R2 = rot_x(0.4), rot_z(2.0) @ rot_x(-1.3)
    cond = WrenchConditioner(params)
    cond.tare(synth_reading(params, R1, np.zeros(6), bias), R1)
    np.testing.assert_allclose(cond.bias, bias, atol=1e-12)
    out = cond.step(1e-3, synth_reading(params, R2, np.zeros(6), bias), R2)
    np.testing.assert_allclose(out, np.zeros(6), atol=1e-12)


def test_tare_resets_filter_and_reset_keeps_bias() -> None:
    cond = WrenchConditioner(WrenchConditioningParams(cutoff_hz=2.0))
    cond.step(1e-3, np.ones(6), np.eye(3))
    assert cond.filter_state is not None
    bias = np.array([0.5, 0, 0, 0, 0, 0])
    cond.tare(bias, np.eye(3))
    assert cond.filter_state is None
    # First step after tare initialises the filter to its input: no transient.
    np.testing.assert_allclose(cond.step(1e-3, bias + 3.0, np.eye(3)), np.full(6, 3.0), atol=1e-15)
    cond.reset()
    assert cond.filter_state is None
    np.testing.assert_allclose(cond.bias, bias)
    np.testing.assert_allclose(cond.step(1e-3, bias - 1.0, np.eye(3)), -np.ones(6), atol=1e-15)


# --- low-pass ----------------------------------------------------------------------------------


def test_low_pass_step_response_reaches_one_minus_exp_minus_one_at_time_constant() -> None:
    fc = 5.0
    tau = 1.0 / (2.0 * math.pi * fc)  # [s]
    dt = 1e-4
    cond = WrenchConditioner(WrenchConditioningParams(cutoff_hz=fc))
    cond.step(dt, np.zeros(6), np.eye(3))
    steps = round(tau / dt)
    for _ in range(steps):
        out = cond.step(dt, np.ones(6), np.eye(3))
    np.testing.assert_allclose(out, 1.0 - math.exp(-1.0), atol=2e-3)
    np.testing.assert_allclose(out, 1.0 - math.exp(-steps * dt / tau), rtol=1e-12)


def test_low_pass_is_exact_for_any_dt_split() -> None:
    fc = 3.0
    tau = 1.0 / (2.0 * math.pi * fc)
    one, two = (WrenchConditioner(WrenchConditioningParams(cutoff_hz=fc)) for _ in range(2))
    for cond in (one, two):
        cond.step(1e-3, np.zeros(6), np.eye(3))
    out_one = one.step(tau, np.ones(6), np.eye(3))
    two.step(tau / 4, np.ones(6), np.eye(3))
    out_two = two.step(3 * tau / 4, np.ones(6), np.eye(3))
    np.testing.assert_allclose(out_one, 1.0 - math.exp(-1.0), rtol=1e-12)
    np.testing.assert_allclose(out_two, out_one, rtol=1e-12)


def test_the_default_is_a_100_hz_low_pass_and_none_turns_it_off() -> None:
    """Issue 14: the wrench had no low-pass by default. 100 Hz: a sample that passes the
    supervisor's checks counts 47 % at 1 kHz; lower would cost the admittance its margin on a
    stiff contact (tests/control/test_operator.py)."""
    assert WrenchConditioningParams().cutoff_hz == 100.0
    cond = WrenchConditioner(WrenchConditioningParams())
    cond.step(1e-3, np.zeros(6), np.eye(3))
    alpha = 1.0 - math.exp(-2.0 * math.pi * 100.0 * 1e-3)
    np.testing.assert_allclose(cond.step(1e-3, np.ones(6), np.eye(3)), alpha, rtol=1e-12)
    assert alpha == pytest.approx(0.47, abs=0.005)
    unfiltered = WrenchConditioner(WrenchConditioningParams(cutoff_hz=None))
    unfiltered.step(1e-3, np.zeros(6), np.eye(3))
    np.testing.assert_allclose(unfiltered.step(1e-3, np.ones(6), np.eye(3)), np.ones(6))
    assert unfiltered.filter_state is None


# --- deadbands ---------------------------------------------------------------------------------


def test_deadband_hand_worked() -> None:
    cond = WrenchConditioner(
        WrenchConditioningParams(cutoff_hz=None, force_deadband_n=1.0, torque_deadband_nm=0.1)
    )
    out = cond.step(1e-3, np.array([1.8, 2.4, 0.0, 0.0, 0.0, 0.05]), np.eye(3))
    # |f| = 3 → 2 along (0.6, 0.8, 0); |m| = 0.05 < 0.1 → 0.
    np.testing.assert_allclose(out, [1.2, 1.6, 0.0, 0.0, 0.0, 0.0], atol=1e-15)
    out = cond.step(1e-3, np.array([0.0, 0.0, -0.999, 0.0, 0.3, 0.0]), np.eye(3))
    np.testing.assert_allclose(out, [0.0, 0.0, 0.0, 0.0, 0.2, 0.0], atol=1e-15)


def test_deadband_is_continuous_at_threshold() -> None:
    cond = WrenchConditioner(WrenchConditioningParams(cutoff_hz=None, force_deadband_n=2.0))
    u = np.array([2.0, -1.0, 2.0]) / 3.0
    for eps in (1e-3, 1e-6, 1e-9):
        for sign in (1.0, -1.0):
            f = (2.0 + sign * eps) * u
            out = cond.step(1e-3, np.concatenate([f, np.zeros(3)]), np.eye(3))
            assert np.linalg.norm(out[:3]) <= eps * (1 + 1e-6)


@given(wrench=wrench6, df=st.floats(0.0, 50.0), dm=st.floats(0.0, 50.0))
def test_deadband_keeps_direction_and_shrinks_norm(
    wrench: np.ndarray, df: float, dm: float
) -> None:
    cond = WrenchConditioner(WrenchConditioningParams(force_deadband_n=df, torque_deadband_nm=dm))
    out = cond.step(1e-3, wrench, np.eye(3))
    for part, delta in ((slice(0, 3), df), (slice(3, 6), dm)):
        x, y = wrench[part], out[part]
        norm = float(np.linalg.norm(x))
        assert math.isclose(np.linalg.norm(y), max(0.0, norm - delta), abs_tol=1e-9)
        if norm > delta:
            np.testing.assert_allclose(y, x * (norm - delta) / norm, atol=1e-9)


# --- properties --------------------------------------------------------------------------------


@settings(max_examples=200)
@given(
    mass=st.floats(0.0, 5.0),
    com=vec3,
    grasp=vec3,
    bias=wrench6,
    contact=wrench6,
    R0=rotations,
    R=rotations,
)
def test_recovers_contact_wrench_after_tare(
    mass: float,
    com: np.ndarray,
    grasp: np.ndarray,
    bias: np.ndarray,
    contact: np.ndarray,
    R0: np.ndarray,
    R: np.ndarray,
) -> None:
    params = WrenchConditioningParams(
        tool_mass_kg=mass, tool_com_sensor_m=com, p_sensor_grasp_m=grasp
    )
    cond = WrenchConditioner(params)
    cond.tare(synth_reading(params, R0, np.zeros(6), bias), R0)
    out = cond.step(1e-3, synth_reading(params, R, contact, bias), R)
    np.testing.assert_allclose(out, contact, atol=1e-9)


@settings(max_examples=200)
@given(
    mass=st.floats(0.0, 5.0),
    com=vec3,
    grasp=vec3,
    reading=wrench6,
    R=rotations,
    Q=rotations,
    df=st.floats(0.0, 5.0),
    dm=st.floats(0.0, 1.0),
)
def test_equivariant_under_rotation_of_the_world(
    mass: float,
    com: np.ndarray,
    grasp: np.ndarray,
    reading: np.ndarray,
    R: np.ndarray,
    Q: np.ndarray,
    df: float,
    dm: float,
) -> None:
    """Rotating the world (sensor pose and gravity) by Q rotates the output by Q."""

    def make(gravity: np.ndarray) -> WrenchConditioner:
        return WrenchConditioner(
            WrenchConditioningParams(
                tool_mass_kg=mass,
                tool_com_sensor_m=com,
                p_sensor_grasp_m=grasp,
                gravity_world_m_s2=gravity,
                cutoff_hz=10.0,
                force_deadband_n=df,
                torque_deadband_nm=dm,
            )
        )

    a, b = make(G), make(Q @ G)
    second = reading[::-1].copy()
    out_a = [a.step(1e-3, w, R) for w in (reading, second)]
    out_b = [b.step(1e-3, w, Q @ R) for w in (reading, second)]
    for wa, wb in zip(out_a, out_b, strict=True):
        np.testing.assert_allclose(wb[:3], Q @ wa[:3], atol=1e-9)
        np.testing.assert_allclose(wb[3:], Q @ wa[3:], atol=1e-9)


def test_output_is_a_fresh_array() -> None:
    cond = WrenchConditioner(WrenchConditioningParams(cutoff_hz=1.0))
    first = cond.step(1e-3, np.ones(6), np.eye(3))
    first[:] = 100.0
    np.testing.assert_allclose(cond.filter_state, np.ones(6))
    second = cond.step(1e-3, np.ones(6), np.eye(3))
    np.testing.assert_allclose(second, np.ones(6))


# --- bad parameters and inputs -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("tool_mass_kg", -0.1),
        ("tool_mass_kg", math.nan),
        ("tool_com_sensor_m", (0.0, 1.0)),
        ("tool_com_sensor_m", (0.0, math.inf, 0.0)),
        ("p_sensor_grasp_m", (math.nan, 0.0, 0.0)),
        ("p_sensor_grasp_m", np.zeros((3, 3))),
        ("gravity_world_m_s2", (0.0, -9.81)),
        ("cutoff_hz", 0.0),
        ("cutoff_hz", -5.0),
        ("cutoff_hz", math.inf),
        ("force_deadband_n", -1e-3),
        ("torque_deadband_nm", -1.0),
        ("torque_deadband_nm", "a lot"),
    ],
)
def test_bad_params_name_the_parameter(name: str, value: object) -> None:
    with pytest.raises(ValueError, match=name):
        WrenchConditioningParams(**{name: value})


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.nan, math.inf])
def test_bad_dt_raises(dt: float) -> None:
    cond = WrenchConditioner(WrenchConditioningParams())
    with pytest.raises(ParameterError, match="dt"):
        cond.step(dt, np.zeros(6), np.eye(3))


def test_tare_checks_its_inputs() -> None:
    cond = WrenchConditioner(WrenchConditioningParams())
    with pytest.raises(ParameterError, match="wrench_sensor"):
        cond.tare(np.zeros(5), np.eye(3))
    with pytest.raises(ParameterError, match="R_world_sensor"):
        cond.tare(np.zeros(6), np.diag([1.0, 1.0, -1.0]))


def test_params_are_frozen_and_read_only() -> None:
    params = WrenchConditioningParams(tool_com_sensor_m=(0.0, 0.0, 0.1))
    with pytest.raises(AttributeError):
        params.tool_mass_kg = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        params.tool_com_sensor_m[0] = 1.0


@settings(max_examples=30, deadline=None)
@given(
    reading=st.lists(st.floats(-300.0, 300.0), min_size=6, max_size=6),
    angle=st.floats(-math.pi, math.pi),
)
def test_lists_are_taken_as_arrays(reading, angle):
    """Issue 12, item 3: a list reading and a nested-list rotation give the array's result."""
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    params = WrenchConditioningParams(tool_mass_kg=0.5, force_deadband_n=0.5)
    a, b = WrenchConditioner(params), WrenchConditioner(params)
    for _ in range(3):
        expected = a.step(1e-3, np.array(reading), R)
        np.testing.assert_array_equal(b.step(1e-3, list(reading), R.tolist()), expected)


@pytest.mark.parametrize(
    ("wrench", "R", "name"),
    [
        (np.zeros(5), np.eye(3), "wrench_sensor"),
        (np.zeros((6, 1)), np.eye(3), "wrench_sensor"),
        ("reading", np.eye(3), "wrench_sensor"),
        (np.zeros(6), np.eye(3).ravel(), "R_world_sensor"),
        (np.zeros(6), None, "R_world_sensor"),
    ],
)
def test_wrong_shapes_name_the_argument(wrench, R, name):
    with pytest.raises(ParameterError, match=name):
        WrenchConditioner(WrenchConditioningParams()).step(1e-3, wrench, R)
