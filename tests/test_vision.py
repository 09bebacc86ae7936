"""Depth camera, body-part forest and pose estimation from the top view."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from dressing_sim.errors import ConfigError, ModelError
from dressing_sim.scene.compose import SceneOptions, build_scene
from dressing_sim.scene.human import HumanBody, arm_pose_to_qpos, set_arm_pose
from dressing_sim.vision.depth import CameraConfig, RayCache, capture_depth
from dressing_sim.vision.forest import (
    BG_DEPTH,
    BodyPartForest,
    ForestConfig,
    LabelledFrame,
    foreground_mask,
    make_offsets,
    make_training_set,
    pixel_accuracy,
    pixel_features,
    prepared_depth,
    train_forest,
)
from dressing_sim.vision.parts import PART_INDEX, ROBOT, label_frame
from dressing_sim.vision.pose import (
    CONFIDENCE_THRESHOLD,
    PoseEstimator,
    estimate_pose,
    evaluate,
    model_filename,
)

# A small forest the tests train themselves (~6 s), and held-out bodies from other seeds.
SMALL = ForestConfig(n_trees=4, max_depth=18, n_bodies=8, poses_per_body=6)
HELD_OUT_SEEDS = (100, 101)


@pytest.fixture(scope="module")
def forest() -> BodyPartForest:
    return train_forest(seed=0, config=SMALL)


@pytest.fixture(scope="module")
def held_out() -> list[LabelledFrame]:
    return [it for s in HELD_OUT_SEEDS for it in make_training_set(s, 2, 5, occluders=False)]


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    return build_scene(HumanBody.default(), SceneOptions(jacket="coarse"))


def _project(frame, point):  # type: ignore[no-untyped-def]
    cam = (point - frame.cam_pos) @ frame.cam_mat
    d = -cam[2]
    return round(float(frame.cy - frame.fy * cam[1] / d)), round(
        float(frame.cx + frame.fx * cam[0] / d)
    )


def test_floor_depth_and_back_projection() -> None:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    spec.worldbody.add_camera(name="top", pos=[0.3, -0.2, 2.3], fovy=60.0)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    frame = capture_depth(model, data, "top", CameraConfig(width=161, height=121))
    assert frame.depth[60, 80] == pytest.approx(2.3, abs=1e-6)
    # Straight down: every floor pixel is 2.3 m away along the optical axis.
    np.testing.assert_allclose(frame.depth, 2.3, atol=1e-6)
    np.testing.assert_allclose(
        frame.to_world(np.array([60]), np.array([80]))[0], [0.3, -0.2, 0.0], atol=1e-6
    )
    # Image row 0 is camera +y (world +y here), column 0 camera -x.
    corner = frame.to_world(np.array([0]), np.array([0]))[0]
    assert corner[0] < 0.3 and corner[1] > -0.2
    assert math.degrees(2 * math.atan(60.5 / frame.fy)) == pytest.approx(60.0, rel=0.02)


def test_scene_depth_head_and_parts(scene) -> None:  # type: ignore[no-untyped-def]
    m, d = scene.model, scene.data
    human = scene.handles.human
    for side in ("right", "left"):  # arms straight out sideways, visible from above
        set_arm_pose(m, d, human, side, arm_pose_to_qpos(scene.body, shoulder_abd=math.radians(85)))
    mujoco.mj_forward(m, d)
    frame = capture_depth(m, d, scene.handles.top_camera)
    labels = label_frame(m, frame, human)
    floor = frame.geom_id == m.geom("floor").id
    np.testing.assert_allclose(frame.depth[floor], 2.3, atol=1e-6)
    head = m.geom("human/head")
    top = d.geom_xpos[head.id][2] + m.geom_size[head.id][0]
    head_px = labels == PART_INDEX["head"]
    pitch = 2.3 - top  # a pixel spans ~ depth / fy metres
    assert float(frame.depth[head_px].min()) == pytest.approx(2.3 - top, abs=pitch / frame.fy)
    r, c = _project(frame, d.geom_xpos[head.id])
    assert labels[r, c] == PART_INDEX["head"]
    for side in ("right", "left"):
        elbow = d.site_xpos[human.site_id(m, side, "elbow")]
        r, c = _project(frame, elbow)
        window = labels[r - 1 : r + 2, c - 1 : c + 2]
        parts = {PART_INDEX[f"{side}_upper_arm"], PART_INDEX[f"{side}_forearm"]}
        assert parts & set(window.ravel().tolist()), side
    assert np.any(labels == ROBOT)
    assert labels[0, -1] == PART_INDEX["background"]


def test_the_ray_cache_gives_the_same_image_bit_for_bit() -> None:
    scene = build_scene(HumanBody.default(), SceneOptions(jacket="coarse"))
    m, d, human = scene.model, scene.data, scene.handles.human
    cam, cache = scene.handles.top_camera, RayCache()
    rng = np.random.default_rng(5)
    pixels = 160 * 120
    robot_joint = m.jnt_qposadr[m.joint("robot/right_s0").id]

    def same(expect_cast: str) -> None:
        before = cache.cast
        mujoco.mj_forward(m, d)
        full, cached = capture_depth(m, d, cam), capture_depth(m, d, cam, cache=cache)
        assert cached.depth.tobytes() == full.depth.tobytes()
        assert cached.geom_id.tobytes() == full.geom_id.tobytes()
        cast = cache.cast - before
        if expect_cast == "all":
            assert cast == pixels
        elif expect_cast == "none":
            assert cast == 0
        else:
            assert 0 < cast < 0.5 * pixels

    same("all")  # nothing cached yet
    same("none")  # nothing moved
    for _ in range(6):  # one arm at a time, as perception moves them
        side = str(rng.choice(["right", "left"]))
        pose = {"shoulder_flex": rng.uniform(0.0, 1.5), "shoulder_abd": rng.uniform(0.0, 1.2)}
        set_arm_pose(m, d, human, side, arm_pose_to_qpos(scene.body, clip=True, **pose))
        same("some")
    d.qpos[robot_joint] += 0.3  # the robot's arm moves: its geoms are cast again
    same("some")
    m.cam_pos[m.camera(cam).id][0] += 0.05  # the camera moves: everything is
    same("all")


def test_no_opengl_needed() -> None:
    code = (
        "import sys; from dressing_sim.scene.compose import build_scene, SceneOptions;"
        "from dressing_sim.vision.depth import capture_depth;"
        "s = build_scene(None, SceneOptions(jacket='coarse'));"
        "f = capture_depth(s.model, s.data);"
        "assert f.valid.mean() > 0.9; print('ok')"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env["DISPLAY"] = ""
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")


def test_jacket_rays_hit_the_flex(scene) -> None:  # type: ignore[no-untyped-def]
    m, d = scene.model, scene.data
    scene.reset()
    # Lay the (vertical) jacket flat at 1.3 m over the person: the camera must see cloth.
    fid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_FLEX, "jacket/cloth")
    adr, num = int(m.flex_vertadr[fid]), int(m.flex_vertnum[fid])
    bodies = m.flex_vertbodyid[adr : adr + num]
    rest = m.body_pos[bodies]
    target = np.stack(
        [rest[:, 0] + (rest[:, 2] - rest[:, 2].min()) + 0.2, rest[:, 1], np.full(num, 1.3)], 1
    )
    qadr = m.jnt_qposadr[m.body_jntadr[bodies][:, None] + np.arange(3)]
    d.qpos[qadr] = target - rest  # slides along world x, y, z
    mujoco.mj_forward(m, d)
    frame = capture_depth(m, d)
    cloth = frame.geom_id <= -2
    assert cloth.sum() > 100
    np.testing.assert_allclose(frame.depth[cloth], 2.3 - 1.3, atol=1e-5)
    scene.reset()


def test_config_validation() -> None:
    with pytest.raises(ConfigError):
        CameraConfig(width=0)
    with pytest.raises(ConfigError):
        ForestConfig(n_trees=0)
    with pytest.raises(ModelError):
        model, data = _empty_model()
        capture_depth(model, data, "nope")


def _empty_model():  # type: ignore[no-untyped-def]
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    model = spec.compile()
    return model, mujoco.MjData(model)


def test_pose_from_ground_truth_labels(held_out) -> None:  # type: ignore[no-untyped-def]
    res = evaluate(None, [], items=held_out)
    for side in ("right", "left"):
        assert res[f"{side}_shoulder"]["max_cm"] < 5.0
        assert res[f"{side}_elbow"]["max_cm"] < 12.0
        assert res[f"{side}_elbow"]["mean_cm"] < 6.5
        assert res[f"{side}_shoulder"]["detection_rate"] >= 0.9
        if res[f"{side}_hand"]["n"]:
            assert res[f"{side}_hand"]["max_cm"] < 6.0


def test_forest_accuracy_and_pose_on_held_out(forest, held_out) -> None:  # type: ignore[no-untyped-def]
    # Measured 0.98-0.99 for this small forest; human-only pixels are ~0.97.
    assert pixel_accuracy(forest, held_out) > 0.96
    res = evaluate(PoseEstimator(forest), [], items=held_out)
    for side in ("right", "left"):
        assert res[f"{side}_shoulder"]["mean_cm"] < 4.0
        assert res[f"{side}_shoulder"]["max_cm"] < 8.0
        assert res[f"{side}_elbow"]["mean_cm"] < 8.0
        assert res[f"{side}_shoulder"]["detection_rate"] >= 0.8
        # Measured with this small forest: hand max up to 13 cm, elbow max up to 18 cm (a confused
        # upper-arm/forearm junction), shoulder max ~4 cm.
        for joint, bound in (("hand", 15.0), ("elbow", 20.0), ("shoulder", 8.0)):
            if res[f"{side}_{joint}"]["n"]:
                assert res[f"{side}_{joint}"]["max_cm"] < bound, (side, joint)


def test_masked_joints_are_reported_occluded(held_out) -> None:  # type: ignore[no-untyped-def]
    item = next(
        it
        for it in held_out
        if estimate_pose(it.frame, it.labels).joints["right"]["elbow"] is not None
    )
    labels = item.labels.copy()
    arm = np.isin(labels, [PART_INDEX["right_forearm"], PART_INDEX["right_hand"]])
    labels[arm] = ROBOT  # a gripper over the forearm and hand
    est = estimate_pose(item.frame, labels)
    assert est.joints["right"]["hand"] is None and "right_hand" in est.occluded
    assert est.joints["right"]["elbow"] is None and "right_elbow" in est.occluded
    assert est.confidence["right"]["hand"] < CONFIDENCE_THRESHOLD
    assert est.joints["left"]["shoulder"] is not None  # the other arm is unaffected


def test_occluders_never_give_confident_far_joints(forest) -> None:  # type: ignore[no-untyped-def]
    # Robot arms perturbed and the jacket draped over the person, forest labels.
    items = make_training_set(102, 2, 6, occluders=True)
    est = PoseEstimator(forest)
    worst = 0.0
    missing = 0
    for it in items:
        pose = est.estimate(it.frame)
        for side in ("right", "left"):
            for joint in ("hand", "elbow", "shoulder"):
                p = pose.joints[side][joint]
                if p is None:
                    missing += 1
                    assert f"{side}_{joint}" in pose.occluded
                else:
                    assert pose.confidence[side][joint] >= CONFIDENCE_THRESHOLD
                    worst = max(worst, float(np.linalg.norm(p - it.joints[side][joint])))
    assert worst < 0.15
    assert missing > 0  # occlusion does happen in these images and is reported


def test_painted_occluder_over_the_hand(held_out, forest) -> None:  # type: ignore[no-untyped-def]
    est = PoseEstimator(forest)
    item = next(it for it in held_out if est.estimate(it.frame).joints["right"]["hand"] is not None)
    hand = item.labels == PART_INDEX["right_hand"]
    rows, cols = np.nonzero(hand)
    depth = item.frame.depth.copy()
    # A flat plate 25 cm above the hand, twice its size, like a gripper in the way.
    r0, r1, c0, c1 = rows.min() - 4, rows.max() + 5, cols.min() - 4, cols.max() + 5
    depth[r0:r1, c0:c1] = float(depth[hand].min()) - 0.25
    frame = type(item.frame)(**{**item.frame.__dict__, "depth": depth})
    pose = est.estimate(frame)
    p = pose.joints["right"]["hand"]
    assert p is None or np.linalg.norm(p - item.joints["right"]["hand"]) < 0.06


def test_same_seed_same_predictions(held_out) -> None:  # type: ignore[no-untyped-def]
    tiny = ForestConfig(n_trees=2, max_depth=12, n_bodies=2, poses_per_body=3)
    a, b = train_forest(seed=3, config=tiny), train_forest(seed=3, config=tiny)
    frame = held_out[0].frame
    np.testing.assert_array_equal(a.predict(frame), b.predict(frame))
    np.testing.assert_array_equal(a.u, b.u)


def test_save_load_roundtrip(forest, held_out, tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "f.joblib"
    forest.save(path)
    again = BodyPartForest.load(path)
    frame = held_out[1].frame
    np.testing.assert_array_equal(forest.predict(frame), again.predict(frame))
    forest.save(tmp_path / model_filename(SMALL, 0))  # the cache file load_or_train looks for
    est = PoseEstimator.load_or_train(tmp_path, config=SMALL, seed=0)
    np.testing.assert_array_equal(est.forest.predict(frame), forest.predict(frame))


def _plain_features(frame, image, rows, cols, u, v):  # type: ignore[no-untyped-def]
    """The depth-comparison features written out directly, as the forest was trained on."""
    h, w = image.shape
    d = image[rows, cols].astype(np.float64)

    def at(off):  # type: ignore[no-untyped-def]
        out = np.full((len(rows), off.shape[0]), BG_DEPTH, dtype=np.float32)
        for k, (dr, dc) in enumerate(off):
            pr = rows + np.rint(dr * (frame.fy / d)).astype(np.int64)
            pc = cols + np.rint(dc * (frame.fx / d)).astype(np.int64)
            ok = (pr >= 0) & (pr < h) & (pc >= 0) & (pc < w)
            out[ok, k] = image[pr[ok], pc[ok]]
        return out

    pos = np.stack([d, (cols - frame.cx) * d / frame.fx, -(rows - frame.cy) * d / frame.fy], axis=1)
    return np.concatenate([at(u) - at(v), pos.astype(np.float32)], axis=1)


def test_pixel_features_equal_the_plain_formula(held_out) -> None:  # type: ignore[no-untyped-def]
    # A real frame with the default offsets, then every pixel of a random close-up frame
    # (image borders, offsets up to 40 pixels off the image) with long offsets.
    frame = held_out[0].frame
    fg = foreground_mask(frame)
    rows, cols = np.nonzero(fg)
    image = prepared_depth(frame, fg)
    u, v = make_offsets(200, 0.45, seed=0)
    assert 0.3 < float(np.mean(~np.any(v != 0.0, axis=1))) < 0.7  # both kinds are present
    got = pixel_features(frame, image, rows, cols, u, v)
    np.testing.assert_array_equal(got, _plain_features(frame, image, rows, cols, u, v))

    rng = np.random.default_rng(5)
    depth = rng.uniform(0.3, 2.0, frame.depth.shape).astype(np.float32)
    close = dataclasses.replace(frame, depth=depth)
    rows, cols = np.indices(depth.shape).reshape(2, -1)
    u, v = make_offsets(24, 1.5, seed=1)
    got = pixel_features(close, depth, rows, cols, u, v)
    assert np.any(got[:, :24] == 0.0) and np.any(np.abs(got[:, :24]) > 1.0)
    np.testing.assert_array_equal(got, _plain_features(close, depth, rows, cols, u, v))


@pytest.mark.parametrize("content", ["garbage", "list", "empty-dict"])
def test_a_damaged_forest_file_is_a_model_error(tmp_path: Path, content: str) -> None:
    import joblib

    from dressing_sim.vision.forest import BodyPartForest

    path = tmp_path / "forest.joblib"
    if content == "garbage":  # a copy cut short
        joblib.dump({"config": {}, "seed": 0, "forest": list(range(1000))}, path)
        path.write_bytes(path.read_bytes()[:200])
    else:
        joblib.dump([1, 2] if content == "list" else {}, path)
    with pytest.raises(ModelError, match="delete it to retrain"):
        BodyPartForest.load(path)
