"""Alternative sources of the motion direction ``d``: baselines for the paper's estimator.

The paper sets the attractor velocity ``ṗ_d = v_d d`` from an SMA of the measured hand velocity
(Sec. II-B, II-C; :class:`pliant.control.estimator.DirectionEstimator`). The three sources here
put other answers to "where is the mechanism going?" into the same admittance, so that a
benchmark compares only the direction (``docs/methods.md``):

- :class:`FixedDirection` -- ``d = d0`` forever: admittance without estimation, the "constant
  attractor direction" of Sec. II-B whose contact forces grow as the attractor leaves the path.
- :class:`PathFitDirection` -- a kinematic fit of the hand's recent path, after the equilibrium
  point control of Jain and Kemp (Humanoids 2009, ICRA 2010): a circle (or, when the radius is
  huge or the fit degenerate, a line) through the last centimetres of the path; ``d`` is its
  tangent at the hand.
- :class:`ForceAdaptiveDirection` -- a tangent estimate turned by the force across it, after
  the adaptive force/velocity controllers of Karayiannidis et al. (IROS 2012, ICRA 2013, T-RO
  2016): an ideal constraint's reaction is normal to the true tangent, so a force across the
  estimate means the estimate points into the constraint.

Each is a :class:`pliant.control.estimator.DirectionSource`: built by ``params.build()``, called
as ``step(dt, v_world_hand, p_world_hand, f_world)``, and returning a
:class:`~pliant.control.estimator.DirectionEstimate` whose ``direction`` is always a unit vector
and whose ``v_filtered`` is the time-weighted SMA of the measured hand velocity over
``window_s`` (the supervisor's path length and stall detection read it, whatever the source).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from pliant.control import checks, inputs
from pliant.control.articulation import Circle, Line, fit_path
from pliant.control.checks import ArrayLike
from pliant.control.estimator import (
    DirectionEstimate,
    MovingAverage,
    MovingAverageParams,
    check_source_fields,
    initial_direction,
)
from pliant.errors import ParameterError


def _velocity_average(window_s: float, nominal_dt_s: float) -> MovingAverage:
    """The SMA of the measured hand velocity that every source reports as ``v_filtered``."""
    return MovingAverage(MovingAverageParams(window_s, size=3, nominal_dt_s=nominal_dt_s))


def _frozen_unit(x: float, y: float, z: float) -> np.ndarray:
    """A read-only (3,) array of an already unit vector."""
    array = np.array((x, y, z))
    array.setflags(write=False)
    return array


# --------------------------------------------------------------------------------------- fixed


@dataclass(frozen=True, eq=False)
class FixedDirectionParams:
    """A constant attractor direction: admittance without estimation (Sec. II-B).

    Attributes:
        window_s: window of the SMA reported as ``v_filtered`` [s], > 0.
        d0: the direction, shape (3,), non-zero; stored normalised.
        nominal_dt_s: expected control period [s], > 0; sizes the SMA buffer only.
    """

    window_s: float
    d0: ArrayLike
    nominal_dt_s: float = 1e-3

    def __post_init__(self) -> None:
        check_source_fields(self)

    def build(self) -> FixedDirection:
        """The direction source these parameters describe."""
        return FixedDirection(self)


class FixedDirection:
    """``d = d0`` at every tick; ``trusted`` is always False (nothing is estimated).

    Sec. II-B: with a constant attractor direction the mechanism still moves if ``d0`` is in the
    right hemisphere, but the attractor leaves the constraint further and further and the
    contact forces grow. State: the SMA of the measured velocity only.
    """

    def __init__(self, params: FixedDirectionParams) -> None:
        self.params = params
        self._sma = _velocity_average(params.window_s, params.nominal_dt_s)
        self._d0 = params.d0  # (3,) read-only, the direction of this run

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Empty the velocity SMA and hold ``d0`` (3,) (default ``params.d0``) from now on."""
        self._sma.reset()
        self._d0 = initial_direction(self.params.d0, d0)

    def step(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None = None,
        f_world: np.ndarray | None = None,
    ) -> DirectionEstimate:
        """One tick.

        Args:
            dt: time since the previous step [s], > 0.
            v_world_hand: measured hand velocity, world frame, shape (3,) [m/s], finite.
            p_world_hand: unused (accepted so that every direction source is called alike).
            f_world: unused, as ``p_world_hand``.

        Returns:
            ``d0`` (the same read-only array every tick), the velocity SMA, ``trusted`` False.
        """
        return DirectionEstimate(
            self._d0,
            self._sma.step(dt, inputs.floats("v_world_hand", v_world_hand, 3, "m/s")),
            False,
        )


# ------------------------------------------------------------------------------------ path fit


@dataclass(frozen=True, eq=False)
class PathFitDirectionParams:
    """A circle (or line) fitted to the hand's recent path, after Jain and Kemp's EPC.

    Jain and Kemp ("Pulling open novel doors and drawers with equilibrium point control",
    Humanoids 2009) estimate the mechanism's kinematics on line by fitting a circle to the
    trajectory of the end effector, a very large radius meaning a drawer, and move the
    equilibrium point along the estimated tangent. Here the fit is in 3-D (best plane, then a
    circle in it) and ``d`` is the fitted tangent at the hand (:class:`PathFitDirection`).

    Attributes:
        window_s: window of the SMA reported as ``v_filtered`` [s], > 0.
        d0: direction held until ``min_points`` path points are stored, shape (3,), non-zero;
            stored normalised. Only its hemisphere needs to be right.
        point_spacing_m: length of the pieces the path is cut into, one path point each [m],
            > 0. Default 3 mm: ten times the 0.3 mm position noise one may expect of the hand
            (encoders, a compliant grasp), and a new point (and refit) every 0.06–0.3 s at
            v_d = 5–1 cm/s; each point averages the 60–300 positions of its piece.
        history_m: path length covered by the stored points [m], >= (min_points − 1) ·
            point_spacing_m; older points are dropped. Default 8 cm: long enough for the
            curvature of a 0.25–1 m door radius to stand out of the noise (sagitta 0.8–3.2 mm
            over 8 cm), short enough for the fit to follow a path whose curvature changes.
        min_points: points needed before the first fit; until then ``d0`` is held; integer
            >= 3 (a circle needs three). Default 6: 15 mm of path at the default spacing, the
            first fit after 0.3–1.5 s of motion at v_d = 5–1 cm/s.
        max_radius_m: a fitted circle with a larger radius is taken for a straight path and a
            line is fitted instead [m], > 0. Default 3 m: above any hinged furniture, and over
            the 8 cm history the tangent of a 3 m circle is within 0.8° of its chord.
        nominal_dt_s: expected control period [s], > 0; sizes the SMA buffer only.
    """

    window_s: float
    d0: ArrayLike
    point_spacing_m: float = 0.003
    history_m: float = 0.08
    min_points: int = 6
    max_radius_m: float = 3.0
    nominal_dt_s: float = 1e-3

    def __post_init__(self) -> None:
        check_source_fields(self)
        set_ = object.__setattr__
        set_(self, "point_spacing_m", checks.positive("point_spacing_m", self.point_spacing_m))
        min_points = checks.positive_int("min_points", self.min_points)
        if min_points < 3:
            raise ParameterError(f"min_points must be an integer >= 3, got {self.min_points!r}")
        set_(self, "min_points", min_points)
        shortest = (min_points - 1) * self.point_spacing_m
        history = checks.real("history_m", self.history_m)
        if history < shortest:
            raise ParameterError(
                f"history_m must be a finite length >= (min_points - 1) * point_spacing_m "
                f"= {shortest:g} m (else min_points are never held), got {self.history_m!r}"
            )
        set_(self, "history_m", history)
        set_(self, "max_radius_m", checks.positive("max_radius_m", self.max_radius_m))

    def build(self) -> PathFitDirection:
        """The direction source these parameters describe."""
        return PathFitDirection(self)


class PathFitDirection:
    """Hand positions → tangent of a circle (or line) fitted to the recent path.

    Path points: the path is cut into pieces. A piece starts at an anchor (the first position
    after reset, then the position that ended the previous piece) and ends at the first
    position at least ``point_spacing_m`` from the anchor **and** ahead of it (a non-negative
    component along the current ``d``); the piece's path point is the mean of the positions
    sampled during it, which divides i.i.d. position noise by the square root of the samples
    per piece. Because pieces only end ahead, the back-and-forth of a hand pressing on a stuck
    latch ends at most a piece or two instead of storing a zig-zag. Points are kept over the
    last ``history_m`` of path (at least ``min_points`` of them).

    Fit: each time a point is stored and at least ``min_points`` are held, :func:`fit_path`
    fits a circle (best plane by SVD, Kåsa fit in it) or, when the curvature is not
    significant or the radius exceeds ``max_radius_m``, a line. It is oriented along the motion
    (oldest to newest point).

    Output: with a circle, ``d`` is the tangent at the current hand position,
    ``a × (p − c) / |a × (p − c)|`` for the oriented axis ``a`` and the centre ``c`` (a few
    float operations per tick, so ``d`` turns smoothly between refits); with a line, its
    direction. Before the first fit ``d0`` is held and ``trusted`` is False.

    State: the velocity SMA, the current piece, the path points, the model.
    """

    def __init__(self, params: PathFitDirectionParams) -> None:
        self.params = params
        self._sma = _velocity_average(params.window_s, params.nominal_dt_s)
        self._spacing_sq = params.point_spacing_m**2
        self.reset()

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Forget the path and hold ``d0`` (3,) (default ``params.d0``)."""
        self._sma.reset()
        self._anchor: tuple[float, float, float] | None = None  # start of the piece [m]
        self._sum = [0.0, 0.0, 0.0]  # (3,) Σ positions sampled in the piece [m]
        self._count = 0  # positions sampled in the piece
        self._points: deque[tuple[float, float, float]] = deque()  # path points [m]
        self._segments: deque[float] = deque()  # distances between successive points [m]
        self._length = 0.0  # Σ segments [m]
        self._direction = initial_direction(self.params.d0, d0)  # (3,) read-only, the last output
        self._held = tuple(self._direction.tolist())
        self._model: Circle | Line | None = None
        self._circle: tuple[float, ...] | None = None  # (centre, axis) of a Circle model
        self._trusted = False

    @property
    def points(self) -> np.ndarray:
        """The stored path points, oldest first, shape (n, 3) [m]."""
        return np.array(self._points, dtype=float).reshape(-1, 3)

    @property
    def model(self) -> Circle | Line | None:
        """The current fit (None before the first one)."""
        return self._model

    def step(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None = None,
        f_world: np.ndarray | None = None,
    ) -> DirectionEstimate:
        """One tick.

        Args:
            dt: time since the previous step [s], > 0.
            v_world_hand: measured hand velocity, world frame, shape (3,) [m/s], finite.
            p_world_hand: measured hand (grasp point) position, world frame, shape (3,) [m],
                finite; required.
            f_world: unused (accepted so that every direction source is called alike).

        Returns:
            The unit direction, the velocity SMA, and whether a fit has been made.
        """
        if p_world_hand is None:
            raise ParameterError("p_world_hand is required by PathFitDirection, got None")
        v_filtered = self._sma.step(dt, inputs.floats("v_world_hand", v_world_hand, 3, "m/s"))
        px, py, pz = inputs.floats("p_world_hand", p_world_hand, 3, "m")
        total = self._sum
        total[0] += px
        total[1] += py
        total[2] += pz
        self._count += 1
        anchor = self._anchor
        if anchor is None:
            self._anchor = (px, py, pz)
        else:
            dx, dy, dz = px - anchor[0], py - anchor[1], pz - anchor[2]
            hx, hy, hz = self._held
            if (
                dx * dx + dy * dy + dz * dz >= self._spacing_sq
                and dx * hx + dy * hy + dz * hz >= 0.0
            ):
                self._end_piece(px, py, pz)
        circle = self._circle
        if circle is not None:
            cx, cy, cz, ax, ay, az = circle
            rx, ry, rz = px - cx, py - cy, pz - cz
            tx, ty, tz = ay * rz - az * ry, az * rx - ax * rz, ax * ry - ay * rx
            norm_sq = tx * tx + ty * ty + tz * tz
            if norm_sq > 1e-18:  # the hand is off the circle's axis
                inv = 1.0 / math.sqrt(norm_sq)
                self._held = (tx * inv, ty * inv, tz * inv)
                self._direction = _frozen_unit(*self._held)
        return DirectionEstimate(self._direction, v_filtered, self._trusted)

    def _end_piece(self, px: float, py: float, pz: float) -> None:
        """Store the piece's mean as a path point, start the next piece at ``p``, refit."""
        inv = 1.0 / self._count
        sx, sy, sz = self._sum
        point = (sx * inv, sy * inv, sz * inv)
        self._anchor = (px, py, pz)
        self._sum = [0.0, 0.0, 0.0]
        self._count = 0
        points, segments = self._points, self._segments
        if points:
            segment = math.dist(point, points[-1])
            segments.append(segment)
            self._length += segment
        points.append(point)
        min_points = self.params.min_points
        while len(points) > min_points and self._length - segments[0] >= self.params.history_m:
            points.popleft()
            self._length -= segments.popleft()
        if len(points) < min_points:
            return
        model = fit_path(np.array(points), self.params.max_radius_m)
        self._model = model
        self._trusted = True
        if isinstance(model, Circle):
            self._circle = (*model.centre.tolist(), *model.axis.tolist())
        else:
            self._circle = None
            self._held = tuple(model.direction.tolist())
            self._direction = model.direction


# ------------------------------------------------------------------------------ force adaptive


@dataclass(frozen=True, eq=False)
class ForceAdaptiveDirectionParams:
    """A tangent estimate turned by the contact force across it, after Karayiannidis et al.

    Defaults are set for the admittance of ``docs/controller.md`` (D = 150 N·s/m, eq. (3) on)
    and v_d of 1–5 cm/s; the analysis behind them is in ``docs/methods.md``.

    Attributes:
        window_s: window of the SMA of the measured hand velocity [s], > 0; reported as
            ``v_filtered`` and used by the motion gate.
        d0: initial tangent estimate, shape (3,), non-zero; stored normalised. Only its
            hemisphere needs to be right.
        gain_rad_s_n: adaptation gain γ [rad/(s·N)], > 0: a force ``|f⊥|`` (beyond the
            deadband) across the estimate turns it at ``γ |f⊥|`` rad/s. Default 0.2, i.e. 10 N
            turns it at 2 rad/s. With eq. (3) an estimate ``θ`` off the path meets
            ``|f⊥| ≈ D v_d θ``, so it converges with the time constant ``1 / (γ D v_d)``
            (0.7–3.3 s at v_d = 5–1 cm/s) and on a door of radius r lags the tangent by
            ``1 / (γ D r)`` (5.5° at r = 0.35 m) at a normal force of only ``v_d / (γ r)``
            (0.4 N at 3 cm/s). Half the gain doubles the lag; higher gains amplify the sensor
            noise and the turning caused by the mechanism's resistance along the path.
        force_deadband_n: norm of ``f⊥`` below which the estimate is not turned [N], >= 0;
            above it ``f⊥`` is shrunk by this amount (direction kept, continuous). Default
            0.1 N, one sigma of a JR3-class sensor's noise: the conditioner's own deadband
            (0.5 N in our parameter set) already removes the noise at rest, and each newton of
            deadband adds about ``1 / (D v_d)`` rad of lag (0.2 rad at 3 cm/s).
        min_speed_m_s: the estimate is only turned while the SMA of the hand speed is at least
            this [m/s], > 0. Default 4 mm/s (the methods registry uses 0.4 v_d, as for the gated
            estimator). A constraint's reaction is normal to the tangent only while the
            mechanism moves: a latch, a stall or an end stop also resists along the path, and
            seen from a tilted estimate that resistance pushes the estimate further away.
        nominal_dt_s: expected control period [s], > 0; sizes the SMA buffer only.
    """

    window_s: float
    d0: ArrayLike
    gain_rad_s_n: float = 0.2
    force_deadband_n: float = 0.1
    min_speed_m_s: float = 0.004
    nominal_dt_s: float = 1e-3

    def __post_init__(self) -> None:
        check_source_fields(self)
        set_ = object.__setattr__
        set_(self, "gain_rad_s_n", checks.positive("gain_rad_s_n", self.gain_rad_s_n))
        set_(
            self,
            "force_deadband_n",
            checks.non_negative("force_deadband_n", self.force_deadband_n),
        )
        set_(self, "min_speed_m_s", checks.positive("min_speed_m_s", self.min_speed_m_s))

    def build(self) -> ForceAdaptiveDirection:
        """The direction source these parameters describe."""
        return ForceAdaptiveDirection(self)


class ForceAdaptiveDirection:
    """Contact force → tangent estimate ``t̂``, turned by the force across it.

    An ideal (frictionless) constraint reacts on the moving hand normal to the true tangent.
    If the estimate ``t̂`` is tilted into the constraint, the attractor presses the hand into it
    and the reaction, seen across ``t̂``, points back out; adding it turns ``t̂`` towards the
    tangent. Per tick, with ``f`` the contact force the environment exerts on the hand and
    ``v̄`` the SMA of the measured hand velocity::

        f⊥ = (I − t̂ t̂ᵀ) f,                          the force across the estimate [N]
        if |v̄| ≥ v_min and |f⊥| > δ:
            f⊥ ← (1 − δ / |f⊥|) f⊥                   deadband δ, continuous
            t̂ ← (t̂ + dt γ f⊥) / |t̂ + dt γ f⊥|

    Since ``f⊥ ⊥ t̂`` the step turns ``t̂`` by ``atan(dt γ |f⊥|)`` (≈ ``dt γ |f⊥|``) and the
    normalisation never divides by less than 1. The motion gate ``|v̄| ≥ v_min`` holds ``t̂``
    while the mechanism is stuck (see :class:`ForceAdaptiveDirectionParams`). ``trusted``
    becomes True at the first update.

    State: the velocity SMA, the estimate.
    """

    def __init__(self, params: ForceAdaptiveDirectionParams) -> None:
        self.params = params
        self._sma = _velocity_average(params.window_s, params.nominal_dt_s)
        self._gain = params.gain_rad_s_n
        self._deadband = params.force_deadband_n
        self._min_speed_sq = params.min_speed_m_s**2
        self.reset()

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Back to ``d0`` (3,) (default ``params.d0``), the velocity SMA emptied."""
        self._sma.reset()
        self._direction = initial_direction(self.params.d0, d0)  # (3,) read-only, the last output
        self._held = tuple(self._direction.tolist())
        self._trusted = False

    def step(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None = None,
        f_world: np.ndarray | None = None,
    ) -> DirectionEstimate:
        """One tick.

        Args:
            dt: time since the previous step [s], > 0.
            v_world_hand: measured hand velocity, world frame, shape (3,) [m/s], finite.
            p_world_hand: unused (accepted so that every direction source is called alike).
            f_world: contact force the environment exerts on the hand (the conditioned force
                of :class:`pliant.control.wrench.WrenchConditioner`), world frame, shape (3,)
                [N], finite; required.

        Returns:
            The unit estimate ``t̂``, the velocity SMA, and whether ``t̂`` has been updated.
        """
        if f_world is None:
            raise ParameterError("f_world is required by ForceAdaptiveDirection, got None")
        v_filtered = self._sma.step(dt, inputs.floats("v_world_hand", v_world_hand, 3, "m/s"))
        vx, vy, vz = v_filtered.tolist()
        if vx * vx + vy * vy + vz * vz >= self._min_speed_sq:
            fx, fy, fz = inputs.floats("f_world", f_world, 3, "N")
            tx, ty, tz = self._held
            along = fx * tx + fy * ty + fz * tz
            nx, ny, nz = fx - along * tx, fy - along * ty, fz - along * tz
            across = math.sqrt(nx * nx + ny * ny + nz * nz)
            if across > self._deadband:
                scale = dt * self._gain * (1.0 - self._deadband / across)
                tx, ty, tz = tx + scale * nx, ty + scale * ny, tz + scale * nz
                inv = 1.0 / math.sqrt(tx * tx + ty * ty + tz * tz)
                self._held = (tx * inv, ty * inv, tz * inv)
                self._direction = _frozen_unit(*self._held)
                self._trusted = True
        return DirectionEstimate(self._direction, v_filtered, self._trusted)
