"""Tests of the fault-injection suite: a subset of its faults in closed loop (fixed seed), the
definitions and the table. The whole suite is ``pliant faults`` (docs/faults.md)."""

import math

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.experiments.faults import (
    FAULTS,
    KINDS,
    SMOKE,
    TRIGGERS,
    Fault,
    FaultResult,
    WorldEvent,
    fault_spec,
    fault_table,
    run_fault,
)
from pliant.sim.world import World

VERDICTS = {
    "invalid_input",
    "stale_input",
    "invalid_output",
    "force_limit",
    "torque_limit",
    "stalled",
    "opened",
    "grasp_lost",
    "timeout",
}  # what a fault may be documented to end in (never collision or unstable)


@pytest.fixture(scope="module")
def smoke() -> dict[str, FaultResult]:
    spec = fault_spec()
    return {name: run_fault(FAULTS[name], spec) for name in SMOKE}


@pytest.mark.parametrize("name", SMOKE)
def test_each_smoke_fault_ends_as_documented_and_safe(smoke, name):
    r = smoke[name]
    assert r.verdict == r.expected, r.reason  # one verdict each, these
    assert r.struck_s is not None and r.struck_s > 1.0, "struck in the middle of the opening"
    assert r.non_finite_commands == 0
    assert r.grasp_kept
    assert r.peak_force_n <= 1.02 * r.force_limit_n, r.peak_force_n
    assert r.passed


def test_one_absurd_sample_no_longer_lurches_the_robot(smoke):
    """Issue 14, defect 1, in the simulated world: one sample of 1e5 N while the drawer moves.
    Before, the controller yielded to it: the base moved 0.22–0.25 m, the true grasp force
    reached 98–100 N and the grasp was lost 0.75 s later. Now the reading is refused and the
    robot holds: the hand moves by its tracking lag (mm), the force stays at the drawer's."""
    r = smoke["spike 1e5 N"]
    assert r.stop_after_ms == 0.0
    assert "outside the sensor's range" in r.reason
    assert r.moved_after_mm < 10.0
    assert r.peak_after_n < 10.0  # the free drawer's friction, not the spike
    assert 0.3 <= r.opening < 0.35  # held where it was struck


def test_a_100_ms_hiccup_is_a_safe_stop_not_an_exception(smoke):
    """Issue 14, defect 3, in the simulated world: dt = 0.1 s raised from the admittance
    after the filter and the estimator had advanced."""
    r = smoke["hiccup 100 ms"]
    assert r.reason == "dt must be in (0, 10 ms], got 100 ms"
    assert r.moved_after_mm < 10.0


def test_a_jammed_mechanism_ends_at_the_force_limit_and_holds_compliant(smoke):
    r = smoke["locks half-way"]
    assert 0.49 < r.opening < 0.51
    assert r.peak_after_n > 0.98 * r.force_limit_n  # the limit, not a stall, ended it
    assert r.moved_after_mm < 5.0


def test_every_fault_is_documented_with_a_verdict_a_run_can_give():
    assert set(SMOKE) <= set(FAULTS)
    for name, fault in FAULTS.items():
        assert fault.name == name
        assert set(fault.expected.split(" or ")) <= VERDICTS, fault
        assert fault.kind in KINDS and fault.trigger in TRIGGERS
    assert {fault.kind for fault in FAULTS.values()} == set(KINDS)
    assert {fault.trigger for fault in FAULTS.values()} == set(TRIGGERS)


def test_a_fault_refuses_an_unknown_kind_trigger_or_action():
    with pytest.raises(ParameterError, match=r"^kind must be one of sensor, loop, world"):
        Fault("x", "x", "software", "start", "opened")
    with pytest.raises(ParameterError, match=r"^trigger must be one of start, loaded"):
        Fault("x", "x", "world", "later", "opened")
    with pytest.raises(ParameterError, match=r"^preset must be one of drawer"):
        fault_spec("oven")
    with pytest.raises(ParameterError, match=r"^action must be one of lock, release, weaken"):
        WorldEvent("x", "x", "world", "start", "opened", action="explode")


def test_the_table_has_a_row_per_fault_with_its_numbers():
    result = FaultResult(
        name="spike 1e5 N",
        kind="sensor",
        trigger="moving",
        expected="invalid_input",
        verdict="invalid_input",
        reason="F/T force reading 1e+05 N...",
        passed=True,
        struck_s=4.2,
        stop_after_ms=0.0,
        peak_force_n=28.04,
        peak_after_n=2.31,
        force_limit_n=80.0,
        grasp_kept=True,
        non_finite_commands=0,
        moved_after_mm=4.34,
        opening=0.312,
        sim_s=6.2,
        wall_s=1.3,
    )
    failed = result._replace(name="x", verdict="running", passed=False, stop_after_ms=None)
    lines = fault_table([result, failed]).splitlines()
    assert len(lines) == 4 and lines[0].startswith("| fault | kind | strikes | expected |")
    assert lines[2] == (
        "| spike 1e5 N | sensor | moving | invalid_input | invalid_input | 0 | 28.0 / 2.3 | yes "
        "| 4.3 | 0 | 31 % | yes |"
    )
    assert lines[3].endswith("| **no** |") and "| – |" in lines[3]
    assert all(line.count("|") == lines[0].count("|") for line in lines)


def test_a_wrench_offset_adds_for_its_samples_only():
    fault = FAULTS["spike 1e5 N"]
    m = World(fault_spec().mechanism).measure()
    before = m
    first, age = fault.reading(0, m, before, 1e-3)
    assert first.wrench_sensor[0] == m.wrench_sensor[0] + 1e5 and age == 0.0
    assert fault.reading(1, m, before, 1e-3)[0] is m
    held = FAULTS["dropout 50 ms"].reading(9, m, before._replace(wrench_sensor=np.ones(6)), 1e-3)
    np.testing.assert_array_equal(held[0].wrench_sensor, np.ones(6))
    assert held[1] == pytest.approx(0.010)
    assert math.isnan(FAULTS["NaN burst"].reading(4, m, before, 1e-3)[0].wrench_sensor[3])
