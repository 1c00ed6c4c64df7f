"""Randomized benchmark suites: one-DoF mechanisms of every kind the robot has never seen.

A suite is a seeded list of trials, each a mechanism of one of the families of
:mod:`pliant.experiments.families` (drawers, doors hinged on any side or at the bottom, lids,
flaps, sliding doors, pushed or pulled), a placement of the robot and the controller's inputs
(v_d, T_MA, the initial direction d0, the sensor seed), drawn from ranges around the paper's
devices (Sec. III-C) and wider than its protocol. Trial i is drawn from its own generator
``default_rng((suite_seed, i))``, so it is the same whatever the suite's size, and its family is
``FAMILIES[i % len(FAMILIES)]`` (round robin, so the families are balanced); ``families=``
selects the trials of some families out of the same suite.

**Reachability redraw.** Each trial's start is checked once at generation time (what building
its World would find, :func:`pliant.sim.world.start_failure`). When no start
is valid (:class:`pliant.sim.stance.PlacementError`: the hand cannot reach the handle, a joint
would start on its limit, the robot would start touching something or with its arm closer than
:data:`pliant.sim.stance.START_CLEARANCE_M` to its body), the placement is drawn again from the
same stream, up to :data:`PLACEMENT_ATTEMPTS` times, then the mechanism with new placements, up
to :data:`MECHANISM_ATTEMPTS` times. Each trial records how many draws it took
(:class:`SuiteTrial`), and the benchmark reports the share of trials redrawn per family: the
redraw keeps every trial a fair test of the controller, but biases the suite towards set-ups
the robot can reach.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from pliant.control import checks
from pliant.errors import ParameterError
from pliant.experiments import runner
from pliant.experiments.families import (
    FAMILIES,
    FRONT_X_M,
    describe_family,
    draw_mechanism,
    family,
)
from pliant.experiments.trial import TrialSpec
from pliant.sim.mechanisms import Mechanism
from pliant.sim.stance import Placement, PlacementError
from pliant.sim.world import start_failure as world_start_failure

# --- robot and controller
FORWARD_M = 0.10  # placement offsets ~ U[-0.10, 0.10] m, forward and lateral
LATERAL_M = 0.10
YAW_RAD = math.radians(15.0)  # extra heading ~ U[-15°, 15°]
D0_ERROR_RAD = (0.0, math.radians(60.0))  # d0 off the true initial tangent [rad]
V_D_M_S = (0.01, 0.05)  # Sec. III-C
WINDOW_S = (0.3, 1.0)  # T_MA, Sec. III-C

PLACEMENT_ATTEMPTS = 4
"""Placements drawn for one mechanism before it is drawn again."""

MECHANISM_ATTEMPTS = 5
"""Mechanisms drawn for one trial before generation gives up (PlacementError)."""


class SuiteDef(NamedTuple):
    """A named suite: its seed and its number of trials."""

    seed: int
    trials: int


SUITES: dict[str, SuiteDef] = {
    "smoke": SuiteDef(seed=7, trials=27),
    "standard": SuiteDef(seed=2010, trials=1000),
}
"""The named suites: ``smoke`` (3 trials per family, minutes) and ``standard`` (1000)."""


class SuiteTrial(NamedTuple):
    """One drawn trial and how many draws its reachability took."""

    name: str  # "<family>-<index:04d>"
    family: str
    index: int
    spec: TrialSpec
    mechanism_draws: int  # mechanisms drawn (1 = the first was reachable)
    placement_draws: int  # placements drawn for the kept mechanism
    redraws: tuple[str, ...]  # the constraint that failed at each refused draw


# ------------------------------------------------------------------------------ drawing


def draw_placement(rng: np.random.Generator) -> Placement:
    """Offsets ~ U[±:data:`FORWARD_M`], U[±:data:`LATERAL_M`] [m], yaw ~ U[±:data:`YAW_RAD`]."""
    return Placement(
        forward_m=float(rng.uniform(-FORWARD_M, FORWARD_M)),
        lateral_m=float(rng.uniform(-LATERAL_M, LATERAL_M)),
        yaw_rad=float(rng.uniform(-YAW_RAD, YAW_RAD)),
    )


def start_failure(mechanism: Mechanism, placement: Placement) -> str | None:
    """Why no valid start exists from ``placement`` (the failed constraint), or None: what
    building the trial's World would say (:func:`pliant.sim.world.start_failure`, without
    choosing the start, which the trial's World does)."""
    failure = world_start_failure(mechanism, placement)
    return None if failure is None else failure.constraint


def draw_trial(seed: int, index: int) -> SuiteTrial:
    """Trial ``index`` of the suite of ``seed``, from its own ``default_rng((seed, index))``.

    Draw order: the controller's inputs (v_d ~ U[0.01, 0.05] m/s, T_MA ~ U[0.3, 1.0] s, the d0
    error ~ U[0°, 60°] about the true initial tangent with a roll ~ U[−π, π) about it, so d0
    stays in the opening hemisphere, the sensor seed), then the mechanism, then placements
    until one gives a valid start (see the module's reachability redraw).

    Raises:
        PlacementError: no reachable set-up in :data:`MECHANISM_ATTEMPTS` mechanisms ×
            :data:`PLACEMENT_ATTEMPTS` placements.
    """
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ParameterError(f"index must be an integer >= 0, got {index!r}")
    family = tuple(FAMILIES)[index % len(FAMILIES)]
    name = f"{family}-{index:04d}"
    rng = np.random.default_rng((seed, index))
    v_d = float(rng.uniform(*V_D_M_S))
    window = float(rng.uniform(*WINDOW_S))
    error = float(rng.uniform(*D0_ERROR_RAD))
    roll = float(rng.uniform(-math.pi, math.pi))
    sensor_seed = int(rng.integers(0, 2**31 - 1))
    redraws: list[str] = []
    for mechanism_draw in range(1, MECHANISM_ATTEMPTS + 1):
        mechanism = draw_mechanism(rng, family)
        for placement_draw in range(1, PLACEMENT_ATTEMPTS + 1):
            placement = draw_placement(rng)
            failure = start_failure(mechanism, placement)
            if failure is not None:
                redraws.append(failure)
            else:
                spec = TrialSpec(
                    mechanism,
                    placement=placement,
                    v_d_m_s=v_d,
                    window_s=window,
                    d0_error_rad=error,
                    d0_roll_rad=roll,
                    seed=sensor_seed,
                )
                return SuiteTrial(
                    name, family, index, spec, mechanism_draw, placement_draw, tuple(redraws)
                )
    counts = ", ".join(f"{c} {redraws.count(c)}" for c in sorted(set(redraws)))
    raise PlacementError(
        "reach",
        f"{name} (seed {seed}): no valid start in {MECHANISM_ATTEMPTS} mechanisms × "
        f"{PLACEMENT_ATTEMPTS} placements ({counts})",
    )


def suite_def(name: str) -> SuiteDef:
    """The named suite ``name``; ParameterError listing the known ones otherwise."""
    try:
        return SUITES[name]
    except (KeyError, TypeError):
        raise ParameterError(f"suite must be one of {', '.join(SUITES)}, got {name!r}") from None


def generate(seed: int, trials: int) -> list[SuiteTrial]:
    """Trials 0 … ``trials`` − 1 of the suite of ``seed`` (see :func:`draw_trial`)."""
    return [draw_trial(seed, index) for index in range(checks.positive_int("trials", trials))]


def suite(
    name: str, trials: int | None = None, families: Sequence[str] | None = None
) -> list[tuple[str, TrialSpec]]:
    """The named suite as (trial name, spec) pairs, e.g. ``("drawer-0007", spec)``.

    Args:
        name: one of :data:`SUITES`.
        trials: only the first ``trials`` (1 … the suite's size); None = all. A prefix is the
            same trials as in the whole suite.
        families: only the trials of these families (names of :data:`FAMILIES`), the same
            trials as in the whole suite; None = all.
    """
    return [(trial.name, trial.spec) for trial in suite_trials(name, trials, families)]


def suite_trials(
    name: str,
    trials: int | None = None,
    families: Sequence[str] | None = None,
    workers: int = 1,
) -> list[SuiteTrial]:
    """:func:`suite` with each trial's draws (:class:`SuiteTrial`), drawn by ``workers``
    processes (each draw checks a start per placement, tens to hundreds of ms): the same
    trials, in the same order, for any number of workers."""
    workers = checks.positive_int("workers", workers)
    definition = suite_def(name)
    count = definition.trials if trials is None else checks.positive_int("trials", trials)
    if count > definition.trials:
        raise ParameterError(
            f"trials must be <= {definition.trials}, the size of suite {name!r}, got {count}"
        )
    chosen = family_names(families)
    order = tuple(FAMILIES)
    indices = [index for index in range(count) if order[index % len(order)] in chosen]
    draw = functools.partial(draw_trial, definition.seed)
    if workers == 1 or len(indices) == 1:
        return [draw(index) for index in indices]
    with runner.worker_pool(workers) as pool:
        return list(pool.map(draw, indices, chunksize=max(1, len(indices) // (8 * workers))))


def family_names(families: Sequence[str] | None) -> list[str]:
    """``families`` checked against :data:`FAMILIES`, or all of them when None."""
    names = list(FAMILIES) if families is None else list(families)
    if not names:
        raise ParameterError("families must name at least one family")
    for name in names:
        family(name)  # ParameterError listing the known ones
    return names


def family_of(name: str) -> str:
    """The family of a suite trial name: ``"door_left-0004"`` → ``"door_left"``."""
    family, _, index = name.rpartition("-")
    if family not in FAMILIES or not index.isdigit():
        raise ParameterError(
            f"trial names must be '<family>-<index>' with a family of {', '.join(FAMILIES)}, "
            f"got {name!r}"
        )
    return family


# ------------------------------------------------------------------------------ describing


def suite_description(
    name: str, trials: int | None = None, families: Sequence[str] | None = None
) -> dict[str, Any]:
    """The seed, size and ranges of the named suite, JSON-ready (for ``summary.json``)."""
    definition = suite_def(name)
    return {
        "name": name,
        "seed": definition.seed,
        "trials": definition.trials if trials is None else trials,
        "families": {
            chosen: describe_family(FAMILIES[chosen]) for chosen in family_names(families)
        },
        "front_x_m": FRONT_X_M,
        "forward_m": [-FORWARD_M, FORWARD_M],
        "lateral_m": [-LATERAL_M, LATERAL_M],
        "yaw_deg": [-math.degrees(YAW_RAD), math.degrees(YAW_RAD)],
        "d0_error_deg": [math.degrees(bound) for bound in D0_ERROR_RAD],
        "d0_roll_deg": [-180.0, 180.0],
        "v_d_m_s": V_D_M_S,
        "window_s": WINDOW_S,
        "placement_attempts": PLACEMENT_ATTEMPTS,
        "mechanism_attempts": MECHANISM_ATTEMPTS,
    }
