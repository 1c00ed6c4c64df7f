"""``pliant view``, ``list`` and ``--version``: a look at a set-up, the names the commands
accept, the version."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Annotated

import typer

from pliant.cli.common import JsonOutput, Target, fail, load_target, print_json, say, target_world
from pliant.experiments.families import FAMILIES
from pliant.experiments.faults import FAULTS
from pliant.experiments.methods import METHODS
from pliant.experiments.statistics import plural
from pliant.experiments.suites import SUITES
from pliant.experiments.trial import TrialSpec
from pliant.sim.approaches import APPROACHES
from pliant.sim.mechanisms import PRESETS
from pliant.sim.render import ViewerUnavailableError, launch_viewer


def show_version_and_exit(shown: bool) -> None:
    """``--version``: print pliant's version and exit."""
    if shown:
        try:
            typer.echo(f"pliant {version('pliant')}")
        except PackageNotFoundError:  # run from a source tree that is not installed
            typer.echo("pliant (not installed: no version)")
        raise typer.Exit()


def options(
    show_version: Annotated[
        bool,
        typer.Option(
            "--version",
            help="Print the version and exit.",
            callback=show_version_and_exit,
            is_eager=True,
        ),
    ] = False,
) -> None:
    """Operate unknown constrained mechanisms (Lutscher et al., ICRA 2010) in MuJoCo (the
    options before the command)."""


def view(target: Target) -> None:
    """Open MuJoCo's viewer on the world of a mechanism, the robot on its handle.

    The viewer runs the passive physics (no controller, no grasp spring): a look at the
    set-up, not a trial.
    """
    spec = TrialSpec(load_target(target))
    world = target_world(spec)
    try:
        launch_viewer(world.model, world.data)
    except ViewerUnavailableError as error:
        fail(str(error), 1)


def _catalogue() -> dict[str, dict[str, str] | list[str]]:
    """Every name the commands accept: presets, methods, suites and faults (``faults
    --fault``) with one line each, the families (``bench --families``) and approaches (``run
    --approach``) by name."""
    return {
        "presets": {name: (make.__doc__ or "").split("\n")[0] for name, make in PRESETS.items()},
        "methods": {name: chosen.description for name, chosen in METHODS.items()},
        "suites": {
            name: f"{plural(spec.trials, 'trial')} over every family, seed {spec.seed}"
            for name, spec in SUITES.items()
        },
        "faults": {name: fault.description for name, fault in FAULTS.items()},
        "families": list(FAMILIES),
        "approaches": [*APPROACHES, "auto"],
    }


def list_names(json_output: JsonOutput = False) -> None:
    """List the presets, methods, suites, faults, families and approaches the commands
    accept."""
    catalogue = _catalogue()
    if json_output:
        print_json(catalogue)
        return
    for section, entries in catalogue.items():
        if isinstance(entries, list):
            say(f"{section}: {', '.join(entries)}")
            continue
        say(f"{section}:")
        width = max(map(len, entries))
        for name, line in entries.items():
            say(f"  {name:<{width}}  {line}")
