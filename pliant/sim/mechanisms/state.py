"""Ground truth of a mechanism: its opening, the handle's position and path tangent, its
articulation (type, axis, centre and radius)."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from pliant.sim.mechanisms.builder import MechanismNames, add_mechanism
from pliant.sim.mechanisms.spec import Mechanism, latched_friction


class MechanismState(NamedTuple):
    """Ground truth of a mechanism at one instant."""

    q: float  # opening from closed [m] or [rad]
    qdot: float  # opening rate [m/s] or [rad/s]
    p_world_handle: np.ndarray  # (3,) handle point [m]
    t_world_handle: np.ndarray  # (3,) unit tangent of the handle path, towards opening
    arc_length_m: float  # distance the handle travelled along its path from closed [m]


def mechanism_state(
    model: mujoco.MjModel, data: mujoco.MjData, names: MechanismNames
) -> MechanismState:
    """The mechanism's state from ``data.qpos``/``qvel`` (:meth:`MechanismGauge.state`)."""
    return MechanismGauge(model, names).state(data)


class MechanismGauge:
    """The mechanism's state in the datas of one model, its ids looked up once (a trial reads
    it every few ticks).

    Args:
        model: the compiled model holding the mechanism.
        names: the mechanism's element names in it.
    """

    def __init__(self, model: mujoco.MjModel, names: MechanismNames) -> None:
        self._model = model
        joint = model.joint(names.joint)
        self._dof, self._qadr = int(joint.dofadr[0]), int(joint.qposadr[0])
        self._site = model.site(names.handle_site).id
        self._jacp = np.zeros((3, model.nv))  # (3, nv) mj_jacSite's output

    def state(self, data: mujoco.MjData) -> MechanismState:
        """The mechanism's state from ``data.qpos``/``qvel``.

        Recomputes the kinematics of ``data`` (``mj_kinematics``, ``mj_comPos``; the
        simulation state is unchanged) so that the handle pose matches q. The tangent is the
        column of the handle site's Jacobian for the mechanism's dof, normalised; its norm (1
        for a slide, the radius for a hinge) converts q into the arc length.
        """
        model, dof, site = self._model, self._dof, self._site
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, self._jacp, None, site)
        column = self._jacp[:, dof]  # (3,)
        scale = float(np.linalg.norm(column))
        q = float(data.qpos[self._qadr])
        return MechanismState(
            q=q,
            qdot=float(data.qvel[dof]),
            p_world_handle=data.site_xpos[site].copy(),
            t_world_handle=column / scale,
            arc_length_m=q * scale,
        )


class ArticulationTruth(NamedTuple):
    """What a mechanism is, from the compiled model: the answer an identification is judged
    against (world frame)."""

    type: str  # "prismatic" (a slide joint) or "revolute" (a hinge)
    axis: np.ndarray  # (3,) unit: the slide's opening direction, or the hinge axis, opening = +
    centre_m: np.ndarray | None  # (3,) the handle's circle centre (revolute) [m]
    radius_m: float | None  # the handle's distance from the hinge axis (revolute) [m]


def articulation_truth(
    model: mujoco.MjModel, data: mujoco.MjData, names: MechanismNames
) -> ArticulationTruth:
    """The mechanism's joint as MuJoCo has it: type, world axis, and for a hinge the handle
    site's circle about it (its foot on the axis and its distance).

    Recomputes the kinematics of ``data`` (``mj_kinematics``; the simulation state is
    unchanged). The axis is the joint's (``xaxis``), a positive q opening; the circle is the
    handle site's at the current opening (any opening: the site turns rigidly about the axis).
    """
    joint = model.joint(names.joint)
    mujoco.mj_kinematics(model, data)
    axis = data.xaxis[joint.id] / np.linalg.norm(data.xaxis[joint.id])  # (3,) a copy, unit
    if int(joint.type[0]) == mujoco.mjtJoint.mjJNT_SLIDE:
        return ArticulationTruth("prismatic", axis, None, None)
    anchor = data.xanchor[joint.id]  # (3,) a point of the axis [m]
    handle = data.site_xpos[model.site(names.handle_site).id]  # (3,)
    centre = anchor + float((handle - anchor) @ axis) * axis
    return ArticulationTruth("revolute", axis, centre, float(np.linalg.norm(handle - centre)))


def start_force_n(mech: Mechanism) -> float:
    """The force along the handle's path that starts the mechanism from closed and at rest [N].

    The latch's hold (or the joint's dry friction, if larger) plus what the weight of the
    moving part and the closing spring push it shut with at the handle, less what they push it
    open with (an oven door's leaf past its balance); ≤ 0: it opens by itself once nothing holds
    it. Computed on the mechanism alone in MuJoCo (gravity and spring at q = 0, the handle's
    lever from the joint's column of the handle Jacobian). Pushing along a direction θ off the
    path, a controller needs about this / cos θ before anything moves.
    """
    spec = mujoco.MjSpec()
    names = add_mechanism(spec, mech)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    dof = int(model.joint(names.joint).dofadr[0])
    jacp = np.zeros((3, model.nv))  # (3, nv)
    mujoco.mj_jacSite(model, data, jacp, None, model.site(names.handle_site).id)
    lever = float(np.linalg.norm(jacp[:, dof]))  # 1 for a slide, the radius for a hinge
    opening = float(data.qfrc_passive[dof] - data.qfrc_bias[dof])  # towards opening, at rest
    return (latched_friction(mech) - opening) / lever
