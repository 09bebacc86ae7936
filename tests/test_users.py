"""Property tests of user profiles and the ground-truth path (dressing_sim.users)."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.scene.compose import build_scene, shoulder_positions
from dressing_sim.scene.human import ARM_JOINTS, SIDES, arm_pose_to_qpos, set_arm_pose

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from dressing_sim.users import (
    USER_NAMES,
    ArmKinematics,
    ArmTrajectory,
    ReachRange,
    UserProfile,
    builtin_user,
    default_start_pose,
    format_profile,
    ground_truth_path,
    load_profile,
    point_at_progress,
    progress_along_arm,
    random_user,
    save_profile,
)

BUILTINS = [builtin_user(n) for n in USER_NAMES]
RANDOM_SEEDS = range(50)
GRIP = np.array([-0.03, 0.02, -0.08])


def write(tmp_path: Path, d: dict[str, Any]) -> Path:
    """A TOML file of the dict ``d`` (via a profile-independent tiny writer for tests)."""
    lines: list[str] = []

    def value(v: Any) -> str:
        if isinstance(v, str):
            return '"' + v + '"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    def table(prefix: str, t: dict[str, Any]) -> None:
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict)}
        if prefix:
            lines.append(f"[{prefix}]")
        lines.extend(f"{k} = {value(v)}" for k, v in scalars.items())
        for k, v in t.items():
            if isinstance(v, dict):
                table(f"{prefix}.{k}" if prefix else k, v)

    table("", d)
    path = tmp_path / "u.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


# --- round trips ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "profile", BUILTINS + [random_user(s) for s in (0, 7, 123)], ids=lambda p: p.name
)
def test_save_load_round_trip(tmp_path: Path, profile: UserProfile) -> None:
    path = tmp_path / f"{profile.name}.toml"
    save_profile(profile, path)
    assert load_profile(path) == profile
    assert not [p for p in tmp_path.iterdir() if p.name != path.name]  # no temp file left
    text = format_profile(profile)
    assert UserProfile.from_dict(tomllib.loads(text)) == profile
    assert path.read_text(encoding="utf-8") == text


def test_descriptions_round_trip_or_are_refused(tmp_path: Path) -> None:
    # JSON leaves DEL raw, which TOML forbids; a lone surrogate cannot be written at all.
    path = tmp_path / "u.toml"
    for text in ("a\x7fb", "tab\there", 'q"uote\\ \u00e9 \x01 \U0001f600'):
        profile = dataclasses.replace(builtin_user("user1"), description=text)
        save_profile(profile, path)
        assert load_profile(path) == profile
    with pytest.raises(ConfigError) as err:
        dataclasses.replace(builtin_user("user1"), description="\ud800")
    assert err.value.field == "user.description"


def test_dict_round_trip_keeps_overrides() -> None:
    p = builtin_user("user5")
    d = p.to_dict()
    assert d["body"]["shoulder_flex_range"] == [-35.0, 150.0]  # degrees in the file
    assert "upper_arm_length" not in d["body"]  # derived from stature: not written
    assert UserProfile.from_dict(d) == p
    assert math.isclose(p.body.shoulder_flex_range[0], math.radians(-35.0))
    # A seat other than 0.45 m moves the shoulders by the rule, so they are not written;
    # user6's are pinned (the height its results were measured with), so they are.
    random = next(random_user(s) for s in range(20) if random_user(s).body.seat_height != 0.45)
    assert "shoulder_height" not in random.to_dict()["body"]
    assert UserProfile.from_dict(random.to_dict()) == random
    assert builtin_user("user6").to_dict()["body"]["shoulder_height"] == 0.94455


# --- built-in users ------------------------------------------------------------------------


def test_builtins_are_distinct() -> None:
    bodies = {(p.body.stature, p.mass) for p in BUILTINS}
    stiffness = {p.body.shoulder_stiffness for p in BUILTINS}
    trajectories = {repr(p.to_dict()["trajectory"]) for p in BUILTINS}
    reaches = {repr(p.to_dict()["reach"]) for p in BUILTINS}
    assert len(bodies) == len(trajectories) == len(reaches) == 6
    assert len(stiffness) >= 5
    statures = [p.body.stature for p in BUILTINS]
    assert max(statures) - min(statures) > 0.3  # 5th-percentile woman to 95th man
    assert min(stiffness) <= 15.0 and max(stiffness) >= 60.0
    assert all(0.75 <= p.body.x <= 0.85 and p.body.yaw == 0.0 for p in BUILTINS)
    assert [p.name for p in BUILTINS] == list(USER_NAMES)


# experiments/profiles/: a built-in user with one trait changed each (docs/physics.md, "Update rules
# from a perception error the force can see" for user5's, "Which starts catch" for the
# trajectory swaps). A comparison means something only if each file changes what it says and
# nothing else.
VARIANTS = {
    "user5-abd": ("user5", {("reach", "right")}),
    "user5-traj4": ("user5", {("trajectory", "right")}),
    "user5-soft": (
        "user5",
        {("body", k) for k in ("shoulder_stiffness", "elbow_stiffness", "wrist_stiffness")},
    ),
    "user5-ext": ("user5", {("reach", "right"), ("body", "shoulder_flex_range")}),
    "user5-small": ("user5", {("body", "stature"), ("body", "mass")}),
    "user4-still": ("user4", {("trajectory", "right")}),
    "user2-traj4": ("user2", {("trajectory", "right")}),
}
# Whose right arm trajectory a trajectory swap takes.
TRAJECTORY_FROM = {"user5-traj4": "user4", "user4-still": "user2", "user2-traj4": "user4"}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_variants_change_one_trait(name: str) -> None:
    root = Path(__file__).resolve().parents[1]
    variant = load_profile(root / "experiments" / "profiles" / f"{name}.toml").to_dict()
    user, traits = VARIANTS[name]
    base = builtin_user(user).to_dict()
    changed = {
        (section, key)
        for section in ("body", "reach", "trajectory")
        for key in set(base[section]) | set(variant[section])
        if base[section].get(key) != variant[section].get(key)
    }
    assert changed == traits
    assert variant["user"]["name"] == name
    if name in TRAJECTORY_FROM:
        donor = builtin_user(TRAJECTORY_FROM[name]).to_dict()
        assert variant["trajectory"]["right"] == donor["trajectory"]["right"]


def test_builtin_trajectory_characters() -> None:
    still = builtin_user("user2").trajectory["right"]
    assert all(v == 0.0 for s in np.linspace(0, 1, 11) for v in still.at(s).values())
    bend = builtin_user("user3").trajectory["right"].at(1.0)["elbow_flex"]
    assert bend >= math.radians(70.0)  # bends the elbow a lot
    early = builtin_user("user4").trajectory["right"]
    assert early.at(0.25)["shoulder_flex"] >= 0.8 * early.at(1.0)["shoulder_flex"]
    limited = builtin_user("user5")
    assert limited.body.shoulder_flex_range[0] > builtin_user("user1").body.shoulder_flex_range[0]
    asym = builtin_user("user6").trajectory
    assert asym["right"] != asym["left"]


def test_builtin_start_pose_is_a_dressing_posture() -> None:
    for p in BUILTINS:
        kin = ArmKinematics(p)
        for side in SIDES:
            pose = default_start_pose(p, side)
            assert math.radians(-60) <= pose["shoulder_flex"] < 0.0  # extended backward
            assert pose["shoulder_abd"] > 0.0
            marks = kin.landmarks(side, pose)
            assert marks["hand"][0] < p.body.x - 0.05  # hand behind the back, towards the robot
            assert marks["hand"][2] < marks["shoulder"][2]


def test_builtin_user_unknown_name() -> None:
    with pytest.raises(InvalidName, match=r"user.*user1"):
        builtin_user("user7")


def test_all_builtins_build_into_the_scene_and_fk_matches() -> None:
    for p in BUILTINS:
        scene = build_scene(p.body)  # raises ModelError if the robot cannot hold the jacket
        kin = ArmKinematics(p)
        side = "left" if p.name == "user6" else "right"
        pose = p.arm_pose(side, default_start_pose(p, side), 0.6)
        q = arm_pose_to_qpos(p.body, **dict[str, Any](pose))
        h = scene.handles.human
        set_arm_pose(scene.model, scene.data, h, side, q)
        mujoco.mj_forward(scene.model, scene.data)
        for lm, xyz in kin.landmarks(side, pose).items():
            np.testing.assert_allclose(
                scene.data.site_xpos[h.site_id(scene.model, side, lm)], xyz, atol=1e-6
            )


# --- random users --------------------------------------------------------------------------


def test_random_users_deterministic_valid_and_different() -> None:
    seen = set()
    for seed in RANDOM_SEEDS:
        p = random_user(seed)
        assert p == random_user(seed)
        assert p.name == f"random{seed}"
        assert 1.45 <= p.body.stature <= 1.90
        assert 15.0 <= p.body.shoulder_stiffness <= 60.0
        assert 0.75 <= p.body.x <= 0.85
        for side in SIDES:
            assert p.reach[side].contains(default_start_pose(p, side))
        seen.add(format_profile(p).split("\n", 2)[2])  # text without the name line
    assert len(seen) == len(RANDOM_SEEDS)
    assert random_user(1).body != random_user(2).body


def test_random_users_build_into_the_scene() -> None:
    # Each random body composes with the robot and the jacket as the profile says: its
    # shoulders where the ground truth puts them, the grippers on the jacket's shoulder
    # points, and no robot-person contact in the holding pose.
    for seed in (0, 1, 2):
        scene = build_scene(random_user(seed).body)
        scene.reset()
        m, d, h = scene.model, scene.data, scene.handles
        expected = shoulder_positions(scene.body)
        for side in SIDES:
            site = h.human.site_id(m, side, "shoulder")
            np.testing.assert_allclose(d.site_xpos[site], expected[side], atol=1e-9)
        for side, target in zip(SIDES, h.jacket.shoulder_positions, strict=True):
            np.testing.assert_allclose(
                d.site_xpos[m.site(h.endpoint_site[side]).id], target, atol=1e-3
            )
        owners = {
            (m.body(m.geom_bodyid[c.geom1]).name[:6], m.body(m.geom_bodyid[c.geom2]).name[:6])
            for c in d.contact[: d.ncon]
        }
        assert not owners & {("robot/", "human/"), ("human/", "robot/")}, seed


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3", 2**63, 10**58])
def test_random_user_bad_seed(seed: Any) -> None:
    with pytest.raises(ConfigError, match="seed"):
        random_user(seed)


# --- bad input -----------------------------------------------------------------------------


def base_dict() -> dict[str, Any]:
    return builtin_user("user1").to_dict()


def mutate(path: str, value: Any = None, *, delete: bool = False) -> dict[str, Any]:
    d = base_dict()
    *parents, key = path.split(".")
    t = d
    for k in parents:
        t = t[k]
    if delete:
        del t[key]
    else:
        t[key] = value
    return d


BAD = [
    ("unknown top key", mutate("colour", "red"), "colour"),
    ("unknown body key", mutate("body.height", 1.7), "body.height"),
    ("unknown reach joint", mutate("reach.right.knee", [0.0, 1.0]), "reach.right.knee"),
    ("unknown side", mutate("trajectory.middle", {"progress": [0.0, 1.0]}), "trajectory.middle"),
    ("missing name", mutate("user.name", delete=True), "user.name"),
    ("missing stature", mutate("body.stature", delete=True), "body.stature"),
    ("missing mass", mutate("body.mass", delete=True), "body.mass"),
    ("missing reach side", mutate("reach.left", delete=True), "reach.left"),
    (
        "missing progress",
        mutate("trajectory.right.progress", delete=True),
        "trajectory.right.progress",
    ),
    ("missing body", mutate("body", delete=True), "body"),
    ("stature out of range", mutate("body.stature", 2.5), "body.stature"),
    ("mass out of range", mutate("body.mass", 300.0), "body.mass"),
    ("stiffness out of range", mutate("body.shoulder_stiffness", -1.0), "body.shoulder_stiffness"),
    ("stiffness not a number", mutate("body.elbow_stiffness", "stiff"), "body.elbow_stiffness"),
    ("bad joint range", mutate("body.elbow_flex_range", [10.0, 150.0]), "body.elbow_flex_range"),
    (
        "non-increasing progress",
        mutate("trajectory.right.progress", [0.0, 0.6, 0.6]),
        "trajectory.right.progress",
    ),
    (
        "progress not ending at 1",
        mutate("trajectory.left.progress", [0.0, 0.5, 0.9]),
        "trajectory.left.progress",
    ),
    (
        "offset count",
        mutate("trajectory.right.elbow_flex", [0.0, 10.0]),
        "trajectory.right.elbow_flex",
    ),
    (
        "non-zero start offset",
        mutate("trajectory.right.elbow_flex", [5.0, 10.0, 20.0]),
        "trajectory.right.elbow_flex",
    ),
    (
        "huge offset",
        mutate("trajectory.left.shoulder_flex", [0.0, 10.0, 200.0]),
        "trajectory.left.shoulder_flex",
    ),
    (
        "reach outside joint range",
        mutate("reach.right.shoulder_flex", [-80.0, -30.0]),
        "reach.right.shoulder_flex",
    ),
    ("reach lo > hi", mutate("reach.left.elbow_flex", [30.0, 5.0]), "reach.left.elbow_flex"),
    ("bad name", mutate("user.name", "no spaces allowed"), "user.name"),
    ("torso wider than shoulders", mutate("body.torso_width", 0.5), "body.torso_width"),
]


@pytest.mark.parametrize(("case", "d", "field"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_names_the_field(
    tmp_path: Path, case: str, d: dict[str, Any], field: str
) -> None:
    with pytest.raises(ConfigError) as err:
        UserProfile.from_dict(d)
    assert err.value.field == field, case
    assert field in str(err.value)
    with pytest.raises(ConfigError) as err_file:
        load_profile(write(tmp_path, d))
    assert err_file.value.field == field
    assert "u.toml" in str(err_file.value)  # the file is named


def test_unknown_key_lists_valid_keys() -> None:
    with pytest.raises(InvalidName) as err:
        UserProfile.from_dict(mutate("body.height", 1.7))
    assert "stature" in err.value.valid and "shoulder_stiffness" in err.value.valid
    with pytest.raises(InvalidName) as err:
        UserProfile.from_dict(mutate("reach.right.knee", [0.0, 1.0]))
    assert set(err.value.valid) == set(ARM_JOINTS)


def test_out_of_range_message_gives_the_range() -> None:
    with pytest.raises(ConfigError, match=r"\[1.4, 2.1\] m"):
        UserProfile.from_dict(mutate("body.stature", 2.5))
    with pytest.raises(ConfigError, match=r"-60 deg"):
        UserProfile.from_dict(mutate("reach.right.shoulder_flex", [-80.0, -30.0]))


def test_bad_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as err:
        load_profile(tmp_path / "missing.toml")
    assert err.value.field == "user_file"
    bad = tmp_path / "bad.toml"
    bad.write_text("[user\nname = 1\n")
    with pytest.raises(ConfigError) as err:
        load_profile(bad)
    assert err.value.field == "user_file" and "TOML" in str(err.value)
    # Which option named the file is the caller's to say (the CLI: --out).
    with pytest.raises(FileNotFoundError):
        save_profile(builtin_user("user1"), tmp_path / "no" / "such" / "dir" / "u.toml")
    assert not list(tmp_path.rglob("*.tmp"))


def test_python_construction_is_validated() -> None:
    good = builtin_user("user1")
    with pytest.raises(ConfigError, match="progress"):
        ArmTrajectory(progress=(0.0, 0.7, 0.3, 1.0), offsets={})
    with pytest.raises(ConfigError, match="elbow_flex"):
        ArmTrajectory(progress=(0.0, 1.0), offsets={"elbow_flex": (0.1, 0.2)})
    with pytest.raises(InvalidName, match="knee"):
        ReachRange(ranges={"knee": (0.0, 1.0)})
    with pytest.raises(ConfigError, match=r"reach\.left"):
        dataclasses.replace(good, reach={"right": good.reach["right"]})
    narrow = dataclasses.replace(
        good.body, shoulder_abd_range=(math.radians(-30.0), math.radians(20.0))
    )
    with pytest.raises(ConfigError, match=r"reach\.right\.shoulder_abd"):
        dataclasses.replace(good, body=narrow)
    with pytest.raises(InvalidName, match="start"):
        good.arm_pose("right", {"knee": 0.1}, 0.5)


# --- trajectories and poses ----------------------------------------------------------------


def test_trajectory_is_piecewise_linear_and_clipped() -> None:
    t = ArmTrajectory(progress=(0.0, 0.5, 1.0), offsets={"elbow_flex": (0.0, 0.4, 0.6)})
    assert t.at(0.25)["elbow_flex"] == pytest.approx(0.2)
    assert t.at(0.75)["elbow_flex"] == pytest.approx(0.5)
    assert t.at(-1.0)["elbow_flex"] == 0.0 and t.at(2.0)["elbow_flex"] == pytest.approx(0.6)
    assert t.at(0.3)["shoulder_rot"] == 0.0
    assert set(t.at(0.3)) == set(ARM_JOINTS)


@pytest.mark.parametrize(
    "profile", BUILTINS + [random_user(s) for s in range(10)], ids=lambda p: p.name
)
def test_arm_pose_within_joint_ranges(profile: UserProfile) -> None:
    body = profile.body
    extreme = {j: body.joint_range(j)[1] for j in ARM_JOINTS}  # pushes offsets past the limits
    for side in SIDES:
        for start in (default_start_pose(profile, side), extreme, {}):
            for s in np.linspace(0.0, 1.0, 21):
                pose = profile.arm_pose(side, start, float(s))
                for j in ARM_JOINTS:
                    lo, hi = body.joint_range(j)
                    assert lo <= pose[j] <= hi
        start = default_start_pose(profile, side)
        assert profile.arm_pose(side, start, 0.0) == pytest.approx(start)


# --- polyline progress ---------------------------------------------------------------------


STRAIGHT = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [4.0, 0.0, 0.0]])
L_SHAPE = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [3.0, 0.0, 1.0]])  # lengths 3 + 1


def test_progress_on_straight_chain() -> None:
    assert progress_along_arm(STRAIGHT, np.array([1.0, 0.5, 0.0])) == pytest.approx(0.25)
    assert progress_along_arm(STRAIGHT, np.array([3.0, 0.0, -2.0])) == pytest.approx(0.75)
    assert progress_along_arm(STRAIGHT, np.array([-5.0, 1.0, 0.0])) == 0.0
    assert progress_along_arm(STRAIGHT, np.array([9.0, 0.0, 0.0])) == 1.0
    np.testing.assert_allclose(point_at_progress(STRAIGHT, 0.625), [2.5, 0.0, 0.0])


def test_progress_on_l_shaped_chain() -> None:
    assert progress_along_arm(L_SHAPE, np.array([1.5, 0.0, -0.3])) == pytest.approx(1.5 / 4)
    assert progress_along_arm(L_SHAPE, np.array([3.4, 0.0, 0.5])) == pytest.approx(3.5 / 4)
    # Outside the corner: the corner itself is closest (3 of 4).
    assert progress_along_arm(L_SHAPE, np.array([4.0, 0.0, -1.0])) == pytest.approx(0.75)
    np.testing.assert_allclose(point_at_progress(L_SHAPE, 0.5), [2.0, 0.0, 0.0])
    np.testing.assert_allclose(point_at_progress(L_SHAPE, 0.9), [3.0, 0.0, 0.6])
    np.testing.assert_allclose(point_at_progress(L_SHAPE, 1.5), [3.0, 0.0, 1.0])


def test_progress_and_point_are_inverse() -> None:
    rng = np.random.default_rng(0)
    kin = ArmKinematics(builtin_user("user3"))
    arm = kin.chain("right", {"shoulder_flex": -0.7, "shoulder_abd": 0.3, "elbow_flex": 1.2})
    for chain in (STRAIGHT, L_SHAPE, arm, rng.normal(size=(5, 3))):
        for s in np.linspace(0.0, 1.0, 17):
            p = point_at_progress(chain, float(s))
            s2 = progress_along_arm(chain, p)
            assert s2 == pytest.approx(s, abs=1e-9)  # none of these chains crosses itself


def test_progress_bad_input() -> None:
    with pytest.raises(ConfigError, match="chain"):
        progress_along_arm(np.zeros((1, 3)), np.zeros(3))
    with pytest.raises(ConfigError, match="point"):
        progress_along_arm(STRAIGHT, np.zeros(2))
    with pytest.raises(ConfigError, match="s"):
        point_at_progress(STRAIGHT, math.nan)


# --- ground truth --------------------------------------------------------------------------


@pytest.mark.parametrize("name", USER_NAMES)
def test_ground_truth_endpoints(name: str) -> None:
    p = builtin_user(name)
    kin = ArmKinematics(p)
    for side in SIDES:
        start = default_start_pose(p, side)
        path = ground_truth_path(p, side, start, grip_offset=GRIP, kinematics=kin)
        assert path.shape == (41, 3)
        start_marks = kin.landmarks(side, p.arm_pose(side, start, 0.0))
        np.testing.assert_allclose(path[0], start_marks["hand"] + GRIP, atol=1e-12)
        # The shoulder joint centre does not move with the arm.
        np.testing.assert_allclose(path[-1], start_marks["shoulder"] + GRIP, atol=1e-12)
        end_marks = kin.landmarks(side, p.arm_pose(side, start, 1.0))
        np.testing.assert_allclose(end_marks["shoulder"], start_marks["shoulder"], atol=1e-12)
        steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
        assert steps.max() < 0.1  # continuous: no jumps between neighbouring samples


def test_ground_truth_follows_the_trajectory() -> None:
    # A user who keeps the arm still: the path is the start chain walked from hand to shoulder.
    p = builtin_user("user2")
    kin = ArmKinematics(p)
    start = default_start_pose(p, "right")
    chain = kin.chain("right", start)
    path = ground_truth_path(p, "right", start, grip_offset=np.zeros(3), n_points=9)
    for s, point in zip(np.linspace(0, 1, 9), path, strict=True):
        assert progress_along_arm(chain, point) == pytest.approx(s, abs=1e-9)
    # A user who bends the elbow: the middle of the path leaves the start chain.
    p3 = builtin_user("user3")
    kin3 = ArmKinematics(p3)
    start3 = default_start_pose(p3, "right")
    path3 = ground_truth_path(p3, "right", start3, grip_offset=np.zeros(3), kinematics=kin3)
    chain3 = kin3.chain("right", start3)
    mid = path3[len(path3) // 2]
    closest = point_at_progress(chain3, progress_along_arm(chain3, mid))
    assert np.linalg.norm(mid - closest) > 0.03


def test_ground_truth_bad_input() -> None:
    p = builtin_user("user1")
    start = default_start_pose(p, "right")
    with pytest.raises(ConfigError, match="grip_offset"):
        ground_truth_path(p, "right", start, grip_offset=np.zeros(2))
    with pytest.raises(ConfigError, match="n_points"):
        ground_truth_path(p, "right", start, grip_offset=np.zeros(3), n_points=1)
    with pytest.raises(InvalidName, match="side"):
        ground_truth_path(p, "middle", start, grip_offset=np.zeros(3))
    with pytest.raises(ConfigError, match="kinematics"):
        ground_truth_path(
            p,
            "right",
            start,
            grip_offset=np.zeros(3),
            kinematics=ArmKinematics(builtin_user("user2")),
        )
