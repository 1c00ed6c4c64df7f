"""The inner joint loop of Sec. II-B: a PD on the integrated joint reference plus feed-forward.

The IK's ``q̇_d`` is integrated into the reference ``q_d``, which the PD tracks::

    q_d ← q_d + q̇_d dt
    τ = D_j (q̇_d − q̇) + P_j (q_d − q) + τ_ff,   clipped to ±torque_max

Encoder velocities are finite differences of quantised angles (Sec. II-C): at 1 kHz one count
of a 4096-count encoder is 1.5 rad/s. Fed straight into ``D_j`` that makes the torque chatter,
so ``q̇`` may first pass a first-order low-pass (``velocity_cutoff_hz``), as joint drives do.

``D_j`` and ``P_j`` are diagonal (one gain per joint, as in the paper); ``τ_ff`` is supplied by
the caller, typically the gravity torque of the robot's model. Base joints (x, y) take forces
[N] where arm joints take torques [N·m]; their gains are then in N/m and N·s/m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pliant.control import checks, paths
from pliant.control.checks import ArrayLike
from pliant.errors import ParameterError, PliantError


@dataclass(frozen=True, eq=False)
class JointPDParams:
    """Per-joint gains and torque limits; n is the length of ``p_gain``.

    Attributes:
        p_gain: P_j, shape (n,), ≥ 0 [N·m/rad].
        d_gain: D_j, scalar or shape (n,), ≥ 0 [N·m·s/rad].
        torque_max: symmetric torque limit, scalar or shape (n,), > 0 [N·m].
        velocity_cutoff_hz: cutoff of the first-order low-pass on the measured q̇ of the D
            term [Hz], > 0, or None to use q̇ as measured.
    """

    p_gain: ArrayLike
    d_gain: ArrayLike
    torque_max: ArrayLike
    velocity_cutoff_hz: float | None = None
    n_joints: int = field(init=False, repr=False)
    torque_min: np.ndarray = field(init=False, repr=False)  # (n,) −torque_max

    def __post_init__(self) -> None:
        shape = np.shape(self.p_gain)
        if len(shape) != 1 or shape[0] == 0:
            raise ParameterError(f"p_gain must have shape (n,) with n >= 1, got shape {shape}")
        n = shape[0]
        p_gain = checks.non_negative_vector("p_gain", self.p_gain, n)
        d_gain = checks.non_negative_vector("d_gain", self.d_gain, n)
        torque_max = checks.positive_vector("torque_max", self.torque_max, n)
        torque_min = -torque_max
        torque_min.setflags(write=False)
        object.__setattr__(self, "p_gain", p_gain)
        object.__setattr__(self, "d_gain", d_gain)
        object.__setattr__(self, "torque_max", torque_max)
        object.__setattr__(self, "n_joints", n)
        object.__setattr__(self, "torque_min", torque_min)
        if self.velocity_cutoff_hz is not None:
            cutoff = checks.positive("velocity_cutoff_hz", self.velocity_cutoff_hz)
            object.__setattr__(self, "velocity_cutoff_hz", cutoff)


class JointPD:
    """PD tracking of the integrated reference ``q_d`` (Sec. II-B).

    State: ``q_d`` (n,), set by :meth:`reset` (required before the first :meth:`step`), and
    the low-passed velocity ``qdot_filtered`` (n,); each step makes new arrays of both.

    Args:
        params: gains, limits and the velocity filter.
        compiled: run the step as the numba kernel :func:`pliant.control.tick_kernels.
            joint_pd_step` (True), as the numpy reference (False), or as ``PLIANT_KERNELS``
            says (None; :mod:`pliant.control.paths`).
    """

    def __init__(self, params: JointPDParams, compiled: bool | None = None) -> None:
        self.params = params
        self._kernels = paths.tick_kernels() if paths.chosen(compiled) else None
        # (4, n) P_j, D_j, −τ_max, τ_max: the compiled step's table
        self._gains = np.array((params.p_gain, params.d_gain, params.torque_min, params.torque_max))
        self._p = params.p_gain
        self._d = params.d_gain
        self._tau_min = params.torque_min
        self._tau_max = params.torque_max
        self._q_d: np.ndarray | None = None
        self._cutoff_rad_s = (
            None if params.velocity_cutoff_hz is None else 2.0 * math.pi * params.velocity_cutoff_hz
        )
        self._alpha_dt = math.nan  # the dt of self._alpha (NaN: none yet)
        self._alpha = 0.0  # low-pass gain 1 − exp(−ω_c dt)
        self.qdot_filtered = np.zeros(params.n_joints)

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs the kernel :func:`pliant.control.tick_kernels.
        joint_pd_step`."""
        return self._kernels is not None

    @property
    def q_d(self) -> np.ndarray:
        """The joint reference ``q_d``, shape (n,) [rad; m for base x, y]."""
        if self._q_d is None:
            raise PliantError("JointPD.reset(q) must be called before q_d is read")
        return self._q_d

    def reset(self, q: np.ndarray) -> None:
        """Start the reference at the configuration ``q`` (n,), so that the PD starts at rest
        (the velocity filter starts at zero)."""
        q_d = np.array(q, dtype=float)
        if q_d.shape != (self.params.n_joints,):
            raise ParameterError(
                f"q must have shape ({self.params.n_joints},), got shape {q_d.shape}"
            )
        if not np.all(np.isfinite(q_d)):
            raise ParameterError(f"q must be finite, got {q_d.tolist()}")
        self._q_d = q_d
        self.qdot_filtered = np.zeros(self.params.n_joints)

    def step(
        self,
        dt: float,
        qdot_d: np.ndarray,
        q: np.ndarray,
        qdot: np.ndarray,
        tau_ff: np.ndarray,
    ) -> np.ndarray:
        """Integrate the reference, then apply the PD law.

        Args:
            dt: timestep in [s], > 0.
            qdot_d: desired joint velocities (the IK output), shape (n,) [rad/s].
            q: measured joint positions, shape (n,) [rad].
            qdot: measured joint velocities, shape (n,) [rad/s] (low-passed first if
                ``velocity_cutoff_hz`` is set).
            tau_ff: feed-forward torques (e.g. gravity), shape (n,) [N·m].

        Returns:
            The commanded torques τ, shape (n,) [N·m], within ±torque_max.
        """
        if not 0.0 < dt < math.inf:
            raise ParameterError(f"dt must be a finite timestep > 0 s, got {dt!r}")
        if self._q_d is None:
            raise PliantError("JointPD.reset(q) must be called before step")
        if self._cutoff_rad_s is not None and dt != self._alpha_dt:
            self._alpha = 1.0 - math.exp(-self._cutoff_rad_s * dt)  # kept while dt is unchanged
            self._alpha_dt = dt
        if self._kernels is not None:
            return self._compiled_step(dt, qdot_d, q, qdot, tau_ff)
        if self._cutoff_rad_s is not None:
            change = qdot - self.qdot_filtered
            change *= self._alpha
            qdot = self.qdot_filtered + change
            self.qdot_filtered = qdot
        q_d = qdot_d * dt  # (n,)
        q_d += self._q_d
        self._q_d = q_d
        # τ = D (q̇_d − q̇) + P (q_d − q) + τ_ff, in place (same operations, fewer temporaries)
        tau = qdot_d - qdot  # (n,)
        tau *= self._d
        position = q_d - q
        position *= self._p
        tau += position
        tau += tau_ff
        np.maximum(tau, self._tau_min, out=tau)
        np.minimum(tau, self._tau_max, out=tau)
        return tau

    def _compiled_step(
        self, dt: float, qdot_d: np.ndarray, q: np.ndarray, qdot: np.ndarray, tau_ff: np.ndarray
    ) -> np.ndarray:
        """:meth:`step` through :func:`pliant.control.tick_kernels.joint_pd_step`."""
        n = self.params.n_joints
        q_d = np.empty(n)
        tau = np.empty(n)
        filtered = self._cutoff_rad_s is not None
        qdot_filtered = np.empty(n) if filtered else self.qdot_filtered
        self._kernels.joint_pd_step(
            dt,
            qdot_d,
            q,
            qdot,
            tau_ff,
            self._gains,
            self._alpha if filtered else -1.0,
            self._q_d,
            self.qdot_filtered,
            q_d,
            qdot_filtered,
            tau,
        )
        self._q_d = q_d
        self.qdot_filtered = qdot_filtered
        return tau
