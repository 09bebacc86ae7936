"""experiments/ik_limits.py: which IK limits a step leaves tight, without changing the step."""

from __future__ import annotations

import subprocess
import sys
from types import ModuleType

import mujoco
import numpy as np
import pytest
from experiment_scripts import EXPERIMENTS, load_experiment

from dressing_sim.dressing.motion import MotionConfig, RobotIK
from dressing_sim.errors import DressingSimError
from dressing_sim.scene.compose import DressingScene, SceneOptions, build_scene
from dressing_sim.scene.robot import solve_arm_pose
from dressing_sim.users import builtin_user


@pytest.fixture(scope="module")
def il() -> ModuleType:
    return load_experiment("ik_limits")


@pytest.fixture(scope="module")
def scene() -> DressingScene:
    return build_scene(builtin_user("user1").body, SceneOptions(jacket="coarse"))


def _aim(ik: RobotIK, target: np.ndarray, steps: int) -> np.ndarray:
    q0 = ik.configuration.q.copy()
    left = ik.endpoint("left")
    for _ in range(steps):
        ik.step({"right": target, "left": left})
    q = ik.configuration.q.copy()
    ik.configuration.update(q0)
    return q


def test_watching_changes_no_step_and_names_what_holds_the_arm(
    il: ModuleType, scene: DressingScene
) -> None:
    ik = RobotIK(scene, MotionConfig())
    head = scene.data.geom_xpos[scene.model.geom(scene.handles.human.full("head")).id].copy()
    plain = _aim(ik, head, 150)
    with il.watching(0.01, scene) as seen:
        watched = _aim(ik, head, 150)
    assert np.array_equal(plain, watched)  # the same QP, solved the same way
    assert seen.steps["right"] == seen.steps["left"] == 150
    # The head is out of reach of IK's margin: the steps near it are held back by the person.
    held = seen.held_steps["right"]
    assert 0 < held <= 150
    assert seen.kinds["right"]["collision with the person"] > 0
    assert any("human/head" in row for row in seen.rows["right"])
    assert any(
        hold.startswith("collision with the person: human/head") for hold in seen.holds["right"]
    )
    # The fingers rest at their joint range: those rows are not the arm's.
    assert not any(kind.startswith("joint range") for kind in seen.kinds["right"])
    # The left arm held still: never further than 1 cm from its target.
    assert seen.held_steps["left"] == 0


def test_a_far_target_is_held_by_joint_speeds_and_a_near_one_by_nothing(
    il: ModuleType, scene: DressingScene
) -> None:
    ik = RobotIK(scene, MotionConfig())
    start = ik.endpoint("right")
    with il.watching(0.01, scene) as far:
        _aim(ik, start + np.array([0.0, -0.25, 0.0]), 3)  # outwards, away from the person
    assert far.held_steps["right"] == 3
    assert far.kinds["right"]["joint speed"] == 3
    assert far.kinds["right"]["collision with the person"] == 0
    with il.watching(0.01, scene) as near:
        _aim(ik, start + np.array([0.0, -0.001, 0.0]), 3)
        # A pose solve (as perception's reach checks make) is not a control tick.
        solve_arm_pose({"right": start + np.array([0.0, -0.25, 0.0])}, model=ik.model)
    assert near.steps["right"] == 3
    assert near.held_steps["right"] == 0
    assert "right" not in near.kinds


def test_the_report_counts_held_back_steps_by_hand(il: ModuleType) -> None:
    seen = il.Watched(held=0.01)
    speed = il.Row("joint speed", "right_e1 (+)", "right_e1")
    seen.note("right", 0.005, [speed])  # kept up: not counted, whatever is tight
    seen.note("right", 0.02, [speed, speed._replace(name="right_e1 (-)")])
    seen.note("right", 0.03, [])
    assert (seen.steps["right"], seen.held_steps["right"]) == (3, 2)
    text = il.report("someone", seen, same=True)
    assert "someone: right arm, 2 of 3 IK steps held back (IK's endpoint more than 1.0 cm" in text
    assert "the record equals a plain run's" in text
    assert "tight on the arm: joint speed 1 (50%), none 1 (50%)" in text
    assert "held by: joint speed: right_e1 1 (50%)" in text  # one step, though two rows
    assert "joint speed: right_e1 (+): 1 (50%)" in text
    assert "DIFFERS" in il.report("someone", seen, same=False)
    assert "at a joint speed bound, in all steps (the other bound the step before): " in text
    assert "right_e1 2 (1)" in text


def test_the_simulated_joints_are_paired_with_the_ik_step_that_drove_them(
    il: ModuleType,
) -> None:
    # Its own scene: this one is stepped.
    scene = build_scene(builtin_user("user1").body, SceneOptions(jacket="coarse"))
    ik = RobotIK(scene, MotionConfig())
    m, d = scene.model, scene.data
    substeps = round(0.01 / m.opt.timestep)
    outwards = np.array([0.0, -0.1, 0.0])
    target = {"right": ik.endpoint("right") + outwards, "left": ik.endpoint("left")}
    with il.watching(0.01, scene) as seen:
        for _ in range(20):
            ik.step(target)
            for _ in range(substeps):
                mujoco.mj_step(m, d)
        d.time += 1.0  # a jump, as a snapshot's restore makes: no pair across it
        ik.step(target)
    assert seen.period == pytest.approx(0.01)
    pairs = seen.followed["right"]
    assert len(pairs) == 19  # each tick after the first, until the jump
    times = np.array([t for t, _, _ in pairs])
    np.testing.assert_allclose(np.diff(times), 0.01)
    # The joint IK moves most moves the same way in the simulation while IK moves it (IK
    # arrives within ten ticks; the servos trail on after).
    steps = np.array([c for _, c, _ in pairs])
    moved = np.array([q for _, _, q in pairs])
    k = int(np.argmax(np.abs(steps).sum(axis=0)))
    moving = np.abs(steps[:, k]) > 1e-3
    assert 5 <= moving.sum() < 19
    assert np.all(np.sign(moved[moving, k]) == np.sign(steps[moving, k]))


def test_how_much_of_a_reversal_the_joint_follows_by_hand(il: ModuleType) -> None:
    seen = il.Watched(held=0.01, period=0.01)
    e1 = il.ARM_JOINTS.index("e1")

    def joints(x: float) -> np.ndarray:
        out = np.zeros(7)
        out[e1] = x
        return out

    # IK: +20, -20, +20 mrad, then a gap, then -20; the joint: +8, -5, +1, then -3.
    for t, ik, sim in ((0.0, 0.02, 0.008), (0.01, -0.02, -0.005), (0.02, 0.02, 0.001)):
        seen.followed.setdefault("right", []).append((t, joints(ik), joints(sim)))
    seen.followed["right"].append((0.5, joints(-0.02), joints(-0.003)))
    # Then IK stops: a reversal by rounding, which does not count.
    seen.followed["right"].append((0.51, joints(1e-17), joints(-0.001)))
    text = il.passed_on(seen, "right", "right_e1")
    # Reversals at the second and third periods only (the fourth comes after a gap).
    assert text == (
        "  right_e1, in the 2 of 5 periods where IK's step reversed: IK's step 20.0 mrad "
        "(median), the simulated joint's motion 3.0 mrad, reversing with it in 100%"
    )
    assert "never reverses" in il.passed_on(seen, "right", "right_s0")


def test_a_joint_flipping_between_its_speed_bounds_is_counted(il: ModuleType) -> None:
    seen = il.Watched(held=0.01)
    up = il.Row("joint speed", "right_e1 (+)", "right_e1")
    down = up._replace(name="right_e1 (-)")
    wrist = il.Row("joint speed", "right_w1 (+)", "right_w1")
    # +, -, - (no flip), none, + (not after -: a step between), -, and the wrist along.
    for tight in ([up], [down, wrist], [down], [], [up, wrist], [down, wrist]):
        seen.note("right", 0.02, tight)
    assert seen.at_speed_bound["right"] == {"right_e1": 5, "right_w1": 3}
    assert seen.flips["right"] == {"right_e1": 2}
    assert "right_e1 5 (2), right_w1 3 (0)" in il.report("someone", seen, same=True)


def test_each_resistance_is_judged_from_the_point_and_from_the_target(il: ModuleType) -> None:
    # The truth runs along x. The first resistance's gripper is 10 cm above it, held back
    # 20 cm above its target (10 cm below the truth); the second's is 1 cm behind its target.
    # The third is held back 3 cm short of the path's fixed end, which it does not move.
    truth = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    path = [[0.0, 0.0, 0.1], [0.6, 0.0, 0.1], [1.0, 0.0, 0.1]]
    record = {
        "arms": [
            {
                "side": "right",
                "truth": truth,
                "paths": [path],
                "detections": [
                    {
                        "iteration": 1,
                        "segment": 0,
                        "point": [0.5, 0.0, 0.1],
                        "updated_point": [0.5, 0.0, 0.15],
                    },
                    {
                        "iteration": 1,
                        "segment": 0,
                        "point": [0.3, 0.0, 0.1],
                        "updated_point": [0.3, 0.0, 0.05],
                    },
                    {
                        "iteration": 1,
                        "segment": 1,
                        "point": [0.97, 0.0, 0.1],
                        "updated_point": path[-1],
                    },
                ],
            }
        ]
    }
    seen = il.Watched(held=0.01)
    seen.resistances += [
        il.Felt("right", np.array([0.5, 0.0, -0.1]), np.array([0.5, 0.0, 0.1]), 0.02),
        il.Felt("right", np.array([0.31, 0.0, 0.1]), np.array([0.3, 0.0, 0.1]), 0.001),
        il.Felt("right", np.array([1.0, 0.0, 0.1]), np.array([0.97, 0.0, 0.1]), 0.03),
    ]
    text = il.resistance_report(record, seen)
    assert "at 2 resistances that moved a waypoint:" in text
    assert "and 1 at the fixed final waypoint (no update), IK held back at 1" in text
    assert (
        "IK held back: 1, the gripper 20.00 cm from its target (median); the update towards "
        "the true path from the returned point 0, from the target 1"
    ) in text
    assert "IK kept up: 1, the gripper 1.00 cm from its target (median)" in text
    assert "from the returned point 1, from the target 1" in text
    seen.resistances.pop()
    with pytest.raises(DressingSimError, match="2 resistances seen but 3 detections recorded"):
        il.resistance_report(record, seen)


def test_a_bad_user_exits_2() -> None:
    done = subprocess.run(
        [sys.executable, str(EXPERIMENTS / "ik_limits.py"), "--users", "nobody"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert "--users: unknown value 'nobody'; valid values are: user1, user2" in done.stderr
    assert "Traceback" not in done.stderr
