"""Per-pixel body-part classification with a randomised decision forest (Shotton et al.).

Features (Shotton et al., CACM 2013): for a pixel x with depth d(x) and an offset pair (u, v),
``f = d(x + u / d(x)) - d(x + v / d(x))``. The offsets are drawn once from the forest's seed, in
metres on the surface (``u * f_px / d(x)`` pixels), so a feature means the same at any distance;
half of the pairs have ``v = 0`` (the probe against the pixel itself). Probes outside the image
or on background read :data:`BG_DEPTH`. Three more features are appended: the pixel's depth and
its metric (x, y) in the camera frame. The top camera hangs over the person, so these carry
where a pixel lies relative to the body; Shotton's camera did not, ours does.

"Background" (not classified, labelled background) is any pixel with no hit or less than
:data:`FOREGROUND_MARGIN` above the floor plane z = 0: the background subtraction Shotton
assumes. Everything else (person, stool, robot, jacket) goes through the forest.

Training data: randomised bodies (``HumanBody.from_stature``, stature 1.5-1.95 m, mass
50-110 kg) in random dressing postures, with the robot's arms perturbed around the holding
pose and the (coarse) jacket rigidly tilted and shifted over the person as occluders; labels
come from the geom ids. ``python -m dressing_sim.vision.forest --seed 0 --out model.joblib``
trains and writes the model reproducibly.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pickle
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import joblib
import mujoco
import numpy as np
import sklearn
from numpy.typing import NDArray
from sklearn.ensemble import RandomForestClassifier

from dressing_sim._checks import boolean, integer, real
from dressing_sim.errors import ConfigError, ModelError
from dressing_sim.scene.compose import DressingScene, SceneOptions, build_scene
from dressing_sim.scene.human import LANDMARKS, SIDES, HumanBody, arm_pose_to_qpos, set_arm_pose
from dressing_sim.vision.depth import CameraConfig, DepthFrame, capture_depth
from dressing_sim.vision.parts import BACKGROUND, PART_NAMES, label_frame

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Depth read by probes off the image or on background (m): far beyond anything in the scene.
BG_DEPTH = 10.0
#: Pixels lower than this above the floor are background (m).
FOREGROUND_MARGIN = 0.08
#: Dressing posture ranges sampled for training and evaluation (degrees), per arm.
POSE_RANGES_DEG: dict[str, tuple[float, float]] = {
    "shoulder_flex": (-60.0, -20.0),
    "shoulder_abd": (5.0, 40.0),
    "shoulder_rot": (-30.0, 30.0),
    "elbow_flex": (0.0, 60.0),
    "wrist_flex": (-20.0, 20.0),
    "wrist_dev": (-15.0, 15.0),
}
STATURE_RANGE = (1.5, 1.95)
MASS_RANGE = (50.0, 110.0)


@dataclass(frozen=True, kw_only=True)
class ForestConfig:
    """Forest, feature and training-set settings (all of it goes into the cache key)."""

    n_trees: int = 6
    """Trees in the forest."""
    max_depth: int = 20
    """Maximum tree depth (levels)."""
    min_samples_leaf: int = 3
    """Minimum training pixels per leaf."""
    n_offsets: int = 200
    """Depth-difference feature pairs (u, v)."""
    max_offset: float = 0.45
    """Largest probe offset on the surface (m)."""
    pixels_per_class: int = 150
    """Training pixels drawn per class per image (all of a class if it has fewer)."""
    n_bodies: int = 24
    """Random bodies in the training set (one scene each)."""
    poses_per_body: int = 8
    """Random postures per body."""
    occluders: bool = True
    """Perturb the robot's arms and move the jacket over the person in training images."""

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("n_trees", 1, 64),
            ("max_depth", 2, 40),
            ("min_samples_leaf", 1, 1000),
            ("n_offsets", 1, 2000),
            ("pixels_per_class", 1, 100000),
            ("n_bodies", 1, 1000),
            ("poses_per_body", 1, 1000),
        ):
            integer(name, getattr(self, name), lo, hi)
        real("max_offset", self.max_offset, 0.01, 2.0, "m")
        boolean("occluders", self.occluders)

    def key(self) -> str:
        """Short stable text of the settings, for cache file names."""
        values = dataclasses.astuple(self)
        return "-".join(str(v).replace(".", "p") for v in values)


# ---------------------------------------------------------------- features


def foreground_mask(frame: DepthFrame) -> NDArray[np.bool_]:
    """(H, W) pixels that hit something at least ``FOREGROUND_MARGIN`` above the floor."""
    h, w = frame.shape
    rows, cols = np.indices((h, w)).reshape(2, -1)
    z = frame.to_world(rows, cols)[:, 2].reshape(h, w)
    return frame.valid & (z > FOREGROUND_MARGIN)


def make_offsets(n: int, max_offset: float, seed: int) -> tuple[FloatArray, FloatArray]:
    """(n, 2) probe offsets u and v (m, (row, col)); v is zero for half of the pairs."""
    rng = np.random.default_rng([seed, 7919])

    def disc(k: int) -> FloatArray:
        # Radius ~ U^1.5 puts more probes near the pixel, where parts are small.
        r = max_offset * rng.random(k) ** 1.5
        a = rng.uniform(0.0, 2.0 * math.pi, k)
        return np.stack([r * np.sin(a), r * np.cos(a)], axis=1)

    u = disc(n)
    v = disc(n)
    v[rng.random(n) < 0.5] = 0.0
    return u, v


def pixel_features(
    frame: DepthFrame,
    image: NDArray[np.float32],
    rows: IntArray,
    cols: IntArray,
    u: FloatArray,
    v: FloatArray,
) -> NDArray[np.float32]:
    """(n, K + 3) features of the pixels (rows, cols) of ``image`` (depth, BG on background).

    Feature k is ``image[p + u_k / d] - image[p + v_k / d]`` (offsets scaled by the pixel's
    depth ``d``, rounded to the nearest pixel; probes off the image read ``BG_DEPTH``), then
    the depth and the camera-frame x, y of the pixel. This runs for every foreground pixel of
    every frame perception sees, so it avoids the work that cannot change a value: a zero
    ``v`` probes the pixel itself, and indices fit in 32 bits when the largest probe does.
    The values are the same as the plain formula's, bit for bit (``tests/test_vision.py``).
    """
    h, w = image.shape
    here = image[rows, cols]
    d = here.astype(np.float64)
    flat = np.concatenate([image.ravel(), np.array([BG_DEPTH], dtype=np.float32)])
    outside = h * w  # index of the BG sentinel
    sy = (frame.fy / d)[:, None]
    sx = (frame.fx / d)[:, None]
    reach = max(float(np.abs(u).max(initial=0.0)), float(np.abs(v).max(initial=0.0)))
    small = len(d) == 0 or reach * max(frame.fx, frame.fy) / float(d.min()) + h + w < 2**30
    itype = np.int32 if small else np.int64
    r0 = rows.astype(itype)[:, None]
    c0 = cols.astype(itype)[:, None]
    utype = np.uint32 if small else np.uint64

    def probe(off: FloatArray) -> NDArray[np.float32]:
        pr = np.rint(off[None, :, 0] * sy).astype(itype)
        pr += r0
        pc = np.rint(off[None, :, 1] * sx).astype(itype)
        pc += c0
        # A negative index wraps to a huge unsigned one, so one comparison checks both ends.
        inside = pr.view(utype) < h
        inside &= pc.view(utype) < w
        pr *= w
        pr += pc
        np.putmask(pr, ~inside, outside)
        return flat.take(pr)

    k = u.shape[0]
    moving = np.any(v != 0.0, axis=1)
    out = np.empty((len(rows), k + 3), dtype=np.float32)
    out[:, :k] = probe(u)
    out[:, np.flatnonzero(moving)] -= probe(v[moving])
    out[:, np.flatnonzero(~moving)] -= here[:, None]
    out[:, -3] = d
    out[:, -2] = (cols - frame.cx) * d / frame.fx
    out[:, -1] = -(rows - frame.cy) * d / frame.fy
    return out


def prepared_depth(frame: DepthFrame, fg: NDArray[np.bool_]) -> NDArray[np.float32]:
    """The depth image with background set to ``BG_DEPTH``."""
    return np.where(fg, frame.depth, np.float32(BG_DEPTH)).astype(np.float32)


class BodyPartForest:
    """A randomised decision forest labelling each foreground depth pixel with a body part."""

    def __init__(self, config: ForestConfig | None = None, *, seed: int = 0) -> None:
        self.config = config or ForestConfig()
        self.seed = int(seed)
        self.u, self.v = make_offsets(self.config.n_offsets, self.config.max_offset, self.seed)
        self.classes_: IntArray | None = None
        self._forest: RandomForestClassifier | None = None

    def features(self, frame: DepthFrame) -> tuple[IntArray, IntArray, NDArray[np.float32]]:
        """Foreground pixel rows, cols and their features."""
        fg = foreground_mask(frame)
        rows, cols = np.nonzero(fg)
        image = prepared_depth(frame, fg)
        return rows, cols, pixel_features(frame, image, rows, cols, self.u, self.v)

    def fit(self, x: NDArray[np.float32], y: IntArray) -> BodyPartForest:
        """Fit on a feature matrix (from :meth:`features`) and class indices."""
        c = self.config
        forest = RandomForestClassifier(
            n_estimators=c.n_trees,
            max_depth=c.max_depth,
            min_samples_leaf=c.min_samples_leaf,
            max_features="sqrt",
            n_jobs=1,
            random_state=self.seed,
        )
        forest.fit(x, y)
        self._forest = forest
        self.classes_ = np.asarray(forest.classes_, dtype=np.int64)
        return self

    @property
    def fitted(self) -> bool:
        return self._forest is not None

    def predict_proba(self, frame: DepthFrame) -> tuple[IntArray, NDArray[np.float32]]:
        """(H, W) labels and (H, W) probability of the chosen label (1 on background)."""
        if self._forest is None or self.classes_ is None:
            raise ModelError("the forest is not trained; call fit or load")
        h, w = frame.shape
        labels = np.full((h, w), BACKGROUND, dtype=np.int64)
        prob = np.ones((h, w), dtype=np.float32)
        rows, cols, x = self.features(frame)
        if len(rows):
            p = self._forest.predict_proba(x)
            best = np.argmax(p, axis=1)
            labels[rows, cols] = self.classes_[best]
            prob[rows, cols] = p[np.arange(len(best)), best]
        return labels, prob

    def predict(self, frame: DepthFrame) -> IntArray:
        """(H, W) class index per pixel (see ``PART_NAMES``)."""
        return self.predict_proba(frame)[0]

    def save(self, path: str | Path) -> None:
        """Write the forest with its settings and the scikit-learn version (joblib)."""
        if self._forest is None:
            raise ModelError("the forest is not trained; nothing to save")
        payload = {
            "format": 1,
            "sklearn_version": sklearn.__version__,
            "config": dataclasses.asdict(self.config),
            "seed": self.seed,
            "part_names": PART_NAMES,
            "forest": self._forest,
        }
        joblib.dump(payload, Path(path), compress=3)

    @classmethod
    def load(cls, path: str | Path) -> BodyPartForest:
        """Read a forest written by :meth:`save` by the same scikit-learn version."""
        path = Path(path)
        try:
            payload: dict[str, Any] = joblib.load(path)
        except (OSError, EOFError, ValueError, pickle.UnpicklingError, AttributeError) as err:
            raise ModelError(
                f"cannot read the forest {path}: {err}; delete it to retrain"
            ) from None
        if not isinstance(payload, dict) or not {"config", "seed", "forest"} <= payload.keys():
            raise ModelError(f"{path} is not a forest written by save(); delete it to retrain")
        if payload.get("sklearn_version") != sklearn.__version__:
            raise ModelError(
                f"forest {path} was written by scikit-learn {payload.get('sklearn_version')}, "
                f"this is {sklearn.__version__}; retrain it"
            )
        if tuple(payload.get("part_names", ())) != PART_NAMES:
            raise ModelError(f"forest {path} was trained on other part classes; retrain it")
        out = cls(ForestConfig(**payload["config"]), seed=int(payload["seed"]))
        out._forest = payload["forest"]
        out.classes_ = np.asarray(out._forest.classes_, dtype=np.int64)
        return out


# ---------------------------------------------------------------- training data


@dataclass(frozen=True, eq=False)
class LabelledFrame:
    """A simulated depth image with its ground truth."""

    frame: DepthFrame
    labels: IntArray
    """(H, W) ground-truth classes from the geom ids."""
    joints: dict[str, dict[str, FloatArray]]
    """side -> landmark -> world position of the ground-truth site (m)."""
    body: HumanBody


def random_body(rng: np.random.Generator) -> HumanBody:
    """A person with stature and mass drawn uniformly from the training ranges."""
    return HumanBody.from_stature(
        float(rng.uniform(*STATURE_RANGE)), float(rng.uniform(*MASS_RANGE))
    )


def random_arm_pose(body: HumanBody, rng: np.random.Generator) -> FloatArray:
    """One arm's 6 joint angles in the dressing range (rad, ``ARM_JOINTS`` order)."""
    angles = {
        j: math.radians(float(rng.uniform(lo, hi))) for j, (lo, hi) in POSE_RANGES_DEG.items()
    }
    return arm_pose_to_qpos(body, clip=True, **angles)


def _jacket_qpos(model: mujoco.MjModel, cloth: str) -> tuple[IntArray, FloatArray, FloatArray]:
    """qpos addresses (V, 3), slide axes (V, 3, 3) and rest positions (V, 3) of the jacket."""
    fid = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, cloth))
    if fid < 0:
        raise ModelError(f"model has no flex {cloth!r}")
    adr, num = int(model.flex_vertadr[fid]), int(model.flex_vertnum[fid])
    bodies = model.flex_vertbodyid[adr : adr + num]
    jnt = model.body_jntadr[bodies]
    if np.any(model.body_jntnum[bodies] != 3):
        raise ModelError(f"flex {cloth!r} vertices are not 3-slide bodies")
    jids = jnt[:, None] + np.arange(3)[None, :]
    return model.jnt_qposadr[jids], model.jnt_axis[jids], model.body_pos[bodies].copy()


def randomise_scene(scene: DressingScene, rng: np.random.Generator, *, occluders: bool) -> None:
    """Random dressing posture for both arms; optionally move the robot and the jacket."""
    model, data = scene.model, scene.data
    scene.reset()
    human = scene.handles.human
    for side in SIDES:
        set_arm_pose(model, data, human, side, random_arm_pose(scene.body, rng))
    if occluders:
        for side in SIDES:
            for name in scene.handles.arm_joints[side]:
                adr = model.jnt_qposadr[model.joint(name).id]
                data.qpos[adr] += rng.uniform(-0.3, 0.3)
        if rng.random() < 0.7:
            qadr, axes, rest = _jacket_qpos(model, scene.handles.jacket.name)
            layout = scene.handles.jacket
            top = 0.5 * (rest[layout.right_shoulder] + rest[layout.left_shoulder])
            # Tilt the hanging sheet forward over the person about its top line (world y).
            a = math.radians(float(rng.uniform(0.0, 85.0)))
            rot = np.array(
                [[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]]
            )
            shift = np.array(
                [rng.uniform(-0.05, 0.3), rng.uniform(-0.1, 0.1), rng.uniform(-0.25, 0.05)]
            )
            target = (rest - top) @ rot.T + top + shift
            disp = target - rest
            data.qpos[qadr] = np.einsum("vkj,vj->vk", axes, disp)
    mujoco.mj_forward(model, data)


def ground_truth_joints(scene: DressingScene) -> dict[str, dict[str, FloatArray]]:
    """side -> landmark -> world position of the person's ground-truth sites (m)."""
    m, d, h = scene.model, scene.data, scene.handles.human
    return {s: {lm: d.site_xpos[h.site_id(m, s, lm)].copy() for lm in LANDMARKS} for s in SIDES}


def _random_scene(rng: np.random.Generator, attempts: int = 20) -> DressingScene:
    """A scene for a random body; bodies the robot cannot dress are redrawn (deterministic)."""
    for _ in range(attempts):
        try:
            return build_scene(random_body(rng), SceneOptions(jacket="coarse"))
        except ModelError:
            continue
    raise ModelError(f"no reachable random body in {attempts} draws")


def make_training_set(
    seed: int,
    n_bodies: int,
    poses_per_body: int,
    *,
    occluders: bool = True,
    camera: CameraConfig | None = None,
) -> list[LabelledFrame]:
    """Labelled depth images of ``n_bodies`` random bodies in ``poses_per_body`` postures each.

    Deterministic in ``seed``; different seeds give different bodies (use disjoint seeds for
    held-out users).
    """
    rng = np.random.default_rng([seed, 104729])
    out: list[LabelledFrame] = []
    for _ in range(n_bodies):
        scene = _random_scene(rng)
        body = scene.body
        for _ in range(poses_per_body):
            randomise_scene(scene, rng, occluders=occluders)
            frame = capture_depth(scene.model, scene.data, scene.handles.top_camera, camera)
            labels = label_frame(scene.model, frame, scene.handles.human)
            out.append(LabelledFrame(frame, labels, ground_truth_joints(scene), body))
    return out


def sample_pixels(
    forest: BodyPartForest, items: Sequence[LabelledFrame], seed: int
) -> tuple[NDArray[np.float32], IntArray]:
    """Class-capped random foreground pixels of every image: features and labels."""
    rng = np.random.default_rng([seed, 15485863])
    xs, ys = [], []
    cap = forest.config.pixels_per_class
    for item in items:
        fg = foreground_mask(item.frame)
        image = prepared_depth(item.frame, fg)
        rows, cols = np.nonzero(fg)
        y = item.labels[rows, cols]
        keep: list[IntArray] = []
        for c in np.unique(y):
            idx = np.flatnonzero(y == c)
            keep.append(idx if len(idx) <= cap else rng.choice(idx, cap, replace=False))
        sel = np.sort(np.concatenate(keep))
        xs.append(pixel_features(item.frame, image, rows[sel], cols[sel], forest.u, forest.v))
        ys.append(y[sel])
    return np.concatenate(xs), np.concatenate(ys)


def train_forest(
    seed: int = 0, config: ForestConfig | None = None, *, verbose: bool = False
) -> BodyPartForest:
    """Simulate the training set from ``seed`` and fit a forest (deterministic in ``seed``)."""
    config = config or ForestConfig()
    t0 = time.perf_counter()
    items = make_training_set(
        seed, config.n_bodies, config.poses_per_body, occluders=config.occluders
    )
    forest = BodyPartForest(config, seed=seed)
    x, y = sample_pixels(forest, items, seed)
    t1 = time.perf_counter()
    forest.fit(x, y)
    if verbose:
        print(
            f"{len(items)} images, {len(y)} pixels: simulated in {t1 - t0:.1f} s, "
            f"fitted in {time.perf_counter() - t1:.1f} s"
        )
    return forest


def pixel_accuracy(forest: BodyPartForest, items: Sequence[LabelledFrame]) -> float:
    """Fraction of ground-truth non-background pixels the forest labels correctly."""
    right = total = 0
    for item in items:
        pred = forest.predict(item.frame)
        mask = item.labels != BACKGROUND
        right += int(np.sum(pred[mask] == item.labels[mask]))
        total += int(np.sum(mask))
    return right / max(total, 1)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dressing_sim.vision.forest --seed 0 --out model.joblib``."""
    parser = argparse.ArgumentParser(description="Train the body-part forest reproducibly.")
    parser.add_argument("--seed", type=int, default=0, help="training-set and forest seed")
    parser.add_argument("--out", type=Path, required=True, help="joblib file to write")
    parser.add_argument("--trees", type=int, default=ForestConfig.n_trees, help="trees")
    parser.add_argument("--depth", type=int, default=ForestConfig.max_depth, help="max depth")
    parser.add_argument("--bodies", type=int, default=ForestConfig.n_bodies, help="bodies")
    parser.add_argument("--poses", type=int, default=ForestConfig.poses_per_body, help="poses/body")
    parser.add_argument("--eval-seed", type=int, default=None, help="report accuracy on this seed")
    args = parser.parse_args(argv)
    try:
        config = ForestConfig(
            n_trees=args.trees,
            max_depth=args.depth,
            n_bodies=args.bodies,
            poses_per_body=args.poses,
        )
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    forest = train_forest(args.seed, config, verbose=True)
    elapsed = time.perf_counter() - t0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    forest.save(args.out)
    size = args.out.stat().st_size / 1e6
    print(f"trained in {elapsed:.1f} s; wrote {args.out} ({size:.2f} MB)")
    if args.eval_seed is not None:
        held = make_training_set(args.eval_seed, 4, 5)
        acc = pixel_accuracy(forest, held)
        print(f"per-pixel accuracy on held-out seed {args.eval_seed}: {acc:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
