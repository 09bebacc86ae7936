"""Hand, elbow and shoulder positions from body-part pixels of one top-view depth image.

Joints come from the part pixels back-projected to 3D, keeping only pixels chained to the body
(upper arm touching the torso, forearm touching that upper arm, hand touching that forearm):

* hand: robust centroid of the hand pixels;
* elbow: centroid of the upper-arm and forearm pixels that touch each other (the junction);
* shoulder: centroid of the upper-arm pixels that touch the torso (the proximal end; the joint
  itself is hidden under the shoulder, see ``SHOULDER_INSET``).

The camera sees the skin, so each estimate is pushed along the viewing ray by the limb radius,
estimated from the part's apparent width (a cylinder seen side-on projects uniformly over its
diameter, so r = sqrt(3) * std across the limb axis), clipped to ``RADIUS_BOUNDS`` of the
reference radius when there are too few pixels to measure it.

Confidence (0..1) = pixel support / the support expected for an unoccluded joint at that depth,
times the fraction of the part's outline NOT bordering the robot or the jacket (a part cut by an
occluder has a biased centroid). Joints below ``CONFIDENCE_THRESHOLD`` are ``None`` and listed
in ``PoseEstimate.occluded``; so are joints whose distance to the neighbouring joint is not
anatomically plausible (``SEGMENT_BOUNDS``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sklearn
from numpy.typing import NDArray
from scipy import ndimage

from dressing_sim.scene.human import SIDES
from dressing_sim.vision.depth import DepthFrame
from dressing_sim.vision.forest import (
    BodyPartForest,
    ForestConfig,
    LabelledFrame,
    make_training_set,
    train_forest,
)
from dressing_sim.vision.parts import BACKGROUND, OCCLUDERS, PART_INDEX, arm_part

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

JOINTS: tuple[str, ...] = ("hand", "elbow", "shoulder")
#: Joints with confidence below this are reported as None (and listed as occluded).
CONFIDENCE_THRESHOLD = 0.5
#: Reference limb radii (m) of the 1.75 m / 75 kg body; the estimate is clipped to
#: RADIUS_BOUNDS times these.
REFERENCE_RADIUS: dict[str, float] = {"upper_arm": 0.045, "forearm": 0.037, "hand": 0.028}
RADIUS_BOUNDS = (0.6, 1.5)
#: Visible area of an unoccluded hand (m^2) and junction width (m) that give confidence 1.
HAND_AREA = 0.002
JUNCTION_WIDTH = 0.04
#: Learned offsets (m) from the pushed-down pixel estimate to the joint centre, as (forward,
#: outward, up) for a person facing +x (the dressing scene's only heading), in the spirit of
#: Shotton et al.'s learned per-part offsets. The shoulder joint is hidden under the shoulder,
#: 5-7 cm from the upper arm's visible proximal end. Fitted by :func:`fit_joint_offsets` on
#: ground-truth labels of the training bodies (seed 0), see assets/vision/README.md.
JOINT_OFFSETS: dict[str, tuple[float, float, float]] = {
    "hand": (0.001, -0.0158, 0.0168),
    "elbow": (0.0024, -0.0203, 0.0058),
    "shoulder": (0.0455, -0.0307, 0.0444),
}
#: Plausible joint-to-joint distances (m): (shoulder, elbow) and (elbow, hand).
SEGMENT_BOUNDS: dict[tuple[str, str], tuple[float, float]] = {
    ("shoulder", "elbow"): (0.20, 0.45),
    ("elbow", "hand"): (0.20, 0.45),
}


@dataclass(frozen=True)
class PoseEstimate:
    """Upper-body joints from one depth image."""

    joints: dict[str, dict[str, FloatArray | None]]
    """side -> "hand"/"elbow"/"shoulder" -> world position (m), or None when not found."""
    confidence: dict[str, dict[str, float]]
    """side -> joint -> confidence in [0, 1] (see the module docstring)."""
    occluded: list[str] = field(default_factory=list)
    """"<side>_<joint>" of every joint reported None."""
    labels: IntArray | None = field(default=None, compare=False, repr=False)
    """(H, W) per-pixel classes (``PART_NAMES`` indices) the joints were estimated from: the
    forest's prediction for :meth:`PoseEstimator.estimate`. Kept for showing (recordings);
    not part of the estimate's value (``==`` ignores it)."""

    def position(self, side: str, joint: str) -> FloatArray | None:
        return self.joints[side][joint]


def _neighbours(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Pixels with at least one 8-neighbour in ``mask`` (dilation minus nothing)."""
    p = np.pad(mask, 1)
    h, w = mask.shape
    out = np.zeros_like(mask)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                out |= p[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w]
    return out


def _attached(part: NDArray[np.bool_], anchor: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The connected components of ``part`` within 2 pixels of ``anchor``."""
    comps, _ = ndimage.label(part, structure=np.ones((3, 3)))
    near = ndimage.binary_dilation(anchor, structure=np.ones((5, 5)))
    keep = np.unique(comps[near & part])
    return np.isin(comps, keep[keep > 0])


def _robust_centre(points: FloatArray, radius: float = 0.08) -> FloatArray:
    """Mean of the points within ``radius`` of their median (stray pixels do not pull it)."""
    med = np.median(points, axis=0)
    near = np.linalg.norm(points - med, axis=1) <= radius
    return points[near].mean(axis=0) if np.any(near) else med


def _limb_radius(frame: DepthFrame, mask: NDArray[np.bool_], segment: str) -> float:
    ref = REFERENCE_RADIUS[segment]
    rows, cols = np.nonzero(mask)
    if len(rows) < 12:
        return ref
    xy = frame.to_camera(rows, cols)[:, :2]
    xy = xy - xy.mean(axis=0)
    # Smallest principal spread = across the limb.
    sigma = math.sqrt(max(float(np.linalg.eigvalsh(np.cov(xy.T))[0]), 0.0))
    return float(np.clip(math.sqrt(3.0) * sigma, RADIUS_BOUNDS[0] * ref, RADIUS_BOUNDS[1] * ref))


def _occluded_border(part: NDArray[np.bool_], occluder: NDArray[np.bool_]) -> float:
    """Fraction of the pixels just outside ``part`` that belong to an occluder."""
    ring = _neighbours(part) & ~part
    n = int(ring.sum())
    return float((ring & occluder).sum()) / n if n else 0.0


def _inside_point(frame: DepthFrame, mask: NDArray[np.bool_], radius: float) -> FloatArray:
    rows, cols = np.nonzero(mask)
    surface = frame.to_world(rows, cols)
    rays = frame.ray_world(rows, cols)
    return _robust_centre(surface + radius * rays)


def _expected_pixels(frame: DepthFrame, mask: NDArray[np.bool_], area: float) -> float:
    d = float(np.median(frame.depth[mask]))
    return area * frame.fx * frame.fy / (d * d)


def _side_sign(side: str) -> float:
    """+1 if the side's outward direction is world +y (left), -1 for the right."""
    return 1.0 if side == "left" else -1.0


def _raw_joints(
    frame: DepthFrame, labels: IntArray, side: str
) -> tuple[dict[str, FloatArray | None], dict[str, float]]:
    """Joint estimates of one arm before the learned offsets, and their confidences."""
    occluder = np.isin(labels, OCCLUDERS)
    torso = labels == PART_INDEX["torso"]
    # Chain the parts torso -> upper arm -> forearm -> hand: pixels of a part not connected to
    # the previous one are forest errors elsewhere (thighs, robot) or cut off by an occluder.
    ua = _attached(labels == arm_part(side, "upper_arm"), torso)
    fa = _attached(labels == arm_part(side, "forearm"), ua)
    hd = _attached(labels == arm_part(side, "hand"), fa)
    pos: dict[str, FloatArray | None] = {j: None for j in JOINTS}
    conf = {j: 0.0 for j in JOINTS}

    if hd.sum() >= 3:
        support = min(1.0, float(hd.sum()) / _expected_pixels(frame, hd, HAND_AREA))
        conf["hand"] = support * (1.0 - _occluded_border(hd, occluder))
        pos["hand"] = _inside_point(frame, hd, REFERENCE_RADIUS["hand"])

    r_ua = _limb_radius(frame, ua, "upper_arm")
    junction = (ua & _neighbours(fa)) | (fa & _neighbours(ua))
    if junction.sum() >= 2:
        d = float(np.median(frame.depth[junction]))
        support = min(1.0, float(junction.sum()) / (2.0 * JUNCTION_WIDTH * frame.fx / d))
        conf["elbow"] = support * (1.0 - _occluded_border(ua | fa, occluder))
        r_fa = _limb_radius(frame, fa, "forearm")
        pos["elbow"] = _inside_point(frame, junction, 0.5 * (r_ua + r_fa))

    proximal = ua & _neighbours(torso)
    if proximal.sum() >= 2:
        d = float(np.median(frame.depth[proximal]))
        support = min(1.0, float(proximal.sum()) / (JUNCTION_WIDTH * frame.fx / d))
        conf["shoulder"] = support * (1.0 - _occluded_border(ua, occluder))
        pos["shoulder"] = _inside_point(frame, proximal, r_ua)
    return pos, conf


def estimate_pose(frame: DepthFrame, labels: IntArray) -> PoseEstimate:
    """Joints of both arms from per-pixel classes (ground truth or :class:`BodyPartForest`)."""
    labels = np.asarray(labels)
    if labels.shape != frame.shape:
        raise ValueError(f"labels shape {labels.shape} does not match the frame {frame.shape}")
    joints: dict[str, dict[str, FloatArray | None]] = {}
    confidence: dict[str, dict[str, float]] = {}
    occluded: list[str] = []
    for side in SIDES:
        pos, conf = _raw_joints(frame, labels, side)
        sign = _side_sign(side)
        for j in JOINTS:
            p = pos[j]
            if p is not None:
                fwd, out, up = JOINT_OFFSETS[j]
                pos[j] = p + np.array([fwd, sign * out, up])

        # Anatomically impossible spacing: the less confident joint of the pair is wrong.
        for (a, b), (lo, hi) in SEGMENT_BOUNDS.items():
            pa, pb = pos[a], pos[b]
            if pa is not None and pb is not None and not lo <= float(np.linalg.norm(pa - pb)) <= hi:
                worse = a if conf[a] < conf[b] else b
                conf[worse] = min(conf[worse], 0.5 * CONFIDENCE_THRESHOLD)

        for j in JOINTS:
            conf[j] = float(np.clip(conf[j], 0.0, 1.0))
            if conf[j] < CONFIDENCE_THRESHOLD:
                pos[j] = None
                occluded.append(f"{side}_{j}")
        joints[side] = pos
        confidence[side] = conf
    return PoseEstimate(joints=joints, confidence=confidence, occluded=occluded, labels=labels)


def fit_joint_offsets(items: Iterable[LabelledFrame]) -> dict[str, tuple[float, float, float]]:
    """Mean (forward, outward, up) offset (m) from raw estimates on ground-truth labels to the
    true joints, over confident joints of both sides: how ``JOINT_OFFSETS`` was measured."""
    acc: dict[str, list[FloatArray]] = {j: [] for j in JOINTS}
    for item in items:
        for side in SIDES:
            pos, conf = _raw_joints(item.frame, item.labels, side)
            for j in JOINTS:
                p = pos[j]
                if p is not None and conf[j] >= CONFIDENCE_THRESHOLD:
                    e = item.joints[side][j] - p
                    acc[j].append(np.array([e[0], _side_sign(side) * e[1], e[2]]))
    out: dict[str, tuple[float, float, float]] = {}
    for j, v in acc.items():
        m = np.mean(v, axis=0) if v else np.zeros(3)
        out[j] = (round(float(m[0]), 4), round(float(m[1]), 4), round(float(m[2]), 4))
    return out


#: Where a model trained by ``python -m dressing_sim.vision.forest`` may ship (if its file name
#: matches the installed scikit-learn version and the settings, it is used without training).
SHIPPED_MODEL_DIR = Path(__file__).resolve().parents[2] / "assets" / "vision"


def default_cache_dir() -> Path:
    """``$DRESSING_SIM_CACHE`` or ``~/.cache/dressing_sim``."""
    env = os.environ.get("DRESSING_SIM_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "dressing_sim"


def model_filename(config: ForestConfig, seed: int) -> str:
    """Cache file name: scikit-learn version, seed and training settings."""
    return f"bodypart-forest-sk{sklearn.__version__}-seed{seed}-{config.key()}.joblib"


class PoseEstimator:
    """A trained :class:`BodyPartForest` plus :func:`estimate_pose`."""

    def __init__(self, forest: BodyPartForest) -> None:
        if not forest.fitted:
            raise ValueError("the forest is not trained")
        self.forest = forest

    @classmethod
    def load_or_train(
        cls,
        cache_dir: str | Path | None = None,
        *,
        config: ForestConfig | None = None,
        seed: int = 0,
    ) -> PoseEstimator:
        """Load the cached forest for (sklearn version, seed, config), or train and cache it."""
        config = config or ForestConfig()
        directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        name = model_filename(config, seed)
        for candidate in (SHIPPED_MODEL_DIR / name, directory / name):
            if candidate.exists():
                return cls(BodyPartForest.load(candidate))
        path = directory / name
        forest = train_forest(seed, config)
        directory.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        forest.save(tmp)
        tmp.replace(path)  # atomic: concurrent users never read a half-written file
        return cls(forest)

    def estimate(self, frame: DepthFrame) -> PoseEstimate:
        return estimate_pose(frame, self.forest.predict(frame))


def evaluate(
    estimator: PoseEstimator | None,
    seeds_not_in_training: Iterable[int],
    *,
    n_bodies: int = 3,
    poses_per_body: int = 5,
    occluders: bool = False,
    items: list[LabelledFrame] | None = None,
) -> dict[str, dict[str, float]]:
    """Joint errors (cm) and detection rates on held-out bodies.

    ``estimator=None`` evaluates :func:`estimate_pose` on ground-truth labels. Returns
    "<side>_<joint>" -> {"mean_cm", "max_cm", "detection_rate", "n"} over detected joints, and
    "pixels" -> {"accuracy"} (forest only; fraction of non-background pixels right).
    """
    if items is None:
        items = [
            it
            for s in seeds_not_in_training
            for it in make_training_set(s, n_bodies, poses_per_body, occluders=occluders)
        ]
    errors: dict[str, list[float]] = {f"{s}_{j}": [] for s in SIDES for j in JOINTS}
    seen = {k: 0 for k in errors}
    right = total = 0
    for item in items:
        if estimator is None:
            labels = item.labels
        else:
            labels = estimator.forest.predict(item.frame)
            mask = item.labels != BACKGROUND
            right += int(np.sum(labels[mask] == item.labels[mask]))
            total += int(mask.sum())
        est = estimate_pose(item.frame, labels)
        for s in SIDES:
            for j in JOINTS:
                seen[f"{s}_{j}"] += 1
                p = est.joints[s][j]
                if p is not None:
                    errors[f"{s}_{j}"].append(100.0 * float(np.linalg.norm(p - item.joints[s][j])))
    out: dict[str, dict[str, float]] = {}
    for k, e in errors.items():
        out[k] = {
            "mean_cm": float(np.mean(e)) if e else math.nan,
            "max_cm": float(np.max(e)) if e else math.nan,
            "detection_rate": len(e) / max(seen[k], 1),
            "n": float(len(e)),
        }
    if estimator is not None:
        out["pixels"] = {"accuracy": right / max(total, 1)}
    return out


__all__ = [
    "CONFIDENCE_THRESHOLD",
    "JOINTS",
    "PoseEstimate",
    "PoseEstimator",
    "estimate_pose",
    "evaluate",
]
