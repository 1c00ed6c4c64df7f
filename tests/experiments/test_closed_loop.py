"""Closed loop in simulation: the paper's method opens every preset (fixed seeds).

Each trial runs the whole chain of Fig. 2 at 1 kHz (sensor models → conditioning → estimator →
admittance → whole-body IK → joint PD → torques) and is judged on ground truth only.
"""

import math

import pytest

from pliant.experiments.trial import TrialSpec, run_trial
from pliant.sim.mechanisms import PRESETS, drawer
from pliant.sim.stance import Placement


@pytest.mark.parametrize(
    ("preset", "placement", "seed"),
    [
        ("drawer", Placement(0.03, -0.02, 0.1), 11),
        ("cupboard_door", Placement(-0.02, 0.03, -0.1), 12),
        ("microwave_door", Placement(0.02, 0.02, 0.05), 13),
    ],
)
def test_paper_method_opens_each_preset_with_small_perpendicular_force(preset, placement, seed):
    spec = TrialSpec(PRESETS[preset](), placement, v_d_m_s=0.05, window_s=0.5, seed=seed)
    result = run_trial(spec)
    assert result.outcome == "opened", result.reason
    assert result.opening >= spec.goal
    m = result.metrics
    # Before break-away the latch holds ~20 N; afterwards the path of least resistance.
    assert m["peak_force_n"] < 40.0
    assert m["persistent_f_perp_n"] < 1.0
    assert m["final_direction_error_deg"] < 10.0
    assert m["direction_convergence_s"] is not None
    # The IK never lets the reference cross a limit; the tracked joint may touch it (< 1 mrad).
    assert m["min_joint_margin_rad"] > -1e-3


def test_without_projection_the_perpendicular_force_persists():
    """Fig. 6 against Fig. 7: the same drawer trial with and without eq. (3)."""
    runs = {
        project: run_trial(
            TrialSpec(drawer(), v_d_m_s=0.05, window_s=0.5, seed=21, project=project)
        )
        for project in (False, True)
    }
    assert all(r.outcome == "opened" for r in runs.values())
    plain = runs[False].metrics["persistent_f_perp_n"]
    projected = runs[True].metrics["persistent_f_perp_n"]
    assert plain > 10.0  # of the order of the 20 N break-away force
    assert projected < 1.0
    # Both estimates converge: the persistent force is not an estimation error.
    assert runs[False].metrics["final_direction_error_deg"] < 10.0
    assert math.isfinite(runs[True].metrics["final_direction_error_deg"])


def test_a_strong_latch_far_off_d0_is_pushed_open_with_f_over_cos_theta():
    """38 N latch, d0 55° off: breaking it takes about 38 / cos 55° = 66 N along d0.

    The base must hold its pose under the arm's reaction and the supervisor must not call the
    loading of the latch a stall (with slipping base servos and no rise condition in the stall
    rule this trial stalled at 60 N).
    """
    spec = TrialSpec(
        drawer(breakaway_force_n=38.0),
        v_d_m_s=0.035,
        window_s=0.5,
        d0_error_rad=math.radians(55.0),
        seed=15,
    )
    result = run_trial(spec)
    assert result.outcome == "opened", result.reason
    assert 60.0 < result.metrics["peak_force_n"] < 75.0
    assert result.metrics["persistent_f_perp_n"] < 1.0
