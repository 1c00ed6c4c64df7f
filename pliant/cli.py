"""The ``pliant`` command line: run a trial, reproduce the paper, benchmark, view a device.

::

    pliant run drawer --v-d 0.03 --t-ma 0.5 --out results/run   # one trial (Sec. III-C)
    pliant run my_door.toml --no-projection --video door.mp4     # any mechanism, eq. (1) only
    pliant reproduce --trials 20 --out results/reproduce          # 3 × 20 trials, summary, figures
    pliant figures --out results/reproduce                        # the figures again
    pliant bench --suite smoke --workers 2                        # every method, random devices
    pliant view cupboard_door                                     # MuJoCo's viewer on the world

Bad arguments or files (unknown preset, missing or invalid TOML, out-of-range values) fail
with one line on stderr and exit code 2; a missing display or OpenGL backend with exit code 1.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Annotated, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from pliant.errors import ParameterError
from pliant.experiments import journal
from pliant.experiments.families import FAMILIES
from pliant.experiments.methods import METHODS
from pliant.experiments.protocol import (
    ABLATION_DIR,
    SUMMARY_MD,
    ablation_description,
    paper_protocol,
    projection_ablation,
    protocol_description,
    run_protocol,
    summarize,
)
from pliant.experiments.runner import RunnerError
from pliant.experiments.suites import SUITES, suite_description, suite_trials
from pliant.experiments.trial import TrialResult, TrialSpec, build_world, run_trial
from pliant.sim.mechanisms import PRESETS, Mechanism, Prismatic, load_mechanism
from pliant.sim.render import (
    RenderingUnavailableError,
    VideoRecorder,
    ViewerUnavailableError,
    launch_viewer,
    trial_camera,
)
from pliant.sim.stance import APPROACHES, Placement, PlacementError
from pliant.sim.world import ENCODER_GEAR_RATIO, World

VIDEO_FPS = 30
FRAME_EVERY = 33  # control ticks between video frames: ~30 frames per simulated second at 1 kHz

app = typer.Typer(
    name="pliant",
    help="Operate unknown constrained mechanisms (Lutscher et al., ICRA 2010) in MuJoCo.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="markdown",
)
console = Console(soft_wrap=True)  # long lines stay whole (paths, the markdown table)

Target = Annotated[
    str,
    typer.Argument(
        metavar="PRESET|SPEC.toml",
        help=f"A preset ({', '.join(PRESETS)}) or a mechanism TOML file (docs/mechanisms.md).",
        show_default=False,
    ),
]


def _fail(message: str, code: int) -> NoReturn:
    """One line on stderr, then exit with ``code``."""
    typer.echo(f"error: {' '.join(message.split())}", err=True)
    raise typer.Exit(code)


def _mechanism(target: str) -> Mechanism:
    """A preset by name, or a mechanism from a TOML file; errors exit 2 with one line."""
    if target in PRESETS:
        return PRESETS[target]()
    path = Path(target)
    if path.suffix.lower() != ".toml" and not path.is_file():
        _fail(
            f"unknown preset {target!r}: choose one of {', '.join(PRESETS)} or give a .toml file",
            2,
        )
    try:
        return load_mechanism(path)
    except FileNotFoundError:
        _fail(f"no such file: {target}", 2)
    except OSError as error:
        _fail(f"cannot read {target}: {error.strerror}", 2)
    except ValueError as error:  # ParameterError included
        _fail(str(error), 2)


def _vector_option(flag: str, text: str) -> list[float]:
    """A vector option 'x,y,z'; one line and exit 2 otherwise."""
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        _fail(f"{flag} must be three numbers 'x,y,z', got {text!r}", 2)
    if len(values) != 3:
        _fail(f"{flag} must be three numbers 'x,y,z', got {text!r}", 2)
    return values


def _goal_option(mechanism: Mechanism, goal: float | None) -> float | None:
    """``--goal`` in joint units: metres for a slide, degrees (converted) for a hinge."""
    if goal is None or isinstance(mechanism, Prismatic):
        return goal
    return math.radians(goal)


def _world(spec: TrialSpec) -> World:
    """The world of ``spec``; a placement that cannot reach the handle exits 2."""
    try:
        return build_world(spec)
    except (PlacementError, ValueError) as error:
        _fail(f"cannot set up the trial: {error}", 2)


def _run_recorded(spec: TrialSpec, world: World, video: Path) -> TrialResult:
    """Run ``spec`` on ``world``, capturing every :data:`FRAME_EVERY` th tick into ``video``."""
    try:
        recorder = VideoRecorder(world.model, video, fps=VIDEO_FPS, camera=trial_camera(world))
    except RenderingUnavailableError as error:
        _fail(str(error), 1)

    def capture(tick: int, world: World) -> None:
        if tick % FRAME_EVERY == 0:
            recorder.capture(world.data)

    try:
        return run_trial(spec, world, on_tick=capture)
    finally:
        recorder.close()


def _report(target: str, spec: TrialSpec, result: TrialResult, out: Path) -> None:
    """A few lines on the console: outcome, opening vs goal, time, the key forces."""
    metrics = result.metrics
    door = not isinstance(spec.mechanism, Prismatic)
    unit, scale = ("°", math.degrees(1.0)) if door else (" m", 1.0)

    def force(key: str) -> str:
        value = metrics.get(key)
        return "–" if value is None else f"{value:.1f} N"

    convergence = metrics.get("direction_convergence_s")
    colour = "green" if result.success else "red"
    console.print(
        f"[bold]{escape(target)}[/]: [{colour}]{result.outcome}[/] ({escape(result.reason)})"
    )
    console.print(
        f"  opening {result.opening * scale:.3g}{unit} of goal {result.goal * scale:.3g}{unit}"
        f" after {result.sim_time_s:.2f} s simulated ({result.wall_time_s:.1f} s wall)"
    )
    console.print(
        f"  peak f⊥ {force('peak_f_perp_n')}, persistent f⊥ {force('persistent_f_perp_n')}, "
        f"peak ‖f‖ {force('peak_force_n')}, direction converged "
        + ("never" if convergence is None else f"after {convergence:.2f} s")
    )
    console.print(f"  wrote {out / 'result.json'} and {out / 'series.npz'}")


@app.command()
def run(
    target: Target,
    method: Annotated[
        str, typer.Option(help=f"The method: {', '.join(METHODS)} (docs/controller.md).")
    ] = "gated",
    projection: Annotated[
        bool | None,
        typer.Option(
            "--projection/--no-projection",
            help="Eq. (3) on or off, overriding the method's own setting.",
            show_default="the method's",
        ),
    ] = None,
    v_d: Annotated[float, typer.Option("--v-d", help="Attractor speed v_d [m/s].")] = 0.03,
    t_ma: Annotated[float, typer.Option("--t-ma", help="SMA window T_MA [s].")] = 0.5,
    seed: Annotated[int, typer.Option(help="Sensor noise seed.")] = 0,
    fixed_base: Annotated[
        bool, typer.Option("--fixed-base", help="The arm alone; the base stays put (Fig. 5).")
    ] = False,
    encoder_gear: Annotated[
        float,
        typer.Option(
            "--encoder-gear",
            help="Motor turns per joint turn behind the 4096-count encoders (1: joint-side).",
        ),
    ] = ENCODER_GEAR_RATIO,
    video: Annotated[
        Path | None, typer.Option(help="Record the trial to this MP4 file.", dir_okay=False)
    ] = None,
    out: Annotated[
        Path, typer.Option(help="Directory for result.json and series.npz.", file_okay=False)
    ] = Path("results/run"),
    time_limit: Annotated[
        float | None,
        typer.Option(
            "--time-limit",
            help="Simulated time allowed [s].",
            show_default="twice the path at v_d, plus 20 s",
        ),
    ] = None,
    d0_error_deg: Annotated[
        float,
        typer.Option(
            "--d0-error-deg", help="Angle of d0 from the true initial opening direction [°]."
        ),
    ] = 45.0,
    d0_roll_deg: Annotated[
        float,
        typer.Option(
            "--d0-roll-deg",
            help="Which way d0 errs, about the opening direction (0: downward) [°].",
        ),
    ] = 0.0,
    d0: Annotated[
        str | None,
        typer.Option(
            help="An explicit d0 'x,y,z' (world), instead of --d0-error-deg/--d0-roll-deg.",
            show_default=False,
        ),
    ] = None,
    goal: Annotated[
        float | None,
        typer.Option(
            help="Opening that counts as opened: [m] for a slide, [°] for a hinge.",
            show_default="the mechanism's goal",
        ),
    ] = None,
    forward: Annotated[
        float, typer.Option(help="Stance offset towards the device [m], within ±0.3.")
    ] = 0.0,
    lateral: Annotated[
        float, typer.Option(help="Stance offset to the robot's left [m], within ±0.3.")
    ] = 0.0,
    yaw_deg: Annotated[
        float, typer.Option("--yaw-deg", help="Extra heading of the stance [°], within ±45.")
    ] = 0.0,
    approach: Annotated[
        str,
        typer.Option(help=f"How the hand comes to the handle: {', '.join(APPROACHES)} or auto."),
    ] = "auto",
) -> None:
    """Run one trial on a preset or a TOML mechanism and report its outcome and forces.

    The start is checked as the suites check it: a stance that cannot reach the handle, starts
    a joint on its limit, touching something or with the arm too close to the body exits 2
    with the constraint that failed.
    """
    mechanism = _mechanism(target)
    try:
        spec = TrialSpec(
            mechanism,
            placement=Placement(forward, lateral, math.radians(yaw_deg)),
            v_d_m_s=v_d,
            window_s=t_ma,
            d0_error_rad=math.radians(d0_error_deg),
            d0_roll_rad=math.radians(d0_roll_deg),
            d0=None if d0 is None else _vector_option("--d0", d0),
            method=method,
            project=projection,
            seed=seed,
            goal=_goal_option(mechanism, goal),
            time_limit_s=time_limit,
            fixed_base=fixed_base,
            encoder_gear_ratio=encoder_gear,
            approach=approach,
        )
    except ValueError as error:  # ParameterError included
        _fail(str(error), 2)
    world = _world(spec)
    with console.status(f"running {target} (up to {spec.time_limit_s:.0f} s simulated)"):
        result = run_trial(spec, world) if video is None else _run_recorded(spec, world, video)
    journal.write_json(
        out / "result.json", {"target": target, "spec": spec.describe(), **result.summary()}
    )
    result.save_series(out / "series.npz")
    _report(target, spec, result, out)
    if video is not None:
        console.print(f"  wrote {video}")


def _make_figures(out: Path) -> list[Path]:
    """Fig. 5, 6, 7 (:func:`pliant.experiments.figures.make_figures`) into ``out``."""
    from pliant.experiments.figures import make_figures  # matplotlib only when needed

    return make_figures(out, progress=_say)


def _say(message: str) -> None:
    """One line of progress, printed as is (no rich markup)."""
    console.print(message, markup=False, highlight=False)


@app.command()
def reproduce(
    trials: Annotated[int, typer.Option(help="Trials per device (the paper: 20).")] = 20,
    out: Annotated[Path, typer.Option(help="Run directory.", file_okay=False)] = Path(
        "results/reproduce"
    ),
    workers: Annotated[
        int, typer.Option(help="Worker processes.", show_default="all CPUs")
    ] = os.cpu_count() or 1,
    seed: Annotated[int, typer.Option(help="Seed of the protocol's draws.")] = 2010,
    ablation: Annotated[
        bool,
        typer.Option("--ablation/--no-ablation", help="Also the projection ablation (Fig. 6/7)."),
    ] = True,
    figures: Annotated[
        bool, typer.Option("--figures/--no-figures", help="Make the figures at the end.")
    ] = True,
) -> None:
    """The experiment of Sec. III-C: N trials per device, the summary, the figures.

    Resumable: trials already journaled in OUT/trials are skipped, so rerun the same command
    after an interruption.
    """
    started = time.perf_counter()
    try:
        protocol = paper_protocol(trials, seed)
        ablation_trials = projection_ablation(seed) if ablation else []
        run_protocol(protocol, out, workers, description=protocol_description(trials, seed))
        if ablation_trials:
            run_protocol(
                ablation_trials, out / ABLATION_DIR, workers, description=ablation_description(seed)
            )
    except ParameterError as error:
        _fail(str(error), 2)
    except KeyboardInterrupt:
        _fail(f"interrupted; finished trials are kept in {out}: rerun to resume", 130)
    except RunnerError as error:  # a worker killed by Ctrl-C (often first), the OOM killer...
        _fail(f"{error}; finished trials are kept in {out}: rerun to resume", 1)
    summary = summarize(out)
    console.print()
    _say((out / SUMMARY_MD).read_text(encoding="utf-8"))
    if figures:
        _make_figures(out)
    console.print(f"{out}: {time.perf_counter() - started:.0f} s wall")
    if summary["total"]["outcomes"][journal.ERROR]:
        _fail(f"{summary['total']['outcomes'][journal.ERROR]} trials raised errors", 1)


@app.command()
def bench(
    suite: Annotated[
        str,
        typer.Option(
            "--suite",
            help="A named suite: "
            + ", ".join(f"{name} ({spec.trials} trials)" for name, spec in SUITES.items())
            + ".",
            show_default=False,
        ),
    ],
    methods: Annotated[
        str | None,
        typer.Option(
            help=f"Comma-separated methods (docs/methods.md): {', '.join(METHODS)}.",
            show_default="all of them",
        ),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            help="Benchmark directory.", file_okay=False, show_default="results/bench/SUITE"
        ),
    ] = None,
    workers: Annotated[
        int, typer.Option(help="Local worker processes.", show_default="all CPUs")
    ] = os.cpu_count() or 1,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Run the trials on the Dask scheduler at this address (`tcp://host:8786`).",
            show_default=False,
        ),
    ] = None,
    trials: Annotated[
        int | None,
        typer.Option(help="Only the suite's first N trials.", show_default="all"),
    ] = None,
    families: Annotated[
        str | None,
        typer.Option(
            help=f"Comma-separated families (docs/benchmark.md): {', '.join(FAMILIES)}.",
            show_default="all of them",
        ),
    ] = None,
) -> None:
    """Every method on a randomized suite of one-DoF mechanisms (docs/benchmark.md).

    Writes `OUT/METHOD/TRIAL.json` (and `.npz`) per trial, `OUT/summary.json`,
    `OUT/summary.md` and plots. Resumable: trials already journaled are skipped, so rerun the
    same command after an interruption.
    """
    import pliant.experiments.bench as benchmark  # matplotlib only when needed

    started = time.perf_counter()
    out = out if out is not None else Path("results/bench") / suite
    try:
        names = None if methods is None else [name.strip() for name in methods.split(",")]
        chosen = benchmark.method_names(names)
        picked = None if families is None else [name.strip() for name in families.split(",")]
        with console.status(f"drawing suite {suite} (a World per trial, to check its reach)"):
            drawn = suite_trials(suite, trials, picked)
        described = suite_description(suite, len(drawn), picked)
        benchmark.run_bench(
            [(trial.name, trial.spec) for trial in drawn],
            out,
            chosen,
            workers,
            scheduler=scheduler,
            suite=described,
            redraws={trial.name: trial.redraws for trial in drawn},
        )
        summary = benchmark.summarize_bench(out)
    except ParameterError as error:
        _fail(str(error), 2)
    except PlacementError as error:  # the suite's ranges and the robot's reach disagree
        _fail(f"cannot draw suite {suite}: {error}", 1)
    except KeyboardInterrupt:
        _fail(f"interrupted; finished trials are kept in {out}: rerun to resume", 130)
    except RunnerError as error:
        _fail(f"{error}; finished trials are kept in {out}: rerun to resume", 1)
    console.print()
    _say((out / benchmark.SUMMARY_MD).read_text(encoding="utf-8"))
    console.print(f"{out}: {time.perf_counter() - started:.0f} s wall")
    errors = sum(stats["outcomes"][journal.ERROR] for stats in summary["methods"].values())
    if errors:
        _fail(f"{errors} trials raised errors (tracebacks in their records)", 1)


@app.command()
def figures(
    out: Annotated[Path, typer.Option(help="Directory for the figures.", file_okay=False)] = Path(
        "results/reproduce"
    ),
) -> None:
    """Make the figures (Fig. 5, 6, 7 and their numbers) into OUT, as at the end of reproduce."""
    _make_figures(out)


@app.command()
def view(target: Target) -> None:
    """Open MuJoCo's viewer on the world of a mechanism, the robot on its handle.

    The viewer runs the passive physics (no controller, no grasp spring): a look at the
    set-up, not a trial.
    """
    spec = TrialSpec(_mechanism(target))
    world = _world(spec)
    try:
        launch_viewer(world.model, world.data)
    except ViewerUnavailableError as error:
        _fail(str(error), 1)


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
