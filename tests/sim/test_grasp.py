"""Tests of the compliant grasp: GraspParams validation and the GraspSpring wrench.

The spring is read on a tiny model of two free bodies, a "gripper" and a "handle", each with a
site off its origin and turned against it, so the relative pose and velocity of the sites can
be set exactly through qpos and qvel.
"""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.sim.grasp import GraspParams, GraspSpring
from pliant.sim.mechanisms import drawer
from pliant.sim.sensors import ForceTorqueNoise
from pliant.sim.world import World

NO_NOISE = ForceTorqueNoise(0.0, 0.0, 0.0, 0.0)

# Where each site sits on its body (body frame): off the origin and turned.
P_BODY_SITE = {"gripper": np.array([0.10, -0.02, 0.03]), "handle": np.array([-0.04, 0.05, 0.0])}
AXIS_ANGLE_BODY_SITE = {"gripper": ([1.0, 2.0, 0.5], 0.7), "handle": ([0.0, -1.0, 1.0], 1.2)}


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _axis_angle(axis, angle):
    """(3, 3) rotation by ``angle`` about ``axis``, by Rodrigues' formula."""
    K = _skew(np.asarray(axis, dtype=float) / np.linalg.norm(axis))
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _quat(R):
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).ravel())
    return quat


def _R_body_site(body):
    return _axis_angle(*AXIS_ANGLE_BODY_SITE[body])


class TwoSites:
    """A gripper body and a handle body, free, with a site each; no gravity."""

    def __init__(self):
        spec = mujoco.MjSpec()
        spec.option.gravity = [0.0, 0.0, 0.0]
        for name in ("gripper", "handle"):
            body = spec.worldbody.add_body(name=name)
            body.add_freejoint(name=name)
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0.0, 0.0])
            body.add_site(name=name, pos=P_BODY_SITE[name], quat=_quat(_R_body_site(name)))
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.grasp_site = self.model.site("gripper").id
        self.handle_site = self.model.site("handle").id

    def spring(self, params):
        return GraspSpring(params, self.model, self.data, self.grasp_site, self.handle_site)

    def place(self, body, p_world_site, R_world_site, v_world_site=(0, 0, 0), w_world=(0, 0, 0)):
        """Put ``body``'s site at the pose (p, R) moving with (v, ω), world frame."""
        joint = self.model.joint(body)
        R_world_body = R_world_site @ _R_body_site(body).T
        p_world_body = p_world_site - R_world_body @ P_BODY_SITE[body]
        w_world = np.asarray(w_world, dtype=float)
        # a free joint's qvel: origin velocity in world, angular velocity in the body frame
        v_world_origin = np.asarray(v_world_site, dtype=float) - np.cross(
            w_world, p_world_site - p_world_body
        )
        adr, dof = joint.qposadr[0], joint.dofadr[0]
        self.data.qpos[adr : adr + 3] = p_world_body
        self.data.qpos[adr + 3 : adr + 7] = _quat(R_world_body)
        self.data.qvel[dof : dof + 3] = v_world_origin
        self.data.qvel[dof + 3 : dof + 6] = R_world_body.T @ w_world

    def wrench(self, spring):
        mujoco.mj_forward(self.model, self.data)
        return spring.wrench(*self.data.site_xpos[self.handle_site])


P_GRASP = np.array([0.6, -0.1, 0.9])
R_GRASP = _axis_angle([0.3, -0.5, 1.0], 2.1)  # neither the identity nor a simple turn


@pytest.fixture
def sites():
    return TwoSites()


def test_the_fixture_places_the_sites_where_asked(sites):
    sites.place("gripper", P_GRASP, R_GRASP)
    mujoco.mj_forward(sites.model, sites.data)
    np.testing.assert_allclose(sites.data.site_xpos[sites.grasp_site], P_GRASP, atol=1e-12)
    np.testing.assert_allclose(
        sites.data.site_xmat[sites.grasp_site].reshape(3, 3), R_GRASP, atol=1e-12
    )


# ---------------------------------------------------------------------------- GraspParams


@pytest.mark.parametrize(
    "field", ["stiffness_n_m", "rot_stiffness_nm_rad", "release_force_n", "release_torque_nm"]
)
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_grasp_params_need_positive_stiffness_and_thresholds(field, value):
    with pytest.raises(ParameterError, match=field):
        GraspParams(**{field: value})


@pytest.mark.parametrize("field", ["damping_n_s_m", "rot_damping_nm_s_rad"])
def test_grasp_params_need_non_negative_damping(field):
    assert getattr(GraspParams(**{field: 0.0}), field) == 0.0
    with pytest.raises(ParameterError, match=field):
        GraspParams(**{field: -1e-3})


@pytest.mark.parametrize("value", [0.0, -0.5, math.nan, math.inf])
def test_bar_slip_torque_is_positive_or_none(value):
    with pytest.raises(ParameterError, match="bar_slip_torque_nm"):
        GraspParams(bar_slip_torque_nm=value)
    assert GraspParams(bar_slip_torque_nm=None).bar_slip_torque_nm is None
    assert GraspParams().bar_slip_torque_nm == 0.5  # the documented default
    assert type(GraspParams(bar_slip_torque_nm=2).bar_slip_torque_nm) is float


def test_bad_grasp_parameters_fail_with_the_parameter_name():
    with pytest.raises(ValueError, match="stiffness_n_m"):
        GraspParams(stiffness_n_m=0.0)


# ---------------------------------------------------------------------------- the wrench


@pytest.mark.parametrize(
    "offset", [(0.004, 0.0, 0.0), (0.0, -0.003, 0.0), (0.001, 0.002, -0.005), (0.0, 0.0, 0.0)]
)
def test_at_rest_the_force_is_the_stiffness_times_the_offset(sites, offset):
    params = GraspParams(stiffness_n_m=1.2e4, rot_stiffness_nm_rad=25.0)
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP + np.asarray(offset), R_GRASP)
    wrench = np.array(sites.wrench(sites.spring(params)))
    # f = k (p_handle − p_grasp): towards the handle; no moment with the frames aligned
    np.testing.assert_allclose(wrench[:3], 1.2e4 * np.asarray(offset), atol=1e-9)
    np.testing.assert_allclose(wrench[3:], np.zeros(3), atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_at_rest_the_moment_is_the_rotational_stiffness_times_the_rotation_vector(sites, seed):
    """Handle frame = Rot(r) · grasp frame with a small world rotation vector r: m = k_r r in
    world coordinates, and the site positions alone set the force."""
    rng = np.random.default_rng(seed)
    r = rng.normal(size=3)
    r *= 0.05 / np.linalg.norm(r)  # 0.05 rad
    params = GraspParams(rot_stiffness_nm_rad=40.0, bar_slip_torque_nm=None)  # no slip
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP, _axis_angle(r, np.linalg.norm(r)) @ R_GRASP)
    wrench = np.array(sites.wrench(sites.spring(params)))
    np.testing.assert_allclose(wrench[3:], 40.0 * r, atol=1e-9)
    np.testing.assert_allclose(wrench[:3], np.zeros(3), atol=1e-9)


def test_the_moment_turns_the_hand_towards_the_handle(sites):
    """A handle turned +0.1 rad about world z from the hand: the moment on the hand is +z."""
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP, _axis_angle([0.0, 0.0, 1.0], 0.1) @ R_GRASP)
    params = GraspParams(rot_stiffness_nm_rad=30.0, bar_slip_torque_nm=None)
    wrench = sites.wrench(sites.spring(params))
    np.testing.assert_allclose(wrench[3:], [0.0, 0.0, 3.0], atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_damping_acts_on_the_relative_velocity_of_the_sites(sites, seed):
    """Coincident frames, both bodies moving and turning: f = c (v_handle − v_grasp) and
    m = c_r (ω_handle − ω_grasp), with v the velocity of each site (not of its body origin)."""
    rng = np.random.default_rng(seed)
    v_g, w_g, v_h, w_h = (rng.uniform(-0.5, 0.5, 3) for _ in range(4))
    params = GraspParams(damping_n_s_m=50.0, rot_damping_nm_s_rad=0.4)
    sites.place("gripper", P_GRASP, R_GRASP, v_g, w_g)
    sites.place("handle", P_GRASP, R_GRASP, v_h, w_h)
    wrench = np.array(sites.wrench(sites.spring(params)))
    np.testing.assert_allclose(wrench[:3], 50.0 * (v_h - v_g), atol=1e-9)
    np.testing.assert_allclose(wrench[3:], 0.4 * (w_h - w_g), atol=1e-9)


def test_spring_and_damping_add(sites):
    offset, r = np.array([0.002, -0.001, 0.003]), np.array([0.0, 0.03, -0.02])
    v, w = np.array([0.1, 0.2, -0.1]), np.array([0.5, 0.0, -0.3])
    params = GraspParams(
        stiffness_n_m=1e4,
        damping_n_s_m=60.0,
        rot_stiffness_nm_rad=30.0,
        rot_damping_nm_s_rad=0.3,
        bar_slip_torque_nm=None,
    )
    sites.place("gripper", P_GRASP, R_GRASP)
    R_handle = _axis_angle(r, np.linalg.norm(r)) @ R_GRASP
    sites.place("handle", P_GRASP + offset, R_handle, v, w)
    wrench = np.array(sites.wrench(sites.spring(params)))
    np.testing.assert_allclose(wrench[:3], 1e4 * offset + 60.0 * v, atol=1e-9)
    np.testing.assert_allclose(wrench[3:], 30.0 * r + 0.3 * w, atol=1e-9)


def test_the_spring_reads_the_live_data(sites):
    """One GraspSpring per world: it follows the data it was built on, step after step."""
    spring = sites.spring(GraspParams())
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP + np.array([0.001, 0.0, 0.0]), R_GRASP)
    first = sites.wrench(spring)
    sites.place("handle", P_GRASP + np.array([0.0, 0.002, 0.0]), R_GRASP)
    np.testing.assert_allclose(sites.wrench(spring)[:3], [0.0, 20.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(first[:3], [10.0, 0.0, 0.0], atol=1e-9)


# ---------------------------------------------------------------------------- bar slip

SLIP = GraspParams(rot_stiffness_nm_rad=30.0, bar_slip_torque_nm=0.5, release_torque_nm=15.0)
SLIP_LIMIT_RAD = 0.5 / 30.0  # the spring's angle about the bar at the slip torque


def _turned_in_the_grasp_frame(axis_grasp, angle):
    """The handle frame turned from the grasp frame by ``angle`` about ``axis_grasp`` (grasp
    coordinates): its rotation vector in the grasp frame is exactly angle · axis."""
    return R_GRASP @ _axis_angle(axis_grasp, angle)


def test_the_moment_about_the_bar_is_capped_at_the_slip_torque(sites):
    """A handle turned 0.1 rad about the bar (the grasp z) would ask 3 N·m of the spring; the
    bar turns in the fingers instead and the spring holds it at 0.5 N·m, about the bar."""
    spring = sites.spring(SLIP)
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP, _turned_in_the_grasp_frame([0.0, 0.0, 1.0], 0.1))
    wrench = np.array(sites.wrench(spring))
    np.testing.assert_allclose(wrench[3:], 0.5 * R_GRASP[:, 2], atol=1e-9)
    assert spring.slip_rad == pytest.approx(0.1 - SLIP_LIMIT_RAD, abs=1e-12)
    # below the slip torque it is the plain spring, and nothing slips
    still = sites.spring(SLIP)
    sites.place("handle", P_GRASP, _turned_in_the_grasp_frame([0.0, 0.0, 1.0], -0.01))
    np.testing.assert_allclose(sites.wrench(still)[3:], -0.3 * R_GRASP[:, 2], atol=1e-9)
    assert still.slip_rad == 0.0


@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], ids=["approach", "fingers"])
def test_the_other_axes_stay_stiff_while_the_bar_slips(sites, axis):
    """Turned 0.08 rad about the bar and 0.05 rad across it: the across part is k_r times its
    angle (1.5 N·m, three times the slip torque), the bar part is capped at 0.5 N·m."""
    axis = np.asarray(axis)
    rot = 0.05 * axis + np.array([0.0, 0.0, 0.08])  # rotation vector, grasp frame
    spring = sites.spring(SLIP)
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP, _turned_in_the_grasp_frame(rot, np.linalg.norm(rot)))
    moment_grasp = R_GRASP.T @ np.array(sites.wrench(spring))[3:]
    np.testing.assert_allclose(moment_grasp, 30.0 * 0.05 * axis + [0.0, 0.0, 0.5], atol=1e-9)
    # the same turn without slip: the bar part would be the spring's 2.4 N·m
    stiff = sites.spring(dataclasses.replace(SLIP, bar_slip_torque_nm=None))
    moment_stiff = R_GRASP.T @ np.array(sites.wrench(stiff))[3:]
    np.testing.assert_allclose(moment_stiff, 30.0 * rot, atol=1e-9)


def test_the_slip_is_coulomb_it_stays_where_the_bar_turned_until_reset(sites):
    spring = sites.spring(SLIP)
    z = [0.0, 0.0, 1.0]
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP, _turned_in_the_grasp_frame(z, 0.2))
    sites.wrench(spring)
    slipped = spring.slip_rad
    assert slipped == pytest.approx(0.2 - SLIP_LIMIT_RAD, abs=1e-12)
    # at the slipped angle the spring is at rest about the bar: no moment, no further slip
    sites.place("handle", P_GRASP, _turned_in_the_grasp_frame(z, slipped))
    np.testing.assert_allclose(sites.wrench(spring)[3:], np.zeros(3), atol=1e-9)
    assert spring.slip_rad == slipped
    # back to the grasped angle: the moment reverses, capped again, and the bar slips back
    sites.place("handle", P_GRASP, R_GRASP)
    np.testing.assert_allclose(sites.wrench(spring)[3:], -0.5 * R_GRASP[:, 2], atol=1e-9)
    assert spring.slip_rad == pytest.approx(SLIP_LIMIT_RAD, abs=1e-12)
    spring.reset()
    assert spring.slip_rad == 0.0
    np.testing.assert_allclose(sites.wrench(spring)[3:], np.zeros(3), atol=1e-9)


def test_the_slip_keeps_the_grasp_past_the_release_torque_about_the_bar(sites):
    """A turn about the bar that a stiff spring would answer with 30 N·m (past the 15 N·m
    release) only slips; the same turn across the bar releases the grasp."""
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP, _turned_in_the_grasp_frame([0.0, 0.0, 1.0], 1.0))
    assert sites.wrench(sites.spring(SLIP)) is not None
    assert sites.wrench(sites.spring(dataclasses.replace(SLIP, bar_slip_torque_nm=None))) is None
    sites.place("handle", P_GRASP, _turned_in_the_grasp_frame([1.0, 0.0, 0.0], 1.0))
    assert sites.wrench(sites.spring(SLIP)) is None


# ---------------------------------------------------------------------------- hold

ROLL_PI = np.diag([1.0, -1.0, -1.0])  # turned π about the approach (x): z along −bar


def test_hold_with_a_roll_of_pi_pulls_towards_the_rolled_frame(sites):
    """Held rolled by π, a hand on the rolled frame feels nothing; turned 0.03 rad off it (about
    any axis, the bar's included, below the slip), the moment turns it back onto the rolled
    frame: −k_r times the world rotation vector of the offset."""
    params = dataclasses.replace(SLIP, bar_slip_torque_nm=None)
    spring = sites.spring(params)
    spring.hold(ROLL_PI)
    R_handle = _axis_angle([0.2, 1.0, -0.4], 0.9)
    sites.place("handle", P_GRASP, R_handle)
    sites.place("gripper", P_GRASP, R_handle @ ROLL_PI)
    np.testing.assert_allclose(sites.wrench(spring), np.zeros(6), atol=1e-9)
    w = np.array([0.01, -0.02, 0.02])  # world rotation vector, 0.03 rad
    sites.place("gripper", P_GRASP, _axis_angle(w, np.linalg.norm(w)) @ R_handle @ ROLL_PI)
    np.testing.assert_allclose(sites.wrench(spring)[3:], -30.0 * w, atol=1e-9)
    # the unrolled hold sees the rolled hand π off: past the release torque
    unrolled = sites.spring(params)
    assert sites.wrench(unrolled) is None
    # hold(identity) is the default again
    spring.hold(np.eye(3))
    sites.place("gripper", P_GRASP, R_handle)
    np.testing.assert_allclose(sites.wrench(spring), np.zeros(6), atol=1e-9)


def test_hold_turns_the_slip_axis_with_the_grasp_frame(sites):
    """Held rolled by π, the bar is the grasp's −z: a turn of the handle about the bar still
    slips (capped at the slip torque), one across it does not."""
    spring = sites.spring(SLIP)
    spring.hold(ROLL_PI)
    R_handle = _axis_angle([0.2, 1.0, -0.4], 0.9)
    sites.place("gripper", P_GRASP, R_handle @ ROLL_PI)
    bar = R_handle[:, 2]
    sites.place("handle", P_GRASP, _axis_angle(bar, 0.1) @ R_handle)
    moment = np.array(sites.wrench(spring))[3:]
    np.testing.assert_allclose(moment, 0.5 * bar, atol=1e-9)
    assert abs(spring.slip_rad) == pytest.approx(0.1 - SLIP_LIMIT_RAD, abs=1e-12)


# ---------------------------------------------------------------------------- release


def test_the_grasp_releases_just_past_its_force_threshold(sites):
    spring = sites.spring(GraspParams(stiffness_n_m=1e4, release_force_n=10.0))
    sites.place("gripper", P_GRASP, R_GRASP)
    direction = np.array([2.0, -1.0, 2.0]) / 3.0
    sites.place("handle", P_GRASP + 0.99e-3 * direction, R_GRASP)  # 9.9 N
    held = sites.wrench(spring)
    assert held is not None
    assert np.linalg.norm(held[:3]) == pytest.approx(9.9, abs=1e-9)
    sites.place("handle", P_GRASP + 1.01e-3 * direction, R_GRASP)  # 10.1 N
    assert sites.wrench(spring) is None


def test_the_grasp_releases_just_past_its_torque_threshold(sites):
    params = GraspParams(rot_stiffness_nm_rad=30.0, release_torque_nm=1.5, bar_slip_torque_nm=None)
    spring = sites.spring(params)
    sites.place("gripper", P_GRASP, R_GRASP)
    axis = np.array([1.0, -2.0, 2.0]) / 3.0
    sites.place("handle", P_GRASP, _axis_angle(axis, 0.049) @ R_GRASP)  # 1.47 N·m
    held = sites.wrench(spring)
    assert held is not None
    assert np.linalg.norm(held[3:]) == pytest.approx(1.47, abs=1e-9)
    sites.place("handle", P_GRASP, _axis_angle(axis, 0.051) @ R_GRASP)  # 1.53 N·m
    assert sites.wrench(spring) is None


@pytest.mark.parametrize(
    ("v", "w", "released"),
    [
        ((0.19, 0.0, 0.0), (0.0, 0.0, 0.0), False),  # 9.5 N
        ((0.21, 0.0, 0.0), (0.0, 0.0, 0.0), True),  # 10.5 N
        ((0.0, 0.0, 0.0), (0.0, 9.5, 0.0), False),  # 0.95 N·m
        ((0.0, 0.0, 0.0), (0.0, 10.5, 0.0), True),  # 1.05 N·m
    ],
)
def test_the_damping_part_counts_towards_the_release(sites, v, w, released):
    params = GraspParams(
        damping_n_s_m=50.0, rot_damping_nm_s_rad=0.1, release_force_n=10.0, release_torque_nm=1.0
    )
    sites.place("gripper", P_GRASP, R_GRASP)
    sites.place("handle", P_GRASP, R_GRASP, v, w)
    assert (sites.wrench(sites.spring(params)) is None) == released


def test_grasp_releases_past_its_force_and_reports_it():
    world = World(drawer(), grasp=GraspParams(release_force_n=10.0), noise=NO_NOISE)
    world.handle_push_n = np.array([-30.0, 0.0, 0.0])
    for _ in range(200):
        world.step(world.gravity_torque(world.measure().q), np.zeros(3))
    assert not world.truth().grasp_held
    np.testing.assert_array_equal(world.truth().wrench_world, np.zeros(6))
