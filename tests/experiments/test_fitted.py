"""Closed loop in simulation: the ``fitted`` method against ``gated`` (issue 13, item 2).

Once the articulation identifier is sure of the mechanism, ``fitted`` steers along the tangent
of the identified circle (or line) at the handle instead of the gated SMA, which lags a door's
tangent by about v_d T_MA / 2r: the force that lag leaves across the path goes, the latch and
the start are ``gated``'s.
"""

from pliant.experiments.trial import TrialSpec, run_trial
from pliant.sim.mechanisms import cupboard_door


def test_on_the_cupboard_door_the_model_s_tangent_removes_the_lag_and_its_force():
    """The paper's 20 N door at its fastest v_d (5 cm/s), d0 45° off, seed 1."""
    runs = {
        name: run_trial(TrialSpec(cupboard_door(), v_d_m_s=0.05, seed=1, method=name))
        for name in ("gated", "fitted")
    }
    assert all(run.outcome == "opened" for run in runs.values())
    fitted, gated = (runs[name].metrics for name in ("fitted", "gated"))
    assert fitted["final_direction_error_deg"] < 0.1 < 1.0 < gated["final_direction_error_deg"]
    assert fitted["persistent_f_perp_n"] < 0.5 * gated["persistent_f_perp_n"]  # 0.07 vs 0.37 N
    assert fitted["peak_f_perp_n"] == gated["peak_f_perp_n"]  # the break-away is gated's
