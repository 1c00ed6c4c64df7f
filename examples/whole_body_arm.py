"""pliant's whole controller on a robot it was not built for: a fixed-base 7-DoF arm.

The arm is the URDF of ``arm7.py`` (generated, not pliant's robot). Pinocchio gives the
kinematics (``pliant.pinocchio``), pliant's whole-body IK and joint PD turn the method's twist
into torques, and MuJoCo, loading the same URDF, is the world: a drawer and then a door, each
opened from a ``d0`` 45° off and tilted down, with the documented parameter set
(``pliant.control.defaults``). Run::

    python examples/whole_body_arm.py            # one line per mechanism
    python examples/whole_body_arm.py --json     # one JSON object
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).parent))

import arm7  # the arm, its scenes and the ground-truth judge

from pliant.control import (
    ControllerParams,
    JointPDParams,
    Status,
    WholeBodyController,
    WholeBodyIKParams,
    defaults,
)
from pliant.pinocchio import PinocchioKinematics

D0 = np.array([-1.0, 0.0, -1.0])  # 45° off the true opening direction (−x), tilted down
NOISE = np.array([0.1, 0.1, 0.1, 0.005, 0.005, 0.005])  # F/T noise, one sigma [N, N·m]


def controller_params() -> ControllerParams:
    """The documented parameter set on this arm: fixed base, its limits and joint gains."""
    return ControllerParams(
        operator=defaults.operator(defaults.estimator(D0)),  # gated estimator, v_d, T_MA
        ik=WholeBodyIKParams(
            q_lower=arm7.Q_LOWER,
            q_upper=arm7.Q_UPPER,
            qdot_max=arm7.QDOT_MAX,
            q_comfort_arm=arm7.Q_READY,
            n_base=0,  # a fixed base: the arm's 7 joints only
        ),
        joint_pd=JointPDParams(
            p_gain=arm7.P_GAIN,
            d_gain=arm7.D_GAIN,
            torque_max=arm7.TORQUE_MAX,
            velocity_cutoff_hz=20.0,
        ),
        supervisor=defaults.SUPERVISOR,
    )


def open_mechanism(urdf_path: str, mechanism: arm7.Mechanism) -> arm7.Outcome:
    """One opening: reset at the ready posture, then 1 kHz ticks until opened or stopped."""
    kinematics = PinocchioKinematics.from_urdf(urdf_path, "grasp")
    model = pin.buildModelFromUrdf(urdf_path)  # the robot's own model: gravity torques
    data = model.createData()
    world = arm7.World(urdf_path, mechanism, defaults.V_D_M_S)
    controller = WholeBodyController(controller_params(), kinematics)
    hand = kinematics.evaluate(arm7.Q_READY)
    # at rest, nothing but the tool: tare, and this run's d0
    controller.reset(arm7.Q_READY, arm7.sensor_reading(world.wrench, hand.R_world_hand), d0=D0)
    noise = np.random.default_rng(0)
    status = Status.RUNNING
    while True:
        q, qdot = world.data.qpos[:7].copy(), world.data.qvel[:7].copy()  # the encoders
        R_world_hand = kinematics.evaluate(q).R_world_hand  # the sensor is on the hand
        reading = arm7.sensor_reading(world.wrench, R_world_hand) + noise.normal(0.0, NOISE)
        tau_gravity = pin.computeGeneralizedGravity(model, data, q)
        out = controller.step(arm7.DT, q, qdot, reading, tau_gravity)
        status = out.supervisor.status
        if status is not Status.RUNNING:  # a compliant stop holds; a safe stop holds the arm
            break
        if world.step(out.tau_arm):
            break
    return world.outcome(status.value)


if __name__ == "__main__":
    raise SystemExit(arm7.main(None, __doc__.split("\n")[0], open_mechanism))
