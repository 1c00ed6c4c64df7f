"""Closed loop in simulation: the paper's method opens every preset (fixed seeds).

Each trial runs the whole chain of Fig. 2 at 1 kHz (sensor models → conditioning → estimator →
admittance → whole-body IK → joint PD → torques) and is judged on ground truth only.
"""

import dataclasses
import math

import pytest

from pliant.experiments.figures import fig5_specs
from pliant.experiments.suites import draw_trial, suite_def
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
    # Beside the controller, the identifier: a slide is prismatic, a hinge revolute, from the
    # hand's path and force alone (judged against the world's joint).
    identified = result.identified
    assert identified["type"] == ("prismatic" if preset == "drawer" else "revolute")
    assert identified["type_correct"] and identified["type_confidence"] > 0.99
    assert identified["axis_error_deg"] < 1.0
    if preset != "drawer":
        assert abs(identified["radius_error_m"]) < 5e-3
        assert identified["centre_error_m"] < 5e-3
    assert identified["early"]["type_correct"]  # already at 5 cm or 20°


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


@pytest.mark.parametrize(
    "name",
    [
        "door_bottom-0012",
        "lid-0004",
        "flap-0014",
        "sliding_door-0015",
        "drawer_pushed-0016",
        "door_pushed-0008",
    ],
)
def test_a_trial_of_each_new_family_opens_with_small_perpendicular_force(name):
    """One `smoke` trial per family added for issue 10 (horizontal hinges, sliding, pushed),
    as the benchmark runs it: gated method, drawn placement, d0 error and controller inputs."""
    family, index = name.rsplit("-", 1)
    trial = draw_trial(suite_def("smoke").seed, int(index))
    assert trial.family == family
    result = run_trial(trial.spec)
    assert result.outcome == "opened", result.reason
    assert result.opening >= trial.spec.goal
    assert result.metrics["persistent_f_perp_n"] < 1.0


def test_a_door_pushed_into_a_cupboard_just_above_its_shelf_opens():
    """`standard`'s door_pushed-0539: the handle 9 cm above the carcass's bottom panel, pushed
    60° in. Held the way whose wrist hangs under the hand, the forearm met the panel's edge
    and the arm's obstacle damper held the hand at 0.81 rad until the time limit; the stance's
    path check now holds it the other way round."""
    trial = draw_trial(suite_def("standard").seed, 539)
    result = run_trial(trial.spec)
    assert result.outcome == "opened", result.reason
    assert result.metrics["persistent_f_perp_n"] < 1.0


@pytest.mark.parametrize("handle_z_m", [0.25, 1.45])
def test_drawers_at_the_ends_of_the_height_range_open(handle_z_m):
    """The preset drawer with its handle 0.25 m or 1.45 m above the floor: the torso lift
    brings the shoulder down to 0.65 m or up to 1.30 m. The robot stands 10 cm back from the
    nominal stance (nearer, in front of a low handle the hand starts at the chassis)."""
    mechanism = dataclasses.replace(drawer(), handle_position_m=(0.765, 0.0, handle_z_m))
    spec = TrialSpec(
        mechanism,
        Placement(forward_m=-0.1),
        v_d_m_s=0.04,
        window_s=0.5,
        d0_error_rad=math.radians(45.0),
        seed=3,
    )
    result = run_trial(spec)
    assert result.outcome == "opened", result.reason
    assert result.metrics["persistent_f_perp_n"] < 1.0


@pytest.mark.parametrize("spec", fig5_specs(), ids=lambda spec: f"T_MA={spec.window_s:g}s")
def test_the_fig5_trials_with_the_arm_alone_open(spec):
    """Fig. 5 is drawn from these (fixed base, the arm alone): they must open, without the
    elbow meeting the torso (the self-collision damper works with the arm alone too)."""
    result = run_trial(spec)
    assert result.outcome == "opened", result.reason
