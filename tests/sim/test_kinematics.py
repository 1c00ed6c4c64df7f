"""MujocoKinematics: pose and Jacobian of the grasp site, and the self-collision distances and
their Jacobians, against finite differences; the damper in a kinematic closed loop."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from pliant.control.kinematics import CollisionKinematics, Kinematics, PointKinematics
from pliant.errors import ParameterError
from pliant.sim.kinematics import MujocoKinematics
from pliant.sim.robot import (
    FT_SITE,
    GRASP_SITE,
    JOINTS,
    MANIPULATOR_JOINTS,
    Q_READY,
    SELF_COLLISION_PAIRS,
    TORSO_BODY,
    RobotIndices,
    load_robot_spec,
    robot_model,
)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return robot_model()


def _random_q(model: mujoco.MjModel, rng: np.random.Generator) -> np.ndarray:
    """(11,) a configuration: base anywhere near the origin, lift and arm inside their limits."""
    idx = RobotIndices.from_model(model)
    base = rng.uniform([-2.0, -2.0, -4.0], [2.0, 2.0, 4.0])
    return np.concatenate([base, rng.uniform(idx.q_lower[3:], idx.q_upper[3:])])


def _rotation_log(R: np.ndarray) -> np.ndarray:
    """(3,) rotation vector of the rotation matrix R (angle < π)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.ravel())
    omega = np.zeros(3)
    mujoco.mju_quat2Vel(omega, quat, 1.0)
    return omega


def test_satisfies_the_protocol(model: mujoco.MjModel) -> None:
    kinematics = MujocoKinematics(model)
    assert isinstance(kinematics, Kinematics)
    assert kinematics.n_joints == len(JOINTS)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("site", [GRASP_SITE, FT_SITE])
def test_jacobian_matches_finite_differences(model: mujoco.MjModel, seed: int, site: str) -> None:
    kinematics = MujocoKinematics(model, site=site)
    q = _random_q(model, np.random.default_rng(seed))
    J = kinematics.evaluate(q).J_world  # (6, 11)
    h = 1e-6
    J_fd = np.zeros_like(J)
    for i in range(len(q)):
        step = np.zeros_like(q)
        step[i] = h
        plus, minus = kinematics.evaluate(q + step), kinematics.evaluate(q - step)
        J_fd[:3, i] = (plus.p_world_hand - minus.p_world_hand) / (2 * h)
        J_fd[3:, i] = _rotation_log(plus.R_world_hand @ minus.R_world_hand.T) / (2 * h)
    np.testing.assert_allclose(J, J_fd, atol=1e-7)


def test_base_columns_follow_the_convention(model: mujoco.MjModel) -> None:
    """(ẋ, ẏ) translate the hand in world x, y; ψ̇ turns it about the base's vertical axis."""
    q = np.concatenate([[0.3, -0.2, 0.7], Q_READY])
    hand = MujocoKinematics(model).evaluate(q)
    np.testing.assert_allclose(hand.J_world[:, 0], [1, 0, 0, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(hand.J_world[:, 1], [0, 1, 0, 0, 0, 0], atol=1e-12)
    lever = hand.p_world_hand - [0.3, -0.2, 0.0]
    expected = np.concatenate([np.cross([0, 0, 1], lever), [0, 0, 1]])
    np.testing.assert_allclose(hand.J_world[:, 2], expected, atol=1e-12)


def test_pose_matches_the_simulation(model: mujoco.MjModel) -> None:
    q = _random_q(model, np.random.default_rng(7))
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    hand = MujocoKinematics(model).evaluate(q)
    site = model.site(GRASP_SITE).id
    np.testing.assert_allclose(hand.p_world_hand, data.site_xpos[site], atol=1e-12)
    np.testing.assert_allclose(hand.R_world_hand, data.site_xmat[site].reshape(3, 3), atol=1e-12)


def test_does_not_disturb_the_simulation(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    data.qpos[3:] = Q_READY
    for _ in range(10):
        mujoco.mj_step(model, data)
    before = [data.qpos.copy(), data.qvel.copy(), data.xpos.copy(), data.site_xpos.copy()]
    MujocoKinematics(model).evaluate(_random_q(model, np.random.default_rng(3)))
    after = [data.qpos, data.qvel, data.xpos, data.site_xpos]
    for old, new in zip(before, after, strict=True):
        np.testing.assert_array_equal(old, new)


def test_results_are_fresh_copies(model: mujoco.MjModel) -> None:
    kinematics = MujocoKinematics(model)
    first = kinematics.evaluate(np.zeros(11))
    kept = [array.copy() for array in first]
    kinematics.evaluate(_random_q(model, np.random.default_rng(4)))
    for array, copy in zip(first, kept, strict=True):
        np.testing.assert_array_equal(array, copy)


def test_selects_the_columns_of_its_joints_in_a_larger_model() -> None:
    """With a free-floating box first, the robot's dofs sit at 6..16; a subset picks columns."""
    spec = load_robot_spec()
    box = spec.worldbody.add_body(name="box", pos=[2, 0, 0.5])
    box.add_freejoint()
    box.add_geom(size=[0.1, 0, 0])
    model = spec.compile()
    assert model.nv == 17
    idx = RobotIndices.from_model(model)
    q = _random_q(model, np.random.default_rng(5))
    full = MujocoKinematics(model).evaluate(q)
    arm = MujocoKinematics(model, joints=MANIPULATOR_JOINTS).evaluate(q[3:])
    assert full.J_world.shape == (6, 11) and arm.J_world.shape == (6, 8)
    # The lift-and-arm adapter keeps the base at qpos0 (the origin): same columns once rotated.
    data = mujoco.MjData(model)
    data.qpos[idx.qpos_adr] = q
    mujoco.mj_forward(model, data)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, idx.grasp_site_id)
    np.testing.assert_allclose(full.J_world, np.vstack([jacp, jacr])[:, idx.dof_adr], atol=1e-12)
    c, s = np.cos(q[2]), np.sin(q[2])
    R_yaw = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(full.J_world[:3, 3:], R_yaw @ arm.J_world[:3], atol=1e-12)
    np.testing.assert_allclose(full.J_world[3:, 3:], R_yaw @ arm.J_world[3:], atol=1e-12)


def test_rejects_bad_arguments(model: mujoco.MjModel) -> None:
    with pytest.raises(ParameterError, match="site"):
        MujocoKinematics(model, site="nose")
    with pytest.raises(ParameterError, match="joints"):
        MujocoKinematics(model, joints=("arm_1", "arm_8"))
    with pytest.raises(ParameterError, match="joints"):
        MujocoKinematics(model, joints=())
    with pytest.raises(ParameterError, match=r"shape \(11,\)"):
        MujocoKinematics(model).evaluate(np.zeros(7))
    free = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><freejoint name="free"/><geom size="0.1"/>'
        '<site name="s"/></body></worldbody></mujoco>'
    )
    with pytest.raises(ParameterError, match="hinge or slide"):
        MujocoKinematics(free, site="s", joints=("free",))


def test_repeated_q_returns_the_cached_read_only_result(model) -> None:
    kin = MujocoKinematics(model)
    q = _random_q(model, np.random.default_rng(4))
    first = kin.evaluate(q)
    again = kin.evaluate(q.copy())
    assert again is first
    assert not first.J_world.flags.writeable
    moved = q.copy()
    moved[5] += 1e-3
    assert kin.evaluate(moved) is not first
    np.testing.assert_array_equal(kin.evaluate(q).J_world, first.J_world)


@pytest.mark.parametrize("joints", [JOINTS, MANIPULATOR_JOINTS])
def test_posed_is_evaluate_without_copies_and_forgets_the_cached_q(model, joints) -> None:
    kin = MujocoKinematics(model, joints=joints, collision_pairs=SELF_COLLISION_PAIRS)
    reference = MujocoKinematics(model, joints=joints, collision_pairs=SELF_COLLISION_PAIRS)
    rng = np.random.default_rng(8)
    q, other = (_random_q(model, rng)[-len(joints) :] for _ in range(2))
    kin.evaluate(q)  # cached ...
    p, R, J = kin.posed(other)  # ... then the data moved to another q
    want = reference.evaluate(other)
    for got, expected in ((p, want.p_world_hand), (R, want.R_world_hand), (J, want.J_world)):
        assert got.tobytes() == np.ascontiguousarray(expected).tobytes()
    # what evaluate, distances and the gravity torque give at q is q's again, not other's
    again = kin.evaluate(q)
    assert again.J_world.tobytes() == reference.evaluate(q).J_world.tobytes()
    kin.posed(other)
    near, near_too = kin.distances(q, 0.3), reference.distances(q, 0.3)
    assert near.distance_m.size and near.J.tobytes() == near_too.J.tobytes()
    kin.posed(other)
    assert kin.gravity_torque(q).tobytes() == reference.gravity_torque(q).tobytes()


def test_gravity_torque_matches_the_world_model(model) -> None:
    from pliant.sim.mechanisms import drawer
    from pliant.sim.world import World

    world = World(drawer())
    kin = MujocoKinematics(robot_model())
    q = world.q_start
    np.testing.assert_allclose(kin.gravity_torque(q)[3:], world.gravity_torque(q), atol=1e-9)


# --- self-collision distances (the CollisionKinematics protocol) ------------------------------


def _pair_kinematics(model: mujoco.MjModel, pair: tuple[str, str]) -> MujocoKinematics:
    return MujocoKinematics(model, collision_pairs=(pair,))


def _distance(kinematics: MujocoKinematics, q: np.ndarray) -> float:
    """The signed distance of the adapter's one pair at q [m] (< 10 m)."""
    found = kinematics.distances(q, 10.0)
    assert len(found.pairs) == 1
    return float(found.distance_m[0])


def _has_cylinder(model: mujoco.MjModel, pair: tuple[str, str]) -> bool:
    """Cylinders go through MuJoCo's GJK/EPA, whose witness points are only as exact as
    ``opt.ccd_tolerance`` (1e-6 by default); the other pairs have closed-form distances."""
    cylinder = int(mujoco.mjtGeom.mjGEOM_CYLINDER)
    return any(model.geom(name).type == cylinder for name in pair)


def _check_rows_against_finite_differences(
    model: mujoco.MjModel, q: np.ndarray, max_distance_m: float, rtol: float, rtol_gjk: float
) -> int:
    """Every row of ``distances(q)`` against central differences of its pair's distance."""
    found = MujocoKinematics(model, collision_pairs=SELF_COLLISION_PAIRS).distances(
        q, max_distance_m
    )
    h = 1e-6
    for pair, distance, row in zip(found.pairs, found.distance_m, found.J, strict=True):
        single = _pair_kinematics(model, pair)
        assert _distance(single, q) == pytest.approx(distance, abs=1e-12)
        numeric = np.zeros(len(q))
        for i in range(len(q)):
            step = np.zeros(len(q))
            step[i] = h
            numeric[i] = (_distance(single, q + step) - _distance(single, q - step)) / (2 * h)
        tolerance = (rtol_gjk if _has_cylinder(model, pair) else rtol) * np.linalg.norm(numeric)
        np.testing.assert_allclose(row, numeric, atol=tolerance, err_msg=f"{pair} at d={distance}")
    return len(found.pairs)


def _near_postures(model: mujoco.MjModel, seed: int, count: int) -> list[np.ndarray]:
    """``count`` random configurations, lift and arm within limits, with pairs within 0.3 m."""
    kinematics = MujocoKinematics(model, collision_pairs=SELF_COLLISION_PAIRS)
    rng = np.random.default_rng(seed)
    postures = []
    while len(postures) < count:
        q = _random_q(model, rng)
        found = kinematics.distances(q, 0.3)
        if len(found.pairs) and found.distance_m.min() > 0.0:
            postures.append(q)
    return postures


@pytest.fixture(scope="module")
def tight_model() -> mujoco.MjModel:
    """The robot with GJK/EPA converged to 1e-12: cylinder pairs exact too."""
    model = robot_model()
    model.opt.ccd_tolerance = 1e-12
    model.opt.ccd_iterations = 200
    return model


@pytest.mark.parametrize("preset", ["drawer", "cupboard_door", "microwave_door"])
def test_distance_rows_match_finite_differences_at_the_start_poses(
    model: mujoco.MjModel, tight_model: mujoco.MjModel, preset: str
) -> None:
    from pliant.sim.mechanisms import PRESETS
    from pliant.sim.world import World

    q = World(PRESETS[preset]()).q_start
    assert _check_rows_against_finite_differences(model, q, 0.3, 1e-5, 1e-3) >= 3
    _check_rows_against_finite_differences(tight_model, q, 0.3, 1e-5, 1e-5)


@pytest.mark.parametrize("seed", range(3))
def test_distance_rows_match_finite_differences_at_random_postures(
    model: mujoco.MjModel, tight_model: mujoco.MjModel, seed: int
) -> None:
    for q in _near_postures(model, seed, 2):
        assert _check_rows_against_finite_differences(model, q, 0.3, 1e-5, 1e-3) >= 1
        _check_rows_against_finite_differences(tight_model, q, 0.3, 1e-5, 1e-5)


def _sphere_box_distance(model: mujoco.MjModel, q: np.ndarray, sphere: str, box: str) -> float:
    """Signed distance [m] of a sphere geom to a box geom at q, from their poses alone."""
    data = mujoco.MjData(model)
    data.qpos[RobotIndices.from_model(model).qpos_adr] = q
    mujoco.mj_kinematics(model, data)
    s, b = model.geom(sphere).id, model.geom(box).id
    local = data.geom_xmat[b].reshape(3, 3).T @ (data.geom_xpos[s] - data.geom_xpos[b])
    excess = np.abs(local) - model.geom_size[b]
    box_sdf = np.linalg.norm(np.maximum(excess, 0.0)) + min(float(excess.max()), 0.0)
    return float(box_sdf - model.geom_size[s][0])


def test_penetration_gives_a_negative_distance_and_its_rate(
    model: mujoco.MjModel, tight_model: mujoco.MjModel
) -> None:
    rng = np.random.default_rng(11)
    for _ in range(300):  # the first seeded posture with the wrist 1-4 cm deep in the torso
        q = _random_q(model, rng)
        depth = _sphere_box_distance(model, q, "wrist", "torso")
        if -0.04 < depth < -0.01:
            break
    else:
        pytest.fail("no posture with the wrist inside the torso")
    found = MujocoKinematics(model, collision_pairs=SELF_COLLISION_PAIRS).distances(q, 0.05)
    distance = dict(zip(found.pairs, found.distance_m, strict=True))
    assert distance[("wrist", "torso")] == pytest.approx(depth, abs=1e-9)
    # The rows point out of the penetration too (ḋ = J q̇ with the signed d).
    _check_rows_against_finite_differences(model, q, 0.05, 1e-5, 1e-3)
    _check_rows_against_finite_differences(tight_model, q, 0.05, 1e-5, 1e-5)


def test_distance_matches_an_independent_sphere_box_computation(model: mujoco.MjModel) -> None:
    kinematics = _pair_kinematics(model, ("elbow", "torso"))
    for q in _near_postures(model, 5, 4):
        expected = _sphere_box_distance(model, q, "elbow", "torso")
        found = kinematics.distances(q, 10.0)
        assert found.distance_m[0] == pytest.approx(expected, abs=1e-9)


def test_pairs_beyond_the_query_distance_are_left_out(model: mujoco.MjModel) -> None:
    kinematics = MujocoKinematics(model, collision_pairs=SELF_COLLISION_PAIRS)
    assert kinematics.collision_pairs == SELF_COLLISION_PAIRS
    q = np.concatenate([[0.3, -0.2, 0.7], Q_READY])
    every = kinematics.distances(q, 10.0)
    assert every.pairs == SELF_COLLISION_PAIRS  # all of them, in their order
    assert every.J.shape == (len(SELF_COLLISION_PAIRS), 11)
    for cutoff in (0.07, 0.1, 0.3):
        near = every.distance_m < cutoff
        found = kinematics.distances(q, cutoff)
        assert 0 < len(found.pairs) < len(SELF_COLLISION_PAIRS)
        assert found.pairs == tuple(p for p, keep in zip(every.pairs, near, strict=True) if keep)
        np.testing.assert_allclose(found.distance_m, every.distance_m[near], atol=1e-12)
        np.testing.assert_allclose(found.J, every.J[near], atol=1e-12)
        assert np.all(found.distance_m < cutoff)
    none = kinematics.distances(q, 1e-3)
    assert none.pairs == () and none.distance_m.shape == (0,) and none.J.shape == (0, 11)
    assert MujocoKinematics(model).distances(q, 1.0).J.shape == (0, 11)  # no pairs given


@pytest.mark.parametrize("cutoff", [0.02, 0.05, 0.12, 0.3])
def test_the_bounding_sphere_test_leaves_out_only_pairs_beyond_the_cutoff(
    model: mujoco.MjModel, cutoff: float
) -> None:
    """distances() measures only pairs whose bounding spheres come within the cutoff: at many
    random postures it gives what mj_geomDistance on every pair gives, to the bit."""
    kinematics = MujocoKinematics(model, collision_pairs=SELF_COLLISION_PAIRS)
    data, fromto = mujoco.MjData(model), np.empty(6)
    ids = [(model.geom(a).id, model.geom(b).id) for a, b in SELF_COLLISION_PAIRS]
    rng = np.random.default_rng(3)
    measured = 0
    for _ in range(400):
        q = _random_q(model, rng)
        data.qpos[RobotIndices.from_model(model).qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        every = [mujoco.mj_geomDistance(model, data, a, b, cutoff, fromto) for a, b in ids]
        expected = tuple(p for p, d in zip(SELF_COLLISION_PAIRS, every, strict=True) if d < cutoff)
        found = kinematics.distances(q, cutoff)
        assert found.pairs == expected
        np.testing.assert_array_equal(found.distance_m, [d for d in every if d < cutoff])
        measured += len(found.pairs)
    assert measured > 0


def test_distances_satisfy_the_collision_protocol(model: mujoco.MjModel) -> None:
    assert isinstance(
        MujocoKinematics(model, collision_pairs=SELF_COLLISION_PAIRS), CollisionKinematics
    )


@pytest.mark.parametrize(
    "pair",
    [("elbow", "nose"), ("nose", "torso"), ("elbow",), ("elbow", "torso", "column"), "elbow"],
)
def test_bad_collision_pairs_raise(model: mujoco.MjModel, pair) -> None:
    with pytest.raises(ParameterError, match="collision_pairs"):
        MujocoKinematics(model, collision_pairs=(("upper_arm", "torso"), pair))


# --- closed loop: the damper keeps the elbow off the torso -----------------------------------

# The cupboard door's start pose (pliant.sim.world.World, at the time of writing): the elbow
# 9 cm from the torso. Pushing the hand towards the torso at 0.45 m/s for 1 s, the IK without
# the damper drives the elbow 8 mm into the torso.
Q_CUPBOARD = np.array([0.081, 0.2, 0.0, 0.094, -1.37, 0.191, -0.276, 1.832, -0.261, -0.211, -0.516])
PUSH_M_S = 0.45


def _push_hand_to_torso(ik_params, duration_s: float = 1.0, dt: float = 1e-3) -> float:
    """Integrate q += q̇ dt under a hand twist towards the torso; the elbow's closest approach."""
    from pliant.control.ik import WholeBodyIK

    model = robot_model()
    kinematics = MujocoKinematics(model, collision_pairs=SELF_COLLISION_PAIRS)
    elbow = _pair_kinematics(model, ("elbow", "torso"))
    data = mujoco.MjData(model)
    torso = model.body(TORSO_BODY).id
    ik = WholeBodyIK(ik_params)
    q = Q_CUPBOARD.copy()
    closest = np.inf
    for _ in range(round(duration_s / dt)):
        hand = kinematics.evaluate(q)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        towards = data.xpos[torso] - hand.p_world_hand
        towards[2] = 0.0
        twist = np.concatenate([PUSH_M_S * towards / np.linalg.norm(towards), np.zeros(3)])
        detection = ik.detection_distance_m
        distances = None if detection is None else kinematics.distances(q, detection)
        q = q + ik.solve(hand, q, twist, dt, distances).qdot * dt
        closest = min(closest, _distance(elbow, q))
    return closest


@pytest.fixture(scope="module")
def controller_ik():
    from pliant.experiments.methods import method
    from pliant.experiments.params import controller_params

    direction = method("gated").direction(0.05, 0.5, np.array([-1.0, 0.0, 0.0]))
    params = controller_params(robot_model(), 0.05, direction, q_comfort_arm=Q_CUPBOARD[3:])
    assert params.ik.collision is not None
    # The joint-limit repulsion at the default 0.1 band: the trials' wider bands keep this
    # push's elbow off the torso on their own, and the damper is what is tested here.
    return dataclasses.replace(params.ik, limit_margin_rad=0.1)


def test_without_the_damper_the_push_drives_the_elbow_into_the_torso(controller_ik) -> None:
    free = dataclasses.replace(controller_ik, collision=None)
    assert _push_hand_to_torso(free) < controller_ik.collision.min_distance_m - 0.002


@pytest.mark.parametrize("repulsion_gain_1_s", [None, 0.0])
def test_the_damper_keeps_the_elbow_off_the_torso(controller_ik, repulsion_gain_1_s) -> None:
    params = controller_ik
    if repulsion_gain_1_s is not None:  # the rows alone, without the null-space push
        collision = dataclasses.replace(params.collision, repulsion_gain_1_s=repulsion_gain_1_s)
        params = dataclasses.replace(params, collision=collision)
    closest = _push_hand_to_torso(params)
    assert closest >= params.collision.min_distance_m - 0.002
    assert closest < params.collision.detection_distance_m  # the damper had to act


# --- point Jacobians (the arm's obstacle damper) -------------------------------------------


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("link", ["link3", "link5", "base"])
def test_point_jacobian_matches_finite_differences(model: mujoco.MjModel, seed: int, link) -> None:
    """A point fixed to ``link``, 5 cm off its origin: J q̇ dt is how far it moves."""
    kinematics = MujocoKinematics(model)
    assert isinstance(kinematics, PointKinematics)
    rng = np.random.default_rng(seed)
    q = _random_q(model, rng)
    data = mujoco.MjData(model)
    body = model.body(link).id
    offset = rng.normal(size=3) * 0.05  # in the link frame

    def point(qq: np.ndarray) -> np.ndarray:
        data.qpos[:] = qq
        mujoco.mj_kinematics(model, data)
        return data.xpos[body] + data.xmat[body].reshape(3, 3) @ offset

    J = kinematics.point_jacobian(q, link, point(q))
    assert J.shape == (3, len(JOINTS))
    h = 1e-6
    for j in range(len(JOINTS)):
        step = np.zeros(len(JOINTS))
        step[j] = h
        rate = (point(q + step) - point(q - step)) / (2 * h)
        np.testing.assert_allclose(rate, J[:, j], atol=1e-6)


def test_point_jacobian_of_an_unknown_link_names_it(model: mujoco.MjModel) -> None:
    with pytest.raises(ParameterError, match="link must be a body"):
        MujocoKinematics(model).point_jacobian(np.zeros(len(JOINTS)), "no_such_link", np.zeros(3))
