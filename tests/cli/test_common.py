"""Tests of pliant.cli.common: bad targets and unwritable outputs, one line and exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from pliant import cli
from pliant.cli import experiments as cli_experiments
from pliant.cli import trial as cli_trial
from tests.cli.helpers import main_exit, one_line_error, runner


def test_unknown_preset_exits_2_with_one_line() -> None:
    result = runner.invoke(cli.app, ["run", "wardrobe"])
    assert result.exit_code == 2
    assert "unknown preset 'wardrobe'" in one_line_error(result)


def test_missing_toml_exits_2(tmp_path: Path) -> None:
    result = runner.invoke(cli.app, ["run", str(tmp_path / "none.toml")])
    assert result.exit_code == 2
    assert "no such file" in one_line_error(result)


def test_bad_toml_exits_2_naming_the_key(tmp_path: Path) -> None:
    path = tmp_path / "door.toml"
    path.write_text('type = "prismatic"\nflavour = 1\n')
    result = runner.invoke(cli.app, ["run", str(path)])
    assert result.exit_code == 2
    assert "unknown key 'flavour'" in one_line_error(result)


@pytest.mark.parametrize(
    "args",
    [
        ["run", "drawer", "--out", "{blocked}/run"],
        ["run", "drawer", "--out", "{tmp}/run", "--video", "{blocked}/door.mp4"],
        ["figures", "--out", "{blocked}/figures"],
        ["reproduce", "--out", "{blocked}/reproduce"],
        ["bench", "--suite", "smoke", "--out", "{blocked}/bench"],
    ],
)
def test_an_unwritable_output_exits_2_before_any_work(
    args: list[str], tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocked = tmp_path / "file"  # a file where a folder should be: no one can write under it
    blocked.write_text("")

    def no_work(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started")

    for module, name in (
        (cli_trial, "run_trial"),
        (cli_experiments, "run_protocol"),
        (cli_experiments, "suite_trials"),
        (cli_experiments, "_make_figures"),
    ):
        monkeypatch.setattr(module, name, no_work)
    filled = [arg.format(blocked=blocked, tmp=tmp_path) for arg in args]
    code, line = main_exit(filled, capsys, monkeypatch)
    assert code == 2
    flag = "--video" if "--video" in args else "--out"
    assert line.startswith(f"error: {flag}: cannot write to {blocked}")


@pytest.mark.parametrize(
    "args",
    [
        ["run", "drawer", "--approach", "side"],  # a set-up the drawer does not offer
        ["bench", "--suite", "huge"],
        ["bench", "--suite", "smoke", "--methods", "nope"],
        ["reproduce", "--seed", "-1"],
    ],
)
def test_bad_input_creates_no_output_folder(
    args: list[str], tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    code, _ = main_exit([*args, "--out", str(out)], capsys, monkeypatch)
    assert code == 2
    assert not out.exists()
