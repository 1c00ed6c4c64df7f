"""The examples run as scripts and open both mechanisms within the issue's force bounds
(issue 12: persistent f⊥ < 1 N, peak ‖f‖ < 40 N), on a robot that is not pliant's."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")

EXAMPLES = Path(__file__).parents[2] / "examples"
PERSISTENT_F_PERP_MAX_N = 1.0
PEAK_FORCE_MAX_N = 40.0


def run_example(name: str) -> dict[str, dict[str, object]]:
    """The JSON an example prints (it exits 0 when every mechanism opened)."""
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize("script", ["whole_body_arm.py", "cartesian_arm.py"])
def test_example_opens_the_drawer_and_the_door(script: str) -> None:
    outcomes = run_example(script)
    assert set(outcomes) == {"drawer", "door"}
    for name, outcome in outcomes.items():
        assert outcome["opened"], (name, outcome)
        assert outcome["status"] == "running", (name, outcome)  # no stop on the way
        assert outcome["persistent_f_perp_n"] < PERSISTENT_F_PERP_MAX_N, (name, outcome)
        assert outcome["peak_force_n"] < PEAK_FORCE_MAX_N, (name, outcome)


def test_the_arms_urdf_reads_alike_in_pinocchio_and_mujoco(tmp_path: Path) -> None:
    """The examples' URDF is the arm's own (7 revolute joints, fixed base), and the two readers
    of it (Pinocchio for pliant, MuJoCo for the world) give the same hand pose and Jacobian."""
    import mujoco
    import numpy as np

    sys.path.insert(0, str(EXAMPLES))
    try:
        import arm7
    finally:
        sys.path.remove(str(EXAMPLES))
    from pliant.pinocchio import PinocchioKinematics

    path = tmp_path / "arm7.urdf"
    path.write_text(arm7.urdf())
    kinematics = PinocchioKinematics.from_urdf(path, "grasp")
    assert kinematics.n_joints == 7
    model = arm7.scene(str(path), arm7.DOOR)
    data = mujoco.MjData(model)
    grasp = model.body("grasp").id
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(arm7.Q_LOWER, arm7.Q_UPPER)
        data.qpos[:7] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        J = np.zeros((6, model.nv))
        mujoco.mj_jacBody(model, data, J[:3], J[3:], grasp)
        hand = kinematics.evaluate(q)
        np.testing.assert_allclose(hand.p_world_hand, data.xpos[grasp], atol=1e-9)
        np.testing.assert_allclose(hand.R_world_hand.ravel(), data.xmat[grasp], atol=1e-9)
        np.testing.assert_allclose(hand.J_world, J[:, :7], atol=1e-9)
