"""The one controller parameter set used for every mechanism (Sec. III-C: "without change of
parameters"), and its binding to the simulated robot.

The paper leaves the gains open ("chosen heuristically so that no contact instability
occurred"). The task-space ones (admittance, force-follow, deadbands, the gated estimator) are
:mod:`pliant.control.defaults`, explained in ``docs/controller.md``; this module adds what is
the simulated robot's (tool, limits, joint gains, IK weights, the grasp's compliance the
identifier corrects for); the figures that justify them
come from ``pliant reproduce``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pliant.control import defaults
from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.controller import ControllerParams
from pliant.control.identification import ArticulationIdentifierParams
from pliant.control.ik_params import WholeBodyIKParams
from pliant.control.joint_pd import JointPDParams
from pliant.control.limits import CollisionAvoidanceParams
from pliant.control.operator import DirectionSourceParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.control.supervisor import SupervisorParams
from pliant.sim.grasp import GraspParams
from pliant.sim.robot import Q_READY, RobotIndices, tool_conditioning

# The manipulator's joint loop: the torso lift [N/m, N·s/m], then the arm [N·m/rad, N·m·s/rad].
# The lift's 2·10⁴ N/m against its ~25 kg (torso, arm, screw) is a 4.5 Hz loop, below the arm's.
MANIPULATOR_P_GAIN = (20000.0, 1500.0, 1500.0, 800.0, 800.0, 100.0, 100.0, 100.0)
MANIPULATOR_D_GAIN = (1500.0, 30.0, 30.0, 15.0, 15.0, 1.0, 1.0, 1.0)
MANIPULATOR_QDOT_MAX = (0.15, *(1.5,) * 7)  # lift [m/s], arm [rad/s]
LIFT_WEIGHT = 5.0  # the lift costs 5× an arm joint: it moves when the arm alone cannot reach
BASE_QDOT_MAX = (0.5, 0.5, 1.0)  # (ẋ, ẏ) [m/s], ψ̇ [rad/s]
BASE_WEIGHT = 20.0  # base joints cost 20× arm joints: the base follows its law, the arm the task
HAND_IN_BASE_M = (0.68, 0.0)  # the hand in the base frame in Q_READY: where the base keeps it
OBSTACLE_DAMPER = CollisionAvoidanceParams(
    min_distance_m=0.04, detection_distance_m=0.12, approach_speed_m_s=0.1
)  # the base keeps 4 cm from furniture: its box turns near corners one nearest point misses
ARM_OBSTACLE_DAMPER = CollisionAvoidanceParams(
    min_distance_m=0.02, detection_distance_m=0.12, approach_speed_m_s=0.1
)  # the arm keeps 2 cm: a link's nearest point is exact (a forearm past a cupboard's frame)
BASE_FOLLOW_GAIN_1_S = 1.0  # [1/s]: the base lags a hand moving at v_d by v_d / k_b (1–5 cm)


SUPERVISOR = dataclasses.replace(defaults.SUPERVISOR, max_repeated_readings=10)
"""The supervisor of every trial: the library's limits and sensor checks
(:data:`pliant.control.defaults.SUPERVISOR`: an F/T sensor of ±400 N and ±40 N·m, jumps of at
most 50 N and 5 N·m a sample), and a frozen-stream check: the
simulated sensor's noise (0.1 N a sample) never repeats a reading, so one repeated ten times in
a row (10 ms at 1 kHz, past the 5 ms after which a reported input age is stale) is a driver
that no longer reads the sensor (``docs/faults.md``)."""

LIMIT_MARGIN_FRACTION = 0.2
"""The null-space repulsion from a joint limit starts this share of the joint's range from it:
early enough on long arcs (a lid, an oven door) for the redundancy to wind the arm away before a
wrist or shoulder joint ends on its stop."""


def _limit_margins(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Per joint, :data:`LIMIT_MARGIN_FRACTION` of its range; 0.1 for an unlimited joint."""
    span = upper - lower
    return np.where(np.isfinite(span), LIMIT_MARGIN_FRACTION * np.nan_to_num(span), 0.1)


def controller_params(
    model: object,
    v_d_m_s: float,
    direction: DirectionSourceParams,
    project: bool = True,
    supervisor: SupervisorParams | None = None,
    fixed_base: bool = False,
    q_comfort_arm: np.ndarray | None = None,
    translation: TranslationalAdmittanceParams | None = None,
    rotation: RotationalFollowerParams | None = None,
) -> ControllerParams:
    """The controller of every trial, bound to the simulated robot in ``model``.

    Args:
        model: the compiled MuJoCo model of the world (robot limits and tool are read from it).
        v_d_m_s: attractor speed v_d [m/s].
        direction: where the direction comes from (see :mod:`pliant.experiments.methods`).
        project: use eq. (3) (True) or the plain eq. (1).
        supervisor: limits and goal; :data:`SUPERVISOR` when None.
        fixed_base: control the arm alone (7 joints, the base stays put), as in Fig. 5.
        q_comfort_arm: the arm's comfort posture (8,) [rad, m]; :data:`Q_READY` when None.
        translation: the gains of eq. (1) instead of the documented ones (``project`` above
            switches its eq. 3); None: :func:`pliant.control.defaults.translation`.
        rotation: the force-follow of eq. (4) instead of the documented one.
    """
    robot = RobotIndices.from_model(model)
    comfort = Q_READY if q_comfort_arm is None else q_comfort_arm
    operator = defaults.operator(
        direction, v_d_m_s, project, defaults.wrench_conditioning(*tool_conditioning(model))
    )
    if translation is not None or rotation is not None:
        operator = dataclasses.replace(
            operator,
            translation=(
                operator.translation
                if translation is None
                else dataclasses.replace(translation, project=project)
            ),
            rotation=operator.rotation if rotation is None else rotation,
        )
    weights = np.r_[LIFT_WEIGHT, [1.0] * (len(MANIPULATOR_P_GAIN) - 1)]  # (8,)
    if fixed_base:
        ik = WholeBodyIKParams(
            q_lower=robot.q_lower[3:],
            q_upper=robot.q_upper[3:],
            qdot_max=MANIPULATOR_QDOT_MAX,
            q_comfort_arm=comfort,
            n_base=0,
            joint_weights=weights,
            limit_margin_rad=_limit_margins(robot.q_lower[3:], robot.q_upper[3:]),
            collision=CollisionAvoidanceParams(),
        )
    else:
        ik = WholeBodyIKParams(
            q_lower=robot.q_lower,
            q_upper=robot.q_upper,
            qdot_max=np.r_[BASE_QDOT_MAX, MANIPULATOR_QDOT_MAX],
            q_comfort_arm=comfort,
            base_speed_max_m_s=BASE_QDOT_MAX[0],
            base_yaw_rate_max_rad_s=BASE_QDOT_MAX[2],
            joint_weights=np.r_[[BASE_WEIGHT] * 3, weights],
            hand_in_base_m=HAND_IN_BASE_M,
            base_follow_gain_1_s=BASE_FOLLOW_GAIN_1_S,
            limit_margin_rad=_limit_margins(robot.q_lower, robot.q_upper),
            collision=CollisionAvoidanceParams(),
            obstacles=OBSTACLE_DAMPER,
            arm_obstacles=ARM_OBSTACLE_DAMPER,
        )
    joint_pd = JointPDParams(
        p_gain=MANIPULATOR_P_GAIN,
        d_gain=MANIPULATOR_D_GAIN,
        torque_max=robot.manipulator_force_limit,
        velocity_cutoff_hz=20.0,
    )
    return ControllerParams(
        operator=operator,
        ik=ik,
        joint_pd=joint_pd,
        supervisor=SUPERVISOR if supervisor is None else supervisor,
    )


def identifier_params(grasp: GraspParams) -> ArticulationIdentifierParams:
    """The articulation identifier beside every trial's controller: the library's defaults,
    with the compliance of the simulated robot's grasp, ``1 / grasp.stiffness_n_m`` (the robot
    knows its gripper as it knows its tool; docs/controller.md, Identification)."""
    return ArticulationIdentifierParams(grasp_compliance_m_n=1.0 / grasp.stiffness_n_m)
