"""experiments/ik_limits.py: which IK limits a step leaves tight, without changing the step."""

from __future__ import annotations

import subprocess
import sys
from types import ModuleType

import mink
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


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--users", "nobody"], "--users: unknown value 'nobody'; valid values are: user1, user2"),
        (["--damping", "2"], "--damping: must be in (0, 1]; got 2.0"),
        (["--damping", "0"], "--damping: must be in (0, 1]; got 0.0"),
        (["--below", "0.02"], "--below: needs --damping and must be in (0, 1); got 0.02"),
    ],
)
def test_bad_arguments_exit_2(args: list[str], message: str) -> None:
    done = subprocess.run(
        [sys.executable, str(EXPERIMENTS / "ik_limits.py"), *args],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert message in done.stderr
    assert "Traceback" not in done.stderr


def test_a_step_is_followed_along_its_line_and_the_linear_model_errs_to_second_order(
    il: ModuleType, scene: DressingScene
) -> None:
    ik = RobotIK(scene, MotionConfig())
    q0 = ik.configuration.q.copy()
    outwards = ik.endpoint("right") + np.array([0.0, -0.25, 0.0])
    with il.watching(0.01, scene) as seen:
        ik.step({"right": outwards, "left": ik.endpoint("left")})  # at the joint speeds
    ticks = seen.ticks["right"]
    assert len(ticks) == 1 and ticks[0].along is not None
    before, half, after, _ = ticks[0].along
    task = ik.tasks["right"]
    # The third figure is the task's error where IK's step took the arm.
    moved = float(np.sum((task.cost * task.compute_error(ik.configuration)) ** 2))
    assert after == pytest.approx(moved, rel=1e-12)
    assert before == pytest.approx(0.25**2, rel=1e-3)  # 25 cm off, position cost 1
    assert before > half > after
    np.testing.assert_array_equal(ticks[0].angles, q0[il._arm_dofs(ik.model)["right"]])
    # The linear model's error is of second order in the step: a half step, a quarter of it.
    velocity = (ik.configuration.q - q0) / 0.01  # IK's model has hinges and slides only
    ik.configuration.update(q0)
    scratch = mink.Configuration(ik.model)
    dofs = il._arm_dofs(ik.model)["right"]
    gaps = []
    for scale in (1.0, 0.5):
        t = il._tick(
            task, ik.configuration, scratch, velocity * scale, 0.01, dofs, frozenset(), 0.0, True
        )
        assert t.along is not None
        gaps.append(abs(t.along[2] - t.along[3]))
    assert t.along[2] > 0.0 and gaps[1] > 0.0
    assert 3.5 < gaps[0] / gaps[1] < 4.5


def test_the_arm_loses_a_direction_where_its_elbow_is_straightest(
    il: ModuleType, scene: DressingScene
) -> None:
    # Baxter's forearm is offset 6.9 cm from the upper arm at e1 and 1 cm at w1, so the arm is
    # straightest, and bending the elbow hardly moves the gripper, near
    # atan(0.069 / 0.364) - atan(0.010 / 0.374) = 0.16 rad, not at e1 = 0 (just where depends
    # a little on the other joints).
    ik = RobotIK(scene, MotionConfig())
    m, cfg = ik.model, ik.configuration
    q0 = cfg.q.copy()
    task = ik.tasks["right"]
    task.set_target(cfg.get_transform_frame_to_world("right_endpoint", "site"))
    scratch = mink.Configuration(m)
    dofs = il._arm_dofs(m)["right"]
    e1 = m.jnt_qposadr[m.joint("right_e1").id]

    def sigma(angle: float) -> float:
        q = q0.copy()
        q[e1] = angle
        cfg.update(q)
        return il._tick(
            task, cfg, scratch, np.zeros(m.nv), 0.01, dofs, frozenset(), 0.0, False
        ).sigma

    held = sigma(q0[e1])
    angles = np.linspace(0.0, 0.4, 21)
    sweep = np.array([sigma(a) for a in angles])
    cfg.update(q0)
    assert q0[e1] > 2.0 and held > 0.1
    assert 0.1 <= angles[np.argmin(sweep)] <= 0.25
    assert sweep.min() < 0.05 * held


def test_why_a_joint_flips_is_reported_by_hand(il: ModuleType) -> None:
    seen = il.Watched(held=0.01)
    e1 = il.ARM_JOINTS.index("e1")

    def tick(angle: float, sigma: float, flipped: bool, along: tuple | None) -> object:
        angles = np.zeros(7)
        angles[e1] = angle
        gap = 0.03 if flipped else 0.001
        return il.Tick(angles, sigma, frozenset({"right_e1"} if flipped else ()), gap, along)

    seen.ticks["right"] = [
        tick(2.0, 0.2, False, None),
        tick(1.0, 0.1, False, (5.0, 4.0, 3.0, 2.0)),  # at a bound, not flipping
        tick(0.15, 0.004, True, (3.0e-6, 2.0e-6, 2.9e-6, 1.0e-6)),  # least half-way
        tick(0.17, 0.002, True, (2.9e-6, 2.95e-6, 3.1e-6, 0.9e-6)),  # worse all along
        tick(0.16, 0.003, True, (3.1e-6, 2.0e-6, 3.0e-6, 1.1e-6)),
    ]
    text = il.why_it_flips(seen, "right", "right_e1")
    assert text == (
        "  right_e1 at its 3 flips: at 0.16 rad (0.15 to 0.17), the least singular value "
        "0.003, IK 3.0 cm from its target; in the arm's other 2 steps: at 1.50 rad (1.00 "
        "to 2.00), the least singular value 0.15, IK 0.1 cm from its target (medians, "
        "ranges). Along a flipping step the task's error is least half-way in 67%; it falls "
        "from 3e-6 by 0.10e-6 (medians) where IK's linear model predicts 2.00e-6"
    )
    assert "nothing to compare" in il.why_it_flips(seen, "right", "right_s0")


def test_damping_acts_on_control_ticks_only_and_with_below_only_near_a_singularity(
    il: ModuleType, scene: DressingScene, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[float | None] = []
    solve = mink.solve_ik

    def recording(*args: object, **kw: object) -> np.ndarray:
        seen.append(kw.get("damping"))  # type: ignore[arg-type]
        return solve(*args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(mink, "solve_ik", recording)
    ik = RobotIK(scene, MotionConfig())
    q0 = ik.configuration.q.copy()
    hold = {s: ik.endpoint(s) for s in ("right", "left")}
    with il.damped(0.01, None) as count:
        ik.step(hold)
        solve_arm_pose({"right": hold["right"]}, model=ik.model)  # not a control tick
    assert count == [1] and seen[0] == 0.01 and seen[1] is None
    assert mink.solve_ik is recording  # put back
    # Near the straight elbow only: at the holding pose the arm is far from it.
    ik.configuration.update(q0)
    seen.clear()
    with il.damped(0.01, 0.02) as count:
        ik.step(hold)
        q = q0.copy()
        q[ik.model.jnt_qposadr[ik.model.joint("right_e1").id]] = 0.16
        ik.configuration.update(q)
        task = ik.tasks["right"]
        task.set_target(ik.configuration.get_transform_frame_to_world("right_endpoint", "site"))
        dofs = il._arm_dofs(ik.model)["right"]
        sigma = il._sigma(task, task.compute_jacobian(ik.configuration), dofs)
        # The arm points up, out of RobotIK's reach check: solve as its step does.
        mink.solve_ik(ik.configuration, [task, ik.posture], 0.01, "daqp", limits=ik.limits)
    ik.configuration.update(q0)
    assert count == [1] and sigma < 0.02
    assert seen[0] is None
    assert seen[1] == pytest.approx(0.01 * (1.0 - (sigma / 0.02) ** 2), rel=1e-12)
    with il.damped(None, None) as count:
        ik.step(hold)
    assert count == [0] and seen[2] is None


def test_the_outcome_line_by_hand(il: ModuleType) -> None:
    arm = {
        "side": "right",
        "termination": "converged",
        "iterations": 2,
        "energies": [5.0, 0.5],
        "error_initial": {"mean": 0.06},
        "error_final": {"mean": 0.053},
        "jacket_on": {"on": True},
        "peak_person": {"torso": 4.7, "right_upper_arm": 8.54},
    }
    text = il.outcome({"arms": [arm, {**arm, "side": "left"}]})
    assert text == (
        "  outcome: converged after 2 iterations, energy 5.5, mean path error 6.0 -> 5.3 cm, "
        "jacket on, peak force on the person 8.5 N"
    )
    skipped = {**arm, "error_final": None, "jacket_on": None, "peak_person": {}}
    assert "-> nan cm, jacket not on, peak force on the person 0.0 N" in il.outcome(
        {"arms": [skipped]}
    )
