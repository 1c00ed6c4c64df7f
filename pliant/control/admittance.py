"""Translational velocity-based admittance with the projection of eq. (3) (Sec. II-A, II-B).

The attractor moves at ``ṗ_d = v_d d`` along the estimated direction ``d``. The deviation
``Δp = p_c − p_d`` (eq. 2) obeys the target impedance of eq. (1)

    f = M Δp̈ + D Δṗ + K Δp̂,

where, with projection on (eq. 3), ``Δp̂ = d dᵀ Δp`` (``|d| = 1``) replaces ``Δp`` in the
stiffness term only: the deviation across the estimated direction keeps its inertia and damping
but loses its spring, so a constraint that pushes the hand across ``d`` is yielded to until the
contact force there vanishes. Projecting ``Δṗ`` and ``Δp̈`` too would leave the perpendicular
dynamics undetermined; the paper's text ("Δp̂ replaces Δp in (1)") and its Fig. 7 are consistent
with projecting the stiffness term. With projection off, ``Δp̂ = Δp`` (the plain eq. 1).

Discretisation: semi-implicit (symplectic) Euler at the caller's ``dt``::

    Δp̈ₖ = M⁻¹ (fₖ − D Δṗₖ − K Δp̂ₖ)
    Δṗₖ₊₁ = Δṗₖ + dt Δp̈ₖ
    Δpₖ₊₁ = Δpₖ + dt Δṗₖ₊₁

It is explicit (no solve in the 1 kHz tick), does not add numerical damping, and is stable for a
scalar mass-spring-damper iff ``dt a < 2`` and ``dt² b + 2 dt a < 4`` with ``a = d/m``,
``b = k/m``. For matrices the check uses ``a = ‖M⁻¹D‖₂`` and ``b = ‖M⁻¹K‖₂`` (the projection only
lowers the stiffness), giving :attr:`TranslationalAdmittanceParams.max_stable_dt_s`; a longer
``dt`` is refused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from pliant.control import checks, inputs, paths
from pliant.control.checks import ArrayLike
from pliant.errors import ParameterError


def project_onto(direction: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """Eq. (3): the projection ``d dᵀ x / |d|²`` of ``vector`` onto ``direction``.

    Args:
        direction: d, shape (3,), non-zero (need not be unit length).
        vector: x, shape (3,).

    Returns:
        The component of ``vector`` along ``direction``, shape (3,).
    """
    return direction * (float(direction @ vector) / float(direction @ direction))


def stable_dt_bound(a: float, b: float) -> float:
    """Largest ``dt`` for which semi-implicit Euler on ``ẍ = −a ẋ − b x`` is stable [s].

    Solves ``dt² b + 2 dt a = 4`` (which also implies ``dt a < 2``); ``a, b ≥ 0``. Written as
    ``4 / (a + √(a² + 4b))`` to avoid cancellation when ``b ≪ a²``.
    """
    if a <= 0.0 and b <= 0.0:
        return math.inf
    return 4.0 / (a + math.sqrt(a * a + 4.0 * b))


@dataclass(frozen=True, eq=False)
class TranslationalAdmittanceParams:
    """Target impedance of eq. (1) and the projection switch of eq. (3).

    Each matrix accepts a scalar (times identity), a diagonal (3,) or a full 3×3 matrix.

    Attributes:
        mass_kg: virtual inertia M_v, symmetric positive definite [kg].
        damping_n_s_m: virtual damping D_v, symmetric positive definite [N·s/m]. Set directly:
            it is never derived from the stiffness, so K = 0 does not give D = 0.
        stiffness_n_m: virtual stiffness K_v, symmetric positive semi-definite [N/m].
        project: apply eq. (3) (True, the paper's method) or the plain eq. (1) (False).
    """

    mass_kg: ArrayLike = 5.0
    damping_n_s_m: ArrayLike = 150.0
    stiffness_n_m: ArrayLike = 300.0
    project: bool = True
    M_inv: np.ndarray = field(init=False, repr=False)
    max_stable_dt_s: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        M = checks.spd_matrix("mass_kg", self.mass_kg)
        D = checks.spd_matrix("damping_n_s_m", self.damping_n_s_m)
        K = checks.spd_matrix("stiffness_n_m", self.stiffness_n_m, allow_zero=True)
        checks.flag("project", self.project)
        M_inv = np.linalg.inv(M)
        M_inv.setflags(write=False)
        a = float(np.linalg.norm(M_inv @ D, 2))
        b = float(np.linalg.norm(M_inv @ K, 2))
        object.__setattr__(self, "mass_kg", M)
        object.__setattr__(self, "damping_n_s_m", D)
        object.__setattr__(self, "stiffness_n_m", K)
        object.__setattr__(self, "M_inv", M_inv)
        object.__setattr__(self, "max_stable_dt_s", stable_dt_bound(a, b))


class AdmittanceOutput(NamedTuple):
    """One step of the translational admittance (all world frame)."""

    pdot_c: np.ndarray  # (3,) compliant velocity command ṗ_c = ṗ_d + Δṗ [m/s]
    pdot_d: np.ndarray  # (3,) attractor velocity ṗ_d = v_d d [m/s]
    delta_p: np.ndarray  # (3,) deviation Δp = p_c − p_d (eq. 2) [m]
    delta_pdot: np.ndarray  # (3,) deviation rate Δṗ [m/s]


class TranslationalAdmittance:
    """Eq. (1)–(3): attractor velocity ``v_d d`` → compliant velocity command ``ṗ_c``.

    State: the deviation ``Δp`` and its rate ``Δṗ`` (start at zero after :meth:`reset`). The
    1 kHz step works on Python floats: for 3-vectors that is about five times faster than
    numpy's per-call overhead; with ``compiled`` (:mod:`pliant.control.paths`) it is a numba
    kernel on an array of the state.
    """

    def __init__(self, params: TranslationalAdmittanceParams, compiled: bool | None = None) -> None:
        self.params = params
        self._K = tuple(params.stiffness_n_m.ravel().tolist())  # (9,) row-major
        self._D = tuple(params.damping_n_s_m.ravel().tolist())  # (9,)
        self._M_inv = tuple(params.M_inv.ravel().tolist())  # (9,)
        self._project = params.project
        self._dt_max = params.max_stable_dt_s
        self._kernels = paths.tick_kernels() if paths.chosen(compiled) else None
        self.reset()

    @property
    def compiled(self) -> bool:
        """Whether the step runs the kernel :func:`pliant.control.tick_kernels.
        admittance_step` (the state is then an array)."""
        return self._kernels is not None

    def _refuse(self, dt: float) -> None:
        """Raise the ParameterError of a ``dt`` outside (0, ``max_stable_dt_s``]."""
        raise ParameterError(
            f"dt must be in (0, {self._dt_max:.6g}] s for a stable admittance, got {dt!r}"
        )

    def reset(self) -> None:
        """Zero the deviation: the compliant trajectory restarts on the attractor."""
        if self._kernels is not None:
            self._state = np.zeros(6)  # Δp (3,) [m], Δṗ (3,) [m/s]
            return
        self._state = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # Δp (3,) [m], Δṗ (3,) [m/s]

    @property
    def delta_p(self) -> np.ndarray:
        """Deviation Δp = p_c − p_d (eq. 2), world frame, shape (3,) [m]."""
        return np.array(self._state[:3])

    @property
    def delta_pdot(self) -> np.ndarray:
        """Deviation rate Δṗ, world frame, shape (3,) [m/s]."""
        return np.array(self._state[3:])

    def step(
        self, dt: float, f_world: np.ndarray, direction: np.ndarray, v_d_m_s: float
    ) -> AdmittanceOutput:
        """Advance the deviation by one step.

        Args:
            dt: timestep in [s], in (0, params.max_stable_dt_s].
            f_world: force the environment exerts on the hand, world frame, shape (3,) [N].
            direction: the unit direction d (estimate of the motion direction), shape (3,).
            v_d_m_s: attractor speed v_d [m/s] (0 holds the attractor).

        Returns:
            The compliant command and the deviation state after the step.
        """
        f = inputs.floats("f_world", f_world, 3, "N")
        d = inputs.floats("direction", direction, 3, "")
        pdot_c, pdot_d = self.advance(dt, f, d, v_d_m_s)
        state = self._state
        return AdmittanceOutput(
            np.array(pdot_c), np.array(pdot_d), np.array(state[:3]), np.array(state[3:])
        )

    def advance(
        self,
        dt: float,
        f_world: Sequence[float],
        direction: Sequence[float],
        v_d_m_s: float,
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """:meth:`step` on Python floats, for callers that already hold them (the operator).

        Args:
            dt: timestep in [s], in (0, params.max_stable_dt_s].
            f_world: force the environment exerts on the hand, world frame, 3 floats [N].
            direction: the unit direction d, 3 floats.
            v_d_m_s: attractor speed v_d [m/s] (0 holds the attractor).

        Returns:
            ``(ṗ_c, ṗ_d)``, 3 floats each [m/s]; the deviation after the step is in
            :attr:`delta_p` and :attr:`delta_pdot`.
        """
        if self._kernels is not None:
            out = np.empty(3)
            d = np.array(direction, dtype=float)
            self.advance_into(dt, np.array(f_world, dtype=float), d, v_d_m_s, out)
            dx, dy, dz = d.tolist()
            return tuple(out.tolist()), (v_d_m_s * dx, v_d_m_s * dy, v_d_m_s * dz)
        if not 0.0 < dt <= self._dt_max:
            self._refuse(dt)
        fx, fy, fz = f_world
        dx, dy, dz = direction
        px, py, pz, vx, vy, vz = self._state
        k0, k1, k2, k3, k4, k5, k6, k7, k8 = self._K
        if self._project:
            # K Δp̂ with Δp̂ = d (dᵀ Δp), |d| = 1: eq. (3) in the stiffness term.
            s = dx * px + dy * py + dz * pz
            sx = (k0 * dx + k1 * dy + k2 * dz) * s
            sy = (k3 * dx + k4 * dy + k5 * dz) * s
            sz = (k6 * dx + k7 * dy + k8 * dz) * s
        else:
            sx = k0 * px + k1 * py + k2 * pz
            sy = k3 * px + k4 * py + k5 * pz
            sz = k6 * px + k7 * py + k8 * pz
        e0, e1, e2, e3, e4, e5, e6, e7, e8 = self._D
        rx = fx - (e0 * vx + e1 * vy + e2 * vz) - sx  # f − D Δṗ − K Δp̂
        ry = fy - (e3 * vx + e4 * vy + e5 * vz) - sy
        rz = fz - (e6 * vx + e7 * vy + e8 * vz) - sz
        m0, m1, m2, m3, m4, m5, m6, m7, m8 = self._M_inv
        vx += dt * (m0 * rx + m1 * ry + m2 * rz)
        vy += dt * (m3 * rx + m4 * ry + m5 * rz)
        vz += dt * (m6 * rx + m7 * ry + m8 * rz)
        px += dt * vx
        py += dt * vy
        pz += dt * vz
        self._state = (px, py, pz, vx, vy, vz)
        ax, ay, az = v_d_m_s * dx, v_d_m_s * dy, v_d_m_s * dz
        return (ax + vx, ay + vy, az + vz), (ax, ay, az)

    def advance_into(
        self, dt: float, wrench: np.ndarray, direction: np.ndarray, v_d_m_s: float, out: np.ndarray
    ) -> None:
        """:meth:`advance` on arrays, for the operator's compiled tick: the force
        ``wrench[:3]`` [N] (float64, ≥ 3 entries), the unit ``direction`` (3,); ṗ_c [m/s] into
        ``out[:3]``. Either path (the reference through :meth:`advance`)."""
        if self._kernels is None:
            pdot_c, _ = self.advance(dt, wrench[:3].tolist(), direction.tolist(), v_d_m_s)
            out[:3] = pdot_c
            return
        if not 0.0 < dt <= self._dt_max:
            self._refuse(dt)
        p = self.params
        self._kernels.admittance_step(
            dt,
            wrench,
            direction,
            v_d_m_s,
            p.stiffness_n_m,
            p.damping_n_s_m,
            p.M_inv,
            self._project,
            self._state,
            out,
        )
