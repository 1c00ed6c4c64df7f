"""What the commands of :mod:`pliant.cli` share: the consoles, exit codes, option types, and
the checks that turn bad input into one line on stderr (:func:`fail`)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console

from pliant.experiments import journal
from pliant.experiments.trial import TrialSpec, build_world
from pliant.sim.mechanisms import PRESETS, Mechanism, load_mechanism
from pliant.sim.stance import PlacementError
from pliant.sim.world import World

NOT_OPENED = 3
"""Exit code of ``pliant run`` when the trial ran but the mechanism did not open."""
INTERRUPTED = 130
"""Exit code after Ctrl-C (128 + SIGINT, as a shell reports it)."""
CPUS = os.cpu_count() or 1

console = Console(soft_wrap=True)  # results on stdout; long lines stay whole (paths, tables)
progress_console = Console(stderr=True, soft_wrap=True)  # apart from the results (--json)

Target = Annotated[
    str,
    typer.Argument(
        metavar="PRESET|SPEC.toml",
        help=f"A preset ({', '.join(PRESETS)}) or a mechanism TOML file (docs/mechanisms.md).",
        show_default=False,
    ),
]

Workers = Annotated[
    int, typer.Option(help="Local worker processes.", show_default="all CPUs", min=1)
]
JsonOutput = Annotated[
    bool, typer.Option("--json", help="Print the result as one JSON object on stdout.")
]


def fail(message: str, code: int) -> NoReturn:
    """One line on stderr, then exit with ``code``."""
    typer.echo(f"error: {' '.join(message.split())}", err=True)
    raise typer.Exit(code)


def writable(flag: str, folder: Path) -> None:
    """Create ``folder`` and write a file in it, before any work; one line and exit 2 if not."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        fail(f"{flag}: cannot write to {folder}: {error.strerror or error}", 2)


def print_json(data: Any) -> None:
    """``data`` as one indented JSON object on stdout (non-finite numbers as null)."""
    typer.echo(json.dumps(journal.json_ready(data), indent=2, allow_nan=False))


def say(message: str) -> None:
    """One line of results on stdout, printed as is (no rich markup)."""
    console.print(message, markup=False, highlight=False)


def progress(message: str) -> None:
    """One line of progress on stderr, printed as is (no rich markup)."""
    progress_console.print(message, markup=False, highlight=False)


def load_target(target: str) -> Mechanism:
    """A preset by name, or a mechanism from a TOML file; errors exit 2 with one line."""
    if target in PRESETS:
        return PRESETS[target]()
    path = Path(target)
    if path.suffix.lower() != ".toml" and not path.is_file():
        fail(
            f"unknown preset {target!r}: choose one of {', '.join(PRESETS)} or give a .toml file",
            2,
        )
    try:
        return load_mechanism(path)
    except FileNotFoundError:
        fail(f"no such file: {target}", 2)
    except OSError as error:
        fail(f"cannot read {target}: {error.strerror}", 2)
    except ValueError as error:  # ParameterError included
        fail(str(error), 2)


def target_world(spec: TrialSpec) -> World:
    """The world of ``spec``; a placement that cannot reach the handle exits 2."""
    try:
        return build_world(spec)
    except (PlacementError, ValueError) as error:
        fail(f"cannot set up the trial: {error}", 2)
