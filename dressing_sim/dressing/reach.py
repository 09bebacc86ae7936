"""Can the second arm's hand get within the jacket's reach? A kinematic scan, no physics.

With the first side of the jacket on, its gripper ends above the first shoulder (the shoulder
plus the grip offset), and the other gripper can be at most ``RigConfig.tether`` from it (the
shoulder points are 0.40 m apart along the cloth). The second arm's start, hand plus grip
offset, must lie inside that ball. :func:`second_arm_reach` searches a grid over the second
arm's whole joint range, and separately over the user's reach box (where vision picks the start
from), for the start nearest the first gripper.

The joint-range scan covers shoulder extension (``shoulder_flex`` from its lower limit to 0, the
arm going back) with abduction up to 90 deg, any rotation and elbow angle. Flexion and
abduction beyond that reach behind the back only through compositions of the three shoulder
angles that the model's independent limits allow and a shoulder does not: flexion 120 deg with
abduction 170 deg puts the arm back with the hand above the shoulder behind the back, 0.25-0.31
m from the first gripper for the built-in users.

A pose counts only if the hand could take the armhole from behind and the armhole could then
climb the arm: the hand centre at least ``clearance`` behind the back (the rig's back plane), on
the second arm's own half of the back, and the elbow behind the back and below the shoulder.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from dressing_sim._checks import real
from dressing_sim.errors import ConfigError
from dressing_sim.scene.robot import SIDES
from dressing_sim.users import UserProfile
from dressing_sim.users.truth import ArmKinematics

SCAN_JOINTS = ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow_flex")
"""The joints the scan varies; the wrist stays at 0."""


@dataclass(frozen=True)
class ReachResult:
    """The nearest second-arm start found, over one set of poses."""

    distance: float
    """From the start (hand + grip offset) to the first gripper's end (m); inf if none."""
    pose: dict[str, float]
    """The pose that gives it (rad), empty if no pose qualified."""
    hand: tuple[float, float, float]
    """World position of the hand in that pose (m)."""
    poses: int
    """How many grid poses qualified (the rules in the module docstring)."""


@dataclass(frozen=True)
class SecondArmReach:
    """The scan of one user; ``within`` says whether any start is inside the tether."""

    user: str
    side: str
    tether: float
    joint_range: ReachResult
    reach_box: ReachResult

    @property
    def within(self) -> bool:
        return self.joint_range.distance <= self.tether


def second_arm_reach(
    profile: UserProfile,
    *,
    tether: float,
    grip_offset: np.ndarray,
    step_deg: float = 10.0,
    clearance: float = 0.08,
) -> SecondArmReach:
    """Scan the second (left) arm's poses for the start nearest the first gripper's end.

    ``step_deg`` is the grid step (deg) over each of :data:`SCAN_JOINTS`; ``clearance`` (m) how
    far behind the back plane the hand centre must be.
    """
    real("step_deg", step_deg, 1.0, 30.0, "deg")
    real("clearance", clearance, 0.0, 0.3, "m")
    offset = np.asarray(grip_offset, dtype=float)
    if offset.shape != (3,) or not np.all(np.isfinite(offset)):
        raise ConfigError("grip_offset", f"must be 3 finite numbers (m); got {grip_offset!r}")
    first, second = SIDES
    kin = ArmKinematics(profile)
    body = profile.body
    end = kin.landmarks(first, {})["shoulder"] + offset
    back_x = body.back_x
    own_half = 1.0 if second == "left" else -1.0  # the person's left is +y

    def scan(ranges: dict[str, tuple[float, float]]) -> ReachResult:
        axes = []
        for joint in SCAN_JOINTS:
            lo, hi = ranges.get(joint, (0.0, 0.0))
            n = max(1, math.floor(math.degrees(hi - lo) / step_deg + 1e-9) + 1)
            axes.append(np.linspace(lo, hi, n))
        best: tuple[float, dict[str, float], tuple[float, float, float]] = (
            math.inf,
            {},
            (math.nan, math.nan, math.nan),
        )
        count = 0
        for values in itertools.product(*axes):
            pose = dict(zip(SCAN_JOINTS, (float(v) for v in values), strict=True))
            marks = kin.landmarks(second, pose)
            hand, elbow = marks["hand"], marks["elbow"]
            if hand[0] > back_x - clearance or elbow[0] > back_x:
                continue
            if elbow[2] >= marks["shoulder"][2]:
                continue
            if own_half * (hand[1] - body.y) < 0.0:
                continue
            count += 1
            d = float(np.linalg.norm(hand + offset - end))
            if d < best[0]:
                best = (d, pose, (float(hand[0]), float(hand[1]), float(hand[2])))
        return ReachResult(distance=best[0], pose=best[1], hand=best[2], poses=count)

    full = {j: body.joint_range(j) for j in SCAN_JOINTS}
    full["shoulder_flex"] = (full["shoulder_flex"][0], 0.0)
    full["shoulder_abd"] = (full["shoulder_abd"][0], min(full["shoulder_abd"][1], math.pi / 2))
    box = dict(profile.reach[second].ranges)
    return SecondArmReach(
        user=profile.name,
        side=second,
        tether=float(tether),
        joint_range=scan(full),
        reach_box=scan(box),
    )


__all__ = ["SCAN_JOINTS", "ReachResult", "SecondArmReach", "second_arm_reach"]
