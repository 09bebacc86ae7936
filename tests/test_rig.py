"""The rig's view of the person: every part the robot or the cloth can press on is sensed."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dressing_sim.dressing.motion import MotionConfig, RobotIK, arm_collision_geoms
from dressing_sim.dressing.person import PersonFollower
from dressing_sim.dressing.probe import RESISTANCE_POINTS, PhysicsProbe
from dressing_sim.dressing.rig import BackOff, Peaks, SafetyAbort, Tracking
from dressing_sim.dressing.trial import TrialConfig, grip_offset, make_rig
from dressing_sim.errors import InvalidName
from dressing_sim.scene.compose import SceneOptions, build_scene
from dressing_sim.scene.human import SEGMENTS, SENSED_PARTS, SIDES
from dressing_sim.scene.robot import load_baxter_spec, solve_arm_pose
from dressing_sim.sensing.safety import Tier
from dressing_sim.users import builtin_user


def test_a_gripper_pressed_into_the_head_is_a_force_on_the_person() -> None:
    profile = builtin_user("user1")
    config = TrialConfig(jacket="coarse")
    scene = build_scene(profile.body, SceneOptions(jacket="coarse"))
    rig = make_rig(scene, PersonFollower(profile, grip_offset(scene)), config)
    m, d = scene.model, scene.data
    forces = rig.person_forces()
    assert list(forces) == [f"{s}_{g}" for s in SIDES for g in SEGMENTS] + list(SENSED_PARTS)
    assert max(forces.values()) < config.safety.abort  # held, nothing pressed
    # Put the right gripper's endpoint 2 cm inside the back of the head (the robot is behind).
    h = scene.handles.human
    head = m.geom(h.full("head")).id
    back = d.geom_xpos[head] - np.array([m.geom_size[head][0] - 0.02, 0.0, 0.0])
    robot = load_baxter_spec().compile()
    pose = solve_arm_pose({"right": back}, model=robot)
    assert pose.position_error < 0.01
    for i in range(robot.njnt):
        d.qpos[m.jnt_qposadr[m.joint(f"robot/{robot.joint(i).name}").id]] = pose.qpos[i]
    mujoco.mj_forward(m, d)
    forces = rig.person_forces()
    np.testing.assert_allclose(
        forces["head"], np.linalg.norm(h.part_force(m, d, "head")), rtol=1e-12
    )
    assert forces["head"] > config.safety.abort
    assert rig.contact_sources()["robot"] > config.safety.abort
    # The monitor stops on it, and names the head.
    tier = rig.safety.check(0.0, forces)
    assert tier in (Tier.ABORT, Tier.HARD_FAIL)
    assert rig.safety.events[-1].part == "head"


def test_ik_keeps_the_arms_off_the_torso_and_head() -> None:
    scene = build_scene(builtin_user("user1").body, SceneOptions(jacket="coarse"))
    config = MotionConfig()
    ik = RobotIK(scene, config)
    m = ik.model
    person = {g for g in range(m.ngeom) if m.geom(g).name.startswith("person_")}
    pairs = [p for p in ik.collision.geom_id_pairs if person & set(p)]
    arm = set(arm_collision_geoms(m, "right"))
    assert {g for p in pairs for g in p} >= person  # every torso and head geom is avoided
    assert arm & {g for p in pairs for g in p}
    # Aim the right gripper at the centre of the head, from behind, for 3 s of control ticks.
    h = scene.handles.human
    head = scene.data.geom_xpos[scene.model.geom(h.full("head")).id].copy()
    closest = np.inf
    for _ in range(300):
        ik.step({"right": head})
        d = ik.configuration.data
        closest = min(closest, min(mujoco.mj_geomDistance(m, d, a, b, 0.5, None) for a, b in pairs))
    assert closest >= config.collision_margin - 0.003
    gripper = ik.endpoint("right")
    assert np.linalg.norm(gripper - head) > m.geom_size[m.geom("person_head_1").id][0]


def test_no_ik_step_brings_a_collision_pair_inside_the_margin() -> None:
    # mink's own limit bounds a step by a velocity (gain * gap / dt): on these approaches it let
    # a pair go 7.9 mm inside the margin in one step. In step units what is left is the
    # first-order error (0.35 mm here).
    scene = build_scene(builtin_user("user4").body, SceneOptions(jacket="coarse"))
    config = MotionConfig()
    ik = RobotIK(scene, config)
    m, d = ik.model, ik.configuration.data
    pairs = ik.collision.geom_id_pairs
    q0, left = ik.configuration.q.copy(), ik.endpoint("left")
    shoulders = scene.data.geom_xpos[scene.model.geom("human/shoulders").id].copy()
    rng = np.random.default_rng(1)

    def distances() -> np.ndarray:
        return np.array([mujoco.mj_geomDistance(m, d, a, b, 0.2, None) for a, b in pairs])

    worst = 0.0
    for _ in range(12):
        ik.configuration.update(q0.copy())
        aim = shoulders + rng.uniform([-0.15, -0.25, -0.05], [0.15, 0.25, 0.25])
        start = ik.endpoint("right")
        before = distances()
        for k in range(200):
            ik.step({"right": start + (aim - start) * min(1.0, (k + 1) / 150), "left": left})
            after = distances()
            inside = after < config.collision_margin
            if inside.any():
                worst = max(worst, float((before - after)[inside].max()))
            before = after
    assert worst <= 1e-3


def test_an_abort_says_what_the_back_off_pressed() -> None:
    err = SafetyAbort("abort: windowed wrist force 1.1 N, largest force on the person 46.9 N")
    assert err.backed_off("", 0.0) is err  # the gripper had not moved
    below = err.backed_off("right_upper_arm", 63.4)
    assert below.reason == "safety_abort"
    assert str(below) == (
        "safety_abort: abort: windowed wrist force 1.1 N, largest force on the person 46.9 N; "
        "backing off, the force on the person peaked at 63.4 N (right_upper_arm)"
    )
    # The upper arm's ISO/TS 15066 quasi-static limit is 150 N, the face's (the head) 65 N.
    assert str(err.backed_off("right_upper_arm", 150.0)).endswith(
        "(right_upper_arm), at or above its ISO/TS 15066 limit (150 N)"
    )
    assert "ISO" not in str(err.backed_off("right_upper_arm", 149.9))
    assert str(err.backed_off("head", 65.0)).endswith("limit (65 N)")


def test_the_back_off_is_counted_in_the_peaks_and_apart() -> None:
    peaks = Peaks(window=2)
    peaks.note_person({"torso": 1.0, "right_hand": 6.0})
    peaks.note_backoff({"torso": 3.0, "right_hand": 2.0})
    peaks.note_backoff({"torso": 2.0, "right_hand": 4.0})
    assert peaks.person_backoff == {"torso": 3.0, "right_hand": 4.0}
    assert peaks.person == {"torso": 3.0, "right_hand": 6.0}
    # Means over up to two ticks: torso 1, (1+3)/2, (3+2)/2; hand 6, (6+2)/2, (2+4)/2.
    assert peaks.person_sustained == {"torso": 2.5, "right_hand": 6.0}
    peaks.backoff = BackOff(
        commanded=0.05,
        travel=0.01,
        lag_start=0.03,
        lag_end=0.002,
        ticks=50,
        above_abort=3,
        person_end={"torso": 2.0},
        sources_start={"cloth": 1.0, "robot": 3.0},
        sources_end={"cloth": 0.5, "robot": 1.0},
    )
    peaks.reset()
    assert peaks.person_backoff == {} and peaks.person == {} and peaks.backoff is None


def test_tracking_summarises_each_phase_by_hand() -> None:
    tracking = Tracking()
    x = np.array([1.0, 0.0, 0.0])
    target = np.zeros(3)
    # Watched: the gripper 3 cm behind along x with IK 1 cm short of the target, then
    # 4 cm to the side with IK on the target.
    tracking.note(
        watched=True,
        direction=x,
        target=target,
        ik_endpoint=np.array([-0.01, 0.0, 0.0]),
        gripper=np.array([-0.03, 0.0, 0.0]),
    )
    tracking.note(
        watched=True, direction=x, target=target, ik_endpoint=target, gripper=np.array([0, 0.04, 0])
    )
    out = tracking.to_dict()
    watched, unwatched = out["watched"], out["unwatched"]
    assert watched["ticks"] == 2 and unwatched["ticks"] == 0
    assert watched["lag_median"] == pytest.approx(0.035)
    assert watched["lag_p90"] == pytest.approx(0.039)  # 0.03 + 0.9 * 0.01
    assert watched["lag_max"] == pytest.approx(0.04)
    assert watched["ik_max"] == pytest.approx(0.01) and watched["ik_median"] == pytest.approx(0.005)
    assert watched["servo_max"] == pytest.approx(0.04)
    assert watched["behind_max"] == pytest.approx(0.03) and watched["behind_median"] == 0.015
    assert all(v == 0.0 for k, v in unwatched.items() if k != "ticks")
    tracking.reset()
    assert tracking.to_dict()["watched"]["ticks"] == 0


def test_move_line_tracks_the_gripper_behind_its_target() -> None:
    profile = builtin_user("user1")
    config = TrialConfig(jacket="coarse")
    scene = build_scene(profile.body, SceneOptions(jacket="coarse"))
    rig = make_rig(scene, PersonFollower(profile, grip_offset(scene)), config)
    up = rig.targets["right"] + np.array([0.0, 0.0, 0.05])
    before = rig.ticks
    rig.move_line(up, watch=False)
    free = rig.tracking.to_dict()
    # Every tick of the motion, to arrival, and none watched.
    assert free["unwatched"]["ticks"] == rig.ticks - before > 50
    assert free["watched"]["ticks"] == 0
    # IK's own model keeps up in free space; the simulated arm trails it, behind its motion.
    assert free["unwatched"]["ik_max"] < 1e-3
    assert free["unwatched"]["behind_median"] > 0.0
    assert np.linalg.norm(rig.gripper("right") - up) <= free["unwatched"]["lag_max"]
    rig.hold(0.1)  # not a motion
    assert rig.tracking.to_dict() == free
    before = rig.ticks
    rig.move_line(up - np.array([0.0, 0.0, 0.02]), watch=True, threshold=1e6)
    after = rig.tracking.to_dict()
    assert after["watched"]["ticks"] == rig.ticks - before > 20
    assert after["unwatched"] == free["unwatched"]


def test_the_probe_returns_the_target_or_where_the_gripper_is() -> None:
    profile = builtin_user("user1")
    config = TrialConfig(jacket="coarse")
    scene = build_scene(profile.body, SceneOptions(jacket="coarse"))
    rig = make_rig(scene, PersonFollower(profile, grip_offset(scene)), config)
    rig.tare()
    start = rig.targets["right"].copy()
    for point in RESISTANCE_POINTS:
        probe = PhysicsProbe(rig, start, point=point)
        # At 0.01 N the sensor noise alone is a resistance within a tick or two.
        hit = probe.move_towards(start + np.array([0.0, 0.0, 0.05]), 0.01)
        assert hit is not None
        target, gripper = rig.targets["right"], rig.gripper("right")
        assert not np.array_equal(target, gripper)  # the gripper trails its target
        np.testing.assert_array_equal(hit.point, target if point == "target" else gripper)
        assert probe.grippers == [gripper.tolist()]
    with pytest.raises(InvalidName, match="valid values are: target, gripper"):
        PhysicsProbe(rig, start, point="elbow")
