"""The task-space operator of Fig. 2: one object per control tick composing Sec. II-A to II-C.

Per tick, in this order (the data flow of ``docs/controller.md``)::

    raw F/T reading ──► WrenchConditioner ──► (f, m) world, at the grasp point
    hand velocity   ──► DirectionEstimator ──► d (Sec. II-C, III-B)
    f, d            ──► TranslationalAdmittance ──► ṗ_c   (eq. 1–3)
    m               ──► RotationalFollower ──► ω_d        (eq. 4)

and the output is the desired hand twist ``ẋ_d = (ṗ_c, ω_d)`` in world coordinates, which the
caller turns into joint commands (:mod:`pliant.control.ik`, :mod:`pliant.control.joint_pd`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

from pliant.control import checks, inputs, paths
from pliant.control.admittance import TranslationalAdmittance, TranslationalAdmittanceParams
from pliant.control.checks import ArrayLike
from pliant.control.estimator import (
    DirectionEstimate,
    DirectionEstimator,
    DirectionEstimatorParams,
    DirectionSource,
)
from pliant.control.probe import StallProbe, StallProbeParams
from pliant.control.rotation import RotationalFollower, RotationalFollowerParams
from pliant.control.wrench import WrenchConditioner, WrenchConditioningParams
from pliant.errors import ParameterError


class DirectionSourceParams(Protocol):
    """Parameters of a direction source: frozen, validated, and able to build it."""

    def build(self) -> DirectionSource:
        """A fresh direction source."""
        ...


@dataclass(frozen=True, eq=False)
class OperatorParams:
    """Everything the task-space operator needs; one parameter set serves every mechanism.

    Attributes:
        v_d_m_s: attractor speed v_d [m/s], in (0, 0.5]; the paper uses 0.01–0.05.
        estimator: where the direction d comes from: the paper's estimator
            (:class:`DirectionEstimatorParams`: window T_MA, d0, gates) or any parameters
            whose ``build()`` returns a :class:`pliant.control.estimator.DirectionSource`.
        translation: target impedance of eq. (1) and the eq. (3) switch.
        rotation: zero-stiffness rotational admittance of eq. (4).
        conditioning: F/T sensor → world wrench at the grasp point.
    """

    v_d_m_s: float
    estimator: DirectionSourceParams
    translation: TranslationalAdmittanceParams = field(
        default_factory=TranslationalAdmittanceParams
    )
    rotation: RotationalFollowerParams = field(default_factory=RotationalFollowerParams)
    conditioning: WrenchConditioningParams = field(default_factory=WrenchConditioningParams)

    def __post_init__(self) -> None:
        object.__setattr__(self, "v_d_m_s", checks.positive("v_d_m_s", self.v_d_m_s, 0.5))
        if not callable(getattr(self.estimator, "build", None)):
            raise ParameterError(
                "estimator must be direction-source parameters with a build() method, e.g. "
                f"DirectionEstimatorParams, got {self.estimator!r}"
            )
        for name, kind in (
            ("translation", TranslationalAdmittanceParams),
            ("rotation", RotationalFollowerParams),
            ("conditioning", WrenchConditioningParams),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(f"{name} must be a {kind.__name__}")


class OperatorOutput(NamedTuple):
    """The desired twist of one tick and what produced it (all world frame)."""

    twist: np.ndarray  # (6,) desired hand twist (ṗ_c [m/s], ω_d [rad/s])
    direction: np.ndarray  # (3,) estimated motion direction d (unit)
    direction_trusted: bool  # d comes from the measured motion (False: the held d0)
    wrench: np.ndarray  # (6,) conditioned wrench on the hand at the grasp point [N, N·m]
    f_parallel_n: float  # force component along d [N]
    f_perp_n: np.ndarray  # (3,) force component across d [N]
    delta_p: np.ndarray  # (3,) admittance deviation Δp = p_c − p_d [m]
    v_filtered: np.ndarray  # (3,) SMA of the measured hand velocity [m/s]


class MechanismOperator:
    """Composes conditioning, estimation, admittance and force-follow for one tick.

    Stateful (filters, the SMA, the admittance deviation) but owns no robot: kinematics and
    sensors stay with the caller.

    Args:
        params: the operator's parameters.
        compiled: run the estimator (the paper's, :class:`DirectionEstimatorParams`, alone or
            inside the stall probe of :class:`~pliant.control.probe.StallProbeParams`; another
            direction source is built by its own ``build()``), the admittance and the
            force-follow as the numba kernels of :mod:`pliant.control.tick_kernels` (True),
            as the reference (False), or as ``PLIANT_KERNELS`` says (None;
            :mod:`pliant.control.paths`).

    Attributes:
        fused: whether :meth:`advance_sensor` is one kernel (the compiled path with the paper's
            estimator: :func:`pliant.control.tick_kernels.operator_step`).
    """

    def __init__(self, params: OperatorParams, compiled: bool | None = None) -> None:
        self.params = params
        compiled = paths.chosen(compiled)
        self._kernels = paths.tick_kernels() if compiled else None
        self.conditioner = WrenchConditioner(params.conditioning, compiled)
        estimator = params.estimator
        self.estimator: DirectionSource
        if type(estimator) is DirectionEstimatorParams:
            self.estimator = DirectionEstimator(estimator, compiled)
        elif type(estimator) is StallProbeParams:  # the gated estimator inside, on this path
            self.estimator = StallProbe(estimator, compiled)
        else:
            self.estimator = estimator.build()
        self.translation = TranslationalAdmittance(params.translation, compiled)
        self.rotation = RotationalFollower(params.rotation, compiled)
        self._v_d = params.v_d_m_s
        # The compiled tick is one kernel over the blocks' state arrays (tick_kernels.
        # operator_step; operator_tail for another direction source): their tables.
        translation, rotation = params.translation, params.rotation
        self._tables = np.array(
            (
                translation.stiffness_n_m,
                translation.damping_n_s_m,
                translation.M_inv,
                rotation.damping_nm_s_rad,
                rotation.M_inv,
            )
        )  # (5, 3, 3)
        self._project = translation.project
        estimator = self.estimator
        self.fused = compiled and isinstance(estimator, DirectionEstimator) and estimator.compiled

    @property
    def compiled(self) -> bool:
        """Whether the tick runs the kernels of :mod:`pliant.control.tick_kernels`."""
        return self._kernels is not None

    @property
    def halted(self) -> bool:
        """Whether the attractor is stopped (see :meth:`halt`)."""
        return self._v_d == 0.0

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Restart: attractor on the hand, estimate back to d0, attractor speed v_d.

        Args:
            d0: the initial direction of this run (Sec. II-B, step 1), shape (3,), non-zero,
                or None for the direction source's own ``d0``; only its hemisphere needs to be
                right.

        The sensor bias is kept: call ``self.conditioner.tare(...)`` to capture a new one.
        """
        self.conditioner.reset()
        if d0 is None:  # a direction source written before reset took d0 still works
            self.estimator.reset()
        else:
            self.estimator.reset(d0)
        self.translation.reset()
        self.rotation.reset()
        self._v_d = self.params.v_d_m_s

    def reverse(self, d0: ArrayLike) -> None:
        """Start the operation back the way it came, keeping the sensor's bias and filters:
        the direction source restarts from ``d0`` (for closing, minus the last estimate), the
        attractor restarts on the hand (Δp = 0) at speed v_d, the force-follow from rest.

        Args:
            d0: the initial direction of the reversed operation, shape (3,), non-zero, world.
        """
        self.estimator.reset(checks.unit_vector("d0", d0))
        self.translation.reset()
        self.rotation.reset()
        self._v_d = self.params.v_d_m_s

    def halt(self) -> None:
        """Stop the attractor (v_d = 0) and stay compliant: the hand settles where the
        admittance balances the contact force, instead of pushing further."""
        self._v_d = 0.0

    def step(
        self,
        dt: float,
        wrench_sensor: ArrayLike,
        R_world_sensor: ArrayLike,
        v_world_hand: ArrayLike,
        p_world_hand: ArrayLike | None = None,
    ) -> OperatorOutput:
        """One control tick from a raw F/T reading.

        Args:
            dt: timestep in [s], > 0.
            wrench_sensor: raw F/T reading (f [N], m [N·m]) in sensor coordinates, shape (6,).
            R_world_sensor: orientation of the sensor, shape (3, 3).
            v_world_hand: measured linear velocity of the grasp point, world frame, shape (3,).
            p_world_hand: measured position of the grasp point, world frame, shape (3,) [m]
                (needed by direction sources that fit the hand's path; None otherwise).

        Returns:
            The desired twist and diagnostics.

        Raises:
            ParameterError: an input of the wrong shape or type (lists and tuples are taken as
                vectors). Values are not checked: a controller's supervisor screens them
                (:class:`~pliant.control.cartesian.CartesianController`).
        """
        if not inputs.is_array(wrench_sensor, (6,)):
            wrench_sensor = inputs.vector("wrench_sensor", wrench_sensor, 6, "N, N·m")
        if not inputs.is_array(R_world_sensor, (3, 3)):
            R_world_sensor = inputs.array("R_world_sensor", R_world_sensor, (3, 3), "rotation")
        v_world_hand, p_world_hand = _hand(v_world_hand, p_world_hand)
        return self.advance_sensor(dt, wrench_sensor, R_world_sensor, v_world_hand, p_world_hand)

    def step_wrench(
        self,
        dt: float,
        wrench: ArrayLike,
        v_world_hand: ArrayLike,
        p_world_hand: ArrayLike | None = None,
    ) -> OperatorOutput:
        """One control tick from an already conditioned wrench (the conditioner is not used).

        Args:
            dt: timestep in [s], > 0.
            wrench: the wrench the environment exerts on the hand (f [N], m [N·m]), world
                frame, moment about the grasp point, shape (6,): what
                :class:`~pliant.control.wrench.WrenchConditioner` gives, or a robot's own
                compensated F/T signal.
            v_world_hand: measured linear velocity of the grasp point, world frame, shape (3,).
            p_world_hand: measured position of the grasp point, world frame, shape (3,) [m]
                (as in :meth:`step`).

        Returns:
            The desired twist and diagnostics.

        Raises:
            ParameterError: as :meth:`step`.
        """
        if not inputs.is_array(wrench, (6,)):
            wrench = inputs.vector("wrench", wrench, 6, "N, N·m")
        v_world_hand, p_world_hand = _hand(v_world_hand, p_world_hand)
        return self.advance(dt, wrench, v_world_hand, p_world_hand)

    def advance(
        self,
        dt: float,
        wrench: np.ndarray,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None,
    ) -> OperatorOutput:
        """:meth:`step_wrench` without the input checks, for the controllers' 1 kHz tick:
        float64 arrays of the shapes (6,), (3,) and (3,) or None, finite. The returned
        ``wrench`` is the array passed in."""
        f = wrench[:3]
        estimate = self.estimator.step(dt, v_world_hand, p_world_hand, f)
        if self._kernels is not None:
            return self._compiled_tail(dt, wrench, estimate)
        d = estimate.direction
        # Admittance and force-follow on Python floats: cheaper than numpy's per-call overhead
        # for 3-vectors, and the same operations, so the same bits.
        fx, fy, fz, mx, my, mz = wrench.tolist()
        dx, dy, dz = d.tolist()
        pdot_c, _ = self.translation.advance(dt, (fx, fy, fz), (dx, dy, dz), self._v_d)
        omega = self.rotation.advance(dt, (mx, my, mz))
        # numpy's dot, the BLAS kernel of d @ f at less call overhead (a Python sum rounds
        # differently)
        f_par = float(d.dot(f))
        return OperatorOutput(
            np.array(pdot_c + omega),
            d,
            estimate.trusted,
            wrench,
            f_par,
            np.array((fx - f_par * dx, fy - f_par * dy, fz - f_par * dz)),
            self.translation.delta_p,
            estimate.v_filtered,
        )

    def advance_sensor(
        self,
        dt: float,
        wrench_sensor: np.ndarray,
        R_world_sensor: np.ndarray,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None,
    ) -> OperatorOutput:
        """:meth:`step` without the input checks, for the controllers' 1 kHz tick: float64
        arrays of the shapes (6,), (3, 3), (3,) and (3,) or None, finite. On the compiled path
        with the paper's estimator, one kernel (:func:`pliant.control.tick_kernels.
        operator_step`)."""
        if not self.fused:
            wrench = self.conditioner.step(dt, wrench_sensor, R_world_sensor)
            return self.advance(dt, wrench, v_world_hand, p_world_hand)
        translation, rotation = self.translation, self.rotation
        if not 0.0 < dt <= translation._dt_max:  # checked before any state changes
            translation._refuse(dt)
        if not dt < rotation._dt_max:
            rotation._refuse(dt)
        estimator = self.estimator
        constants, ring, sums, ints, judged_ring, judged_sums, judged_ints, state = (
            estimator._kernel_state()
        )
        out = np.empty(22)
        status = self._kernels.operator_step(
            dt,
            wrench_sensor,
            R_world_sensor,
            v_world_hand,
            self._v_d,
            self.conditioner._state,
            constants,
            ring,
            sums,
            ints,
            judged_ring,
            judged_sums,
            judged_ints,
            state,
            self._tables,
            self._project,
            translation._state,
            rotation._omega,
            out,
        )
        direction, trusted = estimator._kernel_result(status)
        return OperatorOutput(
            out[6:12],
            direction,
            trusted,
            out[0:6],
            out.item(21),
            out[12:15],
            out[15:18],
            out[18:21],
        )

    def _compiled_tail(
        self, dt: float, wrench: np.ndarray, estimate: DirectionEstimate
    ) -> OperatorOutput:
        """:meth:`advance` after the estimate, through :func:`pliant.control.tick_kernels.
        operator_tail`."""
        translation, rotation = self.translation, self.rotation
        if not 0.0 < dt <= translation._dt_max:
            translation._refuse(dt)
        if not dt < rotation._dt_max:
            rotation._refuse(dt)
        d = estimate.direction
        out = np.empty(22)
        out[:6] = wrench
        self._kernels.operator_tail(
            dt, d, self._v_d, self._tables, self._project, translation._state, rotation._omega, out
        )
        return OperatorOutput(
            out[6:12],
            d,
            estimate.trusted,
            wrench,
            out.item(21),
            out[12:15],
            out[15:18],
            estimate.v_filtered,
        )


def _hand(
    v_world_hand: ArrayLike, p_world_hand: ArrayLike | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """The hand's velocity (3,) [m/s] and position (3,) [m] or None, as float64 arrays
    (ParameterError naming the argument otherwise)."""
    if not inputs.is_array(v_world_hand, (3,)):
        v_world_hand = inputs.vector("v_world_hand", v_world_hand, 3, "m/s")
    if p_world_hand is not None and not inputs.is_array(p_world_hand, (3,)):
        p_world_hand = inputs.vector("p_world_hand", p_world_hand, 3, "m")
    return v_world_hand, p_world_hand
