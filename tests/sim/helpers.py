"""Helpers of the tests of pliant.sim's set-up (stance, pose IK)."""

import math

import numpy as np

from pliant.sim.mechanisms import add_mechanism
from pliant.sim.robot import load_robot_spec


def compiled_world(mech):
    """The world's model (robot and one mechanism) and the id of its handle site."""
    spec = load_robot_spec()
    names = add_mechanism(spec, mech)
    model = spec.compile()
    return model, model.site(names.handle_site).id


def angle_between(R_a, R_b):
    """The angle of the rotation from R_b to R_a [rad], from its matrix (no MuJoCo)."""
    R = R_a @ R_b.T
    sin = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    cos = 0.5 * (np.trace(R) - 1.0)
    return math.atan2(sin, cos)
