"""``pliant run``: one trial on a preset or a TOML mechanism, with its progress, its video and
its report."""

from __future__ import annotations

import math
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from pliant.cli import common
from pliant.cli.common import (
    INTERRUPTED,
    NOT_OPENED,
    Target,
    fail,
    load_target,
    print_json,
    target_world,
    writable,
)
from pliant.control import defaults
from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.errors import ParameterError
from pliant.experiments import journal
from pliant.experiments.methods import METHODS
from pliant.experiments.trial import (
    ENCODER_GEAR_RANGE,
    TIME_LIMIT_MAX_S,
    V_D_RANGE_M_S,
    WINDOW_RANGE_S,
    TrialResult,
    TrialSpec,
    run_trial,
)
from pliant.sim.approaches import APPROACHES
from pliant.sim.grasp import GraspParams
from pliant.sim.mechanisms import Mechanism, Prismatic
from pliant.sim.render import RenderingUnavailableError, VideoRecorder, trial_camera
from pliant.sim.stance import PLACEMENT_OFFSET_M, PLACEMENT_YAW_RAD, Placement
from pliant.sim.world import ENCODER_GEAR_RATIO, World

VIDEO_FPS = 30
FRAME_EVERY = 33  # control ticks between video frames: ~30 frames per simulated second at 1 kHz
PROGRESS_EVERY = 100  # control ticks between updates of a trial's progress bar (0.1 s simulated)
CONTROL_PERIOD_S = 0.001  # the shortest --time-limit: one tick of the 1 kHz loop [s]


def _below_right_angle(degrees: float) -> float:
    """``--d0-error-deg`` in [0, 90): at 90° d0 would be across the path."""
    if not 0.0 <= degrees < 90.0:
        raise typer.BadParameter(f"{degrees:g} is not in the range 0<=x<90.")
    return degrees


def _vector_option(flag: str, text: str) -> list[float]:
    """A vector option 'x,y,z'; one line and exit 2 otherwise."""
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        fail(f"{flag} must be three numbers 'x,y,z', got {text!r}", 2)
    if len(values) != 3:
        fail(f"{flag} must be three numbers 'x,y,z', got {text!r}", 2)
    return values


def _goal_option(
    mechanism: Mechanism, goal: float | None, fraction: float | None = None
) -> float | None:
    """``--goal`` in joint units: metres for a slide, degrees (converted) for a hinge; or
    ``--goal-fraction`` of the end stop's range (travel or opening range), in (0, 1].

    Checked here against the end stop in the units typed (``--goal 110`` on a 100° door is
    refused in degrees, not in radians); one line and exit 2 otherwise, and when both are given.
    """
    prismatic = isinstance(mechanism, Prismatic)
    if fraction is not None:
        if goal is not None:
            fail("--goal and --goal-fraction exclude each other: give one", 2)
        if not 0.0 < fraction <= 1.0:
            fail(f"--goal-fraction must be in (0, 1] of the end stop's range, got {fraction:g}", 2)
        return fraction * (mechanism.travel_m if prismatic else mechanism.opening_range_rad)
    if goal is None:
        return None
    if prismatic:
        value, end, shown, unit = goal, mechanism.travel_m, mechanism.travel_m, "m"
    else:
        end = mechanism.opening_range_rad
        value, shown, unit = math.radians(goal), math.degrees(end), "°"
    if not 0.0 < value <= end:
        fail(f"--goal must be in (0, {shown:.4g}] {unit} for this mechanism, got {goal:g}", 2)
    return value


Gains = tuple[
    TranslationalAdmittanceParams | None, RotationalFollowerParams | None, GraspParams | None
]
"""The spec's ``translation``, ``rotation`` and ``grasp`` from the gain options."""


def _positive_option(flag: str, value: float | None) -> float | None:
    """A gain option checked positive and finite: one line and exit 2 otherwise."""
    if value is not None and not (math.isfinite(value) and value > 0.0):
        fail(f"{flag} must be a positive number, got {value:g}", 2)
    return value


def _gain_options(
    damping: float | None,
    rot_damping: float | None,
    grasp_stiffness: float | None,
    grasp_rot_stiffness: float | None,
) -> Gains:
    """``--damping``, ``--rot-damping``, ``--grasp-stiffness`` and ``--grasp-rot-stiffness``
    as the spec's ``translation``, ``rotation`` and ``grasp`` (None where nothing is given):
    the documented gains and the simulated grasp but for the values given."""
    damping = _positive_option("--damping", damping)
    rot_damping = _positive_option("--rot-damping", rot_damping)
    grasp_stiffness = _positive_option("--grasp-stiffness", grasp_stiffness)
    grasp_rot_stiffness = _positive_option("--grasp-rot-stiffness", grasp_rot_stiffness)
    translation = None
    if damping is not None:
        translation = TranslationalAdmittanceParams(
            mass_kg=defaults.MASS_KG, damping_n_s_m=damping, stiffness_n_m=defaults.STIFFNESS_N_M
        )
    rotation = None
    if rot_damping is not None:
        rotation = RotationalFollowerParams(
            inertia_kg_m2=defaults.INERTIA_KG_M2, damping_nm_s_rad=rot_damping
        )
    grasp = None
    if grasp_stiffness is not None or grasp_rot_stiffness is not None:
        simulated = GraspParams()
        grasp = GraspParams(
            stiffness_n_m=simulated.stiffness_n_m if grasp_stiffness is None else grasp_stiffness,
            rot_stiffness_nm_rad=(
                simulated.rot_stiffness_nm_rad
                if grasp_rot_stiffness is None
                else grasp_rot_stiffness
            ),
        )
    return translation, rotation, grasp


Tick = Callable[[int, World], None]


def _run_recorded(spec: TrialSpec, world: World, video: Path, show: Tick) -> TrialResult:
    """Run ``spec`` on ``world``, capturing every :data:`FRAME_EVERY` th tick into ``video``.

    The video gets its final name only when the trial has run to its end: interrupted or
    failed, the unfinished file is deleted.
    """
    try:
        recorder = VideoRecorder(world.model, video, fps=VIDEO_FPS, camera=trial_camera(world))
    except RenderingUnavailableError as error:
        fail(str(error), 1)

    def capture(tick: int, world: World) -> None:
        show(tick, world)
        if tick % FRAME_EVERY == 0:
            recorder.capture(world.data)

    try:
        result = run_trial(spec, world, on_tick=capture)
    except BaseException:
        recorder.abort()
        raise
    recorder.close()
    return result


def _run_shown(target: str, spec: TrialSpec, world: World, video: Path | None) -> TrialResult:
    """Run the trial (recording ``video`` if given) with a progress bar of simulated time.

    On stderr: a bar where it is a terminal, else one line as the trial starts (CI logs).
    """
    description = f"running {target}" + (f", recording {video}" if video is not None else "")
    if not common.progress_console.is_terminal:
        common.progress_console.print(
            f"{description} (up to {spec.time_limit_s:.1f} s simulated)", markup=False
        )
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s simulated"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=common.progress_console, transient=True) as bar:
        total = spec.time_limit_s * (2 if spec.then_close else 1)  # a closing has its own
        task = bar.add_task(escape(description), total=total)

        def show(tick: int, world: World) -> None:
            if tick % PROGRESS_EVERY == 0:
                bar.update(task, completed=world.time_s)

        if video is None:
            return run_trial(spec, world, on_tick=show)
        return _run_recorded(spec, world, video, show)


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
    common.console.print(
        f"[bold]{escape(target)}[/]: [{colour}]{result.outcome}[/] ({escape(result.reason)})"
    )
    common.console.print(
        f"  opening {result.opening * scale:.3g}{unit} of goal {result.goal * scale:.3g}{unit}"
        f" after {result.sim_time_s:.2f} s simulated ({result.wall_time_s:.1f} s wall)"
    )
    common.console.print(
        f"  peak f⊥ {force('peak_f_perp_n')}, persistent f⊥ {force('persistent_f_perp_n')}, "
        f"peak ‖f‖ {force('peak_force_n')}, direction converged "
        + ("never" if convergence is None else f"after {convergence:.2f} s")
    )
    common.console.print(f"  {escape(_identified(result.identified, unit, scale))}")
    if result.closing is not None:
        common.console.print(f"  {escape(_closing(result.closing, unit, scale))}")
    common.console.print(f"  wrote {out / 'result.json'} and {out / 'series.npz'}")


def _closing(closing: dict[str, Any], unit: str, scale: float) -> str:
    """One line on the closing (``result.json``'s ``closing``): outcome, the final opening,
    the peak force, the handle's speed as it reached closed, the time it took."""
    impact = closing["impact_speed_m_s"]
    took = closing["time_to_close_s"]
    return (
        f"closing: {closing['outcome']} ({closing['reason']}), opening "
        f"{closing['opening'] * scale:.3g}{unit}, peak ‖f‖ {closing['peak_force_n']:.1f} N, "
        + ("never within tolerance" if impact is None else f"impact {1e3 * impact:.1f} mm/s")
        + ("" if took is None else f" after {took:.2f} s")
    )


def _identified(identified: dict[str, Any] | None, unit: str, scale: float) -> str:
    """One line on the identification (``result.json``'s ``identified``): the type and its
    confidence, the axis and its error, a revolute's radius and its error, when it was right.
    ``unit`` and ``scale`` give the opening in the mechanism's units (° or m)."""
    if not identified or identified.get("type") is None:
        return "identified nothing (too little motion)"
    axis = ", ".join(f"{value:.2f}" for value in identified["axis"])
    text = (
        f"identified {identified['type']} (confidence {identified['type_confidence']:.0%}"
        f"{'' if identified['type_correct'] else ', wrong'}), axis ({axis})"
    )
    if identified["axis_error_deg"] is not None:
        text += f" {identified['axis_error_deg']:.2f}° off"
    if identified["radius_m"] is not None:
        text += f", radius {identified['radius_m']:.3f} m"
        if identified["radius_error_m"] is not None:
            text += f" ({1e3 * identified['radius_error_m']:+.1f} mm)"
    since = identified["correct_from_opening"]
    if since is not None:
        text += f"; right since {since * scale:.3g}{unit}"
    return text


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
    v_d: Annotated[
        float,
        typer.Option(
            "--v-d", help="Attractor speed v_d [m/s].", min=V_D_RANGE_M_S[0], max=V_D_RANGE_M_S[1]
        ),
    ] = defaults.V_D_M_S,
    t_ma: Annotated[
        float,
        typer.Option(
            "--t-ma", help="SMA window T_MA [s].", min=WINDOW_RANGE_S[0], max=WINDOW_RANGE_S[1]
        ),
    ] = defaults.T_MA_S,
    seed: Annotated[int, typer.Option(help="Sensor noise seed.", min=0)] = 0,
    fixed_base: Annotated[
        bool, typer.Option("--fixed-base", help="The arm alone; the base stays put (Fig. 5).")
    ] = False,
    encoder_gear: Annotated[
        float,
        typer.Option(
            "--encoder-gear",
            help="Motor turns per joint turn behind the 4096-count encoders (1: joint-side).",
            min=ENCODER_GEAR_RANGE[0],
            max=ENCODER_GEAR_RANGE[1],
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
            min=CONTROL_PERIOD_S,
            max=TIME_LIMIT_MAX_S,
        ),
    ] = None,
    d0_error_deg: Annotated[
        float,
        typer.Option(
            "--d0-error-deg",
            help="Angle of d0 from the true initial opening direction [°].",
            callback=_below_right_angle,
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
    goal_fraction: Annotated[
        float | None,
        typer.Option(
            "--goal-fraction",
            help="Instead of --goal: the opening as a fraction of the end stop's range, (0, 1] "
            "(0.5: a drawer to half its travel).",
            show_default=False,
        ),
    ] = None,
    then_close: Annotated[
        bool,
        typer.Option(
            "--then-close",
            help="Once opened, close it again with the same method reversed "
            "(result.json's closing).",
        ),
    ] = False,
    forward: Annotated[
        float,
        typer.Option(
            help="Stance offset towards the device [m].",
            min=-PLACEMENT_OFFSET_M,
            max=PLACEMENT_OFFSET_M,
        ),
    ] = 0.0,
    lateral: Annotated[
        float,
        typer.Option(
            help="Stance offset to the robot's left [m].",
            min=-PLACEMENT_OFFSET_M,
            max=PLACEMENT_OFFSET_M,
        ),
    ] = 0.0,
    yaw_deg: Annotated[
        float,
        typer.Option(
            "--yaw-deg",
            help="Extra heading of the stance [°].",
            min=-math.degrees(PLACEMENT_YAW_RAD),
            max=math.degrees(PLACEMENT_YAW_RAD),
        ),
    ] = 0.0,
    approach: Annotated[
        str,
        typer.Option(help=f"How the hand comes to the handle: {', '.join(APPROACHES)} or auto."),
    ] = "auto",
    damping: Annotated[
        float | None,
        typer.Option(
            help="Damping D of eq. (1) [N·s/m]; M and K stay the documented ones "
            "(docs/controller.md §3, `pliant gains`).",
            show_default=f"{defaults.DAMPING_N_S_M:g}",
        ),
    ] = None,
    rot_damping: Annotated[
        float | None,
        typer.Option(
            "--rot-damping",
            help="Damping D_rot of eq. (4) [N·m·s/rad] (docs/controller.md §4).",
            show_default=f"{defaults.ROTATIONAL_DAMPING_NM_S_RAD:g}",
        ),
    ] = None,
    grasp_stiffness: Annotated[
        float | None,
        typer.Option(
            "--grasp-stiffness",
            help="The simulated grasp's translational stiffness [N/m].",
            show_default=f"{GraspParams().stiffness_n_m:g}",
        ),
    ] = None,
    grasp_rot_stiffness: Annotated[
        float | None,
        typer.Option(
            "--grasp-rot-stiffness",
            help="The simulated grasp's rotational stiffness [N·m/rad].",
            show_default=f"{GraspParams().rot_stiffness_nm_rad:g}",
        ),
    ] = None,
    json_output: Annotated[
        bool, typer.Option("--json", help="Print result.json on stdout instead of the report.")
    ] = False,
) -> None:
    """Run one trial on a preset or a TOML mechanism and report its outcome and forces.

    The start is checked as the suites check it: a stance that cannot reach the handle, starts
    a joint on its limit, touching something or with the arm too close to the body exits 2
    with the constraint that failed. Exits 0 when the mechanism opened (and, with
    --then-close, closed again), 3 when the trial ran but it did not (the results are written
    either way), 130 when interrupted (nothing
    written, the video deleted). A second run into the same OUT while one runs is refused.
    """
    mechanism = load_target(target)
    translation, rotation, grasp = _gain_options(
        damping, rot_damping, grasp_stiffness, grasp_rot_stiffness
    )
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
            goal=_goal_option(mechanism, goal, goal_fraction),
            time_limit_s=time_limit,
            fixed_base=fixed_base,
            encoder_gear_ratio=encoder_gear,
            approach=approach,
            then_close=then_close,
            translation=translation,
            rotation=rotation,
            grasp=grasp,
        )
    except ValueError as error:  # ParameterError included
        fail(str(error), 2)
    world = target_world(spec)
    writable("--out", out)  # once the input is known good, before the trial
    if video is not None:
        if video.is_dir():
            fail(f"--video: {video} is a directory; give the MP4 file to write", 2)
        writable("--video", video.parent)
    with ExitStack() as held:
        try:  # two runs into one --out would mix their result.json and series.npz
            held.enter_context(journal.locked(out))
        except ParameterError as error:
            fail(str(error), 2)
        try:
            result = _run_shown(target, spec, world, video)
        except KeyboardInterrupt:
            deleted = f", {video} deleted" if video else ""
            fail(f"interrupted: nothing written{deleted}", INTERRUPTED)
        record = {"target": target, "spec": spec.describe(), **result.summary()}
        journal.write_json(out / "result.json", record)
        result.save_series(out / "series.npz")
    if json_output:
        print_json(record)
    else:
        _report(target, spec, result, out)
        if video is not None:
            common.console.print(f"  wrote {video}")
    closed = result.closing is not None and result.closing["closed"]
    if not result.success or (spec.then_close and not closed):
        raise typer.Exit(NOT_OPENED)
