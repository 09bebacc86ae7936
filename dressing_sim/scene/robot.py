"""The Baxter model: where it is, its names, and a holding pose found by mink IK."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import mink
import mujoco
import numpy as np

from dressing_sim.errors import ConfigError, ModelError

ASSETS = Path(__file__).resolve().parents[2] / "assets"
BAXTER_XML = ASSETS / "baxter" / "baxter.xml"

SIDES = ("right", "left")
ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")

# Gripper held pointing down with the fingers closing along world x, so they pinch a
# sheet hanging in the y-z plane: columns are the gripper's x, y, z axes in the world.
GRIP_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def arm_joint_names(side: str, prefix: str = "") -> list[str]:
    return [f"{prefix}{side}_{j}" for j in ARM_JOINTS]


def load_baxter_spec() -> mujoco.MjSpec:
    if not BAXTER_XML.exists():
        raise ModelError(f"the Baxter model is missing: {BAXTER_XML.name} not found in assets/")
    return mujoco.MjSpec.from_file(str(BAXTER_XML))


@dataclass(frozen=True)
class PoseSolution:
    qpos: np.ndarray
    """Joint angles of the robot-only model (rad)."""
    position_error: float
    """Largest endpoint distance from its target (m)."""
    orientation_error: float
    """Largest endpoint orientation error (rad)."""


def solve_arm_pose(
    targets: Mapping[str, np.ndarray],
    *,
    rotation: np.ndarray = GRIP_DOWN,
    iterations: int = 400,
    dt: float = 0.01,
    tolerance: float = 1e-4,
    model: mujoco.MjModel | None = None,
) -> PoseSolution:
    """Joint angles putting each side's ``endpoint`` site at ``targets[side]`` (world, m).

    Differential IK with mink on the robot alone: one frame task per endpoint with the
    orientation fixed, a light posture task towards the ``home`` keyframe (the SDK neutral
    pose), joint-range and velocity limits, integrated until both endpoints are within
    ``tolerance`` (orientation within 10x it, rad) or ``iterations`` run out; the solution
    carries both errors for the caller to check. ``model`` is the compiled robot-only model
    (compiled here when not given).
    """
    for side in targets:
        if side not in SIDES:
            raise ConfigError("targets", f"unknown side {side!r}; valid sides are: right, left")
        if not np.all(np.isfinite(targets[side])) or np.shape(targets[side]) != (3,):
            raise ConfigError("targets", f"{side} target must be 3 finite coordinates (m)")
    model = model or load_baxter_spec().compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    configuration = mink.Configuration(model, data.qpos.copy())
    tasks: list[mink.Task] = []
    frame_tasks = {}
    for side, target in targets.items():
        task = mink.FrameTask(
            f"{side}_endpoint", "site", position_cost=1.0, orientation_cost=0.5, lm_damping=1e-3
        )
        task.set_target(
            mink.SE3.from_rotation_and_translation(
                mink.SO3.from_matrix(rotation), np.asarray(target, dtype=float)
            )
        )
        frame_tasks[side] = task
        tasks.append(task)
    posture = mink.PostureTask(model, cost=1e-3)
    posture.set_target(data.qpos.copy())
    tasks.append(posture)
    velocities = {f"{s}_{j}": (2.0 if j[0] in "se" else 4.0) for s in SIDES for j in ARM_JOINTS}
    limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, velocities)]
    pos_err = rot_err = np.inf
    for _ in range(iterations):
        velocity = mink.solve_ik(configuration, tasks, dt, "daqp", limits=limits)
        configuration.integrate_inplace(velocity, dt)
        errors = [t.compute_error(configuration) for t in frame_tasks.values()]
        pos_err = max(float(np.linalg.norm(e[:3])) for e in errors)
        rot_err = max(float(np.linalg.norm(e[3:])) for e in errors)
        if pos_err < tolerance and rot_err < 10 * tolerance:
            break
    return PoseSolution(configuration.q.copy(), pos_err, rot_err)
