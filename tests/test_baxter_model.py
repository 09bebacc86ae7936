"""Property tests for the standalone Baxter MJCF (assets/baxter/baxter.xml).

Reference numbers: Baxter URDF (baxter_common, baxter_base.urdf.xacro); see assets/baxter/README.md.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

ASSETS = Path(__file__).parents[1] / "assets" / "baxter"
MODEL_XML = ASSETS / "baxter.xml"
SCENE_XML = ASSETS / "scene_baxter.xml"

SIDES = ("left", "right")
ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
ARM_LINKS = (
    "upper_shoulder",
    "lower_shoulder",
    "upper_elbow",
    "lower_elbow",
    "upper_forearm",
    "lower_forearm",
    "wrist",
    "hand",
)
BASE_HEIGHT = 0.93  # base frame above the floor (Gazebo spawn height)

# Zero-configuration frame origins of the left arm in the base frame (right arm: negate y).
ZERO_POSE_LEFT = {
    "upper_shoulder": (0.06403, 0.25903, 0.12963),
    "lower_shoulder": (0.11282, 0.30782, 0.39998),
    "upper_elbow": (0.18494, 0.37994, 0.39998),
    "lower_elbow": (0.37050, 0.56550, 0.33098),
    "upper_forearm": (0.44375, 0.63875, 0.33098),
    "lower_forearm": (0.63516, 0.83017, 0.32098),
    "wrist": (0.71717, 0.91217, 0.32098),
    "hand": (0.79746, 0.99246, 0.32098),
    "gripper_base": (0.81514, 1.01014, 0.32098),
}
ENDPOINT_LEFT = (0.90897, 1.10398, 0.32098)  # extended fingers, 0.1577 m past the hand

_C = float(np.sqrt(0.5))
# Joint axes at q = 0 in the base (= world) frame.
ZERO_AXES = {
    "left": {
        "s0": (0, 0, 1),
        "s1": (-_C, _C, 0),
        "e0": (_C, _C, 0),
        "e1": (-_C, _C, 0),
        "w0": (_C, _C, 0),
        "w1": (-_C, _C, 0),
        "w2": (_C, _C, 0),
    },
    "right": {
        "s0": (0, 0, 1),
        "s1": (_C, _C, 0),
        "e0": (_C, -_C, 0),
        "e1": (_C, _C, 0),
        "w0": (_C, -_C, 0),
        "w1": (_C, _C, 0),
        "w2": (_C, -_C, 0),
    },
}

URDF_RANGES = {
    "s0": (-1.70167993878, 1.70167993878),
    "s1": (-2.147, 1.047),
    "e0": (-3.05417993878, 3.05417993878),
    "e1": (-0.05, 2.618),
    "w0": (-3.059, 3.059),
    "w1": (-1.57079632679, 2.094),
    "w2": (-3.059, 3.059),
}
URDF_EFFORT = {"s0": 50.0, "s1": 50.0, "e0": 50.0, "e1": 50.0, "w0": 15.0, "w1": 15.0, "w2": 15.0}
HOME_ARM = np.array([0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0])
ARM_MASS = 19.71082  # URDF: upper_shoulder .. hand


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    m = mujoco.MjModel.from_xml_path(str(MODEL_XML))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    return m


def _warnings(data: mujoco.MjData) -> int:
    return int(sum(data.warning[i].number for i in range(len(data.warning))))


def _home(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return data


def _step_until(model: mujoco.MjModel, data: mujoco.MjData, t_end: float) -> None:
    while data.time < t_end - 0.5 * model.opt.timestep:
        mujoco.mj_step(model, data)
        if _warnings(data):
            raise AssertionError(f"MuJoCo warning at t={data.time:.3f}")


def _wrist_force_world(data: mujoco.MjData, side: str) -> np.ndarray:
    rot = data.site(f"{side}_ft").xmat.reshape(3, 3)
    return rot @ data.sensor(f"{side}_wrist_force").data


def _subtree_bodies(model: mujoco.MjModel, root: int) -> list[int]:
    out = []
    for b in range(model.nbody):
        a = b
        while a > 0 and a != root:
            a = model.body_parentid[a]
        if a == root:
            out.append(b)
    return out


def test_compiles_with_expected_names(model: mujoco.MjModel) -> None:
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.body("base").pos == pytest.approx([0.0, 0.0, BASE_HEIGHT])
    for name in ("torso", "pedestal", "head", "screen"):
        model.body(name)
    for side in SIDES:
        model.body(f"{side}_arm_mount")
        for link in (*ARM_LINKS, "gripper_base", "gripper"):
            model.body(f"{side}_{link}")
        for site in ("ft", "endpoint"):
            model.site(f"{side}_{site}")
        assert model.sensor(f"{side}_wrist_force").type == mujoco.mjtSensor.mjSENS_FORCE
        assert model.sensor(f"{side}_wrist_torque").type == mujoco.mjtSensor.mjSENS_TORQUE
        model.actuator(f"{side}_gripper")
    assert model.nq == 19  # head + 2 x (7 arm + 2 fingers)
    assert model.nu == 17  # head + 2 x (7 arm + 1 gripper)
    # No floor and no lights in the robot file (they belong to the scene).
    assert model.nlight == 0
    assert not np.any(model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)


def test_zero_pose_forward_kinematics(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    lift = np.array([0.0, 0.0, BASE_HEIGHT])
    errors = []
    for side, sign in (("left", 1.0), ("right", -1.0)):
        flip = np.array([1.0, sign, 1.0])
        for link, pos in ZERO_POSE_LEFT.items():
            expected = np.array(pos) * flip + lift
            errors.append(np.abs(data.body(f"{side}_{link}").xpos - expected).max())
        expected = np.array(ENDPOINT_LEFT) * flip + lift
        errors.append(np.abs(data.site(f"{side}_endpoint").xpos - expected).max())
        np.testing.assert_allclose(data.body(f"{side}_gripper").xpos, expected, atol=1e-4)
        for joint, axis in ZERO_AXES[side].items():
            jnt = data.joint(f"{side}_{joint}")
            np.testing.assert_allclose(jnt.xaxis, axis, atol=1e-5)
            # Joint sits at the child body origin.
            np.testing.assert_allclose(jnt.xanchor, data.xpos[model.jnt_bodyid[jnt.id]], atol=1e-9)
    assert max(errors) < 1e-4, f"max FK error {max(errors):.2e} m"


def test_home_pose_endpoint(model: mujoco.MjModel) -> None:
    """SDK neutral pose: gripper points down in front of the robot."""
    data = _home(model)
    lift = np.array([0.0, 0.0, BASE_HEIGHT])
    for side, sign in (("left", 1.0), ("right", -1.0)):
        flip = np.array([1.0, sign, 1.0])
        hand = np.array([0.6339, 0.8289, 0.2194]) * flip + lift
        endpoint = np.array([0.6463, 0.8413, 0.0626]) * flip + lift
        np.testing.assert_allclose(data.body(f"{side}_hand").xpos, hand, atol=1e-3)
        np.testing.assert_allclose(data.site(f"{side}_endpoint").xpos, endpoint, atol=1e-3)
        z_axis = data.site(f"{side}_endpoint").xmat.reshape(3, 3)[:, 2]
        assert z_axis[2] < -0.99


def test_joint_ranges_and_actuators(model: mujoco.MjModel) -> None:
    for side in SIDES:
        for joint in ARM_JOINTS:
            jnt = model.joint(f"{side}_{joint}")
            assert jnt.type == mujoco.mjtJoint.mjJNT_HINGE
            assert jnt.limited
            np.testing.assert_allclose(jnt.range, URDF_RANGES[joint], atol=1e-9)
            assert jnt.damping == pytest.approx(0.7)
            assert model.dof_armature[jnt.dofadr[0]] >= 0.005
            act = model.actuator(f"{side}_{joint}")
            assert act.trnid[0] == jnt.id
            np.testing.assert_allclose(act.ctrlrange, jnt.range)
            np.testing.assert_allclose(act.forcerange, [-URDF_EFFORT[joint], URDF_EFFORT[joint]])
    head = model.joint("head_pan")
    np.testing.assert_allclose(head.range, [-1.3963, 1.3963])
    assert model.actuator("head_pan").trnid[0] == head.id


def test_arm_mass(model: mujoco.MjModel) -> None:
    for side in SIDES:
        names = ["arm_mount", *ARM_LINKS]
        mass = sum(float(model.body(f"{side}_{n}").mass[0]) for n in names)
        assert mass == pytest.approx(ARM_MASS, rel=0.01)
        gripper = float(model.body_subtreemass[model.body(f"{side}_gripper_base").id])
        assert gripper == pytest.approx(0.36, abs=0.02)


def test_no_gravcomp_below_wrist(model: mujoco.MjModel) -> None:
    for side in SIDES:
        for b in _subtree_bodies(model, model.body(f"{side}_hand").id):
            assert model.body_gravcomp[b] == 0.0, model.body(b).name


def test_home_hold_and_wrist_weight(model: mujoco.MjModel) -> None:
    data = _home(model)
    home = model.key("home").qpos.copy()
    for side in SIDES:
        q = [data.joint(f"{side}_{j}").qpos[0] for j in ARM_JOINTS]
        np.testing.assert_allclose(q, HOME_ARM)
    _step_until(model, data, 2.0)
    assert _warnings(data) == 0
    assert np.abs(data.qpos - home).max() < 0.02
    g = float(np.linalg.norm(model.opt.gravity))
    for side in SIDES:
        hand = model.body(f"{side}_hand").id
        weight = float(model.body_subtreemass[hand]) * g
        force = _wrist_force_world(data, side)
        # The hand receives from the wrist a force that holds it up: +weight along -gravity.
        expected = -model.opt.gravity / g * weight
        assert np.linalg.norm(force - expected) < 0.02 * weight, (side, force, expected)
        # Torque about the site balances the moment of the weight below it.
        site = data.site(f"{side}_ft").xpos
        moment = np.zeros(3)
        for b in _subtree_bodies(model, hand):
            moment += np.cross(data.xipos[b] - site, model.body_mass[b] * model.opt.gravity)
        torque = (
            data.site(f"{side}_ft").xmat.reshape(3, 3) @ data.sensor(f"{side}_wrist_torque").data
        )
        np.testing.assert_allclose(torque, -moment, atol=0.02 * np.abs(moment).max() + 1e-4)


def test_external_push_changes_wrist_force(model: mujoco.MjModel) -> None:
    data = _home(model)
    _step_until(model, data, 1.0)
    before = {side: _wrist_force_world(data, side) for side in SIDES}
    pushes = {"left": np.array([0.0, 0.0, -10.0]), "right": np.array([10.0, 0.0, 0.0])}
    for side, push in pushes.items():
        data.xfrc_applied[model.body(f"{side}_gripper").id, :3] = push
    _step_until(model, data, 3.0)
    assert np.abs(data.qvel).max() < 1e-3  # settled, held by the position servos
    for side, push in pushes.items():
        delta = _wrist_force_world(data, side) - before[side]
        # The wrist now also carries the push: reading changes by -push (reaction).
        assert np.linalg.norm(delta + push) < 0.05 * np.linalg.norm(push), (side, delta)
    assert np.abs(data.qpos - model.key("home").qpos).max() < 0.02


def test_connected_load_is_weighed(model: mujoco.MjModel) -> None:
    """A point mass attached to the gripper body by an equality (as the jacket will be)."""
    spec = mujoco.MjSpec.from_file(str(MODEL_XML))
    for key in list(spec.keys):
        spec.delete(key)
    load = spec.worldbody.add_body(name="load")
    for axis in np.eye(3):
        load.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    load.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], mass=0.2, contype=0, conaffinity=0
    )
    eq = spec.add_equality(
        type=mujoco.mjtEq.mjEQ_CONNECT,
        name1="left_gripper",
        name2="load",
        objtype=mujoco.mjtObj.mjOBJ_BODY,
    )
    eq.data[:6] = 0.0  # anchor at the gripper origin
    m = spec.compile()
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    d = mujoco.MjData(m)
    d.qpos[: model.nq] = model.key("home").qpos
    d.ctrl[:] = model.key("home").ctrl
    mujoco.mj_forward(m, d)
    d.qpos[model.nq : model.nq + 3] = d.body("left_gripper").xpos
    _step_until(m, d, 1.5)
    g = float(np.linalg.norm(m.opt.gravity))
    expected = (float(m.body_subtreemass[m.body("left_hand").id]) + 0.2) * g
    assert _wrist_force_world(d, "left")[2] == pytest.approx(expected, rel=0.02)


def test_gripper_single_ctrl_moves_both_fingers(model: mujoco.MjModel) -> None:
    data = _home(model)
    data.ctrl[model.actuator("left_gripper").id] = 0.0
    _step_until(model, data, 0.5)
    left_l = data.joint("left_gripper_l_finger_joint").qpos[0]
    left_r = data.joint("left_gripper_r_finger_joint").qpos[0]
    assert abs(left_l) < 1e-3 and abs(left_r) < 1e-3  # closed
    right_l = data.joint("right_gripper_l_finger_joint").qpos[0]
    right_r = data.joint("right_gripper_r_finger_joint").qpos[0]
    assert right_l == pytest.approx(0.020833, abs=1e-3)  # still open
    assert right_r == pytest.approx(-0.020833, abs=1e-3)


def test_deterministic(model: mujoco.MjModel) -> None:
    def run() -> np.ndarray:
        data = _home(model)
        rng = np.random.default_rng(7)
        data.ctrl[:] += rng.normal(0.0, 0.05, model.nu)
        lo, hi = model.actuator_ctrlrange.T
        data.ctrl[:] = np.clip(data.ctrl, lo, hi)
        _step_until(model, data, 0.5)
        return data.qpos.copy()

    assert np.array_equal(run(), run())


def test_scene_compiles() -> None:
    m = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    assert d.ncon == 0  # pedestal rests exactly on the floor, nothing penetrates
