"""The Cartesian mode: the method for a robot that takes a hand twist (Sec. II-A to II-C, Fig. 2).

A robot with its own Cartesian velocity interface, operational-space controller or IK needs
from the method only the desired hand twist ``ẋ_d`` of each tick. One
:meth:`CartesianController.step` runs, in this order::

    dt, ṗ, p, R, F/T ──► Supervisor.check_inputs   (NaN/inf, dt, F/T range and jumps, stale)
    raw F/T, R        ──► WrenchConditioner          (optional: or a conditioned world wrench)
    ṗ                 ──► direction source ──► d     (Sec. II-C, III-B)
    f, d              ──► TranslationalAdmittance    (eq. 1–3)
    m                 ──► RotationalFollower          (eq. 4)
    wrench, ṗ_filt    ──► Supervisor.step            (force limits, goal, stall)
    ẋ_d               ──► Supervisor.check_outputs   (finite)

and returns ``ẋ_d`` with the supervisor's verdict. What the caller does with each status
(``docs/robot.md``):

- ``running``: send the twist.
- a **compliant stop** (``force_limit``, ``torque_limit``, ``goal_reached``, ``stalled``;
  :attr:`Status.holds_compliant`): the attractor is halted and the admittance still yields;
  keep sending the twist until the hand has settled, then end the operation (release the grasp).
- a **safe stop** (``invalid_input``, ``stale_input``, ``invalid_output``): the twist is zero
  (nothing measured this tick can be trusted); hold the robot still and end the operation.

A stop latches until :meth:`CartesianController.reset`. Inputs of the wrong shape raise
:class:`~pliant.errors.ParameterError` naming the argument before any state changes (lists and
tuples are taken as vectors).

:class:`pliant.control.controller.WholeBodyController` is this object plus a whole-body IK and
a joint PD: it runs its own input check (on the joints) and then :meth:`CartesianController.
advance`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from pliant.control import checks, inputs
from pliant.control.checks import ArrayLike
from pliant.control.closing import ClosingParams, EndStopDetector
from pliant.control.operator import MechanismOperator, OperatorOutput, OperatorParams
from pliant.control.supervisor import Status, Supervisor, SupervisorParams, SupervisorState
from pliant.errors import ParameterError

_EMPTY = np.zeros(0)  # read-only stand-in for an input the Cartesian mode does not have
_EMPTY.setflags(write=False)


@dataclass(frozen=True, eq=False)
class CartesianParams:
    """Everything the Cartesian mode needs.

    Attributes:
        operator: the task-space method (conditioning, direction source, admittance,
            force-follow), e.g. :func:`pliant.control.defaults.operator`.
        supervisor: limits, goal, stall and input checks; the library's
            (:data:`pliant.control.defaults.SUPERVISOR`) by default.
        R_hand_sensor: orientation of the F/T sensor frame in the hand frame, shape (3, 3).
    """

    operator: OperatorParams
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)
    R_hand_sensor: ArrayLike = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        for name, kind in (("operator", OperatorParams), ("supervisor", SupervisorParams)):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(f"{name} must be a {kind.__name__}")
        object.__setattr__(
            self, "R_hand_sensor", checks.rotation_matrix("R_hand_sensor", self.R_hand_sensor)
        )
        max_dt = self.supervisor.max_dt_s
        for block, bound, closed in (
            ("operator.translation", self.operator.translation.max_stable_dt_s, True),
            ("operator.rotation", self.operator.rotation.max_stable_dt_s, False),
        ):
            if max_dt > bound or (max_dt == bound and not closed):
                raise ParameterError(
                    f"supervisor.max_dt_s must be below the stable step of {block} "
                    f"({bound:.6g} s): a tick that long would make it diverge, got {max_dt:g} s"
                )


class CartesianOutput(NamedTuple):
    """The twist of one tick and the verdict on it."""

    twist: np.ndarray  # (6,) hand twist to send (v [m/s], ω [rad/s]), world; zero on a safe stop
    supervisor: SupervisorState  # status (when to stop), reason, path length
    operator: OperatorOutput | None  # None when the inputs were invalid


class CartesianController:
    """The paper's controller down to the hand twist; the robot's own controller tracks it.

    Args:
        params: all parameters.
        compiled: the path of the operator and the supervisor's checks
            (:class:`~pliant.control.operator.MechanismOperator`, :class:`Supervisor`): the
            numba kernels (True), the reference (False) or as ``PLIANT_KERNELS`` says (None).
    """

    def __init__(self, params: CartesianParams, compiled: bool | None = None) -> None:
        if not isinstance(params, CartesianParams):
            raise ParameterError(f"params must be a CartesianParams, got {params!r}")
        self.params = params
        self.operator = MechanismOperator(params.operator, compiled)
        self.supervisor = Supervisor(params.supervisor, compiled)
        self._R_hand_sensor = params.R_hand_sensor
        # A sensor aligned with the hand (the usual mounting) needs no rotation per tick.
        self._sensor_is_hand = bool(np.array_equal(params.R_hand_sensor, np.eye(3)))
        self._end_stop: EndStopDetector | None = None  # while closing (reverse)

    @property
    def closing(self) -> bool:
        """Whether the operation runs reversed towards an end stop (:meth:`reverse`)."""
        return self._end_stop is not None

    def reset(
        self,
        d0: ArrayLike | None = None,
        tare: ArrayLike | None = None,
        R_world_hand: ArrayLike | None = None,
    ) -> None:
        """Start a run: back to running, attractor on the hand, estimate at ``d0``.

        Args:
            d0: the initial direction of this run (Sec. II-B, step 1), shape (3,), non-zero,
                world frame; only its hemisphere needs to be right. None: the direction
                source's own ``d0``.
            tare: a raw F/T reading (6,) [N, N·m], sensor frame, taken with the hand at rest
                and no contact but the tool's weight: the sensor bias is what the tool model
                does not explain, and the next reading's jump is checked against it. None: the
                bias is kept (e.g. when :meth:`step` is given a conditioned wrench).
            R_world_hand: the hand's orientation (3, 3) at the ``tare`` reading (needed with it).

        Raises:
            ParameterError: ``d0``, ``tare`` or ``R_world_hand`` is not of its shape, or a tare
                without its pose, or a tare outside the sensor's range; nothing is changed then.
        """
        d0 = None if d0 is None else checks.unit_vector("d0", d0)
        if tare is not None:
            tare = inputs.vector("tare", tare, 6, "N, N·m")
            if R_world_hand is None:
                raise ParameterError("R_world_hand must be given with tare (the tare's pose)")
            R = checks.rotation_matrix("R_world_hand", R_world_hand) @ self._R_hand_sensor
        self.supervisor.reset(tare)  # refuses a reading out of the sensor's range
        self.operator.reset(d0)
        self._end_stop = None
        if tare is not None:
            self.operator.conditioner.tare(tare, R)

    def reverse(self, d0: ArrayLike, closing: ClosingParams | None = None) -> None:
        """Drive the mechanism back, e.g. closed after opening it, with the same method.

        The direction source restarts from ``d0`` (to close: minus the last estimated
        direction, ``-out.operator.direction``), the attractor from the hand at v_d, the
        supervisor runs again (its limits, and the F/T jump check against the last reading;
        no path-length goal: the operation ends on the end stop); the sensor's tare is kept.
        While reversed the commanded speed along ``d`` is capped and the end stop is detected
        (:mod:`pliant.control.closing`): the hand still under a force against ``d`` above
        ``closing.force_n`` ends the operation as the compliant stop ``goal_reached``. Call
        it once the hand has settled (e.g. half a second after a compliant stop at the
        opening's goal, or after :meth:`MechanismOperator.halt`).

        Args:
            d0: the reversed operation's initial direction, shape (3,), non-zero, world.
            closing: the speed cap and end-stop detection; None: the defaults.

        Raises:
            ParameterError: ``d0`` is not a non-zero 3-vector, or ``closing`` is not a
                :class:`~pliant.control.closing.ClosingParams`; nothing is changed then.
        """
        d0 = checks.unit_vector("d0", d0)
        if closing is None:
            closing = ClosingParams()
        if not isinstance(closing, ClosingParams):
            raise ParameterError(f"closing must be a ClosingParams, got {closing!r}")
        self.supervisor.restart()
        self.operator.reverse(d0)
        self._end_stop = EndStopDetector(closing)

    def advance(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray,
        R_world_hand: np.ndarray | None,
        wrench_sensor: np.ndarray | None,
        wrench_world: np.ndarray | None = None,
    ) -> tuple[OperatorOutput, SupervisorState]:
        """The tick after the input checks: operator, limits, and the attractor halted on a
        compliant stop. For a caller that has run ``self.supervisor.check_inputs`` and found
        the inputs usable (:class:`~pliant.control.controller.WholeBodyController`); float64
        arrays of the shapes of :meth:`step`, exactly one of the two wrenches given."""
        operator = self.operator
        if wrench_world is not None:
            op = operator.advance(dt, wrench_world, v_world_hand, p_world_hand)
        else:
            R = R_world_hand if self._sensor_is_hand else R_world_hand @ self._R_hand_sensor
            if operator.fused:  # one kernel from the raw reading on
                op = operator.advance_sensor(dt, wrench_sensor, R, v_world_hand, p_world_hand)
            else:
                wrench = operator.conditioner.step(dt, wrench_sensor, R)
                op = operator.advance(dt, wrench, v_world_hand, p_world_hand)
        state = self.supervisor.step(dt, op.wrench, op.v_filtered)
        if self._end_stop is not None:
            state = self._approach(dt, op, state)
        status = state.status  # RUNNING tested first: cheaper than the property, every tick
        if status is not Status.RUNNING and status.holds_compliant and not self.operator.halted:
            self.operator.halt()
        return op, state

    def _approach(self, dt: float, op: OperatorOutput, state: SupervisorState) -> SupervisorState:
        """While closing: cap the twist's speed along ``d`` (in place) and stop on the end
        stop."""
        detector = self._end_stop
        cap = detector.params.max_speed_m_s
        d = op.direction
        twist = op.twist
        along = float(twist[:3].dot(d))
        if along > cap:
            twist[:3] -= (along - cap) * d
        if state.status is Status.RUNNING and detector.step(
            dt, op.f_parallel_n, tuple(op.v_filtered.tolist())
        ):
            state = self.supervisor.end_reached(
                f"end stop: hand still under {-op.f_parallel_n:.1f} N against d for "
                f"{detector.still_s:.2f} s"
            )
        return state

    def step(
        self,
        dt: float,
        v_world_hand: ArrayLike,
        p_world_hand: ArrayLike,
        R_world_hand: ArrayLike | None = None,
        *,
        wrench_sensor: ArrayLike | None = None,
        wrench_world: ArrayLike | None = None,
        input_age_s: float = 0.0,
    ) -> CartesianOutput:
        """One control tick.

        Args:
            dt: time since the previous tick in [s]; outside (0, ``supervisor.max_dt_s``] it
                is invalid input (a safe stop). Measure it each tick.
            v_world_hand: measured linear velocity of the grasp point, world frame, shape (3,)
                [m/s] (the direction estimate is made from it, Sec. II-C).
            p_world_hand: measured position of the grasp point, world frame, shape (3,) [m].
            R_world_hand: measured orientation of the hand, shape (3, 3), a proper rotation
                (checked finite, not orthonormal: a tick cannot afford it); needed with
                ``wrench_sensor`` (to rotate the reading into the world), else optional.
            wrench_sensor: the raw F/T reading (f [N], m [N·m]), sensor frame, moment about
                the sensor origin, shape (6,): conditioned by ``params.operator.conditioning``.
            wrench_world: instead, the wrench the environment exerts on the hand, already
                conditioned: world frame, moment about the grasp point, shape (6,) [N, N·m]
                (the supervisor's range and jump checks then apply to it).
            input_age_s: age of the oldest input [s], ≥ 0 (for the staleness check).

        Returns:
            The twist to send (zero on a safe stop) and the supervisor's verdict.

        Raises:
            ParameterError: an input of the wrong shape or type, or not exactly one of the two
                wrenches, or ``wrench_sensor`` without ``R_world_hand``; before any state
                changes.
        """
        if type(dt) is not float:
            dt = inputs.scalar("dt", dt, "s")
        if type(input_age_s) is not float:
            input_age_s = inputs.scalar("input_age_s", input_age_s, "s")
        if not inputs.is_array(v_world_hand, (3,)):
            v_world_hand = inputs.vector("v_world_hand", v_world_hand, 3, "m/s")
        if not inputs.is_array(p_world_hand, (3,)):
            p_world_hand = inputs.vector("p_world_hand", p_world_hand, 3, "m")
        if (wrench_sensor is None) == (wrench_world is None):
            raise ParameterError("step needs exactly one of wrench_sensor and wrench_world")
        if wrench_world is None:
            wrench = wrench_sensor
            if not inputs.is_array(wrench, (6,)):
                wrench = inputs.vector("wrench_sensor", wrench, 6, "N, N·m")
            wrench_sensor = wrench
            if R_world_hand is None:
                raise ParameterError("R_world_hand must be given with wrench_sensor")
        else:
            wrench = wrench_world
            if not inputs.is_array(wrench, (6,)):
                wrench = inputs.vector("wrench_world", wrench, 6, "N, N·m")
            wrench_world = wrench
        if R_world_hand is None:
            rotation = _EMPTY
        else:
            if not inputs.is_array(R_world_hand, (3, 3)):
                R_world_hand = inputs.array("R_world_hand", R_world_hand, (3, 3), "rotation")
            rotation = R_world_hand.reshape(9)  # a view: checked finite with the rest
        state = self.supervisor.check_inputs(
            dt, input_age_s, wrench, p_world_hand, v_world_hand, rotation, hand=True
        )
        if state.status is not Status.RUNNING and not state.status.holds_compliant:
            return CartesianOutput(np.zeros(6), state, None)
        op, state = self.advance(
            dt, v_world_hand, p_world_hand, R_world_hand, wrench_sensor, wrench_world
        )
        state = self.supervisor.check_outputs(op.twist, _EMPTY, _EMPTY)
        if state.status is Status.INVALID_OUTPUT:  # not sent
            return CartesianOutput(np.zeros(6), state, op)
        return CartesianOutput(op.twist, state, op)
