"""The one controller parameter set used for every mechanism (Sec. III-C: "without change of
parameters"), and its binding to the simulated robot.

The paper leaves the gains open ("chosen heuristically so that no contact instability
occurred"). Ours, and why, are in ``docs/controller.md``; the figures that justify them come
from ``pliant reproduce``.
"""

from __future__ import annotations

import numpy as np

from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.controller import ControllerParams
from pliant.control.ik import WholeBodyIKParams
from pliant.control.joint_pd import JointPDParams
from pliant.control.limits import CollisionAvoidanceParams
from pliant.control.operator import DirectionSourceParams, OperatorParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.control.supervisor import SupervisorParams
from pliant.control.wrench import WrenchConditioningParams
from pliant.sim.robot import Q_ARM_READY, RobotIndices, tool_conditioning

ARM_P_GAIN = (1500.0, 1500.0, 800.0, 800.0, 100.0, 100.0, 100.0)  # [N·m/rad]
ARM_D_GAIN = (30.0, 30.0, 15.0, 15.0, 1.0, 1.0, 1.0)  # [N·m·s/rad]
ARM_QDOT_MAX = 1.5  # [rad/s]
BASE_QDOT_MAX = (0.5, 0.5, 1.0)  # (ẋ, ẏ) [m/s], ψ̇ [rad/s]
BASE_WEIGHT = 3.0  # base joints cost 3× arm joints in the weighted least squares


def controller_params(
    model: object,
    v_d_m_s: float,
    direction: DirectionSourceParams,
    project: bool = True,
    supervisor: SupervisorParams | None = None,
    fixed_base: bool = False,
) -> ControllerParams:
    """The controller of every trial, bound to the simulated robot in ``model``.

    Args:
        model: the compiled MuJoCo model of the world (robot limits and tool are read from it).
        v_d_m_s: attractor speed v_d [m/s].
        direction: where the direction comes from (see :mod:`pliant.experiments.methods`).
        project: use eq. (3) (True) or the plain eq. (1).
        supervisor: limits and goal; defaults to :class:`SupervisorParams` defaults.
        fixed_base: control the arm alone (7 joints, the base stays put), as in Fig. 5.
    """
    robot = RobotIndices.from_model(model)
    mass, com, grasp = tool_conditioning(model)
    operator = OperatorParams(
        v_d_m_s=v_d_m_s,
        estimator=direction,
        translation=TranslationalAdmittanceParams(
            mass_kg=5.0, damping_n_s_m=150.0, stiffness_n_m=300.0, project=project
        ),
        rotation=RotationalFollowerParams(inertia_kg_m2=0.05, damping_nm_s_rad=2.0),
        conditioning=WrenchConditioningParams(
            tool_mass_kg=mass,
            tool_com_sensor_m=com,
            p_sensor_grasp_m=grasp,
            force_deadband_n=0.5,
            torque_deadband_nm=0.05,
        ),
    )
    n_arm = len(ARM_P_GAIN)
    if fixed_base:
        ik = WholeBodyIKParams(
            q_lower=robot.q_lower[3:],
            q_upper=robot.q_upper[3:],
            qdot_max=ARM_QDOT_MAX,
            q_comfort_arm=Q_ARM_READY,
            n_base=0,
        )
    else:
        ik = WholeBodyIKParams(
            q_lower=robot.q_lower,
            q_upper=robot.q_upper,
            qdot_max=np.r_[BASE_QDOT_MAX, [ARM_QDOT_MAX] * n_arm],
            q_comfort_arm=Q_ARM_READY,
            base_speed_max_m_s=BASE_QDOT_MAX[0],
            base_yaw_rate_max_rad_s=BASE_QDOT_MAX[2],
            joint_weights=np.r_[[BASE_WEIGHT] * 3, [1.0] * n_arm],
            collision=CollisionAvoidanceParams(),
        )
    joint_pd = JointPDParams(
        p_gain=ARM_P_GAIN,
        d_gain=ARM_D_GAIN,
        torque_max=robot.arm_torque_limit,
        velocity_cutoff_hz=20.0,
    )
    return ControllerParams(
        operator=operator,
        ik=ik,
        joint_pd=joint_pd,
        supervisor=supervisor if supervisor is not None else SupervisorParams(),
    )
