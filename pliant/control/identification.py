"""Online identification of a one-DoF mechanism from the hand's path: its type and geometry.

A hinged mechanism moves its handle on a circle about the hinge axis, a sliding one on a line
(Sec. I of the paper: "restriction of movement to one-DoF manifolds"). The
:class:`ArticulationIdentifier` watches the hand's position tick by tick, keeps a bounded,
decimated record of its path and fits both models to it (:func:`pliant.control.articulation.
fit_models`): the type (prismatic or revolute) with a probability, the axis, the centre and
radius or the line, each with its standard deviation. It is an observer: no controller of
pliant steers along its estimate yet (``docs/controller.md``, "Identification").

Cost: a tick is a few float operations (the position summed into the current piece of path);
a tick that ends a piece (one every ``point_spacing_m`` of hand travel, doubling as the record
fills) refits on at most ``capacity`` points. Measured on the 2-core development machine:
``python benchmarks/identification.py``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pliant.control import checks, inputs
from pliant.control.articulation import CircleFit, LineFit, fit_models
from pliant.errors import ParameterError


class ArticulationType(enum.Enum):
    """The model of a one-DoF mechanism: it slides (a line) or turns (a circle)."""

    PRISMATIC = "prismatic"
    REVOLUTE = "revolute"


class ArticulationEstimate(NamedTuple):
    """What the path says the mechanism is, at one refit (world frame).

    ``line`` and ``circle`` are both models fitted to the same points; ``type`` says which
    one the evidence favours. The axis of the mechanism is ``circle.axis`` (a hinge) or
    ``line.direction`` (a slide).
    """

    type: ArticulationType  # the more probable model
    revolute_probability: float  # P(revolute | path) in [0, 1], equal priors by default
    type_confidence: float  # the probability of ``type``, in [0.5, 1]
    line: LineFit  # the line fitted to the path
    circle: CircleFit | None  # the circle (None: the path is straight to round-off)
    log_bayes_factor: float  # ln p(path | revolute) / p(path | prismatic)
    points: int  # path points fitted
    path_length_m: float  # length of the polyline through them [m]
    point_spacing_m: float  # the spacing of the newest points [m]


@dataclass(frozen=True, eq=False)
class ArticulationIdentifierParams:
    """The path record and the model prior of an :class:`ArticulationIdentifier`.

    Attributes:
        point_spacing_m: length of the first pieces the path is cut into, one point each [m],
            > 0. Default 5 mm: ten times the 0.3 mm position noise one may expect of the hand
            (a compliant grasp), and the first estimate after ``min_points`` of them.
        capacity: most points held, an integer >= 2 ``min_points``. When full, every other
            point is dropped (the newest kept) and the spacing doubles, so the record always
            spans the whole path at bounded memory and refit cost. Default 64: 32 cm of path
            at the first spacing, 64 cm at the second, 1.28 m at the third (a 0.9 m door
            opened 80°).
        min_points: points before the first estimate, an integer >= 4 (a circle and its noise
            need them). Default 6: the first estimate after 2.5 cm of path.
        min_noise_m: floor of the path's noise estimate [m], > 0: a path fitted exactly is
            not taken as exact. Default 0.3 mm.
        min_radius_m: smallest radius of a revolute's handle circle [m], > 0. Default 10 cm:
            a handle nearer its hinge is rare on furniture.
        max_radius_m: largest radius of a revolute's handle circle [m], > ``min_radius_m``; a
            path bending less than this is evidence for a slide. Default 2.5 m: above any
            hinged furniture (the benchmark's doors are 0.25–0.9 m). Between the two the prior
            is log-uniform in the radius.
        prior_revolute: prior probability of a revolute, in (0, 1). Default 0.5.
        grasp_compliance_m_n: the compliance between the hand and the handle [m/N], >= 0: the
            handle is taken at ``p_hand + c f``, with ``f`` the contact force on the hand (a
            grasp spring of stiffness 1 / c pulls the hand towards the handle with ``f``).
            Default 0: the hand's own path. A compliant grasp moves the hand off the handle's
            path by ``f / k`` (2 mm at 20 N on 10⁴ N/m), and the force changes most as a latch
            breaks away: on the paper's drawer the uncorrected path bends by a few millimetres
            over its first 15 cm, enough for a 1–3 m circle to fit better than a line.
    """

    point_spacing_m: float = 0.005
    capacity: int = 64
    min_points: int = 6
    min_noise_m: float = 3e-4
    min_radius_m: float = 0.1
    max_radius_m: float = 2.5
    prior_revolute: float = 0.5
    grasp_compliance_m_n: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "point_spacing_m", checks.positive("point_spacing_m", self.point_spacing_m))
        min_points = checks.positive_int("min_points", self.min_points)
        if min_points < 4:
            raise ParameterError(f"min_points must be an integer >= 4, got {self.min_points!r}")
        set_(self, "min_points", min_points)
        capacity = checks.positive_int("capacity", self.capacity)
        if capacity < 2 * min_points:
            raise ParameterError(
                f"capacity must be an integer >= 2 * min_points = {2 * min_points} (else "
                f"decimation leaves fewer than min_points), got {self.capacity!r}"
            )
        set_(self, "capacity", capacity)
        set_(self, "min_noise_m", checks.positive("min_noise_m", self.min_noise_m))
        low = checks.positive("min_radius_m", self.min_radius_m)
        set_(self, "min_radius_m", low)
        high = checks.real("max_radius_m", self.max_radius_m)
        if not high > low:
            raise ParameterError(
                f"max_radius_m must be a finite length > min_radius_m = {low:g} m, "
                f"got {self.max_radius_m!r}"
            )
        set_(self, "max_radius_m", high)
        prior = checks.real("prior_revolute", self.prior_revolute, 0.0, 1.0)
        if prior in (0.0, 1.0):
            raise ParameterError(f"prior_revolute must be in (0, 1), got {self.prior_revolute!r}")
        set_(self, "prior_revolute", prior)
        compliance = checks.non_negative("grasp_compliance_m_n", self.grasp_compliance_m_n)
        set_(self, "grasp_compliance_m_n", compliance)

    def build(self) -> ArticulationIdentifier:
        """The identifier these parameters describe."""
        return ArticulationIdentifier(self)


def _probability(log_odds: float) -> float:
    """The logistic function, without overflow for any finite log-odds."""
    if log_odds >= 0.0:
        return 1.0 / (1.0 + math.exp(-log_odds))
    odds = math.exp(log_odds)
    return odds / (1.0 + odds)


class ArticulationIdentifier:
    """Hand positions → the mechanism's type, axis, centre and radius or line, online.

    Path record: the handle's position, ``p_hand + c f`` (``c`` the grasp's compliance, 0 by
    default: the hand's), is cut into pieces. A piece starts at an anchor (the first position
    after reset, then the position that ended the previous piece) and ends at the first
    position at least the current spacing from the anchor; its point is the time-weighted mean
    of the positions sampled during it (``Σ p dt / Σ dt``, which divides i.i.d. position noise
    by the square root of the samples per piece). When ``capacity`` points are held, every
    other one is dropped, keeping the newest, and the spacing doubles: the record spans the
    whole path since reset in at most ``capacity`` points, about evenly spaced along it (the
    kept points two old pieces apart, the new ones one piece of the doubled spacing).

    Refit: each time a point is stored and at least ``min_points`` are held,
    :func:`~pliant.control.articulation.fit_models` fits the line and the circle and weighs
    them; the estimate holds until the next refit.

    State: the current piece, the points, the spacing, the estimate.
    """

    def __init__(self, params: ArticulationIdentifierParams) -> None:
        self.params = params
        self._prior_log_odds = math.log(params.prior_revolute / (1.0 - params.prior_revolute))
        self._compliance = params.grasp_compliance_m_n
        self.reset()

    def reset(self) -> None:
        """Forget the path (a new operation starts)."""
        self._anchor: tuple[float, float, float] | None = None  # start of the piece [m]
        self._sum = [0.0, 0.0, 0.0]  # (3,) Σ p dt over the piece [m·s]
        self._duration_s = 0.0  # Σ dt over the piece [s]
        self._points: list[tuple[float, float, float]] = []  # path points, oldest first [m]
        self._spacing_m = self.params.point_spacing_m
        self._spacing_sq = self._spacing_m**2
        self._estimate: ArticulationEstimate | None = None
        self._fits = 0
        self._handle: tuple[float, float, float] | None = None  # the last step's handle [m]

    @property
    def points(self) -> np.ndarray:
        """The stored path points, oldest first, shape (n, 3) with n <= ``capacity`` [m]."""
        return np.array(self._points, dtype=float).reshape(-1, 3)

    @property
    def estimate(self) -> ArticulationEstimate | None:
        """The latest estimate (None before ``min_points`` points are held)."""
        return self._estimate

    @property
    def handle_m(self) -> tuple[float, float, float] | None:
        """The handle's position of the last step, ``p_hand + c f`` [m] (None before one)."""
        return self._handle

    @property
    def fits(self) -> int:
        """How many refits since reset (one per stored point from ``min_points`` on)."""
        return self._fits

    def step(
        self, dt: float, p_world_hand: np.ndarray, f_world: np.ndarray | None = None
    ) -> ArticulationEstimate | None:
        """One tick.

        Args:
            dt: time since the previous step [s], > 0 and finite: the weight of this
                position in its piece's mean.
            p_world_hand: measured hand (grasp point) position, world frame, shape (3,) [m],
                finite.
            f_world: contact force the environment exerts on the hand (the conditioned force
                of :class:`pliant.control.wrench.WrenchConditioner`), world frame, shape (3,)
                [N], finite; required when ``grasp_compliance_m_n`` > 0, unused otherwise.

        Returns:
            The latest estimate (None before the first one).

        Raises:
            ParameterError: ``dt`` not a positive finite number, ``p_world_hand`` or
                ``f_world`` not a vector of 3 finite numbers, ``f_world`` missing; the state
                is unchanged.
        """
        if type(dt) is not float:
            dt = inputs.scalar("dt", dt, "s")
        if not 0.0 < dt < math.inf:
            raise ParameterError(f"dt must be a finite number > 0 [s], got {dt!r}")
        px, py, pz = inputs.floats("p_world_hand", p_world_hand, 3, "m")
        compliance = self._compliance
        if compliance:
            if f_world is None:
                raise ParameterError("f_world is required with grasp_compliance_m_n > 0, got None")
            fx, fy, fz = inputs.floats("f_world", f_world, 3, "N")
            px, py, pz = px + compliance * fx, py + compliance * fy, pz + compliance * fz
        if not math.isfinite(px + py + pz):
            raise ParameterError(
                f"p_world_hand and f_world must be finite, got {p_world_hand!r}, {f_world!r}"
            )
        self._handle = (px, py, pz)
        total = self._sum
        total[0] += px * dt
        total[1] += py * dt
        total[2] += pz * dt
        self._duration_s += dt
        anchor = self._anchor
        if anchor is None:
            self._anchor = (px, py, pz)
            return self._estimate
        dx, dy, dz = px - anchor[0], py - anchor[1], pz - anchor[2]
        if dx * dx + dy * dy + dz * dz >= self._spacing_sq:
            self._end_piece(px, py, pz)
        return self._estimate

    def _end_piece(self, px: float, py: float, pz: float) -> None:
        """Store the piece's mean as a path point, start the next piece at ``p``, refit."""
        inv = 1.0 / self._duration_s
        sx, sy, sz = self._sum
        self._points.append((sx * inv, sy * inv, sz * inv))
        self._anchor = (px, py, pz)
        self._sum = [0.0, 0.0, 0.0]
        self._duration_s = 0.0
        points = self._points
        if len(points) > self.params.capacity:
            del points[-2::-2]  # every other point, the newest kept
            self._spacing_m *= 2.0
            self._spacing_sq = self._spacing_m**2
        if len(points) >= self.params.min_points:
            self._refit()

    def _refit(self) -> None:
        """Fit both models to the points and weigh them (:func:`fit_models`): the estimate."""
        params = self.params
        path = np.array(self._points)  # (n, 3)
        models = fit_models(path, params.min_noise_m, params.min_radius_m, params.max_radius_m)
        log_odds = models.log_bayes_factor + self._prior_log_odds
        probability = _probability(log_odds)
        revolute = log_odds > 0.0
        steps = np.diff(path, axis=0)  # (n − 1, 3)
        self._estimate = ArticulationEstimate(
            type=ArticulationType.REVOLUTE if revolute else ArticulationType.PRISMATIC,
            revolute_probability=probability,
            type_confidence=probability if revolute else 1.0 - probability,
            line=models.line,
            circle=models.circle,
            log_bayes_factor=models.log_bayes_factor,
            points=len(path),
            path_length_m=float(np.sqrt((steps * steps).sum(axis=1)).sum()),
            point_spacing_m=self._spacing_m,
        )
        self._fits += 1
