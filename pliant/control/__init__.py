"""The method of Lutscher et al. (ICRA 2010), hardware-agnostic: numpy only, no simulator.

The tick can run as numba kernels (the IK: :mod:`pliant.control.kernels`; the estimate,
conditioning, eq. 1–4, joint PD and the supervisor's checks: :mod:`pliant.control.tick_kernels`;
extra ``pliant[fast]``), opt-in by ``PLIANT_KERNELS=numba`` or ``compiled=True``
(:mod:`pliant.control.paths`); numba is imported only then.

Blocks, in the order of the data flow (``docs/controller.md``):

- :class:`WrenchConditioner` -- raw F/T reading → contact wrench at the grasp point (world).
- :class:`DirectionEstimator` -- hand velocity → motion direction d (Sec. II-C, III-B).
- :class:`FixedDirectionParams`, :class:`PathFitDirectionParams`,
  :class:`ForceAdaptiveDirectionParams` -- alternative direction sources (baselines).
- :class:`StallProbeParams` -- sweeps a held ``d0`` round a cone while a latch holds (ours).
- :class:`ArticulationIdentifier` -- beside the controller, an observer: hand path → the
  mechanism's type (prismatic or revolute), axis, centre and radius or line, with uncertainties.
- :class:`TranslationalAdmittance` -- eq. (1)–(3): attractor ``v_d d`` → compliant velocity.
- :class:`RotationalFollower` -- eq. (4): moment → angular velocity (zero stiffness).
- :class:`MechanismOperator` -- the four above in one tick → desired hand twist.
- :class:`CartesianController` -- the Cartesian mode: the operator and the supervisor, for a
  robot that takes a hand twist (its own OSC, IK or Cartesian velocity interface).
- :class:`WholeBodyIK` -- whole-body differential IK of base and arm (Sec. II-B, II-D), with
  :class:`CollisionAvoidanceParams` for self-collision avoidance.
- :class:`JointPD` -- the inner joint loop (Sec. II-B).
- :class:`Supervisor` -- limits, goal, stall, invalid or stale inputs.
- :class:`WholeBodyController` -- the whole 1 kHz tick; kinematics injected (:class:`Kinematics`).
- :mod:`pliant.control.defaults` -- the documented parameter set (gains, deadbands, the gated
  estimator, the supervisor's limits, v_d and T_MA).
"""

from pliant.control import defaults
from pliant.control.admittance import (
    AdmittanceOutput,
    TranslationalAdmittance,
    TranslationalAdmittanceParams,
    project_onto,
)
from pliant.control.cartesian import CartesianController, CartesianOutput, CartesianParams
from pliant.control.closing import ClosingParams, EndStopDetector
from pliant.control.controller import ControllerParams, ControlOutput, WholeBodyController
from pliant.control.estimator import (
    DirectionEstimate,
    DirectionEstimator,
    DirectionEstimatorParams,
    DirectionSource,
)
from pliant.control.identification import (
    ArticulationEstimate,
    ArticulationIdentifier,
    ArticulationIdentifierParams,
    ArticulationType,
)
from pliant.control.ik import IKSolution, WholeBodyIK
from pliant.control.ik_params import WholeBodyIKParams
from pliant.control.joint_pd import JointPD, JointPDParams
from pliant.control.kinematics import (
    CollisionKinematics,
    Distances,
    HandKinematics,
    Kinematics,
    PointKinematics,
)
from pliant.control.limits import (
    ArmProximity,
    BaseProximity,
    CollisionAvoidanceLimit,
    CollisionAvoidanceParams,
    Constraint,
)
from pliant.control.model_tangent import ModelTangentDirection, ModelTangentDirectionParams
from pliant.control.operator import (
    DirectionSourceParams,
    MechanismOperator,
    OperatorOutput,
    OperatorParams,
)
from pliant.control.probe import StallProbe, StallProbeParams
from pliant.control.rotation import RotationalFollower, RotationalFollowerParams
from pliant.control.sma import MovingAverage, MovingAverageParams
from pliant.control.strategies import (
    FixedDirectionParams,
    ForceAdaptiveDirectionParams,
    PathFitDirectionParams,
)
from pliant.control.supervisor import Status, Supervisor, SupervisorParams, SupervisorState
from pliant.control.wrench import WrenchConditioner, WrenchConditioningParams

__all__ = [
    "AdmittanceOutput",
    "ArmProximity",
    "ArticulationEstimate",
    "ArticulationIdentifier",
    "ArticulationIdentifierParams",
    "ArticulationType",
    "BaseProximity",
    "CartesianController",
    "CartesianOutput",
    "CartesianParams",
    "ClosingParams",
    "CollisionAvoidanceLimit",
    "CollisionAvoidanceParams",
    "CollisionKinematics",
    "Constraint",
    "ControlOutput",
    "ControllerParams",
    "DirectionEstimate",
    "DirectionEstimator",
    "DirectionEstimatorParams",
    "DirectionSource",
    "DirectionSourceParams",
    "Distances",
    "EndStopDetector",
    "FixedDirectionParams",
    "ForceAdaptiveDirectionParams",
    "HandKinematics",
    "IKSolution",
    "JointPD",
    "JointPDParams",
    "Kinematics",
    "MechanismOperator",
    "ModelTangentDirection",
    "ModelTangentDirectionParams",
    "MovingAverage",
    "MovingAverageParams",
    "OperatorOutput",
    "OperatorParams",
    "PathFitDirectionParams",
    "PointKinematics",
    "RotationalFollower",
    "RotationalFollowerParams",
    "StallProbe",
    "StallProbeParams",
    "Status",
    "Supervisor",
    "SupervisorParams",
    "SupervisorState",
    "TranslationalAdmittance",
    "TranslationalAdmittanceParams",
    "WholeBodyController",
    "WholeBodyIK",
    "WholeBodyIKParams",
    "WrenchConditioner",
    "WrenchConditioningParams",
    "defaults",
    "project_onto",
]
