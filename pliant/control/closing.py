"""Closing what was opened: the attractor reversed, its speed capped, the closed end stop found.

The controller does not know where closed is (it has no model of the mechanism). Closing is
the same method run backwards (``docs/controller.md`` §9): at the switch the direction source
restarts from ``d0 = −d`` (the last estimate, reversed), the attractor moves along the new
estimate at ``v_d``, and two things are added for the approach to an end stop it cannot see:

- a **speed cap**: the commanded hand velocity along ``d`` is limited to ``max_speed_m_s``.
  In steady state the stiffness along ``d`` (eq. 3 keeps it) holds a mechanism that pulls the
  hand closed (a lid's or an oven door's weight) at ``v_d`` with a lead of ``f / K``, but a
  transient is yielded to at up to ``f / D``: a catch that gives, a spring that releases, the
  reversal itself. Capped, the handle meets the stop at most at the cap, whatever the
  transient. The admittance's state does not depend on the measured hand, so the cap winds
  nothing up.
- an **end-stop detector** (:class:`EndStopDetector`): the hand still (filtered speed below
  ``speed_m_s``) while the mechanism pushes back along ``−d`` with more than ``force_n``, for
  ``time_s``: the mechanism has reached its stop. A latch on the way (a catch of up to 40 N
  near closed) also stops the hand under a rising force, so ``force_n`` sits above the largest
  catch to push through: a stop below it is a catch, pushed on, and one above it the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pliant.control import checks


@dataclass(frozen=True, eq=False)
class ClosingParams:
    """How a reversed operation approaches and detects the closed end stop.

    Attributes:
        max_speed_m_s: the largest commanded hand speed along ``d`` while closing [m/s], > 0,
            at most 0.5. Default 0.05 m/s, the paper's fastest ``v_d``.
        force_n: the force against ``d`` above which a still hand is on the end stop [N], > 0.
            Default 45 N: above the 40 N catches of the suites, below the supervisor's 80 N
            force limit (:class:`~pliant.control.supervisor.SupervisorParams`).
        speed_m_s: the hand counts as still below this filtered speed [m/s], > 0; default
            2 mm/s (the supervisor's stall speed).
        time_s: how long the hand must stay still under that force [s], > 0; default 0.2 s.
    """

    max_speed_m_s: float = 0.05
    force_n: float = 45.0
    speed_m_s: float = 0.002
    time_s: float = 0.2

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "max_speed_m_s", checks.positive("max_speed_m_s", self.max_speed_m_s, 0.5))
        for name in ("force_n", "speed_m_s", "time_s"):
            set_(self, name, checks.positive(name, getattr(self, name)))


class EndStopDetector:
    """Whether a reversed operation has reached an end stop, tick by tick (numpy-free)."""

    def __init__(self, params: ClosingParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Forget the still time: a new approach."""
        self._still_s = 0.0

    @property
    def still_s(self) -> float:
        """How long the hand has been still under the end-stop force so far [s]."""
        return self._still_s

    def step(self, dt: float, f_parallel_n: float, v_filtered: tuple[float, float, float]) -> bool:
        """One tick; True once the hand has been on the end stop for ``time_s``.

        Args:
            dt: timestep [s], > 0.
            f_parallel_n: the contact force along the direction of motion ``d`` [N]
                (negative: the mechanism pushes back).
            v_filtered: the hand's filtered velocity (x, y, z) [m/s], world.
        """
        p = self.params
        vx, vy, vz = v_filtered
        if -f_parallel_n > p.force_n and math.sqrt(vx * vx + vy * vy + vz * vz) < p.speed_m_s:
            self._still_s += dt
        else:
            self._still_s = 0.0
        return self._still_s >= p.time_s
