"""Steering by the identified mechanism: the tangent of the fitted circle or line, once trusted.

Beyond the paper (issue 13): after convergence every SMA-based estimate lags the true tangent
of a circle by about ``v_d T_MA / 2r``, and that lag is what leaves a persistent force across a
door's path (``docs/controller.md`` §3, the gain study). The articulation identifier
(:mod:`pliant.control.identification`) knows the path is a circle or a line; its tangent at
the handle does not lag. :class:`ModelTangentDirection` wraps a direction source (the gated
estimator, the fallback) and the identifier and, each tick:

1. steps the fallback and the identifier on the same measured hand (the identifier on the
   handle's position, ``p_hand + c f`` with the grasp's compliance ``c``);
2. uses the model's tangent at the handle -- ``a × r⊥ / |r⊥|`` for a circle of oriented axis
   ``a`` (``r⊥`` the handle's offset from the centre across the axis), the line's direction
   for a line, both oriented along the newest motion -- only if the fallback's estimate is
   trusted, the identifier's type confidence is at least ``min_confidence``, the handle lies
   within ``max(max_deviation_sigmas σ̂, min_deviation_m)`` of the model (σ̂ the fit's noise)
   and the tangent is within ``max_disagreement_rad`` of the fallback's direction;
3. otherwise returns the fallback's estimate: before the first confident fit, while a latch
   holds, and whenever the fit and the motion disagree (a mechanism that is not what it
   seemed);
4. restarts the identifier's record when the handle has stayed off the model for
   ``restart_after_m`` of travel, so that a path made of two different motions is not fitted
   as one (the new record then needs ``min_points`` pieces before it steers again).

``v_filtered`` is always the fallback's (the supervisor reads it). The model's tangent is a
few float operations a tick, the model's floats taken once per refit; the identifier refits
in the tick that stores a point (every 5 mm or more of travel: 0.4 ms median, up to 5 ms,
``benchmarks/identification.py``), which a real robot's 1 kHz loop would move off the tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pliant.control import checks
from pliant.control.checks import ArrayLike
from pliant.control.estimator import DirectionEstimate, DirectionSource
from pliant.control.identification import (
    ArticulationEstimate,
    ArticulationIdentifierParams,
    ArticulationType,
)
from pliant.control.operator import DirectionSourceParams
from pliant.errors import ParameterError


@dataclass(frozen=True, eq=False)
class ModelTangentDirectionParams:
    """The fallback source, the identifier, and when the model's tangent is trusted.

    Attributes:
        fallback: parameters of the direction source used whenever the model is not
            trusted (its ``build()`` gives it), e.g. the gated estimator in its stall probe.
        identifier: the articulation identifier's parameters, with the grasp's compliance
            (``grasp_compliance_m_n``) if the robot knows it.
        min_confidence: the identifier's type confidence at or above which its model may
            steer, in [0.5, 1]. Default 0.95: the confidence the identifier reaches on every
            opened trial of ``smoke`` once the hand has moved 5 cm or 20° (docs/controller.md
            §8).
        max_deviation_sigmas: the handle may lie this many σ̂ (the fit's noise) off the model,
            > 0. Default 4.
        min_deviation_m: ... or this far, whichever is more [m], > 0. Default 2 mm: the
            model is refitted once per stored point (5 mm or more apart), and between refits
            the handle runs ahead of the newest point; a circle fitted to a 5 mm spacing
            extrapolates one piece with well under 2 mm of error for radii above 0.1 m.
        max_disagreement_rad: the model's tangent may differ from the fallback's direction by
            at most this much [rad], in (0, π/2). Default 30°: far beyond the SMA's lag (a few
            degrees), well short of a direction across the path.
        restart_after_m: travel of the handle off the model after which the record restarts
            [m], > 0. Default 2 cm.
    """

    fallback: DirectionSourceParams
    identifier: ArticulationIdentifierParams
    min_confidence: float = 0.95
    max_deviation_sigmas: float = 4.0
    min_deviation_m: float = 0.002
    max_disagreement_rad: float = math.radians(30.0)
    restart_after_m: float = 0.02

    def __post_init__(self) -> None:
        if not callable(getattr(self.fallback, "build", None)):
            raise ParameterError(
                "fallback must be direction-source parameters with a build() method, got "
                f"{self.fallback!r}"
            )
        if not isinstance(self.identifier, ArticulationIdentifierParams):
            raise ParameterError(
                f"identifier must be ArticulationIdentifierParams, got {self.identifier!r}"
            )
        set_ = object.__setattr__
        set_(self, "min_confidence", checks.real("min_confidence", self.min_confidence, 0.5, 1.0))
        for name in ("max_deviation_sigmas", "min_deviation_m", "restart_after_m"):
            set_(self, name, checks.positive(name, getattr(self, name)))
        disagreement = checks.positive(
            "max_disagreement_rad", self.max_disagreement_rad, math.pi / 2
        )
        if disagreement == math.pi / 2:
            raise ParameterError(
                f"max_disagreement_rad must be in (0, π/2), got {self.max_disagreement_rad!r}"
            )
        set_(self, "max_disagreement_rad", disagreement)

    def build(self) -> ModelTangentDirection:
        """The direction source these parameters describe."""
        return ModelTangentDirection(self)


ModelFloats = tuple[bool, tuple[float, ...], tuple[float, float, float], float, float]
"""An estimate as Python floats for the tick: (revolute, the circle's centre or the line's
point (3,), the oriented axis or direction (3,), the radius (0 for a line), the fit's noise)."""


def model_floats(estimate: ArticulationEstimate) -> ModelFloats:
    """The model of ``estimate`` that steers (its circle for a revolute, else its line) as
    floats, computed once per refit."""
    if estimate.type is ArticulationType.REVOLUTE and estimate.circle is not None:
        circle = estimate.circle
        centre = tuple(circle.centre_m.tolist())
        axis = tuple(circle.axis.tolist())
        return True, centre, axis, circle.radius_m, circle.noise_m
    line = estimate.line
    return False, tuple(line.point_m.tolist()), tuple(line.direction.tolist()), 0.0, line.noise_m


def tangent_at(
    model: ModelFloats, hx: float, hy: float, hz: float
) -> tuple[float, float, float, float] | None:
    """The unit tangent of ``model`` at the handle ``(hx, hy, hz)`` [m] and the handle's
    distance from the model [m], ``(tx, ty, tz, deviation)``; None on a circle's axis.

    A circle's tangent is ``a × r⊥ / |r⊥|`` (``r⊥`` the offset from the centre across the
    oriented axis ``a``), a line's its direction; both point along the newest motion.
    """
    revolute, (px, py, pz), (ax, ay, az), radius, _ = model
    rx, ry, rz = hx - px, hy - py, hz - pz
    along = rx * ax + ry * ay + rz * az
    rx, ry, rz = rx - along * ax, ry - along * ay, rz - along * az
    rho = math.sqrt(rx * rx + ry * ry + rz * rz)
    if not revolute:
        return ax, ay, az, rho
    if rho < 1e-9:
        return None
    inv = 1.0 / rho
    tx, ty, tz = (ay * rz - az * ry) * inv, (az * rx - ax * rz) * inv, (ax * ry - ay * rx) * inv
    return tx, ty, tz, math.hypot(rho - radius, along)


class ModelTangentDirection:
    """The fallback's estimate, or the identified model's tangent when it is trusted (module
    docstring). State: the fallback, the identifier, where the handle left the model.

    Attributes:
        steering: whether the last step's direction was the model's tangent.
    """

    def __init__(self, params: ModelTangentDirectionParams) -> None:
        self.params = params
        self.fallback: DirectionSource = params.fallback.build()
        self.identifier = params.identifier.build()
        self._compliance = params.identifier.grasp_compliance_m_n
        self._cos_max = math.cos(params.max_disagreement_rad)
        self.reset()

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Back to ``d0`` (3,) (default: the fallback's own), the path forgotten."""
        self.fallback.reset(d0)
        self.identifier.reset()
        self._off_from: tuple[float, float, float] | None = None  # handle left the model [m]
        self._model: ArticulationEstimate | None = None  # the estimate self._floats is of
        self._floats: ModelFloats | None = None
        self.steering = False

    def step(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None = None,
        f_world: np.ndarray | None = None,
    ) -> DirectionEstimate:
        """One tick.

        Args:
            dt: time since the previous tick [s], > 0.
            v_world_hand: measured hand velocity, world frame, shape (3,) [m/s].
            p_world_hand: measured hand position, world frame, shape (3,) [m]; None: the
                fallback alone.
            f_world: contact force on the hand, world frame, shape (3,) [N]; required for the
                model when the identifier corrects for the grasp's compliance.

        Returns:
            The fallback's estimate, its direction replaced by the model's tangent when the
            model is trusted.
        """
        estimate = self.fallback.step(dt, v_world_hand, p_world_hand, f_world)
        self.steering = False
        if p_world_hand is None or (self._compliance and f_world is None):
            return estimate
        model = self.identifier.step(dt, p_world_hand, f_world)
        params = self.params
        if model is None or not estimate.trusted or model.type_confidence < params.min_confidence:
            return estimate
        if model is not self._model:  # a refit: its floats once
            self._model, self._floats = model, model_floats(model)
        hx, hy, hz = self.identifier.handle_m  # p_hand + c f, as the identifier recorded it
        found = tangent_at(self._floats, hx, hy, hz)
        if found is None:
            return estimate
        tx, ty, tz, deviation = found
        limit = params.max_deviation_sigmas * self._floats[4]
        if deviation > (limit if limit > params.min_deviation_m else params.min_deviation_m):
            self._left_model((hx, hy, hz))
            return estimate
        self._off_from = None
        dx, dy, dz = estimate.direction.tolist()
        if tx * dx + ty * dy + tz * dz < self._cos_max:
            return estimate
        self.steering = True
        return DirectionEstimate(np.array((tx, ty, tz)), estimate.v_filtered, True)

    def _left_model(self, handle: tuple[float, float, float]) -> None:
        """The handle is off the model: note where it left, restart the record once it has
        gone ``restart_after_m`` since."""
        if self._off_from is None:
            self._off_from = handle
            return
        ox, oy, oz = self._off_from
        hx, hy, hz = handle
        if math.dist((ox, oy, oz), (hx, hy, hz)) >= self.params.restart_after_m:
            self.identifier.reset()
            self._off_from = None
