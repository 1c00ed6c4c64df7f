"""The compliant grasp: a six-axis spring-damper between the gripper and the handle.

It stands for the rubber-lined fingers of Sec. III-A ("preventing slippage of the grip and adding
at least a minimum of mechanical compliance"). :class:`pliant.sim.world.World` applies its
wrench as equal and opposite Cartesian wrenches on the gripper and the moving part
(``xfrc_applied``), so the F/T sensor measures it like a real contact, and releases the grasp for
good when the wrench exceeds a threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pliant.control import checks

_SITE = mujoco.mjtObj.mjOBJ_SITE


@dataclass(frozen=True, eq=False)
class GraspParams:
    """The compliant grasp: a spring-damper between the grasp site and the handle site.

    Attributes:
        stiffness_n_m: translational stiffness [N/m], > 0 (rubber-lined fingers: ~10⁴).
        damping_n_s_m: translational damping [N·s/m], >= 0.
        rot_stiffness_nm_rad: rotational stiffness [N·m/rad], > 0.
        rot_damping_nm_s_rad: rotational damping [N·m·s/rad], >= 0.
        release_force_n: the grasp is lost when its force exceeds this [N], > 0.
        release_torque_nm: the grasp is lost when its moment exceeds this [N·m], > 0.
        bar_slip_torque_nm: the spring's moment about the bar (the handle's z axis) at which
            the bar turns in the fingers [N·m], > 0, or None for no slip. Default 0.5 N·m:
            about μ F r of a 100 N pinch with rubber (μ ≈ 1) on a 12 mm bar. Two fingers hold
            a round bar firmly across, and along it by friction, but only by friction about
            it, as a hand lets an oven-door handle roll.
    """

    stiffness_n_m: float = 1.0e4
    damping_n_s_m: float = 60.0
    rot_stiffness_nm_rad: float = 30.0
    rot_damping_nm_s_rad: float = 0.3
    release_force_n: float = 100.0
    release_torque_nm: float = 15.0
    bar_slip_torque_nm: float | None = 0.5

    def __post_init__(self) -> None:
        for name in (
            "stiffness_n_m",
            "rot_stiffness_nm_rad",
            "release_force_n",
            "release_torque_nm",
        ):
            object.__setattr__(self, name, checks.positive(name, getattr(self, name)))
        for name in ("damping_n_s_m", "rot_damping_nm_s_rad"):
            object.__setattr__(self, name, checks.non_negative(name, getattr(self, name)))
        if self.bar_slip_torque_nm is not None:
            slip = checks.positive("bar_slip_torque_nm", self.bar_slip_torque_nm)
            object.__setattr__(self, "bar_slip_torque_nm", slip)


class GraspSpring:
    """The wrench of the grasp spring on the hand, from the state of one ``MjData``.

    Args:
        params: stiffness, damping and release thresholds.
        model: the compiled world.
        data: the simulation's data (read only: the positions and velocities of its sites).
        grasp_site: id of the gripper's grasp site.
        handle_site: id of the mechanism's handle site.
    """

    def __init__(
        self,
        params: GraspParams,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        grasp_site: int,
        handle_site: int,
    ) -> None:
        self.params = params
        self._model = model
        self._data = data
        self._grasp_site = grasp_site
        self._handle_site = handle_site
        # Views (MjData buffers never move) and the outputs of MuJoCo's C helpers.
        self._p_grasp = data.site_xpos[grasp_site]  # (3,)
        self._R_grasp = data.site_xmat[grasp_site]  # (9,) row-major
        self._R_handle = data.site_xmat[handle_site]  # (9,)
        self._v_grasp = np.empty(6)  # (ω, v) of the grasp site, world
        self._v_handle = np.empty(6)  # (ω, v) of the handle site, world
        self._quat_grasp = np.empty(4)
        self._quat_handle = np.empty(4)
        self._rot_local = np.empty(3)
        self._quat_target = np.empty(4)  # the handle frame turned into the held grasp frame
        self._quat_handle_grasp = np.array([1.0, 0.0, 0.0, 0.0])
        slip = params.bar_slip_torque_nm
        self._slip_limit_rad = None if slip is None else slip / params.rot_stiffness_nm_rad
        self.reset()

    def hold(self, R_handle_grasp: np.ndarray) -> None:
        """Hold the handle with the grasp frame at ``R_handle_grasp`` (3, 3) in the handle frame
        (the approach and roll the stance chose; the identity grasps along the handle frame)."""
        mujoco.mju_mat2Quat(self._quat_handle_grasp, np.ascontiguousarray(R_handle_grasp).ravel())

    def reset(self) -> None:
        """The bar back at its grasped angle (no slip accumulated)."""
        self.slip_rad = 0.0  # how far the bar has turned in the fingers, about the bar [rad]

    def wrench(
        self, hx: float, hy: float, hz: float
    ) -> tuple[float, float, float, float, float, float] | None:
        """The grasp wrench on the hand (f [N], m [N·m] at the grasp point), world frame, for
        the handle at (hx, hy, hz) [m]; None past a release threshold (the grasp is lost).

        ``f = k (p_handle − p_grasp) + c (v_handle − v_grasp)``, ``m = k_r r + c_r (ω_handle −
        ω_grasp)`` with ``r`` the rotation vector from the grasp frame to the held frame (the
        handle frame turned by :meth:`hold`), in world coordinates, less the bar's slip about
        the bar axis (the grasp frame's z): when ``k_r`` times the rest of that component would
        exceed ``bar_slip_torque_nm`` the bar turns in the fingers (:attr:`slip_rad` grows)
        and the spring holds it at that torque.
        Python floats for the 3-vector arithmetic (several times cheaper than numpy calls on
        3-vectors, every physics step), MuJoCo's C helpers for the site velocities and the
        rotation error.
        """
        g, model, data = self.params, self._model, self._data
        mujoco.mj_objectVelocity(model, data, _SITE, self._grasp_site, self._v_grasp, 0)
        mujoco.mj_objectVelocity(model, data, _SITE, self._handle_site, self._v_handle, 0)
        mujoco.mju_mat2Quat(self._quat_grasp, self._R_grasp)
        mujoco.mju_mat2Quat(self._quat_handle, self._R_handle)
        mujoco.mju_mulQuat(self._quat_target, self._quat_handle, self._quat_handle_grasp)
        mujoco.mju_subQuat(self._rot_local, self._quat_target, self._quat_grasp)  # grasp frame
        # (ω, v) of the handle relative to the grasp site
        hwx, hwy, hwz, hvx, hvy, hvz = self._v_handle.tolist()
        gwx, gwy, gwz, gvx, gvy, gvz = self._v_grasp.tolist()
        gx, gy, gz = self._p_grasp.tolist()
        # The rotation error in world coordinates: R_world_grasp · rot_local.
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = self._R_grasp.tolist()
        lx, ly, lz = self._rot_local.tolist()
        limit = self._slip_limit_rad
        if limit is not None:  # Coulomb slip of the bar about its axis, z of the grasp frame
            about = lz - self.slip_rad
            about = math.atan2(math.sin(about), math.cos(about))
            if about > limit:
                self.slip_rad += about - limit
                about = limit
            elif about < -limit:
                self.slip_rad += about + limit
                about = -limit
            lz = about
        rx = r0 * lx + r1 * ly + r2 * lz
        ry = r3 * lx + r4 * ly + r5 * lz
        rz = r6 * lx + r7 * ly + r8 * lz
        k, c = g.stiffness_n_m, g.damping_n_s_m
        kr, cr = g.rot_stiffness_nm_rad, g.rot_damping_nm_s_rad
        fx = k * (hx - gx) + c * (hvx - gvx)
        fy = k * (hy - gy) + c * (hvy - gvy)
        fz = k * (hz - gz) + c * (hvz - gvz)
        mx = kr * rx + cr * (hwx - gwx)
        my = kr * ry + cr * (hwy - gwy)
        mz = kr * rz + cr * (hwz - gwz)
        if (
            fx * fx + fy * fy + fz * fz > g.release_force_n**2
            or mx * mx + my * my + mz * mz > g.release_torque_nm**2
        ):
            return None
        return fx, fy, fz, mx, my, mz
