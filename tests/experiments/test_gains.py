"""Tests of pliant.experiments.gains: the cases, the ripple, the summary and its plot, and in
closed loop the contact limit cycle below the measured onset (docs/controller.md §3)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from pliant import cli
from pliant.control import defaults
from pliant.experiments import gains, journal
from pliant.experiments.gains import GainCase
from pliant.experiments.trial import run_trial
from tests.cli.helpers import runner


def test_the_cases_span_both_studies_with_unique_journal_names() -> None:
    cases = gains.cases()
    translation = [c for c in cases if c.study == "translation"]
    rotation = [c for c in cases if c.study == "rotation"]
    assert len(translation) == len(gains.MECHANISMS) * 3 * len(gains.TRANSLATIONAL_DAMPINGS_N_S_M)
    assert len(rotation) == 3 * len(gains.ROTATIONAL_DAMPINGS_NM_S_RAD)
    names = [journal.check_name(c.name) for c in cases]
    assert len(set(names)) == len(names)
    # the defaults are among the cases, with the simulated grasp's stiffnesses
    assert GainCase("translation", "drawer", defaults.DAMPING_N_S_M, 1.0e4) in cases
    assert GainCase("rotation", "door", defaults.ROTATIONAL_DAMPING_NM_S_RAD, 30.0) in cases


def test_a_case_changes_one_damping_and_one_grasp_stiffness() -> None:
    spec = gains.case_spec(GainCase("translation", "drawer", 40.0, 2.0e3))
    np.testing.assert_array_equal(spec.translation.damping_n_s_m, 40.0 * np.eye(3))
    np.testing.assert_array_equal(spec.translation.mass_kg, defaults.MASS_KG * np.eye(3))
    np.testing.assert_array_equal(
        spec.translation.stiffness_n_m, defaults.STIFFNESS_N_M * np.eye(3)
    )
    assert spec.rotation is None and spec.grasp.stiffness_n_m == 2.0e3
    assert spec.mechanism.latch.breakaway_force_n == 0.0  # the drawer without its catch
    assert spec.v_d_m_s == gains.V_D_M_S and spec.d0_error_rad == pytest.approx(math.pi / 4)
    spec = gains.case_spec(GainCase("rotation", "door", 0.5, 100.0))
    np.testing.assert_array_equal(spec.rotation.damping_nm_s_rad, 0.5 * np.eye(3))
    assert spec.translation is None and spec.grasp.rot_stiffness_nm_rad == 100.0
    assert spec.grasp.stiffness_n_m == 1.0e4  # the translational grasp as simulated


def test_ripple_is_zero_for_a_ramp_and_the_rms_of_a_fast_oscillation() -> None:
    t = np.arange(0.0, 5.0, 0.01)
    assert gains.ripple(2.0 + 3.0 * t, 10) == pytest.approx(0.0, abs=1e-12)
    wave = 4.0 * np.sin(2 * math.pi * (200.0 / 11.0) * t)  # 2 periods per 11-sample window
    assert gains.ripple(1.0 + wave, 10) == pytest.approx(4.0 / math.sqrt(2.0), rel=1e-2)
    assert gains.ripple(1.0 + wave, 11) == gains.ripple(1.0 + wave, 10)  # 10 is widened to 11
    assert gains.ripple(wave[:32], 10) is None


def _series(moment: np.ndarray, force: np.ndarray) -> dict[str, np.ndarray]:
    n = len(moment)
    return {
        "t_s": np.arange(n) * 0.01,
        "arc_length_m": np.r_[np.zeros(10), np.linspace(0.01, 0.3, n - 10)],
        "f_norm_n": force,
        "m_norm_nm": moment,
    }


def test_case_numbers_measure_from_break_away() -> None:
    moment = np.r_[np.full(10, 5.0), np.full(90, 0.2)]  # the peak before break-away counts
    numbers = gains.case_numbers(_series(moment, np.full(100, 3.0)))
    assert numbers["peak_moment_nm"] == 5.0
    assert numbers["persistent_moment_nm"] == pytest.approx(0.2)
    assert numbers["force_ripple_n"] == pytest.approx(0.0, abs=1e-12)
    assert numbers["moment_ripple_nm"] == pytest.approx(0.0, abs=1e-12)


def _journal(out: Path, case: GainCase, outcome: str, value: float) -> None:
    spec = gains.case_spec(case)
    record = {
        "case": case._asdict(),
        "spec": spec.describe(),
        "result": {
            "outcome": outcome,
            "metrics": {
                "peak_f_perp_n": value,
                "persistent_f_perp_n": value / 10,
                "direction_convergence_s": 0.3,
            },
        },
        "series": journal.series_file(out, case.name).name,
    }
    journal.write_json(journal.record_file(out, case.name), record)
    n = 200
    np.savez(
        journal.series_file(out, case.name),
        **_series(np.full(n, value / 100), value + np.sin(np.arange(n))),
    )


def test_the_summary_table_and_figure_come_from_the_journal(tmp_path: Path) -> None:
    cases = [
        GainCase("translation", "drawer", 10.0, 1.0e4),
        GainCase("translation", "drawer", 150.0, 1.0e4),
        GainCase("rotation", "door", 2.0, 30.0),
    ]
    _journal(tmp_path, cases[0], "force_limit", 50.0)
    _journal(tmp_path, cases[1], "opened", 7.0)
    _journal(tmp_path, cases[2], "opened", 20.0)
    summary = gains.summarize(tmp_path)
    rows = summary["cases"]
    keys = ("study", "device", "damping", "grasp_stiffness")
    assert [GainCase(*(r[k] for k in keys)) for r in rows] == cases  # in order, journaled only
    assert rows[0]["outcome"] == "force_limit" and rows[1]["peak_f_perp_n"] == 7.0
    assert rows[2]["persistent_moment_nm"] == pytest.approx(0.2)
    assert rows[1]["force_ripple_n"] > 0.5  # the sine rides on the force
    assert json.loads(json.dumps(journal.json_ready(summary))) == journal.json_ready(summary)
    table = gains.markdown(summary)
    assert "| drawer | 10000 | 10 | force_limit | 50.00 |" in table
    assert "| door | 30 | 2 | opened | 0.20 |" in table
    assert len(gains.figure(summary).axes) == 4


def test_the_predicted_trends_are_linear_in_the_damping() -> None:
    d = np.array([10.0, 100.0])
    peak = gains.predicted_peak_f_perp_n(d)
    assert peak[1] == pytest.approx(10 * peak[0])
    assert peak[1] == pytest.approx(100.0 * 0.05 * math.sqrt(2.0))  # √2 D v_d at 45°
    lag = 0.05 * 0.5 / (2 * 0.4)
    assert gains.predicted_persistent_f_perp_n(d, 0.4)[1] == pytest.approx(
        100.0 * 0.05 * math.sin(lag) / math.cos(lag) ** 2
    )
    assert gains.predicted_moment_nm(np.array([2.0]), 0.4)[0] == pytest.approx(0.25)


def test_the_command_runs_resumes_and_prints_the_table(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    chosen = [
        GainCase("translation", "drawer", 150.0, 1.0e4),
        GainCase("rotation", "door", 2.0, 30.0),
    ]
    spec_of = gains.case_spec
    monkeypatch.setattr(gains, "cases", lambda: chosen)
    monkeypatch.setattr(
        gains, "case_spec", lambda case: dataclasses.replace(spec_of(case), time_limit_s=0.2)
    )
    out = tmp_path / "gains"
    args = ["gains", "--out", str(out), "--workers", "1"]
    result = runner.invoke(cli.app, args)
    assert result.exit_code == 0, result.output
    assert "| drawer | 10000 | 150 | timeout |" in result.stdout
    assert (out / gains.FIGURE_PNG).stat().st_size > 0
    summary = json.loads((out / gains.SUMMARY_JSON).read_text())
    assert [row["outcome"] for row in summary["cases"]] == ["timeout", "timeout"]
    again = runner.invoke(cli.app, [*args, "--json"])  # resumed: nothing runs again
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout) == summary


def test_below_the_measured_onset_the_contact_rings() -> None:
    """The stiff grasp (10⁴ N/m) and D = 10 N·s/m: the hand and the grasp oscillate (the
    force ripples and a force across the path stays); at the default D they do not."""
    numbers = {}
    for damping in (10.0, defaults.DAMPING_N_S_M):
        result = run_trial(gains.case_spec(GainCase("translation", "drawer", damping, 1.0e4)))
        numbers[damping] = (
            gains.case_numbers(result.series)["force_ripple_n"],
            result.metrics["persistent_f_perp_n"],
        )
    (ripple_low, persistent_low), (ripple_default, persistent_default) = numbers.values()
    assert ripple_low > 10 * ripple_default
    assert persistent_low > 5.0 > 1.0 > persistent_default
