"""Closed loop in simulation: the ``quick`` estimator against ``gated`` (issue 13, item 1).

``quick`` trusts an SMA window of coherent motion that does work on the mechanism, where
``gated`` waits for 10 mm of hand travel: less force across the path on a mechanism that moves
freely, and a latch that holds is still not mistaken for motion.
"""

import numpy as np

from pliant.experiments.trial import TrialSpec, run_trial
from pliant.sim.mechanisms import cupboard_door, drawer


def test_on_an_unlatched_drawer_quick_pushes_less_across_the_path_than_gated():
    """d0 45° off (the paper's protocol), no latch: while ``gated`` holds d0 for 10 mm the
    force across the path builds towards √2·D·v_d; ``quick`` turns onto the path sooner."""
    runs = {
        name: run_trial(
            TrialSpec(
                drawer(breakaway_force_n=0.0), v_d_m_s=0.03, window_s=0.5, seed=1, method=name
            )
        )
        for name in ("gated", "quick")
    }
    assert all(run.outcome == "opened" for run in runs.values())
    quick, gated = (runs[name].metrics for name in ("quick", "gated"))
    assert quick["peak_f_perp_n"] < gated["peak_f_perp_n"] - 1.0  # 3.7 N against 5.3 N
    assert quick["direction_convergence_s"] < gated["direction_convergence_s"]
    assert quick["persistent_f_perp_n"] < 0.5


def test_a_latched_cupboard_door_still_opens_with_quick():
    """20 N break-away, d0 45° off: the hand's give while the latch holds is too slow for the
    rule (a tenth of v_d at most); once the door moves the rule takes its direction before
    the 10 mm of ``gated``, and eq. (3) leaves no force across the path."""
    spec = TrialSpec(
        cupboard_door(breakaway_force_n=20.0), v_d_m_s=0.03, window_s=0.5, seed=3, method="quick"
    )
    result = run_trial(spec)
    assert result.outcome == "opened", result.reason
    m = result.metrics
    assert m["persistent_f_perp_n"] < 1.0
    assert m["peak_force_n"] < 40.0  # the latch's 20 N at 45°: no probe, no wrong turn
    series = result.series
    moved = np.flatnonzero(series["arc_length_m"] >= 0.006)[0]
    assert series["direction_error_deg"][moved] < 10.0  # gated: still d0, 45° off
