"""What a trial identified of its mechanism, judged against the ground truth, and its statistics.

Beside the controller of every trial runs an :class:`~pliant.control.identification.
ArticulationIdentifier` (an observer: nothing steers along it). :class:`IdentificationRecorder`
feeds it the measured hand position and the conditioned force of each valid tick, keeps the time
and opening of each refit, and at the end judges the last estimate against the mechanism's joint
in the simulated world (:func:`pliant.sim.mechanisms.articulation_truth`) — the ``identified``
object of ``result.json``. For comparison, on the same ticks: the identifier on the hand's own
path (without the grasp correction), and the fit of that path the ``epc`` method makes
(:func:`pliant.control.articulation.fit_path`: Kåsa's circle in the best plane, a line when the
curvature is not significant or the radius above 3 m; Jain and Kemp's EPC, which fits the end
effector's trajectory). :mod:`pliant.experiments.identification_summary` summarizes the
records of a benchmark.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from pliant.control.articulation import Circle, fit_path
from pliant.control.identification import (
    ArticulationEstimate,
    ArticulationIdentifierParams,
    ArticulationType,
)
from pliant.experiments import journal
from pliant.sim.mechanisms import ArticulationTruth, articulation_truth
from pliant.sim.world import World

CONFIDENT = 0.95
"""A type confidence at least this counts as confident (``confident_from_s``)."""

EARLY_TRAVEL_M = 0.05
EARLY_ANGLE_RAD = math.radians(20.0)
"""The opening of a slide, or of a hinge, at which the estimate is judged once more (the
``early`` object): issue 13 asks for the type to be right "once the hand has moved 20° or 5 cm"."""

EPC_MAX_RADIUS_M = 3.0
"""The largest circle the EPC-style fit accepts [m]: :class:`~pliant.control.strategies.
PathFitDirectionParams`' default, the ``epc`` method's."""


class Refit(NamedTuple):
    """When the identifier refitted, and what it said then."""

    t_s: float  # simulated time [s]
    opening: float  # the mechanism's opening then [m or rad]
    type: ArticulationType
    type_confidence: float


def _angle_between_lines_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle between two lines of unit directions ``a``, ``b`` (3,), sense ignored [deg]."""
    cos = abs(float(a @ b))
    return math.degrees(math.acos(min(1.0, cos)))


def _distance_to_axis_m(point: np.ndarray, truth: ArticulationTruth) -> float:
    """The distance of ``point`` (3,) from the true hinge axis [m]."""
    offset = point - truth.centre_m
    across = offset - float(offset @ truth.axis) * truth.axis
    return float(np.linalg.norm(across))


def judge(
    type_: ArticulationType, axis: np.ndarray, radius_m: float | None, truth: ArticulationTruth
) -> dict[str, Any]:
    """An identified type, axis (3,) and radius [m] against the truth.

    Returns:
        ``type_correct``; when it is, ``axis_error_deg`` (the hinge axis, or the slide's line,
        as lines: the sense of the motion is not judged) and, for a revolute,
        ``radius_error_m`` (identified minus true, signed); None where not judged.
    """
    correct = type_.value == truth.type
    radius_error = None
    if correct and truth.radius_m is not None and radius_m is not None:
        radius_error = radius_m - truth.radius_m
    return {
        "type_correct": correct,
        "axis_error_deg": _angle_between_lines_deg(axis, truth.axis) if correct else None,
        "radius_error_m": radius_error,
    }


def _first_lasting(refits: Sequence[Refit], ok: Sequence[bool]) -> Refit | None:
    """The refit from which ``ok`` holds to the last one (None if the last is not ok)."""
    first = None
    for refit, good in zip(reversed(refits), reversed(ok), strict=True):
        if not good:
            break
        first = refit
    return first


class _Track:
    """One identifier fed every valid tick, and its refits."""

    def __init__(self, params: ArticulationIdentifierParams) -> None:
        self.identifier = params.build()
        self.refits: list[Refit] = []

    def tick(
        self, dt: float, p_world_hand: np.ndarray, f_world: np.ndarray, t_s: float, opening: float
    ) -> ArticulationEstimate | None:
        fits = self.identifier.fits
        estimate = self.identifier.step(dt, p_world_hand, f_world)
        if estimate is not None and self.identifier.fits != fits:
            self.refits.append(Refit(t_s, opening, estimate.type, estimate.type_confidence))
        return estimate

    def judged(self, truth: ArticulationTruth) -> dict[str, Any]:
        """The latest estimate's type, confidence, axis and radius, judged (:func:`judge`);
        ``type`` None before the first estimate."""
        estimate = self.identifier.estimate
        if estimate is None:
            return {"type": None}
        axis, radius = _axis_and_radius(estimate)
        return {
            "type": estimate.type.value,
            "type_confidence": estimate.type_confidence,
            "axis": axis.tolist(),
            "radius_m": radius,
            **judge(estimate.type, axis, radius, truth),
        }

    def since(self, truth: ArticulationTruth) -> dict[str, Any]:
        """When the type became right for good (``correct_from_s``, ``correct_from_opening``)
        and right with a confidence of at least :data:`CONFIDENT` (``confident_from_s``)."""
        right = [refit.type.value == truth.type for refit in self.refits]
        sure = [
            ok and refit.type_confidence >= CONFIDENT
            for ok, refit in zip(right, self.refits, strict=True)
        ]
        correct, confident = _first_lasting(self.refits, right), _first_lasting(self.refits, sure)
        return {
            "correct_from_s": None if correct is None else correct.t_s,
            "correct_from_opening": None if correct is None else correct.opening,
            "confident_from_s": None if confident is None else confident.t_s,
        }


class IdentificationRecorder:
    """The identifier of a trial, fed every valid tick, judged at the end and early on.

    Beside it, two baselines on the same ticks: the same identifier without the grasp
    correction (the hand's own path, ``uncorrected``) and the EPC-style fit of that path's
    points (``epc``: EPC fits the end effector's trajectory, which is the hand's).

    Args:
        params: the identifier's parameters (:func:`pliant.experiments.params.
            identifier_params`: the library's, with the simulated grasp's compliance).
        world: the trial's world, at its start: the mechanism's truth is read from it (for
            the judgement only, never for the identifier).
    """

    def __init__(self, params: ArticulationIdentifierParams, world: World) -> None:
        self._track = _Track(params)
        self._uncorrected = _Track(dataclasses.replace(params, grasp_compliance_m_n=0.0))
        self.identifier = self._track.identifier
        self.refits = self._track.refits
        self.truth = articulation_truth(world.model, world.data, world.names)
        prismatic = self.truth.type == ArticulationType.PRISMATIC.value
        self.early_opening = EARLY_TRAVEL_M if prismatic else EARLY_ANGLE_RAD
        self._early: dict[str, Any] | None = None

    def tick(
        self, dt: float, p_world_hand: np.ndarray, f_world: np.ndarray, t_s: float, opening: float
    ) -> None:
        """Feed one valid tick: the measured hand position (3,) [m] and the conditioned
        contact force (3,) [N] the controller used, at simulated time ``t_s`` [s] and opening
        ``opening`` [m or rad] (ground truth, recorded only)."""
        self._track.tick(dt, p_world_hand, f_world, t_s, opening)
        self._uncorrected.tick(dt, p_world_hand, f_world, t_s, opening)
        if self._early is None and opening >= self.early_opening:
            self._early = {"t_s": t_s, "opening": opening, **self._judged()}

    def _judged(self) -> dict[str, Any]:
        """The identifier's estimate now, the uncorrected one's and the EPC-style fit, judged."""
        return {
            **self._track.judged(self.truth),
            "uncorrected": self._uncorrected.judged(self.truth),
            "epc": _epc(self._uncorrected.identifier.points, self.truth),
        }

    def report(self) -> dict[str, Any]:
        """The ``identified`` object of ``result.json``: the last estimate with its
        uncertainties, the mechanism's truth, the errors, when the type became right, the
        same once the handle had moved :data:`EARLY_TRAVEL_M` or :data:`EARLY_ANGLE_RAD`
        (``early``), and the two baselines (``uncorrected``, ``epc``)."""
        sim = self.truth
        truth = {
            "type": sim.type,
            "axis": sim.axis.tolist(),
            "centre_m": None if sim.centre_m is None else sim.centre_m.tolist(),
            "radius_m": sim.radius_m,
        }
        estimate = self.identifier.estimate
        if estimate is None:
            return {"type": None, "points": len(self.identifier.points), "truth": truth}
        report: dict[str, Any] = {**_describe(estimate), "truth": truth, **self._judged()}
        circle = estimate.circle
        revolute = estimate.type is ArticulationType.REVOLUTE and circle is not None
        report["centre_error_m"] = (
            _distance_to_axis_m(circle.centre_m, sim)
            if revolute and report["type_correct"]
            else None
        )
        report.update(self._track.since(sim))
        report["uncorrected"].update(self._uncorrected.since(sim))
        report["early"] = self._early
        return journal.json_ready(report)  # an axis of a degenerate fit may be inf: None


def _axis_and_radius(estimate: ArticulationEstimate) -> tuple[np.ndarray, float | None]:
    """The identified axis (the circle's for a revolute, the line's for a prismatic) and
    radius (a revolute's)."""
    if estimate.type is ArticulationType.REVOLUTE and estimate.circle is not None:
        return estimate.circle.axis, estimate.circle.radius_m
    return estimate.line.direction, None


def _describe(estimate: ArticulationEstimate) -> dict[str, Any]:
    """An estimate as JSON-ready values: the type, its confidence, the chosen model's axis,
    centre or point, radius, with their standard deviations."""
    circle = estimate.circle
    revolute = estimate.type is ArticulationType.REVOLUTE and circle is not None
    line = estimate.line
    return {
        "type": estimate.type.value,
        "type_confidence": estimate.type_confidence,
        "revolute_probability": estimate.revolute_probability,
        "axis": (circle.axis if revolute else line.direction).tolist(),
        "axis_std_deg": math.degrees(circle.axis_std_rad if revolute else line.direction_std_rad),
        "centre_m": circle.centre_m.tolist() if revolute else None,
        "centre_std_m": circle.centre_std_m if revolute else None,
        "radius_m": circle.radius_m if revolute else None,
        "radius_std_m": circle.radius_std_m if revolute else None,
        "point_m": None if revolute else line.point_m.tolist(),
        "noise_m": circle.noise_m if revolute else line.noise_m,
        "points": estimate.points,
        "path_length_m": estimate.path_length_m,
    }


def _epc(points: np.ndarray, truth: ArticulationTruth) -> dict[str, Any]:
    """The EPC-style fit (:func:`fit_path`) of the path points, judged; type None with fewer
    than three points."""
    if len(points) < 3:
        return {"type": None}
    model = fit_path(points, EPC_MAX_RADIUS_M)
    if isinstance(model, Circle):
        type_, axis, radius = ArticulationType.REVOLUTE, model.axis, model.radius_m
    else:
        type_, axis, radius = ArticulationType.PRISMATIC, model.direction, None
    return {"type": type_.value, "axis": axis.tolist(), "radius_m": radius} | judge(
        type_, axis, radius, truth
    )
