"""A stall probe: when a held direction loads a latch that does not give, sweep it round.

Beyond the paper. Before the first motion the direction ``d`` is the initial guess ``d0``
(Sec. II-B, step 1) and eq. (3) keeps the admittance force along it: only its share
``|f| cos ε`` along the true opening direction, ``ε`` the guess's error, works on the latch.
A catch of ``F_b`` then needs ``F_b / cos ε``: 57 N along the tangent of a heavy latched lid,
taken 48° off, is 85 N of push, above a force limit of 80 N, and the run stops with nothing
moved. A person who feels a lid that does not give tries around the first guess.

:class:`StallProbe` does that around any :class:`~pliant.control.estimator.DirectionSource`.
While the inner source still holds ``d0`` (its estimate not yet trusted) and the force along
``d0`` has reached ``start_force_n``, the direction leaves ``d0`` on a cone about it,

    d(t) = cos α · d0 + sin α · (cos φ · e1 + sin φ · e2),     φ = 2π (t − t_start) / period_s,
    α = cone_rad · clip((f·d0 − start_force_n) / (full_force_n − start_force_n), 0, 1),

with ``e1, e2`` an orthonormal pair across ``d0``. The force keeps rising as the attractor
loads the catch, so the cone opens with it: a small push stays near the guess, a push that
nears the force limit has tried every direction within ``cone_rad`` of it. Eq. (3) turns the
admittance deviation with ``d`` (its share across the new ``d`` is dropped every tick, a loss
of second order in the turn per tick), so the force follows the sweep at its magnitude, and
once the sweep passes within ``ε − α`` of the tangent the catch releases at
``F_b / cos(ε − α)``. When the inner source trusts the motion the probe ends for this run and
the inner estimate is returned from then on. ``α`` only ever grows: a force that drops does
not shrink the cone back.

The inner source keeps its own held ``d0``, so its gates (reversal, retreat) judge the motion
against the guess, not against the sweep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pliant.control import checks
from pliant.control.checks import ArrayLike
from pliant.control.estimator import (
    DirectionEstimate,
    DirectionEstimator,
    DirectionEstimatorParams,
    DirectionSource,
)
from pliant.errors import ParameterError

if TYPE_CHECKING:  # operator.py builds the probe: only the annotation is needed here
    from pliant.control.operator import DirectionSourceParams


@dataclass(frozen=True, eq=False)
class StallProbeParams:
    """The probe and the source it wraps.

    Attributes:
        inner: parameters of the wrapped direction source (its ``build()`` gives it).
        start_force_n: force along ``d0`` at which the sweep starts [N], > 0: above what the
            admittance needs to move a free mechanism, below the supervisor's force limit.
        full_force_n: force along ``d0`` at which the cone is fully open [N], >
            ``start_force_n``.
        cone_rad: the cone's largest half-angle about ``d0`` [rad], in (0, π/2).
        period_s: time of one turn about ``d0`` [s], > 0.
    """

    inner: DirectionSourceParams
    start_force_n: float = 40.0
    full_force_n: float = 70.0
    cone_rad: float = math.radians(45.0)
    period_s: float = 2.0

    def __post_init__(self) -> None:
        if not callable(getattr(self.inner, "build", None)):
            raise ParameterError(
                f"inner must be direction-source parameters with a build() method, got "
                f"{self.inner!r}"
            )
        start = checks.positive("start_force_n", self.start_force_n)
        full = checks.positive("full_force_n", self.full_force_n)
        if full <= start:
            raise ParameterError(
                f"full_force_n must be > start_force_n = {start} N, got {self.full_force_n!r}"
            )
        cone = checks.positive("cone_rad", self.cone_rad, math.pi / 2)
        if cone == math.pi / 2:
            raise ParameterError(f"cone_rad must be in (0, π/2), got {self.cone_rad!r}")
        object.__setattr__(self, "start_force_n", start)
        object.__setattr__(self, "full_force_n", full)
        object.__setattr__(self, "cone_rad", cone)
        object.__setattr__(self, "period_s", checks.positive("period_s", self.period_s))

    def build(self) -> StallProbe:
        """A fresh probe around a fresh inner source."""
        return StallProbe(self)


class StallProbe:
    """A direction source that sweeps the held ``d0`` round a cone while a latch holds
    (module docstring). State: the inner source, the sweep's time, phase and half-angle.

    Args:
        params: the probe and its inner source's parameters.
        compiled: build an inner :class:`~pliant.control.estimator.DirectionEstimator` on the
            compiled path (True), the reference (False) or as ``PLIANT_KERNELS`` says (None);
            another inner source is built by its own ``build()``. The sweep itself is a few
            Python floats a tick.
    """

    def __init__(self, params: StallProbeParams, compiled: bool | None = None) -> None:
        self.params = params
        inner = params.inner
        self.inner: DirectionSource = (
            DirectionEstimator(inner, compiled)
            if type(inner) is DirectionEstimatorParams
            else inner.build()
        )
        self._gain = params.cone_rad / (params.full_force_n - params.start_force_n)
        self._rate = 2.0 * math.pi / params.period_s
        self.reset()

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Reset the inner source (to ``d0``, or its own when None) and stop any sweep."""
        if d0 is None:
            self.inner.reset()
        else:
            self.inner.reset(d0)
        self._done = False  # the inner source trusted the motion: no more probing this run
        self._phase = math.nan  # φ [rad]; NaN until the sweep starts
        self._alpha = 0.0  # α [rad]
        self._d0 = (0.0, 0.0, 0.0)
        self._across = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    @property
    def compiled(self) -> bool:
        """Whether the inner source runs compiled kernels."""
        return bool(getattr(self.inner, "compiled", False))

    @property
    def sweeping(self) -> bool:
        """Whether the direction currently leaves the held ``d0``."""
        return not self._done and not math.isnan(self._phase)

    def step(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None = None,
        f_world: np.ndarray | None = None,
    ) -> DirectionEstimate:
        """One tick of the inner source, its direction swept while a latch holds.

        Args:
            dt: time since the previous tick [s], > 0.
            v_world_hand: measured hand velocity, world frame, shape (3,) [m/s].
            p_world_hand: hand position, shape (3,) [m], passed to the inner source.
            f_world: contact force on the hand, world frame, shape (3,) [N]; None: no sweep.

        Returns:
            The inner estimate, with its direction replaced by the swept one (still
            ``trusted = False``) while the probe runs.
        """
        estimate = self.inner.step(dt, v_world_hand, p_world_hand, f_world)
        if self._done or estimate.trusted or f_world is None:
            self._done = self._done or estimate.trusted
            return estimate
        if math.isnan(self._phase):
            held = estimate.direction
            if -float(held.dot(f_world)) < self.params.start_force_n:
                return estimate
            self._start(held)
        else:
            self._phase += self._rate * dt
        dx, dy, dz = self._d0
        push = -(dx * f_world[0] + dy * f_world[1] + dz * f_world[2])  # f is on the hand
        self._alpha = max(
            self._alpha, min(self.params.cone_rad, self._gain * (push - self.params.start_force_n))
        )
        (ax, ay, az), (bx, by, bz) = self._across
        c, s = math.cos(self._phase), math.sin(self._phase)
        ca, sa = math.cos(self._alpha), math.sin(self._alpha)
        ux, uy, uz = c * ax + s * bx, c * ay + s * by, c * az + s * bz
        direction = np.array((ca * dx + sa * ux, ca * dy + sa * uy, ca * dz + sa * uz))
        direction.setflags(write=False)
        return DirectionEstimate(direction, estimate.v_filtered, False)

    def _start(self, held: np.ndarray) -> None:
        """Begin the sweep about the held direction (unit, shape (3,))."""
        d0 = np.asarray(held, dtype=float)
        helper = np.eye(3)[int(np.argmin(np.abs(d0)))]  # the axis least along d0
        e1 = np.cross(d0, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(d0, e1)
        self._d0 = tuple(d0.tolist())
        self._across = (tuple(e1.tolist()), tuple(e2.tolist()))
        self._phase = 0.0
