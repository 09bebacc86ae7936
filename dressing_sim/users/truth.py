"""Ground-truth optimal dressing path of a user, for evaluation only.

During dressing the person's arm pose is ``profile.arm_pose(side, start, s)``, where ``s`` is the
progress of the jacket's armhole along the arm: 0 at the hand, 1 at the shoulder. The dressing
code measures ``s`` with :func:`progress_along_arm` (the arc-length fraction of the closest
point of the arm polyline hand -> wrist -> elbow -> shoulder) and never lets it decrease, so
the arm follows the preferred trajectory as the jacket goes up it.

The ground truth uses the same ``s``: at progress ``s`` the armhole centre should be at the
point at fraction ``s`` along the arm *in the pose the arm has at s*; the gripper holding the
jacket's shoulder is ``grip_offset`` away from the armhole centre. The path therefore runs from
the hand at the start pose to the (fixed) shoulder.

This module is for scoring results only: the optimiser never sees it (it sees forces and the
vision estimate, as in the paper).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressing_sim._checks import integer
from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.scene.human import (
    ARM_JOINTS,
    LANDMARKS,
    SIDES,
    arm_pose_to_qpos,
    human_scene_spec,
)
from dressing_sim.users.profile import UserProfile

FloatArray = NDArray[np.float64]

#: Landmark sites of the arm polyline, from the hand to the shoulder.
ARM_CHAIN: tuple[str, ...] = ("hand", "wrist", "elbow", "shoulder")


class ArmKinematics:
    """Forward kinematics of a profile's arms on a person-only model (no physics stepping).

    The model is :func:`dressing_sim.scene.human.human_scene_spec` of ``profile.body``, the
    same person (same kinematic tree and placement) as in the dressing scene.
    """

    def __init__(self, profile: UserProfile) -> None:
        if not isinstance(profile, UserProfile):
            raise ConfigError("profile", f"must be a UserProfile; got {type(profile).__name__}")
        self.profile = profile
        spec, self.handles = human_scene_spec(profile.body)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._qpos = {s: self.handles.qpos_adr(self.model, s) for s in SIDES}
        self._sites = {
            s: {lm: self.handles.site_id(self.model, s, lm) for lm in LANDMARKS} for s in SIDES
        }

    def landmarks(self, side: str, pose: Mapping[str, float]) -> dict[str, FloatArray]:
        """World xyz (m) of the 5 landmark sites of one arm in ``pose`` (rad; missing = 0).

        Angles outside the body's joint range raise ConfigError naming the joint.
        """
        if side not in SIDES:
            raise InvalidName("side", side, SIDES)
        for joint in pose:
            if joint not in ARM_JOINTS:
                raise InvalidName("pose", str(joint), ARM_JOINTS)
        angles: dict[str, Any] = {j: float(v) for j, v in pose.items()}
        q = arm_pose_to_qpos(self.profile.body, **angles)
        self.data.qpos[self._qpos[side]] = q
        mujoco.mj_kinematics(self.model, self.data)  # positions only; no dynamics needed
        return {lm: self.data.site_xpos[i].copy() for lm, i in self._sites[side].items()}

    def chain(self, side: str, pose: Mapping[str, float]) -> FloatArray:
        """(4, 3) world points (m) hand, wrist, elbow, shoulder of one arm in ``pose``."""
        marks = self.landmarks(side, pose)
        return np.stack([marks[lm] for lm in ARM_CHAIN])


def _polyline(chain: FloatArray | np.ndarray) -> tuple[FloatArray, FloatArray]:
    """Validated points (n, d) and cumulative arc length (n,) of a polyline."""
    points = np.asarray(chain, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] < 2 or not np.all(np.isfinite(points)):
        raise ConfigError(
            "chain", f"must be an (n >= 2, d) array of finite points; got shape {points.shape}"
        )
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return points, np.concatenate([[0.0], np.cumsum(lengths)])


def progress_along_arm(chain: FloatArray | np.ndarray, point: FloatArray | np.ndarray) -> float:
    """Arc-length fraction in [0, 1] of the polyline point closest to ``point``.

    ``chain`` runs from the hand (0) to the shoulder (1). Of equally close points the one
    nearest the hand wins. A chain of zero length gives 0.
    """
    points, cum = _polyline(chain)
    p = np.asarray(point, dtype=np.float64)
    if p.shape != points.shape[1:] or not np.all(np.isfinite(p)):
        raise ConfigError("point", f"must be {points.shape[1]} finite coordinates; got {point!r}")
    total = cum[-1]
    if total <= 0.0:
        return 0.0
    a, seg = points[:-1], np.diff(points, axis=0)
    seg_len2 = np.einsum("ij,ij->i", seg, seg)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(seg_len2 > 0.0, np.einsum("ij,ij->i", p - a, seg) / seg_len2, 0.0)
    t = np.clip(t, 0.0, 1.0)
    dist = np.linalg.norm(a + t[:, None] * seg - p, axis=1)
    i = int(np.argmin(dist))
    return float(np.clip((cum[i] + t[i] * (cum[i + 1] - cum[i])) / total, 0.0, 1.0))


def point_at_progress(chain: FloatArray | np.ndarray, s: float) -> FloatArray:
    """The polyline point at arc-length fraction ``s`` (clipped to [0, 1]) from the hand."""
    points, cum = _polyline(chain)
    if not (isinstance(s, int | float | np.floating) and np.isfinite(s)):
        raise ConfigError("s", f"must be a finite number in [0, 1]; got {s!r}")
    target = float(np.clip(s, 0.0, 1.0)) * cum[-1]
    return np.array(
        [np.interp(target, cum, points[:, k]) for k in range(points.shape[1])], dtype=np.float64
    )


def ground_truth_path(
    profile: UserProfile,
    side: str,
    start: Mapping[str, float],
    *,
    grip_offset: FloatArray | np.ndarray,
    n_points: int = 41,
    kinematics: ArmKinematics | None = None,
) -> FloatArray:
    """(n_points, 3) world positions (m) the gripper must pass through, s = 0 ... 1.

    For each ``s`` in ``linspace(0, 1, n_points)``: the arm takes ``profile.arm_pose(side,
    start, s)`` and the armhole centre sits at fraction ``s`` along that arm's chain; the
    gripper is ``grip_offset`` (m, world) from the armhole centre. Pass ``kinematics`` to
    reuse a compiled model across calls.
    """
    if side not in SIDES:
        raise InvalidName("side", side, SIDES)
    offset = np.asarray(grip_offset, dtype=np.float64)
    if offset.shape != (3,) or not np.all(np.isfinite(offset)):
        raise ConfigError("grip_offset", f"must be 3 finite numbers (m); got {grip_offset!r}")
    integer("n_points", n_points, 2)
    if kinematics is None:
        kinematics = ArmKinematics(profile)
    elif kinematics.profile != profile:
        raise ConfigError("kinematics", "was built for another profile")
    path = np.empty((int(n_points), 3))
    for k, s in enumerate(np.linspace(0.0, 1.0, int(n_points))):
        pose = profile.arm_pose(side, start, float(s))
        path[k] = point_at_progress(kinematics.chain(side, pose), float(s)) + offset
    return path
