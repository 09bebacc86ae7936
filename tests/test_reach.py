"""The second-arm reach scan (kinematics only): docs/physics.md's 'The second arm' figures.

Regenerate that table with ``python experiments/second_arm_reach.py --step 5``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dressing_sim.dressing.reach import SecondArmReach, second_arm_reach
from dressing_sim.dressing.rig import RigConfig
from dressing_sim.dressing.trial import grip_offset
from dressing_sim.errors import ConfigError
from dressing_sim.scene.compose import build_scene
from dressing_sim.users import USER_NAMES, builtin_user
from dressing_sim.users.truth import ArmKinematics

OFFSET = grip_offset(build_scene())
TETHER = RigConfig().tether


@pytest.fixture(scope="module")
def user1() -> SecondArmReach:
    return second_arm_reach(builtin_user("user1"), tether=TETHER, grip_offset=OFFSET, step_deg=15)


def test_nearest_start_is_recomputable_and_obeys_the_rules(user1: SecondArmReach) -> None:
    profile = builtin_user("user1")
    kin = ArmKinematics(profile)
    body = profile.body
    end = kin.landmarks("right", {})["shoulder"] + OFFSET
    for result in (user1.joint_range, user1.reach_box):
        assert result.poses > 0 and result.pose
        marks = kin.landmarks("left", result.pose)
        assert np.allclose(marks["hand"], result.hand)
        assert np.linalg.norm(marks["hand"] + OFFSET - end) == pytest.approx(result.distance)
        assert marks["hand"][0] <= body.x - 0.5 * body.torso_depth - 0.08  # behind the back
        assert marks["hand"][1] >= body.y  # on the left half
        assert marks["elbow"][2] < marks["shoulder"][2]  # the armhole climbs to the shoulder


def test_a_wider_tether_or_no_clearance_can_only_bring_the_start_nearer(
    user1: SecondArmReach,
) -> None:
    loose = second_arm_reach(
        builtin_user("user1"), tether=0.6, grip_offset=OFFSET, step_deg=15, clearance=0.0
    )
    assert loose.joint_range.poses >= user1.joint_range.poses
    assert loose.joint_range.distance <= user1.joint_range.distance
    assert loose.within


@pytest.mark.parametrize("user", USER_NAMES)
def test_built_in_reach_boxes_are_out_of_jacket_reach(user: str) -> None:
    # What Table II records as 'unreachable' for every left arm, from kinematics alone.
    r = second_arm_reach(builtin_user(user), tether=TETHER, grip_offset=OFFSET, step_deg=15)
    assert r.reach_box.distance > TETHER + 0.2


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"step_deg": 0.0}, "step_deg"),
        ({"clearance": -0.1}, "clearance"),
        ({"grip_offset": [0.0, np.nan, 0.1]}, "grip_offset"),
    ],
)
def test_bad_arguments_name_the_field(kwargs: dict[str, object], field: str) -> None:
    args: dict[str, object] = {"tether": TETHER, "grip_offset": OFFSET, **kwargs}
    with pytest.raises(ConfigError, match=field):
        second_arm_reach(builtin_user("user1"), **args)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def hammerlock() -> dict[str, Any]:
    from dressing_sim.dressing.trial import TrialConfig, run_trial
    from dressing_sim.users import load_profile

    root = Path(__file__).resolve().parents[1]
    profile = load_profile(root / "experiments" / "profiles" / "user1-hammerlock.toml")
    config = TrialConfig(jacket="coarse", perception="truth", t_max=2)
    return run_trial(profile, config)


def test_hammerlock_start_is_within_the_jacket_reach(hammerlock: dict[str, Any]) -> None:
    left = hammerlock["arms"][1]
    assert left["side"] == "left" and left["termination"] != "unreachable"
    assert hammerlock["perception"]["left"]["blocked"] is None


@pytest.mark.xfail(
    strict=True,
    reason="the hammerlock forearm lies in the jacket's plane: the left armhole does not thread "
    "(docs/physics.md, 'The second arm'); this flags the day it does",
)
def test_hammerlock_left_armhole_goes_on(hammerlock: dict[str, Any]) -> None:
    assert hammerlock["arms"][1]["jacket_on"]["on"]
