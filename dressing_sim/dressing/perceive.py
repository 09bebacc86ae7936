"""Perception before dressing (paper Section IV-A): movement space, start position and W0.

For each arm the simulated user moves the hand around their reach range (poses drawn from the
profile's ``reach`` ranges with the trial's seed) while the top depth camera watches; the
vision pipeline's hand positions feed a Gaussian mixture (BIC picks the number of components);
the start is the heaviest component mean the gripper can reach with the grip offset added
(IK converges, and the point is ``TrialConfig.approach`` inside the reach that the motion
checks, ``MAX_REACH`` from the shoulder mount, as is the point ``TrialConfig.approach_rise``
below it, so the approach from beyond the hand, and below it, stays reachable). When no mean
is, the trial ends ``unreachable`` (:class:`StartUnreachable`) and an experiment goes on with
the next one.
For the second (left) arm the start must also be within the jacket's reach of the dressed
side: no further than ``RigConfig.tether`` from where the right gripper ends (the perceived
right shoulder plus the grip offset). When no component mean is, the heaviest reachable one
is kept and the plan is marked ``blocked``: the trial then records the arm as unreachable
instead of dragging the dressed side across the person's back.

The user then moves the hand to the sampled pose whose seen hand was closest to that mean, and
one more depth image gives the hand, elbow and shoulder of W0.

In ``perception="truth"`` mode (an ablation) the simulator's landmark sites replace the camera;
everything else is the same.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from dressing_sim.dressing.motion import MAX_REACH
from dressing_sim.errors import ConfigError, ProbeAborted
from dressing_sim.record.sink import NullSink, Sink
from dressing_sim.scene.compose import DressingScene
from dressing_sim.scene.human import ARM_JOINTS, arm_pose_to_qpos, set_arm_pose
from dressing_sim.scene.robot import SIDES, solve_arm_pose
from dressing_sim.users import UserProfile
from dressing_sim.vision.movement import MovementSpace, choose_start, fit_movement_space
from dressing_sim.vision.parts import PART_NAMES

#: Hand poses sampled per arm for the movement space.
N_SAMPLES = 60
LANDMARKS = ("hand", "elbow", "shoulder")


class PerceptionFailed(ProbeAborted):
    """Vision could not find a joint W0 needs (occluded or out of view)."""

    def __init__(self, message: str) -> None:
        super().__init__("perception_failed", message)


class StartUnreachable(ProbeAborted):
    """No movement-space mean is a start the gripper can reach, the approach beyond it included."""

    def __init__(self, message: str) -> None:
        super().__init__("unreachable", message)


@dataclass
class Perception:
    plans: dict[str, Any]
    summary: dict[str, Any]
    spaces: dict[str, MovementSpace]
    samples: dict[str, np.ndarray]
    views: dict[str, dict[str, Any]]
    """side -> the depth frame, estimate, detected and true joints at the start pose."""


def _sample_poses(
    profile: UserProfile, side: str, rng: np.random.Generator
) -> list[dict[str, float]]:
    reach = profile.reach[side]
    poses = []
    for _ in range(N_SAMPLES):
        pose = {}
        for joint in ARM_JOINTS:
            lo, hi = reach.bounds(joint)
            pose[joint] = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
        poses.append(pose)
    return poses


class _Eyes:
    """Where joint positions come from: the camera and forest, or the simulator."""

    def __init__(self, scene: DressingScene, mode: str) -> None:
        self.scene = scene
        self.mode = mode
        if mode == "vision":
            from dressing_sim.vision import PoseEstimator
            from dressing_sim.vision.depth import RayCache

            self.estimator = PoseEstimator.load_or_train()
            # Only the person's arms move between the images: cast again only near them.
            self.rays = RayCache()
        self.last_frame: Any = None
        self.last_estimate: Any = None

    def truth(self, side: str) -> dict[str, np.ndarray]:
        m, d, h = self.scene.model, self.scene.data, self.scene.handles.human
        return {lm: d.site_xpos[h.site_id(m, side, lm)].copy() for lm in LANDMARKS}

    def look(self, side: str) -> dict[str, np.ndarray | None]:
        if self.mode == "truth":
            return dict(self.truth(side))
        from dressing_sim.vision import capture_depth

        frame = capture_depth(
            self.scene.model, self.scene.data, self.scene.handles.top_camera, cache=self.rays
        )
        estimate = self.estimator.estimate(frame)
        self.last_frame, self.last_estimate = frame, estimate
        return {lm: estimate.joints[side][lm] for lm in LANDMARKS}


def _start_within(
    space: MovementSpace,
    reachable: Callable[[np.ndarray], bool],
    scene: DressingScene,
    side: str,
    config: Any,
) -> tuple[int, np.ndarray]:
    """:func:`choose_start`, with "no mean is reachable" a trial's end, not bad input: it
    depends on the user's movement space as much as on the settings."""
    try:
        return choose_start(space, reachable)
    except ConfigError:
        _reset(scene)
        raise StartUnreachable(
            f"none of the {space.n_components} {side}-hand movement-space means is a start the "
            f"gripper reaches: each must be within {MAX_REACH - config.approach:.2f} m of the "
            f"shoulder mount (MAX_REACH {MAX_REACH:.2f} m less the approach, "
            f"{config.approach:.2f} m){_and_below(config.approach_rise)} and solvable by IK"
        ) from None


def _and_below(rise: float) -> str:
    return f", as must the point {rise:.2f} m below it (the approach's rise)," if rise else ""


def perceive(
    scene: DressingScene,
    profile: UserProfile,
    config: Any,
    offset: np.ndarray,
    *,
    sink: Sink | None = None,
) -> Perception:
    """Movement space, start pose and W0 for both arms (the scene is left at its hold state)."""
    from dressing_sim.dressing.trial import ArmPlan

    sink = sink or NullSink()
    m, d = scene.model, scene.data
    h = scene.handles.human
    eyes = _Eyes(scene, config.perception)
    from dressing_sim.scene.robot import load_baxter_spec

    robot_model = load_baxter_spec().compile()
    robot_data = mujoco.MjData(robot_model)
    mujoco.mj_forward(robot_model, robot_data)
    mounts = {s: robot_data.xpos[robot_model.body(f"{s}_upper_shoulder").id].copy() for s in SIDES}
    # The approach starts config.approach beyond the hand (and below it, the rise) and the
    # optimiser moves waypoints from there, so a start is kept that far inside the reach the
    # motion checks; the rise is straight down, so the point it begins at is checked exactly.
    reach = MAX_REACH - float(config.approach)
    below = config.rise()
    plans: dict[str, ArmPlan] = {}
    summary: dict[str, Any] = {"mode": config.perception}
    spaces: dict[str, MovementSpace] = {}
    samples: dict[str, np.ndarray] = {}
    views: dict[str, dict[str, Any]] = {}
    for k, side in enumerate(SIDES):
        sink.set_context(side=side)
        rng = np.random.default_rng([config.seed, k])
        poses = _sample_poses(profile, side, rng)
        seen: list[np.ndarray] = []
        seen_pose: list[dict[str, float]] = []
        for pose in poses:
            _place(scene, profile, side, pose)
            hand = eyes.look(side)["hand"]
            if hand is not None:
                seen.append(np.asarray(hand, dtype=float))
                seen_pose.append(pose)
        if len(seen) < 10:
            _reset(scene)
            raise PerceptionFailed(
                f"the {side} hand was seen in only {len(seen)} of {N_SAMPLES} poses"
            )
        points = np.array(seen)
        space = fit_movement_space(points, seed=config.seed)

        def reachable(mean: np.ndarray, side: str = side) -> bool:
            start = mean + offset
            for point in (start, start - below) if below.any() else (start,):
                if float(np.linalg.norm(point - mounts[side])) > reach:
                    return False
            pose = solve_arm_pose({side: start}, model=robot_model, iterations=200)
            return pose.position_error < 0.01

        blocked: str | None = None
        # The second arm: where the first arm's gripper ends (its perceived shoulder).
        dressed = plans[SIDES[0]].initial_path[-1] if k > 0 else None
        if dressed is None:
            index, mean = _start_within(space, reachable, scene, side, config)
        else:
            tether = float(config.rig.tether)

            def wearable(
                mean: np.ndarray, end: np.ndarray = dressed, tether: float = tether
            ) -> bool:
                near = float(np.linalg.norm(mean + offset - end)) <= tether
                return near and reachable(mean)

            try:
                index, mean = choose_start(space, wearable)
            except ConfigError:
                index, mean = _start_within(space, reachable, scene, side, config)
                gap = float(np.linalg.norm(mean + offset - dressed))
                if not config.beyond_jacket_reach:
                    blocked = (
                        f"no {side}-hand start within the jacket's reach: the nearest "
                        f"movement-space mean puts the {side} gripper {gap:.2f} m from where "
                        f"the right gripper ends, more than rig.tether = {tether:.2f} m"
                    )
        nearest = int(np.argmin(np.linalg.norm(points - mean, axis=1)))
        start = seen_pose[nearest]
        _place(scene, profile, side, start)
        joints = eyes.look(side)
        truth = eyes.truth(side)
        missing = [lm for lm in LANDMARKS if joints[lm] is None]
        if missing:
            _reset(scene)
            raise PerceptionFailed(f"the {side} {', '.join(missing)} not found in the depth image")
        marks = {lm: np.asarray(joints[lm], dtype=float) for lm in LANDMARKS}
        path = np.array([marks["hand"], marks["elbow"], marks["shoulder"]]) + offset
        plans[side] = ArmPlan(
            dict(start), path, {lm: marks[lm].tolist() for lm in LANDMARKS}, blocked
        )
        spaces[side] = space
        samples[side] = points
        views[side] = {
            "frame": eyes.last_frame,
            "estimate": eyes.last_estimate,
            "detected": marks,
            "truth": truth,
            "start": mean,
        }
        summary[side] = {
            "n_seen": len(seen),
            "components": space.n_components,
            "start_component": index,
            "start_mean": mean.tolist(),
            "start_pose": start,
            "blocked": blocked,
            "joint_error": {lm: float(np.linalg.norm(marks[lm] - truth[lm])) for lm in LANDMARKS},
        }
        if eyes.last_frame is not None and not isinstance(sink, NullSink):
            # Under perception/<side>: each arm has its own image, joints and GMM. Perception
            # comes before any physics, so both arms' are stamped at the trial's start.
            sink.set_time(iteration=0, sim_time=0.0)
            sink.log_perception(
                depth=eyes.last_frame.depth,
                labels=eyes.last_estimate.labels,  # the forest's classes, PART_NAMES indices
                n_labels=len(PART_NAMES),
                label_names=PART_NAMES,
                detected={lm: marks[lm] for lm in LANDMARKS},
                truth=truth,
                gmm_means=space.means,
                gmm_covariances=space.covariances,
                start=mean,
            )
        # The arm goes back down until its turn.
        set_arm_pose(m, d, h, side, np.zeros(len(ARM_JOINTS)))
    _reset(scene)
    return Perception(plans, summary, spaces, samples, views)


def _place(scene: DressingScene, profile: UserProfile, side: str, pose: dict[str, float]) -> None:
    other = "left" if side == "right" else "right"
    m, d, h = scene.model, scene.data, scene.handles.human
    set_arm_pose(m, d, h, side, arm_pose_to_qpos(profile.body, clip=True, **pose))
    set_arm_pose(m, d, h, other, np.zeros(len(ARM_JOINTS)))
    mujoco.mj_forward(m, d)


def _reset(scene: DressingScene) -> None:
    scene.reset()
