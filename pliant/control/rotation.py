"""Rotational force-follow: the zero-stiffness admittance of eq. (4) (Sec. II-B).

The hand's orientation is not commanded: it follows the measured moment through

    m = M_rot ω̇ + D_rot ω,

so any moment the mechanism exerts on the grasped hand rotates the hand until the moment
vanishes (no spring: no steady moment). Discretised with explicit Euler at the caller's ``dt``::

    ωₖ₊₁ = ωₖ + dt M_rot⁻¹ (mₖ − D_rot ωₖ),

stable iff ``dt ‖M_rot⁻¹ D_rot‖₂ < 2`` (checked: :attr:`RotationalFollowerParams.max_stable_dt_s`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pliant.control import checks, inputs, paths
from pliant.control.checks import ArrayLike
from pliant.errors import ParameterError


@dataclass(frozen=True, eq=False)
class RotationalFollowerParams:
    """Virtual rotational inertia and damping of eq. (4).

    Attributes:
        inertia_kg_m2: M_vrot, symmetric positive definite [kg·m²] (scalar, diagonal or 3×3).
        damping_nm_s_rad: D_vrot, symmetric positive definite [N·m·s/rad]. A moment m yields
            a steady angular velocity D_vrot⁻¹ m.
    """

    inertia_kg_m2: ArrayLike = 0.05
    damping_nm_s_rad: ArrayLike = 2.0
    M_inv: np.ndarray = field(init=False, repr=False)
    max_stable_dt_s: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        M = checks.spd_matrix("inertia_kg_m2", self.inertia_kg_m2)
        D = checks.spd_matrix("damping_nm_s_rad", self.damping_nm_s_rad)
        M_inv = np.linalg.inv(M)
        M_inv.setflags(write=False)
        object.__setattr__(self, "inertia_kg_m2", M)
        object.__setattr__(self, "damping_nm_s_rad", D)
        object.__setattr__(self, "M_inv", M_inv)
        object.__setattr__(self, "max_stable_dt_s", 2.0 / float(np.linalg.norm(M_inv @ D, 2)))


class RotationalFollower:
    """Eq. (4): measured moment → desired angular velocity ``ω_d`` (world frame).

    The 1 kHz step works on Python floats (faster than numpy for 3-vectors), or with
    ``compiled`` (:mod:`pliant.control.paths`) as a numba kernel on arrays.
    """

    def __init__(self, params: RotationalFollowerParams, compiled: bool | None = None) -> None:
        self.params = params
        self._M_inv = tuple(params.M_inv.ravel().tolist())  # (9,) row-major
        self._D = tuple(params.damping_nm_s_rad.ravel().tolist())  # (9,)
        self._dt_max = params.max_stable_dt_s
        self._kernels = paths.tick_kernels() if paths.chosen(compiled) else None
        self.reset()

    @property
    def compiled(self) -> bool:
        """Whether the step runs the kernel :func:`pliant.control.tick_kernels.follower_step`
        (ω_d is then held in an array)."""
        return self._kernels is not None

    def _refuse(self, dt: float) -> None:
        """Raise the ParameterError of a ``dt`` outside (0, ``max_stable_dt_s``)."""
        raise ParameterError(
            f"dt must be in (0, {self._dt_max:.6g}) s for a stable follower, got {dt!r}"
        )

    def reset(self) -> None:
        """Zero the angular velocity command."""
        self._omega = (0.0, 0.0, 0.0) if self._kernels is None else np.zeros(3)

    @property
    def omega(self) -> np.ndarray:
        """The current ω_d, world frame, shape (3,) [rad/s]."""
        return np.array(self._omega)

    def step(self, dt: float, m_world: np.ndarray) -> np.ndarray:
        """Advance one step.

        Args:
            dt: timestep in [s], in (0, params.max_stable_dt_s).
            m_world: moment the environment exerts on the hand about the grasp point, world
                frame, shape (3,) [N·m].

        Returns:
            ω_d, shape (3,) [rad/s], world frame.
        """
        return np.array(self.advance(dt, inputs.floats("m_world", m_world, 3, "N·m")))

    def advance(self, dt: float, m_world: Sequence[float]) -> tuple[float, float, float]:
        """:meth:`step` on Python floats (the moment as 3 floats [N·m]): ω_d, 3 floats [rad/s]."""
        if self._kernels is not None:
            out = np.empty(6)
            self.advance_into(dt, np.r_[0.0, 0.0, 0.0, np.array(m_world, dtype=float)], out)
            return tuple(out[3:].tolist())
        if not 0.0 < dt < self._dt_max:
            self._refuse(dt)
        mx, my, mz = m_world
        wx, wy, wz = self._omega
        e0, e1, e2, e3, e4, e5, e6, e7, e8 = self._D
        rx = mx - (e0 * wx + e1 * wy + e2 * wz)  # m − D_rot ω
        ry = my - (e3 * wx + e4 * wy + e5 * wz)
        rz = mz - (e6 * wx + e7 * wy + e8 * wz)
        m0, m1, m2, m3, m4, m5, m6, m7, m8 = self._M_inv
        self._omega = omega = (
            wx + dt * (m0 * rx + m1 * ry + m2 * rz),
            wy + dt * (m3 * rx + m4 * ry + m5 * rz),
            wz + dt * (m6 * rx + m7 * ry + m8 * rz),
        )
        return omega

    def advance_into(self, dt: float, wrench: np.ndarray, out: np.ndarray) -> None:
        """:meth:`advance` on arrays, for the operator's compiled tick: the moment
        ``wrench[3:6]`` [N·m] (float64 (6,)); ω_d [rad/s] into ``out[3:6]``. Either path (the
        reference through :meth:`advance`)."""
        if self._kernels is None:
            out[3:6] = self.advance(dt, wrench[3:6].tolist())
            return
        if not 0.0 < dt < self._dt_max:
            self._refuse(dt)
        p = self.params
        self._kernels.follower_step(dt, wrench, p.damping_nm_s_rad, p.M_inv, self._omega, out)
