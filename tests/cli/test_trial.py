"""Tests of pliant.cli.trial: pliant run, its options, exit codes, progress, video, JSON."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from rich.console import Console

from pliant import cli
from pliant.cli import common as cli_common
from pliant.cli import trial as cli_trial
from pliant.control import defaults
from pliant.experiments import journal
from pliant.experiments.trial import TrialResult, TrialSpec
from pliant.sim.grasp import GraspParams
from pliant.sim.mechanisms import load_mechanism, microwave_door
from pliant.sim.stance import CONSTRAINTS, PlacementError
from pliant.sim.world import World
from tests.cli.helpers import main_exit, one_line_error, opened_result, runner


def test_out_of_range_v_d_exits_2_naming_the_flag(capsys, monkeypatch) -> None:
    code, line = main_exit(["run", "drawer", "--v-d", "0.5"], capsys, monkeypatch)
    assert code == 2
    assert "'--v-d'" in line and "0.2" in line


def test_run_writes_result_and_series(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["run", "drawer", "--time-limit", "0.3", "--v-d", "0.04", "--out", str(out)]
    result = runner.invoke(cli.app, args)
    assert result.exit_code == cli_common.NOT_OPENED, result.output  # ran, but did not open
    data = json.loads((out / "result.json").read_text())
    assert data["outcome"] == "timeout"
    assert data["goal"] == pytest.approx(0.36) and data["opening"] >= 0.0
    for key in ("peak_f_perp_n", "persistent_f_perp_n", "peak_force_n", "direction_convergence_s"):
        assert key in data["metrics"]
    assert data["spec"]["v_d_m_s"] == 0.04 and data["spec"]["time_limit_s"] == 0.3
    assert (out / "series.npz").is_file()
    assert "timeout" in result.stdout
    assert data["identified"]["truth"]["type"] == "prismatic"
    assert "identified nothing (too little motion)" in result.stdout  # 0.3 s: a few mm


def test_the_identification_is_reported_in_one_line() -> None:
    door = {
        "type": "revolute",
        "type_confidence": 0.9994,
        "type_correct": True,
        "axis": [0.0001, -0.0002, 1.0],
        "axis_error_deg": 0.0153,
        "radius_m": 0.40155,
        "radius_error_m": 2.4e-5,
        "correct_from_opening": 0.1132,
    }
    line = cli_trial._identified(door, "°", math.degrees(1.0))
    assert line == (
        "identified revolute (confidence 100%), axis (0.00, -0.00, 1.00) 0.02° off, "
        "radius 0.402 m (+0.0 mm); right since 6.49°"
    )
    wrong = {**door, "type": "prismatic", "type_correct": False, "axis_error_deg": None}
    wrong.update(radius_m=None, radius_error_m=None, correct_from_opening=None)
    assert cli_trial._identified(wrong, "°", math.degrees(1.0)) == (
        "identified prismatic (confidence 100%, wrong), axis (0.00, -0.00, 1.00)"
    )
    assert cli_trial._identified(None, " m", 1.0) == "identified nothing (too little motion)"


def run_spec(tmp_path: Path, args: list[str]) -> dict:
    """``pliant run ARGS --out tmp/run`` (short), its result.json."""
    out = tmp_path / "run"
    result = runner.invoke(cli.app, ["run", *args, "--out", str(out)])
    assert result.exit_code == cli_common.NOT_OPENED, result.output  # too short to open
    return json.loads((out / "result.json").read_text())


def test_the_run_options_reach_the_spec(tmp_path: Path) -> None:
    args = [
        "drawer",
        "--time-limit",
        "0.3",
        "--d0-error-deg",
        "20",
        "--d0-roll-deg",
        "90",
        "--goal",
        "0.3",
        "--forward",
        "0.05",
        "--lateral",
        "-0.04",
        "--yaw-deg",
        "5",
        "--approach",
        "front",
    ]
    data = run_spec(tmp_path, args)
    spec = data["spec"]
    assert spec["d0_error_deg"] == pytest.approx(20.0)
    assert spec["d0_roll_deg"] == pytest.approx(90.0)
    assert spec["d0"] is None
    assert spec["goal"] == 0.3 and data["goal"] == 0.3  # metres for a slide
    assert spec["placement"] == pytest.approx(
        {"forward_m": 0.05, "lateral_m": -0.04, "yaw_rad": math.radians(5.0)}
    )
    assert spec["time_limit_s"] == 0.3 and data["sim_time_s"] <= 0.3 + 1e-9
    assert spec["approach"] == "front"  # not auto


def test_the_run_defaults_reach_the_spec(tmp_path: Path) -> None:
    spec = run_spec(tmp_path, ["drawer", "--time-limit", "0.3"])["spec"]
    assert spec["d0_error_deg"] == pytest.approx(45.0) and spec["d0_roll_deg"] == 0.0
    assert spec["d0"] is None and spec["approach"] == "auto"
    assert spec["placement"] == {"forward_m": 0.0, "lateral_m": 0.0, "yaw_rad": 0.0}
    assert spec["goal"] == pytest.approx(0.36)  # the mechanism's own: 90 % of 0.40 m


def test_an_explicit_d0_and_a_hinge_goal_in_degrees_reach_the_spec(tmp_path: Path) -> None:
    data = run_spec(
        tmp_path, ["cupboard_door", "--time-limit", "0.3", "--d0", "0,-1,-1", "--goal", "60"]
    )
    s = math.sqrt(0.5)
    assert data["spec"]["d0"] == pytest.approx([0.0, -s, -s])
    assert data["spec"]["goal"] == pytest.approx(math.radians(60.0))  # degrees for a hinge
    assert data["goal"] == pytest.approx(math.radians(60.0))
    with np.load(tmp_path / "run" / "series.npz") as series:  # the controller starts from it
        np.testing.assert_allclose(series["direction"][0], [0.0, -s, -s], atol=1e-12)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--d0", "1,2"], "--d0 must be three numbers 'x,y,z', got '1,2'"),
        (["--d0", "1,2,3,4"], "--d0 must be three numbers"),
        (["--d0", "a,b,c"], "--d0 must be three numbers"),
        (["--d0", "0,0,0"], "d0 must be a non-zero vector"),
        (
            ["--approach", "sideways"],
            "approach must be one of front, above, below, side, oblique or auto",
        ),
        # beyond the drawer's end stop, in its units
        (["--goal", "0.5"], "--goal must be in (0, 0.4] m for this mechanism, got 0.5"),
        (["--goal-fraction", "0"], "--goal-fraction must be in (0, 1] of the end stop's range"),
        (["--goal-fraction", "1.5"], "--goal-fraction must be in (0, 1]"),
        (["--goal-fraction", "0.5", "--goal", "0.1"], "--goal and --goal-fraction exclude"),
        (["--forward", "0.5"], "'--forward'"),
        (["--lateral", "-0.4"], "'--lateral'"),
        (["--yaw-deg", "60"], "'--yaw-deg'"),
        (["--d0-error-deg", "90"], "'--d0-error-deg': 90 is not in the range 0<=x<90"),
        (["--time-limit", "-1"], "'--time-limit'"),
        (["--t-ma", "9"], "'--t-ma'"),
        (["--seed", "-1"], "'--seed'"),
        (["--encoder-gear", "0.5"], "'--encoder-gear'"),
        (["--damping", "0"], "--damping must be a positive number, got 0"),
        (["--rot-damping", "-1"], "--rot-damping must be a positive number, got -1"),
        (["--grasp-stiffness", "nan"], "--grasp-stiffness must be a positive number, got nan"),
        (["--grasp-rot-stiffness", "0"], "--grasp-rot-stiffness must be a positive number"),
    ],
)
def test_a_bad_run_option_exits_2_with_one_line_naming_the_flag(
    args: list[str], needle: str, capsys, monkeypatch
) -> None:
    code, line = main_exit(["run", "drawer", *args], capsys, monkeypatch)
    assert code == 2
    assert needle in line


def test_a_hinge_goal_beyond_the_end_stop_exits_2() -> None:
    result = runner.invoke(cli.app, ["run", "microwave_door", "--goal", "110"])  # range 100.3°
    assert result.exit_code == 2
    assert "--goal must be in (0, 100.3] ° for this mechanism, got 110" in one_line_error(result)


def test_a_set_up_that_cannot_be_reached_exits_2_naming_the_constraint(tmp_path: Path) -> None:
    path = tmp_path / "high.toml"
    path.write_text(
        'type = "prismatic"\naxis = [-1.0, 0.0, 0.0]\n'
        "handle_position_m = [0.765, 0.0, 3.0]\ntravel_m = 0.4\n"  # a handle 3 m up
    )
    with pytest.raises(PlacementError) as raised:
        World(load_mechanism(path))
    constraint = raised.value.constraint
    assert constraint in CONSTRAINTS
    result = runner.invoke(cli.app, ["run", str(path), "--out", str(tmp_path / "run")])
    assert result.exit_code == 2
    assert f"cannot set up the trial: {constraint}: " in one_line_error(result)
    assert not (tmp_path / "run" / "result.json").exists()


def test_an_approach_the_handle_does_not_offer_exits_2_naming_it() -> None:
    result = runner.invoke(cli.app, ["run", "drawer", "--approach", "side"])
    assert result.exit_code == 2
    assert "cannot set up the trial: approach: no side approach" in one_line_error(result)


def test_run_help_lists_the_new_options() -> None:
    result = runner.invoke(cli.app, ["run", "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    for flag in (
        "--d0-error-deg",
        "--d0-roll-deg",
        "--d0",
        "--goal",
        "--forward",
        "--lateral",
        "--yaw-deg",
        "--time-limit",
        "--approach",
        "--goal-fraction",
        "--then-close",
        "--damping",
        "--rot-damping",
        "--grasp-stiffness",
        "--grasp-rot-stiffness",
    ):
        assert flag in result.output, flag


def test_the_gain_options_reach_the_spec_and_the_rest_stays_documented(tmp_path: Path) -> None:
    args = ["drawer", "--time-limit", "0.3", "--damping", "40", "--grasp-rot-stiffness", "100"]
    spec = run_spec(tmp_path, args)["spec"]
    assert spec["translation"] == {
        "mass_kg": (defaults.MASS_KG * np.eye(3)).tolist(),
        "damping_n_s_m": (40.0 * np.eye(3)).tolist(),
        "stiffness_n_m": (defaults.STIFFNESS_N_M * np.eye(3)).tolist(),
    }
    assert "rotation" not in spec  # not given: the documented eq. (4)
    assert spec["grasp"]["rot_stiffness_nm_rad"] == 100.0
    assert spec["grasp"]["stiffness_n_m"] == GraspParams().stiffness_n_m
    plain = run_spec(tmp_path / "plain", ["drawer", "--time-limit", "0.3"])["spec"]
    assert not {"translation", "rotation", "grasp"} & set(plain)


def test_a_trial_that_opens_exits_0_and_one_that_does_not_exits_3(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(cli_trial, "run_trial", lambda spec, world, on_tick: opened_result(spec))
    result = runner.invoke(cli.app, ["run", "drawer", "--out", str(tmp_path / "ok")])
    assert result.exit_code == 0, result.output
    assert json.loads((tmp_path / "ok" / "result.json").read_text())["outcome"] == "opened"
    assert cli_common.NOT_OPENED not in (0, 1, 2)  # distinct from success, crashes and bad input


class FakeRecorder:
    """A VideoRecorder stand-in: the frames it got, and whether it was closed or aborted."""

    made: ClassVar[list[FakeRecorder]] = []

    def __init__(self, model: object, path: Path, fps: int, camera: object) -> None:
        self.path, self.frames, self.closed, self.aborted = path, 0, False, False
        FakeRecorder.made.append(self)

    def capture(self, data: object) -> None:
        self.frames += 1

    def close(self) -> Path:
        self.closed = True
        self.path.write_bytes(b"video")  # the final name, as the real one renames into it
        return self.path

    def abort(self) -> None:
        self.aborted = True


def test_an_interrupted_video_is_deleted_not_left_looking_complete(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(spec: TrialSpec, world: World, on_tick) -> TrialResult:
        for tick in range(200):
            on_tick(tick, world)
        raise KeyboardInterrupt

    FakeRecorder.made.clear()
    monkeypatch.setattr(cli_trial, "VideoRecorder", FakeRecorder)
    monkeypatch.setattr(cli_trial, "run_trial", interrupted)
    video, out = tmp_path / "door.mp4", tmp_path / "run"
    result = runner.invoke(cli.app, ["run", "drawer", "--video", str(video), "--out", str(out)])
    assert result.exit_code == cli_common.INTERRUPTED
    last = result.stderr.strip().splitlines()[-1]  # after the line that the trial started
    assert last == f"error: interrupted: nothing written, {video} deleted"
    (recorder,) = FakeRecorder.made
    assert recorder.frames == 7 and recorder.aborted and not recorder.closed
    assert not video.exists() and not (out / "result.json").exists()


def test_run_json_prints_result_json_alone_on_stdout(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["run", "drawer", "--time-limit", "0.2", "--out", str(out), "--json"]
    result = runner.invoke(cli.app, args)
    assert result.exit_code == cli_common.NOT_OPENED
    assert json.loads(result.stdout) == json.loads((out / "result.json").read_text())
    # stderr is not a terminal here: the start of the trial is one line there, for CI logs
    assert "running drawer (up to 0.2 s simulated)" in result.stderr


def test_a_single_trial_shows_its_simulated_time_on_a_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    screen = io.StringIO()
    monkeypatch.setattr(cli_common, "progress_console", Console(file=screen, force_terminal=True))
    seen: list[float] = []

    def ticking(spec: TrialSpec, world: World, on_tick) -> TrialResult:
        for tick in range(301):
            on_tick(tick, world)
            seen.append(tick)
        return opened_result(spec)

    monkeypatch.setattr(cli_trial, "run_trial", ticking)
    result = runner.invoke(cli.app, ["run", "drawer", "--out", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    assert "s simulated" in screen.getvalue() and "running drawer" in screen.getvalue()
    assert len(seen) == 301


def test_a_second_run_into_the_same_out_is_refused_while_one_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    monkeypatch.setattr(cli_trial, "run_trial", lambda spec, world, on_tick: opened_result(spec))
    with journal.locked(out):  # the other run, still going
        result = runner.invoke(cli.app, ["run", "drawer", "--out", str(out)])
    assert result.exit_code == 2
    assert "is in use by another run" in one_line_error(result)
    assert not (out / "result.json").exists()
    assert runner.invoke(cli.app, ["run", "drawer", "--out", str(out)]).exit_code == 0


def test_a_goal_fraction_and_then_close_reach_the_spec(tmp_path: Path) -> None:
    args = ["microwave_door", "--time-limit", "0.3", "--goal-fraction", "0.5", "--then-close"]
    data = run_spec(tmp_path, args)
    end = microwave_door().opening_range_rad
    assert data["goal"] == pytest.approx(0.5 * end) and data["spec"]["then_close"] is True
    assert data["closing"] is None  # not opened in 0.3 s: nothing to close


def test_then_close_opens_to_a_target_closes_and_reports_it(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["run", "drawer", "--goal-fraction", "0.25", "--v-d", "0.05", "--then-close"]
    result = runner.invoke(cli.app, [*args, "--seed", "4", "--out", str(out)])
    assert result.exit_code == 0, result.output  # opened and closed
    data = json.loads((out / "result.json").read_text())
    assert data["outcome"] == "opened" and data["goal"] == pytest.approx(0.1)
    closing = data["closing"]
    assert closing["closed"] and closing["outcome"] == "closed"
    assert closing["peak_force_n"] < 80.0 and closing["impact_speed_m_s"] <= 0.075
    assert "closing: closed (end stop" in result.stdout


def test_the_closing_is_reported_in_one_line() -> None:
    closing = {
        "outcome": "closed",
        "reason": "end stop: hand still under 46.8 N against d for 0.20 s",
        "opening": 0.0004,
        "peak_force_n": 47.12,
        "impact_speed_m_s": 0.00404,
        "time_to_close_s": 12.72,
    }
    assert cli_trial._closing(closing, " m", 1.0) == (
        "closing: closed (end stop: hand still under 46.8 N against d for 0.20 s), opening "
        "0.0004 m, peak ‖f‖ 47.1 N, impact 4.0 mm/s after 12.72 s"
    )
    never = {**closing, "outcome": "timeout", "impact_speed_m_s": None, "time_to_close_s": None}
    assert cli_trial._closing(never, " m", 1.0).endswith("never within tolerance")
