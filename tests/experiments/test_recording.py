"""Tests of pliant.experiments.recording: the convergence rule and the metrics of a series
(the recording of a whole trial is tested through run_trial in test_trial.py)."""

import numpy as np
import pytest

from pliant.experiments.recording import (
    CONVERGED_DEG,
    MOTION_START_M,
    SAMPLE_EVERY,
    SERIES_SHAPES,
    Recorder,
    first_lasting,
    trial_metrics,
)
from pliant.sim.mechanisms import drawer
from pliant.sim.world import World


@pytest.mark.parametrize(
    "ok, hold, first",
    [
        ([False, True, True, True], 2, 1),
        ([True, False, True, True, True], 3, 2),
        ([True, True, False, False], 2, 0),
        ([False, False, True], 5, 2),  # a run to the end counts, however short
        ([False, False, False], 1, None),
        ([True, False, True, False, True, True], 2, 4),
    ],
)
def test_first_lasting_is_the_start_of_the_first_run_long_enough(ok, hold, first):
    assert first_lasting(np.array(ok), hold) == first


def test_metrics_of_a_series_with_a_break_away_half_way():
    world = World(drawer())
    n = 400  # 4 s at 100 Hz: still for 2 s, then moving with the estimate converging
    t = np.arange(n) * SAMPLE_EVERY * world.control_dt_s
    moving = t >= 2.0
    error = np.where(moving, np.maximum(1.0, 40.0 - 40.0 * (t - 2.0)), 45.0)
    series = {name: np.zeros((n, *shape)) for name, shape in SERIES_SHAPES.items()}
    series["t_s"] = t
    series["arc_length_m"] = np.where(moving, 0.01 * (t - 2.0) + 2 * MOTION_START_M, 0.0)
    series["f_perp_n"] = np.where(moving, 0.5, 20.0)
    series["f_par_n"] = np.where(moving, -3.0, -20.0)
    series["direction_error_deg"] = error
    series["base"][:, 0] = np.linspace(0.0, -0.3, n)
    recorder = Recorder(world)
    recorder.peak_force_n = 28.0
    m = trial_metrics(series, recorder, world)
    assert m["peak_f_perp_n"] == 20.0 and m["peak_f_par_n"] == 20.0
    assert m["persistent_f_perp_n"] == pytest.approx(0.5)  # the last quarter of the motion
    assert m["rms_f_par_n"] == pytest.approx(3.0)
    assert m["motion_start_s"] == pytest.approx(2.0)
    converged = t[(t >= 2.0) & (error < CONVERGED_DEG)][0] - 2.0
    assert m["direction_convergence_s"] == pytest.approx(converged)
    assert m["final_direction_error_deg"] == 1.0
    assert m["base_travel_m"] == pytest.approx(0.3)
    assert m["peak_force_n"] == 28.0
