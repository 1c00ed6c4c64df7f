"""The ``pliant`` command line: run a trial, reproduce the paper, benchmark, view a device.

::

    pliant run drawer --v-d 0.03 --t-ma 0.5 --out results/run   # one trial (Sec. III-C)
    pliant run my_door.toml --no-projection --video door.mp4     # any mechanism, eq. (1) only
    pliant reproduce --trials 20 --out results/reproduce          # 3 × 20 trials, summary, figures
    pliant figures --out results/reproduce                        # the figures again
    pliant bench --suite smoke --workers 2                        # every method, random devices
    pliant gains --out results/gains                              # the gain study, its plot
    pliant faults                                                 # fault injection, its table
    pliant view cupboard_door                                     # MuJoCo's viewer on the world
    pliant list                                                   # presets, methods, suites...

Exit codes: 0 success; 1 a failure of the machine, not of the input (no display or OpenGL
backend, a worker process died, trials that raised); 2 bad arguments or files (unknown
preset, missing or invalid TOML, out-of-range values, an unwritable output, a set-up the robot
cannot reach, a folder another run is using), with one line on stderr; 3 ``pliant run`` ran
the trial but the mechanism did not open (its results are written), or a fault of ``pliant
faults`` did not end as documented; 130 interrupted (Ctrl-C).
Progress goes to stderr, results to stdout (``--json``: one JSON object).
"""

from __future__ import annotations

import sys

import typer

from pliant.cli import experiments, faults, info, trial

app = typer.Typer(
    name="pliant",
    help="Operate unknown constrained mechanisms (Lutscher et al., ICRA 2010) in MuJoCo.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="markdown",
    context_settings={"help_option_names": ["-h", "--help"]},
)
app.callback()(info.options)
app.command()(trial.run)
app.command()(experiments.reproduce)
app.command()(experiments.bench)
app.command()(experiments.figures)
app.command()(experiments.gains)
app.command()(faults.faults)
app.command()(info.view)
app.command("list")(info.list_names)


def main() -> None:
    """Console entry point: typer's own usage errors become one line on stderr, exit code 2."""
    try:
        code = app(standalone_mode=False)
    except Exception as error:  # typer's usage errors carry exit_code and format_message()
        format_message = getattr(error, "format_message", None)
        if format_message is None or not hasattr(error, "exit_code"):
            raise
        message = " ".join(format_message().split())
        if message:  # a bare `pliant` prints the help instead
            typer.echo(f"error: {message}", err=True)
        sys.exit(error.exit_code)
    sys.exit(code if isinstance(code, int) else 0)
