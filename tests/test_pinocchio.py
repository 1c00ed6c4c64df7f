"""PinocchioKinematics agrees with MujocoKinematics on the pliant robot (MJCF and URDF); its
collision distances are checked on a small URDF robot with spheres, capsules and a box."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
coal = pytest.importorskip("coal")  # pinocchio's collision library
mujoco = pytest.importorskip("mujoco")

from pliant.control.ik import WholeBodyIK, WholeBodyIKParams  # noqa: E402
from pliant.control.kinematics import CollisionKinematics, Kinematics, PointKinematics  # noqa: E402
from pliant.control.limits import CollisionAvoidanceParams  # noqa: E402
from pliant.errors import ParameterError  # noqa: E402
from pliant.pinocchio import PinocchioKinematics  # noqa: E402
from pliant.sim.kinematics import MujocoKinematics  # noqa: E402
from pliant.sim.robot import (  # noqa: E402
    BASE_BODY,
    FT_SITE,
    GRASP_SITE,
    JOINTS,
    ROBOT_XML,
    SELF_COLLISION_PAIRS,
    RobotIndices,
    robot_model,
)

N = len(JOINTS)  # (x, y, yaw, lift, arm...)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return robot_model()


def _urdf(model: mujoco.MjModel, continuous: tuple[str, ...] = ()) -> str:
    """URDF of the robot below its base (the base joints become Pinocchio's planar root joint).

    Each body becomes a link joined to its parent by its single hinge (``continuous`` ones
    without limits) or slide (prismatic) or rigidly; each site becomes a link on a fixed joint.
    """

    def numbers(values: np.ndarray) -> str:
        return " ".join(repr(float(v)) for v in values)

    def origin(pos: np.ndarray, quat: np.ndarray) -> str:
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, quat)
        R = R.reshape(3, 3)
        rpy = (np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(R[2, 0]), np.arctan2(R[1, 0], R[0, 0]))
        return f'<origin xyz="{numbers(pos)}" rpy="{numbers(np.array(rpy))}"/>'

    base = model.body(BASE_BODY).id
    lines = ['<robot name="pliant">', f'<link name="{BASE_BODY}"/>']
    for body in range(base + 1, model.nbody):
        name, parent = model.body(body).name, model.body(model.body_parentid[body]).name
        lines.append(f'<link name="{name}"/>')
        joint = origin(model.body_pos[body], model.body_quat[body])
        joint += f'<parent link="{parent}"/><child link="{name}"/>'
        if model.body_jntnum[body] == 0:
            lines.append(f'<joint name="{name}_fixed" type="fixed">{joint}</joint>')
            continue
        j = model.body_jntadr[body]
        assert model.body_jntnum[body] == 1 and not model.jnt_pos[j].any()
        jname, axis = model.joint(j).name, numbers(model.jnt_axis[j])
        if jname in continuous:
            lines.append(f'<joint name="{jname}" type="continuous">{joint}<axis xyz="{axis}"/>')
        else:
            low, high = model.jnt_range[j]
            slide = model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
            kind = "prismatic" if slide else "revolute"
            lines.append(f'<joint name="{jname}" type="{kind}">{joint}<axis xyz="{axis}"/>')
            lines.append(f'<limit lower="{low}" upper="{high}" effort="100" velocity="2"/>')
        lines.append("</joint>")
    for site in range(model.nsite):
        name, parent = model.site(site).name, model.body(model.site_bodyid[site]).name
        lines.append(f'<link name="{name}"/><joint name="{name}_fixed" type="fixed">')
        lines.append(origin(model.site_pos[site], model.site_quat[site]))
        lines.append(f'<parent link="{parent}"/><child link="{name}"/></joint>')
    lines.append("</robot>")
    return "\n".join(lines)


def _configurations(model: mujoco.MjModel, count: int) -> list[np.ndarray]:
    """(n,) configurations: base yaw beyond ±π to exercise the angle mapping, lift and arm in
    their limits."""
    rng = np.random.default_rng(11)
    idx = RobotIndices.from_model(model)
    return [
        np.concatenate(
            [rng.uniform([-3, -3, -7], [3, 3, 7]), rng.uniform(idx.q_lower[3:], idx.q_upper[3:])]
        )
        for _ in range(count)
    ]


def _assert_agree(reference: Kinematics, other: Kinematics, qs: list[np.ndarray]) -> None:
    for q in qs:
        expected, actual = reference.evaluate(q), other.evaluate(q)
        for name, a, b in zip(expected._fields, actual, expected, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-9, err_msg=name)


@pytest.mark.parametrize("frame", [GRASP_SITE, FT_SITE])
def test_mjcf_model_agrees_with_mujoco(model: mujoco.MjModel, frame: str) -> None:
    """pinocchio's MJCF loader turns the three base joints into one composite joint."""
    pin_model = pin.buildModelFromMJCF(str(ROBOT_XML))
    assert (pin_model.nq, pin_model.nv) == (N, N)
    kinematics = PinocchioKinematics(pin_model, frame)
    assert isinstance(kinematics, Kinematics) and kinematics.n_joints == N
    _assert_agree(MujocoKinematics(model, site=frame), kinematics, _configurations(model, 50))


@pytest.mark.parametrize("continuous", [(), ("arm_3", "arm_5")], ids=["revolute", "continuous"])
def test_urdf_with_planar_base_agrees_with_mujoco(
    model: mujoco.MjModel, tmp_path: Path, continuous: tuple[str, ...]
) -> None:
    """A planar root joint stores (x, y, cos, sin) and local-frame velocities; q does not."""
    path = tmp_path / "pliant.urdf"
    path.write_text(_urdf(model, continuous))
    stored = pin.buildModelFromUrdf(str(path), pin.JointModelPlanar())
    assert stored.nq == N + 1 + len(continuous)  # cos, sin for the yaw and each continuous joint
    kinematics = PinocchioKinematics.from_urdf(path, GRASP_SITE, planar_base=True)
    assert kinematics.n_joints == N
    _assert_agree(MujocoKinematics(model), kinematics, _configurations(model, 50))


def test_fixed_root_urdf(model: mujoco.MjModel, tmp_path: Path) -> None:
    path = tmp_path / "pliant.urdf"
    path.write_text(_urdf(model))
    kinematics = PinocchioKinematics.from_urdf(path, GRASP_SITE)
    assert kinematics.n_joints == N - 3
    q = _configurations(model, 1)[0]
    q[:3] = 0.0
    hand = kinematics.evaluate(q[3:])
    reference = MujocoKinematics(model).evaluate(q)
    np.testing.assert_allclose(hand.p_world_hand, reference.p_world_hand, atol=1e-9)
    np.testing.assert_allclose(hand.J_world, reference.J_world[:, 3:], atol=1e-9)


def test_results_are_fresh_copies() -> None:
    kinematics = PinocchioKinematics(pin.buildModelFromMJCF(str(ROBOT_XML)), GRASP_SITE)
    first = kinematics.evaluate(np.zeros(N))
    kept = [array.copy() for array in first]
    kinematics.evaluate(np.full(N, 0.3))
    for array, copy in zip(first, kept, strict=True):
        np.testing.assert_array_equal(array, copy)


def test_rejects_bad_arguments(model: mujoco.MjModel, tmp_path: Path) -> None:
    pin_model = pin.buildModelFromMJCF(str(ROBOT_XML))
    with pytest.raises(ParameterError, match="frame_name"):
        PinocchioKinematics(pin_model, "nose")
    with pytest.raises(ParameterError, match=rf"shape \({N},\)"):
        PinocchioKinematics(pin_model, GRASP_SITE).evaluate(np.zeros(N - 3))
    with pytest.raises(ParameterError, match="path"):
        PinocchioKinematics.from_urdf(tmp_path / "missing.urdf", GRASP_SITE)
    path = tmp_path / "pliant.urdf"
    path.write_text(_urdf(model))
    floating = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    with pytest.raises(ParameterError, match="JointModelFreeFlyer"):
        PinocchioKinematics(floating, GRASP_SITE)


def test_clear_error_without_pinocchio(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pinocchio", None)  # makes `import pinocchio` fail
    monkeypatch.delitem(sys.modules, "pliant.pinocchio")
    with pytest.raises(ImportError, match=r"pip install 'pliant\[pinocchio\]'"):
        importlib.import_module("pliant.pinocchio")


# Collision distances, on a small mobile arm: a box base (0.5 × 0.4 × 0.3 m) with a torso sphere
# and a mast capsule; a turret, shoulder and elbow with capsule links, a 3-axis wrist and a hand
# sphere. The forearm can fold down onto the base. Geometry names are pinocchio's <link>_<k>.
TORSO_CENTRE_M = (-0.1, 0.0, 0.45)  # in the base frame
TORSO_RADIUS_M = 0.1
HAND_RADIUS_M = 0.045
TORSO, HAND, BASE_BOX, FOREARM = "base_1", "hand_0", "base_0", "fore_0"
POST = "post"  # a sphere fixed in the world, added by _toy_kinematics
POST_CENTRE_M = (0.7, 0.2, 0.5)
POST_RADIUS_M = 0.1
TOY_LIMIT_RAD = 2.8  # of every arm joint but the wrist roll (continuous)


def _toy_urdf() -> str:
    """The toy robot's URDF: base box, torso sphere and mast capsule on the root link; upper
    arm and forearm capsules; hand sphere 0.15 m beyond the wrist."""

    def numbers(*values: float) -> str:
        return " ".join(repr(float(v)) for v in values)

    def capsule(name: str, xyz: tuple, rpy: tuple, r: float, length: float) -> str:
        # URDF has no capsule: pinocchio makes one of a cylinder listed in <collision_checking>
        return (
            f'<collision name="{name}"><origin xyz="{numbers(*xyz)}" rpy="{numbers(*rpy)}"/>'
            f'<geometry><cylinder radius="{r}" length="{length}"/></geometry></collision>'
            f'<collision_checking><capsule name="{name}"/></collision_checking>'
        )

    def joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str = "") -> str:
        limit = (
            f'<limit lower="{-TOY_LIMIT_RAD}" upper="{TOY_LIMIT_RAD}" effort="10" velocity="2"/>'
        )
        return (
            f'<joint name="{name}" type="{kind}"><origin xyz="{xyz}"/><parent link="{parent}"/>'
            f'<child link="{child}"/>{f"<axis xyz={axis!r}/>" if axis else ""}'
            f"{limit if kind == 'revolute' else ''}</joint>"
        )

    vertical, along_x = (0.0, 0.0, 0.0), (0.0, np.pi / 2, 0.0)
    return "\n".join(
        [
            '<robot name="toy">',
            '<link name="base">'
            '<collision><origin xyz="0 0 0.15"/><geometry><box size="0.5 0.4 0.3"/></geometry>'
            f'</collision><collision><origin xyz="{numbers(*TORSO_CENTRE_M)}"/>'
            f'<geometry><sphere radius="{TORSO_RADIUS_M}"/></geometry></collision>'
            + capsule("mast", (-0.15, 0.15, 0.5), vertical, 0.03, 0.2)
            + "</link>",
            '<link name="torso_centre"/><link name="turret"/>',
            '<link name="upper">'
            + capsule("upper", (0.175, 0, 0), along_x, 0.04, 0.35)
            + "</link>",
            '<link name="fore">' + capsule("fore", (0.15, 0, 0), along_x, 0.035, 0.25) + "</link>",
            '<link name="wrist_1"/><link name="wrist_2"/><link name="wrist_3"/>',
            f'<link name="hand"><collision><geometry><sphere radius="{HAND_RADIUS_M}"/>'
            "</geometry></collision></link>",
            joint("torso_fixed", "fixed", "base", "torso_centre", numbers(*TORSO_CENTRE_M)),
            joint("turret", "revolute", "base", "turret", "0.15 0 0.3", "0 0 1"),
            joint("shoulder", "revolute", "turret", "upper", "0 0 0.15", "0 1 0"),
            joint("elbow", "revolute", "upper", "fore", "0.35 0 0", "0 1 0"),
            joint("wrist_roll", "continuous", "fore", "wrist_1", "0.3 0 0", "1 0 0"),
            joint("wrist_pitch", "revolute", "wrist_1", "wrist_2", "0 0 0", "0 1 0"),
            joint("wrist_yaw", "revolute", "wrist_2", "wrist_3", "0 0 0", "0 0 1"),
            joint("hand_fixed", "fixed", "wrist_3", "hand", "0.15 0 0"),
            "</robot>",
        ]
    )


@pytest.fixture
def toy(tmp_path: Path) -> Path:
    path = tmp_path / "toy.urdf"
    path.write_text(_toy_urdf())
    return path


def _toy_configurations(planar_base: bool, count: int, seed: int = 5) -> list[np.ndarray]:
    """(9,) or (6,) configurations: base near the origin, arm joints anywhere in their range."""
    rng = np.random.default_rng(seed)
    base = [rng.uniform([-1, -1, -4], [1, 1, 4]) for _ in range(count)]
    arm = [rng.uniform(-TOY_LIMIT_RAD, TOY_LIMIT_RAD, 6) for _ in range(count)]
    return [np.concatenate([b, a]) if planar_base else a for b, a in zip(base, arm, strict=True)]


def _distance(kinematics: PinocchioKinematics, q: np.ndarray, pair: tuple[str, str]) -> float:
    found = kinematics.distances(q, np.inf)
    return float(found.distance_m[found.pairs.index(pair)])


def _toy_kinematics(
    path: Path, planar_base: bool, pairs: object = "all"
) -> tuple[PinocchioKinematics, PinocchioKinematics]:
    """The toy with a world-fixed sphere (a post on the universe joint, which only the base
    moves the robot relative to), hand and torso-centre frames."""
    if planar_base:
        model = pin.buildModelFromUrdf(str(path), pin.JointModelPlanar())
    else:
        model = pin.buildModelFromUrdf(str(path))
    geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION)
    placement = pin.SE3(np.eye(3), np.array(POST_CENTRE_M))
    geometry.addGeometryObject(pin.GeometryObject(POST, 0, placement, coal.Sphere(POST_RADIUS_M)))
    return PinocchioKinematics(model, "hand", geometry, pairs), PinocchioKinematics(
        model, "torso_centre"
    )


@pytest.mark.parametrize("planar_base", [True, False], ids=["planar", "fixed"])
def test_sphere_distances_are_exact(toy: Path, planar_base: bool) -> None:
    """Two spheres: |c_b − c_a| − r_a − r_b, its rate uᵀ (J(c_b) − J(c_a)), u from c_a to c_b."""
    kinematics, torso = _toy_kinematics(toy, planar_base, [(TORSO, HAND), (POST, HAND)])
    signs = set()
    for q in _toy_configurations(planar_base, 200):
        hand, centre = kinematics.evaluate(q), torso.evaluate(q)
        found = kinematics.distances(q, np.inf)
        assert found.pairs == ((TORSO, HAND), (POST, HAND))
        others = (
            (centre.p_world_hand, centre.J_world[:3], TORSO_RADIUS_M),
            (np.array(POST_CENTRE_M), np.zeros((3, len(q))), POST_RADIUS_M),
        )
        for (p_a, J_a, r_a), distance, row in zip(others, found.distance_m, found.J, strict=True):
            offset = hand.p_world_hand - p_a  # (3,) from a's centre to the hand's
            expected = np.linalg.norm(offset) - r_a - HAND_RADIUS_M
            u = offset / np.linalg.norm(offset)
            np.testing.assert_allclose(distance, expected, rtol=0, atol=1e-12)
            np.testing.assert_allclose(row, u @ (hand.J_world[:3] - J_a), rtol=0, atol=1e-12)
            signs.add(bool(expected > 0))
    assert signs == {True, False}  # apart and in penetration


@pytest.mark.parametrize("planar_base", [True, False], ids=["planar", "fixed"])
def test_rows_match_finite_differences(toy: Path, planar_base: bool) -> None:
    """Every pair of "all" (spheres, capsules, a box; closed form or GJK), away from contact."""
    kinematics, _ = _toy_kinematics(toy, planar_base)
    n, h = kinematics.n_joints, 1e-6
    checked = set()
    for q in _toy_configurations(planar_base, 12):
        found = kinematics.distances(q, np.inf)
        for pair, distance, row in zip(found.pairs, found.distance_m, found.J, strict=True):
            if distance < 0.005:  # near contact the distance may not be smooth
                continue
            steps = h * np.eye(n)
            fd = np.array(
                [
                    (_distance(kinematics, q + e, pair) - _distance(kinematics, q - e, pair))
                    / (2 * h)
                    for e in steps
                ]
            )
            # relative error < 1e-5; the floor is for pairs that q hardly moves
            assert np.linalg.norm(row - fd) < 1e-5 * np.linalg.norm(fd) + 1e-9, pair
            checked.add(pair)
    assert checked == set(kinematics.collision_pairs)
    assert (HAND, POST) in checked  # the base columns (the planar conversion) count here


def test_iterative_distances_are_converged(toy: Path) -> None:
    """Capsule–box goes through GJK: at coal's default tolerance (1e-6 m) a few finite
    differences are off by the tolerance over the step; the adapter's 1e-9 m keeps them exact."""
    kinematics = PinocchioKinematics.from_urdf(
        toy, "hand", planar_base=True, collision_pairs=[(BASE_BOX, FOREARM), (BASE_BOX, "upper_0")]
    )
    h, checked = 1e-6, 0
    for q in _toy_configurations(True, 150, seed=1):
        found = kinematics.distances(q, np.inf)
        for i in np.flatnonzero(found.distance_m > 0.005):
            fd = [
                (
                    kinematics.distances(q + e, np.inf).distance_m[i]
                    - kinematics.distances(q - e, np.inf).distance_m[i]
                )
                / (2 * h)
                for e in h * np.eye(9)
            ]
            assert np.linalg.norm(found.J[i] - fd) < 1e-5 * np.linalg.norm(fd) + 1e-9
            checked += 1
    assert checked > 150


def test_penetration_rows_push_apart(toy: Path) -> None:
    """In penetration the distance is minus the depth and moving along the row separates."""
    pairs = [(TORSO, HAND), (BASE_BOX, HAND), (BASE_BOX, FOREARM)]
    kinematics = PinocchioKinematics.from_urdf(toy, "hand", planar_base=True, collision_pairs=pairs)
    seen = set()
    for q in _toy_configurations(True, 3000, seed=2):
        found = kinematics.distances(q, 0.0)
        for pair, distance, row in zip(found.pairs, found.distance_m, found.J, strict=True):
            if pair in seen or distance > -0.005:
                continue
            seen.add(pair)
            step = 1e-4 * row / np.linalg.norm(row)  # (9,) 0.1 mm or mrad along the row
            gain = _distance(kinematics, q + step, pair) - distance
            # first order: ḋ = J q̇ = |J| · 1e-4 (EPA's 1e-6 m tolerance for the capsule–box)
            np.testing.assert_allclose(gain, 1e-4 * np.linalg.norm(row), rtol=0.02)
    assert seen == set(pairs)


def test_far_pairs_are_left_out(toy: Path) -> None:
    kinematics = PinocchioKinematics.from_urdf(toy, "hand", planar_base=True, collision_pairs="all")
    q = _toy_configurations(True, 1)[0]
    every = kinematics.distances(q, np.inf)
    assert every.pairs == kinematics.collision_pairs and every.J.shape == (len(every.pairs), 9)
    limit = float(np.median(every.distance_m))
    near = kinematics.distances(q, limit)
    keep = every.distance_m < limit
    assert near.pairs == tuple(p for p, k in zip(every.pairs, keep, strict=True) if k)
    np.testing.assert_allclose(near.distance_m, every.distance_m[keep], rtol=0, atol=1e-15)
    np.testing.assert_allclose(near.J, every.J[keep], rtol=0, atol=1e-15)
    none = kinematics.distances(q, float(every.distance_m.min()))  # at the limit: left out
    assert none.pairs == () and none.distance_m.shape == (0,) and none.J.shape == (0, 9)


def test_is_collision_kinematics(toy: Path) -> None:
    kinematics = PinocchioKinematics.from_urdf(toy, "hand", planar_base=True, collision_pairs="all")
    assert isinstance(kinematics, CollisionKinematics)
    plain = PinocchioKinematics.from_urdf(toy, "hand", planar_base=True)
    assert plain.collision_pairs == ()
    empty = plain.distances(np.zeros(9), np.inf)
    assert empty.pairs == () and empty.J.shape == (0, 9)


def test_all_pairs_leave_out_adjacent_links(toy: Path) -> None:
    """Parent and child links (upper arm–forearm; the base and the world) touch."""
    bodies = ("base_0", "base_1", "base_2")
    expected = {(b, arm) for b in bodies for arm in ("upper_0", "fore_0", "hand_0")}
    expected |= {("upper_0", "hand_0"), ("fore_0", "hand_0")}  # not ("upper_0", "fore_0")
    with_post = expected | {("upper_0", POST), ("fore_0", POST), ("hand_0", POST)}
    for planar_base in (True, False):
        # fixed root: the base is the universe, the turret (no geometry) its child; planar: the
        # base joint is the universe's child, so the world's geometry is not paired with it
        kinematics = PinocchioKinematics.from_urdf(
            toy, "hand", planar_base=planar_base, collision_pairs="all"
        )
        assert set(kinematics.collision_pairs) == expected
        assert set(_toy_kinematics(toy, planar_base)[0].collision_pairs) == with_post


def test_evaluate_and_distances_share_the_kinematics(
    toy: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    kinematics = PinocchioKinematics.from_urdf(toy, "hand", planar_base=True, collision_pairs="all")
    calls = []
    forward = pin.computeJointJacobians
    monkeypatch.setattr(pin, "computeJointJacobians", lambda *a: calls.append(1) or forward(*a))
    q = _toy_configurations(True, 1)[0]
    kinematics.evaluate(q)
    kinematics.distances(q, 0.1)
    kinematics.evaluate(q.copy())
    assert len(calls) == 1
    kinematics.distances(q + 0.01, 0.1)
    assert len(calls) == 2


def test_geometry_model_argument(toy: Path) -> None:
    """An explicit GeometryModel: its own pairs by default; the caller's object is not changed."""
    model = pin.buildModelFromUrdf(str(toy), pin.JointModelPlanar())
    geometry = pin.buildGeomFromUrdf(model, str(toy), pin.COLLISION)
    geometry.addAllCollisionPairs()
    registered = len(geometry.collisionPairs)
    own = PinocchioKinematics(model, "hand", geometry)
    assert len(own.collision_pairs) == registered
    chosen = PinocchioKinematics(model, "hand", geometry, [(HAND, TORSO)])
    assert chosen.collision_pairs == ((HAND, TORSO),)
    assert len(geometry.collisionPairs) == registered
    q = _toy_configurations(True, 1)[0]
    swapped = PinocchioKinematics(model, "hand", geometry, [(TORSO, HAND)]).distances(q, np.inf)
    found = chosen.distances(q, np.inf)
    np.testing.assert_allclose(found.distance_m, swapped.distance_m, rtol=0, atol=1e-15)
    np.testing.assert_allclose(found.J, swapped.J, rtol=0, atol=1e-15)  # d(a, b) = d(b, a)


def test_rejects_bad_collision_pairs(toy: Path) -> None:
    def build(pairs: object) -> PinocchioKinematics:
        return PinocchioKinematics.from_urdf(toy, "hand", planar_base=True, collision_pairs=pairs)

    with pytest.raises(ParameterError, match=r"\('base_0', 'nose_0'\)"):
        build([(BASE_BOX, "nose_0")])
    with pytest.raises(ParameterError, match="collision_pairs must be pairs"):
        build([(BASE_BOX, HAND, TORSO)])
    with pytest.raises(ParameterError, match="collision_pairs must be pairs"):
        build(["base_0"])
    with pytest.raises(ParameterError, match="collision_pairs"):
        build("every")
    with pytest.raises(ParameterError, match="collision_pairs"):
        build(3)
    with pytest.raises(ParameterError, match=r"different joints.*\('base_0', 'base_1'\)"):
        build([(BASE_BOX, TORSO)])
    with pytest.raises(ParameterError, match="repeat"):
        build([(BASE_BOX, HAND), (HAND, BASE_BOX)])
    model = pin.buildModelFromUrdf(str(toy), pin.JointModelPlanar())
    with pytest.raises(ParameterError, match="needs a geometry_model"):
        PinocchioKinematics(model, "hand", None, "all")
    with pytest.raises(ParameterError, match="geometry_model must be"):
        PinocchioKinematics(model, "hand", "toy.urdf", "all")  # type: ignore[arg-type]
    arm_only = pin.buildModelFromUrdf(str(toy))  # one joint fewer than the planar model
    geometry = pin.buildGeomFromUrdf(model, str(toy), pin.COLLISION)
    with pytest.raises(ParameterError, match="belong to the model"):
        PinocchioKinematics(arm_only, "hand", geometry, "all")


def test_whole_body_ik_keeps_the_forearm_off_the_base(toy: Path) -> None:
    """The hand is driven down and back past the base's front edge for 1 s; with the damper the
    forearm stops short of the base box while the base backs away and the hand task is met."""
    kinematics = PinocchioKinematics.from_urdf(toy, "hand", planar_base=True, collision_pairs="all")
    q0 = np.array([0.0, 0.0, 0.0, 0.0, -0.8, 1.9, 0.0, 0.0, 0.0])  # hand at (0.6, 0, 0.3)
    twist = np.array([-0.4, 0.0, -0.15, 0.0, 0.0, 0.0])  # hand velocity [m/s, rad/s]
    limit = np.array([np.inf] * 3 + [TOY_LIMIT_RAD] * 3 + [np.inf] + [TOY_LIMIT_RAD] * 2)
    damper = CollisionAvoidanceParams(min_distance_m=0.02, approach_speed_m_s=0.3)
    dt = 1e-3

    def run(collision: CollisionAvoidanceParams | None) -> tuple[np.ndarray, float, tuple, float]:
        params = WholeBodyIKParams(
            -limit,
            limit,
            2.0,
            q0[3:],
            joint_weights=[100.0] * 3 + [1.0] * 6,  # a heavy base: the arm moves first
            posture_gain_1_s=0.0,
            collision=collision,
        )
        ik = WholeBodyIK(params)
        query = 0.05 if collision is None else ik.detection_distance_m
        q, closest, closest_pair, twist_error = q0.copy(), np.inf, (), 0.0
        for _ in range(1000):
            solution = ik.solve(
                kinematics.evaluate(q), q, twist, dt, kinematics.distances(q, query)
            )
            twist_error = max(twist_error, float(np.abs(solution.twist_error).max()))
            q = q + solution.qdot * dt
            found = kinematics.distances(q, np.inf)
            i = int(np.argmin(found.distance_m))
            if found.distance_m[i] < closest:
                closest, closest_pair = float(found.distance_m[i]), found.pairs[i]
        return q, closest, closest_pair, twist_error

    q_free, closest_free, pair_free, _ = run(None)
    assert pair_free == (BASE_BOX, FOREARM) and closest_free < 0.0  # undamped: into the base
    q, closest, pair, twist_error = run(damper)
    assert pair == (BASE_BOX, FOREARM)
    assert damper.min_distance_m - 1e-3 <= closest < damper.min_distance_m + 5e-3
    assert twist_error < 1e-5  # the hand task is met throughout ...
    moved = kinematics.evaluate(q).p_world_hand - kinematics.evaluate(q0).p_world_hand
    np.testing.assert_allclose(moved, twist[:3] * 1.0, atol=1e-3)
    assert q[0] < q_free[0] - 0.03  # ... by the base, which makes room for the forearm


def test_mjcf_distances_agree_with_mujoco(model: mujoco.MjModel) -> None:
    """pinocchio's MJCF loader keeps the geom names; the floor (not in the robot file) is out.

    The ``ft_body`` cylinder has no closed-form distance in either library (both iterate), so
    its rows agree less closely.
    """
    pairs = [pair for pair in SELF_COLLISION_PAIRS if "floor" not in pair]
    pin_model = pin.buildModelFromMJCF(str(ROBOT_XML))
    geometry = pin.buildGeomFromMJCF(pin_model, str(ROBOT_XML), pin.COLLISION)
    kinematics = PinocchioKinematics(pin_model, GRASP_SITE, geometry, pairs)
    reference = MujocoKinematics(model, collision_pairs=pairs)
    compared = 0
    for q in _configurations(model, 40):
        expected, actual = reference.distances(q, 0.3), kinematics.distances(q, 0.3)
        rows = dict(zip(actual.pairs, zip(actual.distance_m, actual.J, strict=True), strict=True))
        margin = {p for p, d in rows.items() if abs(d[0] - 0.3) < 1e-6}  # either side of 0.3
        assert set(expected.pairs) ^ set(actual.pairs) <= margin
        for pair, distance, row in zip(
            expected.pairs, expected.distance_m, expected.J, strict=True
        ):
            if pair not in rows:
                continue
            atol = 1e-3 if "ft_body" in pair else 1e-7
            np.testing.assert_allclose(rows[pair][0], distance, rtol=0, atol=1e-6, err_msg=pair)
            np.testing.assert_allclose(rows[pair][1], row, rtol=0, atol=atol, err_msg=pair)
            compared += 1
    assert compared > 100


@pytest.mark.parametrize("planar", [False, True], ids=["mjcf", "urdf-planar"])
def test_point_jacobians_agree_with_mujoco(model: mujoco.MjModel, tmp_path: Path, planar) -> None:
    """The arm's obstacle damper needs a link point's velocity: the same on both adapters."""
    if planar:
        path = tmp_path / "pliant.urdf"
        path.write_text(_urdf(model))
        kinematics = PinocchioKinematics.from_urdf(path, GRASP_SITE, planar_base=True)
    else:
        kinematics = PinocchioKinematics(pin.buildModelFromMJCF(str(ROBOT_XML)), GRASP_SITE)
    assert isinstance(kinematics, PointKinematics)
    reference = MujocoKinematics(model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(4)
    for q in _configurations(model, 10):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for link in ("link3", "link5", "gripper"):
            body = model.body(link).id
            point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ rng.normal(size=3) * 0.05
            np.testing.assert_allclose(
                kinematics.point_jacobian(q, link, point),
                reference.point_jacobian(q, link, point),
                atol=1e-9,
                err_msg=link,
            )
    with pytest.raises(ParameterError, match="link must be a frame"):
        kinematics.point_jacobian(q, "no_such_link", point)
