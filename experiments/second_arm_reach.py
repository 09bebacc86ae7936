"""How near can each built-in user's left hand come to the dressed right side? (kinematics only)

    .venv/bin/python experiments/second_arm_reach.py [--step 10] [--users user1 user4]

Prints, per user, the nearest left start (hand + grip offset) to where the right gripper ends,
over the left arm's whole joint range and over the user's reach box, against rig.tether. The
scan and its rules are :func:`dressing_sim.dressing.reach.second_arm_reach`. About 15 s per
user at the default 10 deg step.
"""

from __future__ import annotations

import argparse
import math
import sys

from dressing_sim._checks import real
from dressing_sim.dressing.reach import SCAN_JOINTS, ReachResult, second_arm_reach
from dressing_sim.dressing.rig import RigConfig
from dressing_sim.dressing.trial import grip_offset
from dressing_sim.errors import ConfigError
from dressing_sim.scene.compose import build_scene
from dressing_sim.users import USER_NAMES, builtin_user


def _pose(result: ReachResult) -> str:
    if not result.pose:
        return "none qualifies"
    return ", ".join(f"{j} {math.degrees(result.pose[j]):.0f}" for j in SCAN_JOINTS)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", type=float, default=10.0, help="grid step (deg)")
    parser.add_argument("--users", nargs="+", default=list(USER_NAMES), choices=USER_NAMES)
    args = parser.parse_args()
    try:
        real("--step", args.step, 1.0, 30.0, "deg")  # second_arm_reach's range, checked first
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    tether = RigConfig().tether
    offset = grip_offset(build_scene())  # the jacket's geometry does not depend on the body
    print(f"rig.tether = {tether:.2f} m; grip offset = {offset.round(3).tolist()} m\n")
    print(
        "| user | nearest start, any pose (m) | that pose (deg) "
        "| nearest start, reach box (m) | any pose within tether |"
    )
    print("|---|---|---|---|---|")
    for name in args.users:
        r = second_arm_reach(
            builtin_user(name), tether=tether, grip_offset=offset, step_deg=args.step
        )
        print(
            f"| {name} | {r.joint_range.distance:.2f} | {_pose(r.joint_range)} "
            f"| {r.reach_box.distance:.2f} | {'yes' if r.within else 'no'} |"
        )


if __name__ == "__main__":
    main()
