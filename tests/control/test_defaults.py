"""Tests of pliant.control.defaults: the documented parameter set, its agreement with the docs
and with the presets it builds on."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pliant.control import defaults
from pliant.control.estimator import (
    GATED_MAX_TURN_RATE_RAD_S,
    GATED_MIN_DISPLACEMENT_M,
    GATED_MIN_SPEED_FRACTION,
    QUICK_COHERENCE_TIME_S,
    QUICK_MAX_ANGLE_RAD,
    QUICK_MAX_PUSH_N,
    QUICK_MIN_COHERENCE,
    QUICK_MIN_SPEED_FRACTION,
    QUICK_MIN_TIME_S,
    DirectionEstimatorParams,
)
from pliant.control.operator import MechanismOperator, OperatorParams
from pliant.control.probe import StallProbeParams
from pliant.control.strategies import FixedDirectionParams
from pliant.control.supervisor import SupervisorParams
from pliant.errors import ParameterError

CONTROLLER_MD = (Path(__file__).parents[2] / "docs" / "controller.md").read_text()


def doc_text() -> str:
    """docs/controller.md with line breaks and the inline-code backticks removed."""
    return re.sub(r"\s+", " ", CONTROLLER_MD.replace("`", ""))


def test_v_d_and_t_ma_defaults_lie_in_the_papers_ranges() -> None:
    low, high = defaults.PAPER_V_D_RANGE_M_S
    assert (low, high) == (0.01, 0.05)  # Sec. III-C
    assert low <= defaults.V_D_M_S <= high
    low, high = defaults.PAPER_T_MA_RANGE_S
    assert (low, high) == (0.3, 1.0)
    assert low <= defaults.T_MA_S <= high


@pytest.mark.parametrize(
    "phrase",
    [
        f"M = {defaults.MASS_KG:g} kg",
        f"D = {defaults.DAMPING_N_S_M:g} N·s/m",
        f"K = {defaults.STIFFNESS_N_M:g} N/m",
        f"M_rot = {defaults.INERTIA_KG_M2:g} kg·m²",
        f"D_rot = {defaults.ROTATIONAL_DAMPING_NM_S_RAD:g} N·m·s/rad",
        f"deadbands {defaults.FORCE_DEADBAND_N:g} N and {defaults.TORQUE_DEADBAND_NM:g} N·m",
        f"library's {defaults.CUTOFF_HZ:g} Hz low-pass",
        f"Our parameter set: {GATED_MIN_DISPLACEMENT_M * 1e3:g} mm",
        f"takes {GATED_MIN_SPEED_FRACTION:g} v_d",
        f"{GATED_MAX_TURN_RATE_RAD_S:g} rad/s in gated",
        f"c = |∫ ṡ dτ| / ∫ |ṡ| dτ ≥ {QUICK_MIN_COHERENCE:g}",
        f"τ_c = {QUICK_COHERENCE_TIME_S * 1e3:g} ms",
        f"|∫ ṗ_m dτ| / T_c ≥ {QUICK_MIN_SPEED_FRACTION:g} v_d (2–10 mm/s)",
        f"acos({QUICK_MIN_COHERENCE:g}) = {math.degrees(QUICK_MAX_ANGLE_RAD):.1f}° of the SMA",
        f"the last T_c = {QUICK_MIN_TIME_S:g} s",
        f"has reached {QUICK_MAX_PUSH_N:g} N (the stall probe's",
        f"v_d = {defaults.V_D_M_S} m/s within [{defaults.PAPER_V_D_RANGE_M_S[0]}, "
        f"{defaults.PAPER_V_D_RANGE_M_S[1]}] m/s",
        f"T_MA = {defaults.T_MA_S} s within [{defaults.PAPER_T_MA_RANGE_S[0]}, "
        f"{defaults.PAPER_T_MA_RANGE_S[1]}] s",
        f"force and moment limits ({defaults.SUPERVISOR.force_limit_n:g} N, "
        f"{defaults.SUPERVISOR.torque_limit_nm:g} N·m)",
        f"max_force_step_n = {defaults.SUPERVISOR.max_force_step_n:g} N",
        f"max_torque_step_nm = {defaults.SUPERVISOR.max_torque_step_nm:g} N·m",
        f"force_range_n ±{defaults.SUPERVISOR.force_range_n:g} N",
        f"torque_range_nm ±{defaults.SUPERVISOR.torque_range_nm:g} N·m",
        f"max_dt_s = {defaults.SUPERVISOR.max_dt_s * 1e3:g} ms",
        f"slower than {defaults.SUPERVISOR.stall_speed_m_s * 1e3:g} mm/s for "
        f"{defaults.SUPERVISOR.stall_time_s:g} s while the force exceeds "
        f"{defaults.SUPERVISOR.stall_force_n:g} N and rises by less than "
        f"{defaults.SUPERVISOR.stall_force_rise_n:g} N",
    ],
)
def test_docs_controller_md_states_each_default(phrase: str) -> None:
    assert phrase in doc_text()


def test_the_supervisor_defaults_are_the_librarys() -> None:
    library = SupervisorParams()
    for name in ("force_limit_n", "torque_limit_nm", "max_dt_s", "force_range_n"):
        assert getattr(defaults.SUPERVISOR, name) == getattr(library, name)


def test_operator_holds_the_documented_gains() -> None:
    params = defaults.operator(defaults.estimator([1.0, 0.0, 0.0]))
    assert isinstance(params, OperatorParams)
    assert params.v_d_m_s == defaults.V_D_M_S
    translation = params.translation
    np.testing.assert_array_equal(translation.mass_kg, defaults.MASS_KG * np.eye(3))
    np.testing.assert_array_equal(translation.damping_n_s_m, defaults.DAMPING_N_S_M * np.eye(3))
    np.testing.assert_array_equal(translation.stiffness_n_m, defaults.STIFFNESS_N_M * np.eye(3))
    assert translation.project
    assert not defaults.operator(
        FixedDirectionParams(0.5, [1, 0, 0]), project=False
    ).translation.project
    rotation = params.rotation
    np.testing.assert_array_equal(rotation.inertia_kg_m2, defaults.INERTIA_KG_M2 * np.eye(3))
    np.testing.assert_array_equal(
        rotation.damping_nm_s_rad, defaults.ROTATIONAL_DAMPING_NM_S_RAD * np.eye(3)
    )
    conditioning = params.conditioning
    assert conditioning.tool_mass_kg == 0.0
    assert conditioning.force_deadband_n == defaults.FORCE_DEADBAND_N
    assert conditioning.torque_deadband_nm == defaults.TORQUE_DEADBAND_NM
    assert conditioning.cutoff_hz == defaults.CUTOFF_HZ
    MechanismOperator(params)  # builds


def test_wrench_conditioning_takes_the_tool_and_keeps_the_deadbands() -> None:
    params = defaults.wrench_conditioning(0.8, [0.0, 0.0, 0.05], (0.0, 0.0, 0.12))
    assert params.tool_mass_kg == 0.8
    np.testing.assert_array_equal(params.tool_com_sensor_m, [0.0, 0.0, 0.05])
    np.testing.assert_array_equal(params.p_sensor_grasp_m, [0.0, 0.0, 0.12])
    assert params.force_deadband_n == defaults.FORCE_DEADBAND_N
    with pytest.raises(ParameterError, match="tool_mass_kg"):
        defaults.wrench_conditioning(-1.0)


def test_estimator_is_the_gated_preset_for_the_given_v_d() -> None:
    probe = defaults.estimator([0.0, -1.0, -1.0], v_d_m_s=0.02, window_s=0.8)
    assert isinstance(probe, StallProbeParams)
    assert (probe.start_force_n, probe.full_force_n) == (40.0, 70.0)
    assert (math.degrees(probe.cone_rad), probe.period_s) == pytest.approx((45.0, 2.0))
    estimator = probe.inner
    assert defaults.estimator([0.0, -1.0, -1.0], 0.02, 0.8, probe=False).window_s == 0.8
    assert estimator.window_s == 0.8
    assert estimator.min_speed_m_s == pytest.approx(GATED_MIN_SPEED_FRACTION * 0.02)
    assert estimator.min_displacement_m == GATED_MIN_DISPLACEMENT_M
    assert estimator.max_turn_rate_rad_s == GATED_MAX_TURN_RATE_RAD_S
    np.testing.assert_allclose(estimator.d0, [0.0, -1.0 / math.sqrt(2), -1.0 / math.sqrt(2)])
    same = DirectionEstimatorParams.gated(0.8, [0.0, -1.0, -1.0], 0.02)
    assert estimator.min_speed_m_s == same.min_speed_m_s
    assert defaults.estimator([1, 0, 0]).inner.window_s == defaults.T_MA_S
    with pytest.raises(ParameterError, match="v_d_m_s"):
        defaults.estimator([1, 0, 0], v_d_m_s=0.0)
    with pytest.raises(ParameterError, match="d0"):
        defaults.estimator([0, 0, 0])


def test_the_defaults_import_without_a_simulator():
    """Issue 12, friction 4: the documented numbers need neither MuJoCo nor pliant.sim."""
    code = (
        "import sys; sys.modules['mujoco'] = None; sys.modules['pinocchio'] = None; "
        "from pliant.control import defaults; "
        "assert not any(m.startswith(('mujoco', 'pliant.sim', 'pliant.experiments')) "
        "for m in sys.modules if sys.modules[m] is not None); "
        "print(defaults.MASS_KG)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert float(out.stdout) == defaults.MASS_KG


def test_quick_estimator_is_the_quick_preset_in_the_gated_probe() -> None:
    probe = defaults.quick_estimator([0.0, -1.0, -1.0], v_d_m_s=0.02, window_s=0.8)
    gated = defaults.estimator([0.0, -1.0, -1.0], v_d_m_s=0.02, window_s=0.8)
    assert isinstance(probe, StallProbeParams)
    assert (probe.start_force_n, probe.full_force_n, probe.cone_rad, probe.period_s) == (
        gated.start_force_n,
        gated.full_force_n,
        gated.cone_rad,
        gated.period_s,
    )
    estimator = probe.inner
    same = DirectionEstimatorParams.quick(0.8, [0.0, -1.0, -1.0], 0.02)
    assert estimator.min_coherence == same.min_coherence == QUICK_MIN_COHERENCE
    assert estimator.coherent_min_speed_m_s == pytest.approx(QUICK_MIN_SPEED_FRACTION * 0.02)
    assert estimator.coherent_max_push_n == QUICK_MAX_PUSH_N == probe.start_force_n
    assert estimator.min_displacement_m == GATED_MIN_DISPLACEMENT_M
    with pytest.raises(ParameterError, match="v_d_m_s"):
        defaults.quick_estimator([1, 0, 0], v_d_m_s=0.0)
