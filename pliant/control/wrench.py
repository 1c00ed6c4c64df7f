"""Conditioning of the raw F/T reading into the wrench ``h = (f, m)`` of Fig. 2 (Sec. II-A, III-A).

The admittance of eq. (1) and the force-follow of eq. (4) need the wrench **the environment
exerts on the hand**, in world coordinates, moment about the grasp point (``docs/conventions.md``).
A raw reading ``(f_s, m_s)`` is the wrench the tool side exerts on the sensor, in sensor
coordinates, moment about the sensor origin: the tool's weight plus the contact wrench plus a
sensor bias ``b = (b_f, b_m)``. With ``R = R_world_sensor``, the tool weight ``w = m_tool g_world``,
its centre of mass ``r_com = R tool_com_sensor_m`` and the grasp point ``r = R p_sensor_grasp_m``
(both relative to the sensor origin, world coordinates), one step computes

    f  = R (f_s − b_f) − w                      force on the hand
    m₀ = R (m_s − b_m) − r_com × w              moment about the sensor origin
    m  = m₀ − r × f                             moment about the grasp point

then a first-order low-pass per component (``α = 1 − exp(−2π f_c dt)``, 100 Hz by default,
or none) and a norm deadband on ``f`` and on ``m`` that shrinks the vector,
``h ← h max(0, |h| − δ) / |h|``, so the output keeps its direction and is continuous in the
input.

The arithmetic is done in sensor coordinates and rotated once at the end (``R (a × b) =
Ra × Rb``), with scalar math: :meth:`WrenchConditioner.step` runs at 1 kHz (or, with
``compiled``, :mod:`pliant.control.paths`, as the numba kernel of the same arithmetic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pliant.control import checks, inputs, paths
from pliant.control.checks import ArrayLike
from pliant.errors import ParameterError


@dataclass(frozen=True, eq=False)
class WrenchConditioningParams:
    """Tool model, filter and deadbands of the F/T conditioning.

    Attributes:
        tool_mass_kg: mass of everything distal to the sensor (gripper, fingers) [kg], >= 0.
        tool_com_sensor_m: centre of mass of that tool, sensor coordinates, shape (3,) [m].
        p_sensor_grasp_m: the grasp point (where the moment is reported), sensor coordinates,
            shape (3,) [m].
        gravity_world_m_s2: gravity acceleration, world coordinates, shape (3,) [m/s²].
        cutoff_hz: cutoff f_c of the first-order low-pass [Hz], > 0, or None for no filter.
            Default 100 Hz: a sample that passes the supervisor's checks reaches the
            admittance and the limits at α = 1 − exp(−2π f_c dt) = 47 % of its size at 1 kHz;
            a lower cutoff's lag costs the admittance its margin on a stiff contact (30 Hz
            diverges on 5·10⁴ N/m with M = 5 kg). Why: ``docs/controller.md`` §1.
        force_deadband_n: deadband δ_f on the force norm [N], >= 0 (0 disables).
        torque_deadband_nm: deadband δ_m on the moment norm [N·m], >= 0 (0 disables).
    """

    tool_mass_kg: float = 0.0
    tool_com_sensor_m: ArrayLike = (0.0, 0.0, 0.0)
    p_sensor_grasp_m: ArrayLike = (0.0, 0.0, 0.0)
    gravity_world_m_s2: ArrayLike = (0.0, 0.0, -9.81)
    cutoff_hz: float | None = 100.0
    force_deadband_n: float = 0.0
    torque_deadband_nm: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "tool_mass_kg", checks.non_negative("tool_mass_kg", self.tool_mass_kg))
        set_(
            self,
            "tool_com_sensor_m",
            checks.vector("tool_com_sensor_m", self.tool_com_sensor_m, 3),
        )
        set_(self, "p_sensor_grasp_m", checks.vector("p_sensor_grasp_m", self.p_sensor_grasp_m, 3))
        set_(
            self,
            "gravity_world_m_s2",
            checks.vector("gravity_world_m_s2", self.gravity_world_m_s2, 3),
        )
        if self.cutoff_hz is not None:
            set_(self, "cutoff_hz", checks.positive("cutoff_hz", self.cutoff_hz))
        set_(
            self,
            "force_deadband_n",
            checks.non_negative("force_deadband_n", self.force_deadband_n),
        )
        set_(
            self,
            "torque_deadband_nm",
            checks.non_negative("torque_deadband_nm", self.torque_deadband_nm),
        )


class WrenchConditioner:
    """Raw F/T reading → wrench on the hand at the grasp point, world frame (module docstring).

    State: the sensor bias ``(b_f, b_m)`` (sensor frame, zero until :meth:`tare`) and the
    low-pass state (empty until the first :meth:`step` after construction, :meth:`tare` or
    :meth:`reset`).
    """

    def __init__(self, params: WrenchConditioningParams, compiled: bool | None = None) -> None:
        self.params = params
        self._kernels = paths.tick_kernels() if paths.chosen(compiled) else None
        w = params.tool_mass_kg * params.gravity_world_m_s2  # (3,) tool weight, world [N]
        self._weight_world: tuple[float, float, float] = tuple(w.tolist())
        self._com: tuple[float, float, float] = tuple(params.tool_com_sensor_m.tolist())
        self._grasp: tuple[float, float, float] = tuple(params.p_sensor_grasp_m.tolist())
        self._omega_c = (
            None if params.cutoff_hz is None else 2.0 * math.pi * params.cutoff_hz
        )  # [rad/s]
        self._df = params.force_deadband_n
        self._dm = params.torque_deadband_nm
        self._bias: tuple[float, ...] = (0.0,) * 6  # (6,) sensor frame [N, N·m]
        self._filtered: list[float] | None = None  # (6,) low-pass state, world frame
        self._alpha_dt = math.nan  # the dt of self._alpha (NaN: none yet)
        self._alpha = 0.0  # low-pass gain 1 − exp(−ω_c dt)
        if self._kernels is not None:  # the same state in one array: tick_kernels' layout
            self._state = np.zeros(27)
            self._state[6:15] = (*self._weight_world, *self._com, *self._grasp)
            self._state[15:19] = (
                -1.0 if self._omega_c is None else self._omega_c,
                self._df,
                self._dm,
                math.nan,
            )

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs the kernel :func:`pliant.control.tick_kernels.
        condition_step`."""
        return self._kernels is not None

    @property
    def bias(self) -> np.ndarray:
        """The sensor bias ``(b_f, b_m)`` subtracted from each reading, sensor frame, (6,)."""
        return np.array(self._bias)

    @property
    def filter_state(self) -> np.ndarray | None:
        """The low-pass output of the last step, (6,) world frame; None before the first step."""
        if self._kernels is not None:
            return self._state[21:27].copy() if self._state[20] else None
        return None if self._filtered is None else np.array(self._filtered)

    def predicted_tool_wrench(self, R_world_sensor: np.ndarray) -> np.ndarray:
        """The reading the tool's weight alone produces at this pose, sensor frame, (6,).

        ``(Rᵀ w, c × Rᵀ w)`` with ``w = m_tool g_world`` and ``c = tool_com_sensor_m``.
        """
        R = checks.rotation_matrix("R_world_sensor", R_world_sensor)
        g_s = R.T @ np.array(self._weight_world)  # (3,) tool weight, sensor frame [N]
        cx, cy, cz = self._com
        gx, gy, gz = g_s.tolist()
        return np.array([gx, gy, gz, cy * gz - cz * gy, cz * gx - cx * gz, cx * gy - cy * gx])

    def tare(self, wrench_sensor: np.ndarray, R_world_sensor: np.ndarray) -> None:
        """Store the bias from a reading taken without contact, and reset the low-pass.

        ``b = reading − predicted_tool_wrench(R)``: the tool's weight is modelled, so the bias
        is pose independent and a later pose gives zero output without contact.

        Args:
            wrench_sensor: raw reading ``(f_s, m_s)``, sensor frame, shape (6,) [N, N·m].
            R_world_sensor: orientation of the sensor at the reading, shape (3, 3).
        """
        reading = checks.vector("wrench_sensor", wrench_sensor, 6)
        self._bias = tuple((reading - self.predicted_tool_wrench(R_world_sensor)).tolist())
        self.reset()

    def reset(self) -> None:
        """Empty the low-pass state (the next step re-initialises it); the bias is kept."""
        self._filtered = None
        if self._kernels is not None:
            self._state[:6] = self._bias
            self._state[20] = 0.0

    def step(self, dt: float, wrench_sensor: np.ndarray, R_world_sensor: np.ndarray) -> np.ndarray:
        """Condition one reading.

        Args:
            dt: time since the previous reading in [s], > 0 (used by the low-pass only).
            wrench_sensor: raw reading ``(f_s, m_s)``, sensor frame, moment about the sensor
                origin, shape (6,) [N, N·m]. Must be finite (not checked).
            R_world_sensor: orientation of the sensor, shape (3, 3), a proper rotation (not
                checked: this runs at 1 kHz). Lists and tuples are taken as arrays; another
                shape raises ParameterError naming the argument.

        Returns:
            ``(f, m)``: the wrench the environment exerts on the hand, world frame, moment about
            the grasp point, shape (6,) [N, N·m]. A new array each call.
        """
        if not 0.0 < dt < math.inf:
            raise ParameterError(f"dt must be a finite time > 0 [s], got {dt!r}")
        if type(wrench_sensor) is not np.ndarray or wrench_sensor.shape != (6,):  # slow path
            wrench_sensor = inputs.vector("wrench_sensor", wrench_sensor, 6, "N, N·m")
        if type(R_world_sensor) is not np.ndarray or R_world_sensor.shape != (3, 3):
            R_world_sensor = inputs.array("R_world_sensor", R_world_sensor, (3, 3), "rotation")
        if self._kernels is not None:
            h = np.empty(6)
            self._kernels.condition_step(dt, wrench_sensor, R_world_sensor, self._state, h)
            return h
        fx, fy, fz, mx, my, mz = wrench_sensor.tolist()
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R_world_sensor.tolist()
        bfx, bfy, bfz, bmx, bmy, bmz = self._bias
        wx, wy, wz = self._weight_world
        # Tool weight in sensor coordinates: Rᵀ w.
        gx = r00 * wx + r10 * wy + r20 * wz
        gy = r01 * wx + r11 * wy + r21 * wz
        gz = r02 * wx + r12 * wy + r22 * wz
        # Contact force, sensor frame: f_s − b_f − Rᵀ w.
        fx = fx - bfx - gx
        fy = fy - bfy - gy
        fz = fz - bfz - gz
        # Contact moment about the sensor origin, sensor frame: m_s − b_m − c × Rᵀ w.
        cx, cy, cz = self._com
        mx = mx - bmx - (cy * gz - cz * gy)
        my = my - bmy - (cz * gx - cx * gz)
        mz = mz - bmz - (cx * gy - cy * gx)
        # Shift to the grasp point: m − p × f.
        px, py, pz = self._grasp
        mx -= py * fz - pz * fy
        my -= pz * fx - px * fz
        mz -= px * fy - py * fx
        # Rotate to world coordinates.
        h = [
            r00 * fx + r01 * fy + r02 * fz,
            r10 * fx + r11 * fy + r12 * fz,
            r20 * fx + r21 * fy + r22 * fz,
            r00 * mx + r01 * my + r02 * mz,
            r10 * mx + r11 * my + r12 * mz,
            r20 * mx + r21 * my + r22 * mz,
        ]
        if self._omega_c is not None:
            y = self._filtered
            if y is None:
                self._filtered = h
                h = h.copy()
            else:
                if dt != self._alpha_dt:  # the gain of this dt, kept while dt is unchanged
                    self._alpha = -math.expm1(-self._omega_c * dt)  # 1 − exp(−2π f_c dt)
                    self._alpha_dt = dt
                a = self._alpha
                y0, y1, y2, y3, y4, y5 = y
                h0, h1, h2, h3, h4, h5 = h
                h = [
                    y0 + a * (h0 - y0),
                    y1 + a * (h1 - y1),
                    y2 + a * (h2 - y2),
                    y3 + a * (h3 - y3),
                    y4 + a * (h4 - y4),
                    y5 + a * (h5 - y5),
                ]
                self._filtered = h.copy()
        if self._df > 0.0:
            _shrink(h, 0, self._df)
        if self._dm > 0.0:
            _shrink(h, 3, self._dm)
        return np.array(h)


def _shrink(h: list[float], i: int, delta: float) -> None:
    """Deadband on the norm of ``h[i:i + 3]`` in place: ``x ← x max(0, |x| − δ) / |x|``."""
    x, y, z = h[i], h[i + 1], h[i + 2]
    norm = math.sqrt(x * x + y * y + z * z)
    scale = (norm - delta) / norm if norm > delta else 0.0
    h[i] = x * scale
    h[i + 1] = y * scale
    h[i + 2] = z * scale
