"""Closed-loop dressing: record invariants, determinism, experiment files and bad input."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from record_checks import check_record

from dressing_sim.cli import main
from dressing_sim.dressing.experiment import read_trials, run_trials, summarise, table_ii
from dressing_sim.dressing.trial import TrialConfig, run_trial, settings_digest
from dressing_sim.errors import ConfigError, DatasetError, InvalidName
from dressing_sim.sensing.force import ForceConfig
from dressing_sim.sensing.safety import SafetyConfig
from dressing_sim.users import builtin_user

FAST = TrialConfig(jacket="coarse", perception="truth", t_max=2)


def _strip(record: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in record.items() if k not in ("wall_time", "timing")}


@pytest.fixture(scope="module")
def records() -> list[dict[str, Any]]:
    profile = builtin_user("user1")
    return [run_trial(profile, FAST), run_trial(profile, FAST)]


def test_trial_is_deterministic(records: list[dict[str, Any]]) -> None:
    a, b = (json.dumps(_strip(r), sort_keys=True) for r in records)
    assert a == b


def test_record_invariants(records: list[dict[str, Any]]) -> None:
    # user1 from the true path meets no resistance; the README example (test_api.py) and
    # the abort in test_faults.py check the same invariants on records with detections.
    assert check_record(records[0], FAST) == 0
    # Without a detection the windowed wrist force after the tare stays under tau_f; the
    # approach before it carries the static load (until 2026-12-17 the peak counted it).
    right = records[0]["arms"][0]
    assert right["termination"] == "converged"
    assert right["peak_wrist_windowed"] < FAST.force.threshold < right["peak_wrist_before_tare"]


def test_trials_file_resume_and_torn_line(tmp_path: Path, records: list[dict[str, Any]]) -> None:
    path = tmp_path / "trials.jsonl"
    path.write_text(json.dumps(records[0]) + "\n" + '{"user": "us', encoding="utf-8")
    assert len(read_trials(path)) == 1  # a line cut by a kill is skipped
    path.write_text('{"broken\n' + json.dumps(records[0]) + "\n", encoding="utf-8")
    with pytest.raises(DatasetError):
        read_trials(path)
    # resume: the finished trial is kept and not rerun
    path.write_text(json.dumps(records[0]) + "\n", encoding="utf-8")
    out = run_trials([builtin_user("user1")], [FAST], 1, tmp_path, resume=True)
    assert len(out) == 1 and len(path.read_text().strip().split("\n")) == 1
    table = table_ii(summarise(out))
    assert "user1" in table and "2.60 (1.34)" in table and "of 1" in table


def test_a_resume_after_a_torn_line_appends_on_a_new_line(
    tmp_path: Path, records: list[dict[str, Any]], monkeypatch: pytest.MonkeyPatch
) -> None:
    import dressing_sim.dressing.experiment as experiment

    def fake_trial(profile: Any, config: TrialConfig, *, trial: int, sink: Any = None) -> Any:
        return {**records[0], "trial": trial, "settings": settings_digest(profile, config)}

    monkeypatch.setattr(experiment, "run_trial", fake_trial)
    path = tmp_path / "trials.jsonl"
    first = json.dumps(records[0])
    path.write_text(first + "\n" + first[:40], encoding="utf-8")  # trial 1 cut by a kill
    out = run_trials([builtin_user("user1")], [FAST], 3, tmp_path, jobs=1, resume=True)
    assert [r["trial"] for r in out] == [0, 1, 2]
    lines = path.read_text(encoding="utf-8").split("\n")
    assert lines[0] == first and lines[-1] == "" and len(lines) == 4
    assert [r["trial"] for r in read_trials(path)] == [0, 1, 2]
    # A last record that is whole and lacks only its newline is kept.
    path.write_text(first, encoding="utf-8")
    out = run_trials([builtin_user("user1")], [FAST], 2, tmp_path, jobs=1, resume=True)
    assert [r["trial"] for r in read_trials(path)] == [0, 1]


def test_a_fresh_run_leaves_nothing_of_the_last_one_beside_its_records(
    tmp_path: Path, records: list[dict[str, Any]], monkeypatch: pytest.MonkeyPatch
) -> None:
    import dressing_sim.dressing.experiment as experiment

    def fake_trial(profile: Any, config: TrialConfig, *, trial: int, sink: Any = None) -> Any:
        raise KeyboardInterrupt  # a run stopped before its first trial ends

    monkeypatch.setattr(experiment, "run_trial", fake_trial)
    for name in ("trials.jsonl", *experiment.SUMMARY_FILES, *experiment.PLOT_FILES):
        (tmp_path / name).write_text("the last run's")
    (tmp_path / "config.json").write_text("{}")
    with pytest.raises(KeyboardInterrupt):
        run_trials([builtin_user("user1")], [FAST], 1, tmp_path, jobs=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["config.json"]


def test_the_summary_file_is_strict_json(records: list[dict[str, Any]], tmp_path: Path) -> None:
    from dressing_sim.dressing.experiment import write_summary
    from dressing_sim.io import finite_or_null

    assert finite_or_null({"a": [math.nan, 1.0, (math.inf, 2)], "b": "x"}) == {
        "a": [None, 1.0, [None, 2]],
        "b": "x",
    }
    # An arm that never ran (no optimised arm in its group) has NaN means.
    unrun = [{**r, "arms": []} for r in records]
    write_summary(unrun, tmp_path, "Table II")

    def refuse(name: str) -> None:
        raise AssertionError(f"summary.json holds {name}")

    json.loads((tmp_path / "summary.json").read_text(), parse_constant=refuse)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"optimiser": "newton"}, "optimiser"),
        ({"t_max": 0}, "t_max"),
        ({"learning_rate": float("nan")}, "learning_rate"),
        ({"jacket": "huge"}, "jacket"),
        ({"perception": "psychic"}, "perception"),
        ({"seed": -1}, "seed"),
        ({"w0_offset": -0.01}, "w0_offset"),
        ({"w0_offset": 0.5}, "w0_offset"),
        ({"approach_rise": -0.01}, "approach_rise"),
        ({"approach_rise": 0.25}, "approach_rise"),
        ({"beyond_jacket_reach": "yes"}, "beyond_jacket_reach"),
        ({"resistance_point": "elbow"}, "resistance_point"),
        ({"force": ForceConfig(threshold=15.0)}, "threshold"),
        ({"force": ForceConfig(rate_hz=50.0)}, "force.rate_hz"),
        ({"force": ForceConfig(noise_std=1.0)}, "force.noise_std"),
        ({"force": ForceConfig(noise_seed=3)}, "force.noise_seed"),
        ({"safety": SafetyConfig(warn=4.0, abort=35.0)}, "threshold"),
    ],
)
def test_trial_config_errors(kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError) as err:
        TrialConfig(**kwargs)
    assert err.value.field == field


def test_the_cli_defaults_are_the_trial_defaults() -> None:
    from dressing_sim.cli import TrialArgs

    assert TrialArgs().config() == TrialConfig()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["dress", "--user", "nobody"], "user: unknown value 'nobody'"),
        (["dress", "--optimiser", "newton"], "optimiser: unknown value 'newton'"),
        (["dress", "--threshold", "nan"], "threshold"),
        (["dress", "--threshold", "-1"], "threshold"),
        (["dress", "--window", "0"], "window"),
        (["dress", "--t-max", "0"], "t_max"),
        (["dress", "--w0-offset", "0.3"], "w0_offset"),
        (["dress", "--abort", "70"], "abort: must be a finite number in (15, 65) N"),
        (["dress", "--warn", "40"], "abort: must be a finite number in (40, 65) N"),
        (["dress", "--approach", "0.5"], "approach"),
        (["dress", "--approach-rise", "0.3"], "approach_rise: must be a finite number in"),
        (["dress", "--detect", "sideways"], "detect: unknown value 'sideways'"),
        (["dress", "--trials", "0"], "trials"),
        (["dress", "--trials", "-1"], "trials"),
        (["dress", "--jobs", "-1"], "jobs"),
        (["dress", "--threshold", "20"], "threshold: must be below the warn tier (15 N)"),
        (["dress", "--warn", "4"], "threshold: must be below the warn tier (4 N); got 5 N"),
        (["experiment", "--users", "user1", "--trials", "0"], "trials"),
        (["dress", "--rerun", "save", "x.txt"], "rerun"),
        (["dress", "--user-file", "/nonexistent/u.toml"], "user_file"),
        (["experiment", "--users", "user1", "ghost"], "users: unknown value 'ghost'"),
        (
            ["experiment", "--compare-optimisers", "--rule-rates", "newton=0.1"],
            "rule_rates: unknown value 'newton'; valid values are: sgd, momentum",
        ),
        (["experiment", "--rule-rates", "sgd=0.004"], "valid values are: adam"),
        (["experiment", "--rule-rates", "adam"], "rule_rates: expected RULE=RATE"),
        (["experiment", "--rule-rates", "adam=fast"], "rule_rates: adam: must be a finite"),
        (["experiment", "--rule-rates", "adam=0.5"], "rule_rates: adam: must be a finite"),
        (["experiment", "--rule-rates", "adam=0.01", "adam=0.02"], "'adam' is given twice"),
        (["user", "show", "ghost"], "user: unknown value 'ghost'"),
        (["user", "new", "--seed", "1", "--out", "u.txt"], "out"),
        (["user", "new", "--seed", "1", "--out", "/dev/null/u.toml"], "out: cannot write"),
    ],
)
def test_cli_bad_input(
    argv: list[str], needle: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code = main(
        [*argv, "--out", str(tmp_path / "o")] if argv[0] in ("dress", "experiment") else argv
    )
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()  # nothing written, not even config.json


def test_cli_recording_with_workers_writes_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    rrd = tmp_path / "x.rrd"
    argv = ["experiment", "--users", "user1", "--jobs", "2", "--rerun", "save", str(rrd)]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "rerun: recording needs --jobs 1" in err and len(err.strip().splitlines()) == 1
    assert not rrd.exists() and not (tmp_path / "o").exists()


def test_unwritable_output_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["dress", "--out", str(blocker / "sub")]) == 2
    assert "out" in capsys.readouterr().err


def test_user_new_and_show_round_trip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "u.toml"
    assert main(["user", "new", "--seed", "4", "--out", str(out)]) == 0
    assert main(["user", "show", "random4"]) == 0
    shown = capsys.readouterr().out
    assert 'name = "random4"' in shown
    assert out.read_text(encoding="utf-8").split("\n", 2)[2] in shown


def test_invalid_name_lists_users() -> None:
    with pytest.raises(InvalidName) as err:
        builtin_user("user7")
    assert "user6" in str(err.value)


def test_parallel_trials_match_serial(tmp_path: Path, records: list[dict[str, Any]]) -> None:
    # Two trials, so that they run in worker processes; trial 0 is the fixture's, run here.
    parallel = run_trials([builtin_user("user1")], [FAST], 2, tmp_path, jobs=2)
    assert [(r["trial"], r["seed"]) for r in parallel] == [(0, 0), (1, 1)]
    assert json.dumps(_strip(parallel[0]), sort_keys=True) == json.dumps(
        _strip(records[0]), sort_keys=True
    )


def test_second_arm_out_of_jacket_reach_is_unreachable() -> None:
    from types import SimpleNamespace

    from dressing_sim.dressing.trial import ArmPlan, _out_of_jacket_reach

    config = TrialConfig()
    rig = SimpleNamespace(targets={"right": np.zeros(3), "left": np.zeros(3)})
    near = np.array([[0.0, 0.3, 0.0], [0.0, 0.3, 0.1], [0.0, 0.3, 0.2]])
    far = near + np.array([0.0, 0.2, 0.0])  # 0.5 m from the right gripper; rig.tether is 0.38 m
    plan = ArmPlan({}, near, {})
    assert _out_of_jacket_reach(rig, "left", plan, config) is None  # type: ignore[arg-type]
    why = _out_of_jacket_reach(rig, "left", ArmPlan({}, far, {}), config)  # type: ignore[arg-type]
    assert why is not None and "0.50 m" in why and "rig.tether = 0.38 m" in why
    # The first arm has nothing dressed to drag, wherever the other gripper is.
    assert _out_of_jacket_reach(rig, "right", ArmPlan({}, far, {}), config) is None  # type: ignore[arg-type]
    # Asked to go anyway (timing both arms, studying the drag), nothing stops the second arm.
    anyway = TrialConfig(beyond_jacket_reach=True)
    assert _out_of_jacket_reach(rig, "left", ArmPlan({}, far, {}), anyway) is None  # type: ignore[arg-type]


def test_built_in_left_arm_is_reported_unreachable_not_forced(
    records: list[dict[str, Any]],
) -> None:
    # user1's left-hand movement space is 0.6-1.0 m from the dressed right shoulder, beyond
    # what the jacket spans: the arm is recorded unreachable and nothing presses the person.
    left = records[0]["arms"][1]
    assert left["termination"] == "unreachable"
    assert "jacket" in left["message"] and left["iterations"] == 0
    assert records[0]["perception"]["left"]["blocked"] is not None


def test_beyond_jacket_reach_plans_the_left_arm_from_the_heaviest_reachable_start(
    records: list[dict[str, Any]],
) -> None:
    from dataclasses import replace

    from dressing_sim.dressing.perceive import perceive
    from dressing_sim.dressing.trial import grip_offset
    from dressing_sim.scene.compose import SceneOptions, build_scene

    profile = builtin_user("user1")
    scene = build_scene(profile.body, SceneOptions(jacket="coarse"))
    config = replace(FAST, beyond_jacket_reach=True)
    plans = perceive(scene, profile, config, grip_offset(scene)).plans
    assert plans["left"].blocked is None
    # The same start the blocked plan kept, only no longer refused.
    kept = records[0]["arms"][1]["initial_path"]
    np.testing.assert_array_equal(plans["left"].initial_path, np.array(kept))


def test_update_alignment_hand_computed() -> None:
    from dressing_sim.dressing.calibrate import update_alignment

    down = np.array([0.0, 0.0, -1.0])
    motion = np.array([1.0, 0.0, 0.0])
    # g pointing down along the offset: the step (-g) points up, back to the path.
    assert update_alignment(np.array([0.0, 0.0, -4.0]), down, motion) == {
        "corrective": 1.0,
        "along_motion": 0.0,
    }
    # Pure drag: g along the motion, no information about the offset.
    assert update_alignment(np.array([3.0, 0.0, 0.0]), down, motion) == {
        "corrective": 0.0,
        "along_motion": 1.0,
    }
    # g = (1, 0, 1): the step goes down and back, away from the path.
    got = update_alignment(np.array([1.0, 0.0, 1.0]), down, motion)
    assert got["corrective"] == pytest.approx(-math.sqrt(0.5), abs=1e-3)
    assert update_alignment(np.zeros(3), down, motion)["corrective"] is None


def test_w0_offset_moves_elbow_and_shoulder_below_the_arm() -> None:
    from dressing_sim.dressing.trial import ArmPlan, _perturbed, below_arm

    # Upper arm along +x: "below" is straight down; along (1, 0, 1): down and forward.
    assert np.allclose(below_arm(np.zeros(3), np.array([1.0, 0.0, 0.0])), [0.0, 0.0, -1.0])
    assert np.allclose(
        below_arm(np.zeros(3), np.array([1.0, 0.0, 1.0])), [math.sqrt(0.5), 0.0, -math.sqrt(0.5)]
    )
    w0 = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.6, 0.0, 0.0]])
    moved = _perturbed(ArmPlan({}, w0, {}), 0.05).initial_path
    assert np.array_equal(moved[0], w0[0])  # the hand stays
    assert np.allclose(moved[1:] - w0[1:], [[0.0, 0.0, -0.05]] * 2)


class _Recorder:
    """Stands in for the rig and the person in :func:`trial.approach`: keeps the goals."""

    def __init__(self) -> None:
        self.goals: list[np.ndarray] = []

    def move_line(self, goal: np.ndarray, *, watch: bool) -> None:
        assert not watch  # the approach is unwatched: the tare comes after it
        self.goals.append(np.asarray(goal, dtype=float).copy())

    def __getattr__(self, name: str) -> Any:
        return lambda *args, **kwargs: None  # aim, square_to, hold, tare, begin


@pytest.mark.parametrize("rise", [0.0, 0.08])
def test_the_approach_comes_in_below_and_rises_to_the_start(rise: float) -> None:
    from dressing_sim.dressing.trial import approach, approach_direction

    w0 = np.array([[0.6, -0.3, 0.9], [0.5, -0.3, 1.1], [0.3, -0.3, 1.3]])
    a = approach_direction(w0)
    config = TrialConfig(approach=0.1, approach_rise=rise)
    rig, person = _Recorder(), _Recorder()
    approach(rig, person, "right", {}, w0, config)  # type: ignore[arg-type]
    down = np.array([0.0, 0.0, rise])
    expected = [w0[0] - 0.1 * a - down, w0[0] - down, w0[0]] if rise else [w0[0] - 0.1 * a, w0[0]]
    assert len(rig.goals) == len(expected)
    for got, want in zip(rig.goals, expected, strict=True):
        assert np.allclose(got, want, atol=1e-12)
    # The last leg is straight up by the rise, and the approach starts `approach` from the
    # point the rise begins at (the start rule keeps both inside the reach).
    assert np.allclose(rig.goals[-1] - rig.goals[-2], [0.0, 0.0, rise] if rise else 0.1 * a)
    assert np.linalg.norm(rig.goals[0] - (w0[0] - down)) == pytest.approx(0.1, abs=1e-12)


def test_armhole_at_start_hand_computed() -> None:
    from dressing_sim.dressing.trial import armhole_at_start, grip_offset
    from dressing_sim.scene.compose import SceneOptions, build_scene
    from dressing_sim.scene.jacket import vertex_positions

    scene = build_scene(builtin_user("user1").body, SceneOptions(jacket="coarse"))
    m, d = scene.model, scene.data
    hand = d.site_xpos[scene.handles.human.site_id(m, "right", "hand")].copy()
    layout = scene.handles.jacket
    centre = vertex_positions(m, d, layout)[layout.right_armhole].mean(axis=0)
    # An aim 3 cm beyond the hand in +x, with W0's first segment pointing back (-x), so the
    # approach is straight along +x (approach_direction's armhole normal).
    aim = hand + np.array([0.03, 0.01, -0.02])
    w0 = np.array([aim, aim - [0.3, 0.0, 0.0], aim - [0.3, 0.0, -0.3]]) + grip_offset(scene)
    start = armhole_at_start(scene, "right", w0)
    assert start["aim_to_hand"] == pytest.approx(0.03, abs=1e-12)
    assert start["to_hand"] == pytest.approx(centre[0] - hand[0], abs=1e-12)
    assert start["to_aim"] == pytest.approx(centre[0] - aim[0], abs=1e-12)
    assert start["across_hand"] == pytest.approx(math.hypot(*(centre - hand)[1:]), abs=1e-12)


def test_with_the_true_landmarks_the_robot_aims_at_the_hand(
    records: list[dict[str, Any]],
) -> None:
    # Perception is then the simulator's hand site, so the aim's error is only how far the
    # person's hand has drifted from its start pose during the approach.
    start = records[0]["arms"][0]["armhole_start"]
    assert abs(start["aim_to_hand"]) < 0.005
    assert records[0]["arms"][1]["armhole_start"] == {}  # the left arm is not attempted


@pytest.mark.parametrize(
    ("approach", "needle"),
    [
        (["--approach", "0.3"], "within 0.70 m of the shoulder mount (MAX_REACH 1.00 m less the "),
        (["--approach", "0.1", "--approach-rise", "0.2"], "as must the point 0.20 m below it"),
    ],
)
def test_a_start_the_gripper_cannot_reach_ends_the_trial_not_the_run(
    approach: list[str], needle: str, tmp_path: Path
) -> None:
    # With a 0.3 m approach a start must lie within 0.70 m of the shoulder mount; with a 0.1 m
    # approach and a 0.2 m rise, so must the point 0.2 m below the start, within 0.90 m. None
    # of user5's movement-space means passes either (with the 0.1 m approach alone they do):
    # each trial is recorded unreachable and the run goes on (it used to stop the whole
    # experiment with exit code 2 at the first such trial).
    out = tmp_path / "far"
    args = ["dress", "--user", "user5", "--trials", "2", *approach]
    assert main([*args, "--jacket", "coarse", "--perception", "truth", "--out", str(out)]) == 0
    got = read_trials(out / "trials.jsonl")
    assert [(r["trial"], r["termination"], r["arms"]) for r in got] == [
        (0, "unreachable", []),
        (1, "unreachable", []),
    ]
    assert needle in got[0]["message"]
    # The summary counts them, though they have no arms.
    row = next(line for line in (out / "table2.md").read_text().splitlines() if "| user5 |" in line)
    assert row.endswith("| 0.0 / 0.0 | before dressing: unreachable 2 |")
    assert "| user5 | adam | 2 (0 dressed) | - | - | - |" in row


def test_dress_says_why_each_unfinished_arm_stopped(records: list[dict[str, Any]]) -> None:
    from dressing_sim.cli import _arm_notes

    notes = _arm_notes(records).splitlines()
    assert len(notes) == 2  # two trials; in each the right arm converged and the left did not
    assert notes[0].startswith("trial 0, left arm: unreachable: ") and "jacket" in notes[0]
    failed = {"trial": 3, "termination": "perception_failed", "message": "hand not found"}
    assert _arm_notes([{**failed, "arms": []}]) == "trial 3: perception_failed: hand not found\n"
    # A probe's message that starts with the reason does not say it twice.
    aborted = {
        "side": "right",
        "termination": "safety_abort",
        "message": "safety_abort: abort: 36 N",
    }
    assert (
        _arm_notes([{"trial": 1, "arms": [aborted]}])
        == "trial 1, right arm: safety_abort: abort: 36 N\n"
    )


def test_sustained_person_force_is_the_largest_windowed_mean() -> None:
    from dressing_sim.dressing.rig import Peaks

    peaks = Peaks(window=3)
    for v in (1.0, 2.0, 30.0, 0.0, 0.0, 4.0, 4.0, 4.0):
        peaks.note_person({"hand": v, "torso": 2.0})
    # One-tick peak 30; windows of three: the partial ones (1, 1.5), then 11, 10.67, 10, 1.33,
    # 2.67, 4: the largest is the one holding the spike with the 1 and 2 before it.
    assert peaks.person == {"hand": 30.0, "torso": 2.0}
    assert peaks.person_sustained["hand"] == pytest.approx(11.0, rel=1e-15)
    assert peaks.person_sustained["torso"] == 2.0
    assert peaks.person_sustained_max() == pytest.approx(11.0) and peaks.person_max() == 30.0
    peaks.reset()
    assert peaks.person == {} and peaks.person_sustained == {} and peaks.person_max() == 0.0
    peaks.note_person({"hand": 3.0})
    assert peaks.person_sustained == {"hand": 3.0}  # the window starts again after a reset
    with pytest.raises(ConfigError, match="window"):
        Peaks(window=0)


def test_the_summary_writes_the_table_and_both_figures(
    records: list[dict[str, Any]], tmp_path: Path
) -> None:
    from dressing_sim.dressing.experiment import write_summary

    table = write_summary(records, tmp_path, "Table II")
    assert (tmp_path / "table2.md").read_text().endswith(table)
    assert json.loads((tmp_path / "summary.json").read_text())
    for name in ("energy_curves.png", "paths.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "energy_curves.png",
        "paths.png",
        "summary.json",
        "table2.md",
    ]


def test_the_error_columns_count_only_the_arms_the_optimiser_ran(
    records: list[dict[str, Any]],
) -> None:
    rec = records[0]
    right, left = rec["arms"]
    assert right["optimised"] and right["iterations"] >= 1
    assert left["termination"] == "unreachable" and not left["optimised"]
    s = summarise([rec])["user1|adam"]
    assert s["error_initial"] == (right["error_initial"]["sum"], 0.0)
    assert s["error_final"] == (right["error_final"]["sum"], 0.0)
    assert s["error_final_mean"] == (right["error_final"]["mean"], 0.0)
    # Records written before the field counted every arm but a skipped one.
    old = {**rec, "arms": [{k: v for k, v in a.items() if k != "optimised"} for a in rec["arms"]]}
    both = [a["error_initial"]["sum"] for a in rec["arms"]]
    assert summarise([old])["user1|adam"]["error_initial"][0] == pytest.approx(np.mean(both))
    nothing = {**rec, "arms": [{**a, "optimised": False} for a in rec["arms"]]}
    assert "| - -> - |" in table_ii(summarise([nothing]))


def test_trials_that_ended_before_dressing_are_not_averaged_as_zeros(
    records: list[dict[str, Any]],
) -> None:
    rec = records[0]
    early = {
        **rec,
        "trial": 1,
        "arms": [],
        "termination": "unreachable",
        "iterations": 0,
        "energy": 0.0,
        "wall_time": 0.2,
        "sim_time": 0.0,
    }
    s = summarise([rec, early])["user1|adam"]
    assert (s["trials"], s["dressed"]) == (2, 1)
    assert s["iterations"] == (rec["iterations"], 0.0)  # one trial: std 0
    assert s["energy"] == (rec["energy"], 0.0)
    assert s["time"] == (rec["wall_time"], 0.0)
    assert s["before_dressing"] == {"unreachable": 1}
    row = next(line for line in table_ii({"user1|adam": s}).splitlines() if "| user1 |" in line)
    assert row.startswith(f"| user1 | adam | 2 (1 dressed) | {rec['iterations']:.2f} (0.00) |")
    # None dressed: no means at all, not zeros.
    none = summarise([early])["user1|adam"]
    assert "| user1 | adam | 1 (0 dressed) | - | - | - |" in table_ii({"user1|adam": none})


def test_the_summary_lists_users_in_natural_order(records: list[dict[str, Any]]) -> None:
    users = ["random10", "random2", "user1", "random1"]
    renamed = [{**records[0], "user": u} for u in users]
    assert [s["user"] for s in summarise(renamed).values()] == [
        "random1",
        "random2",
        "random10",
        "user1",
    ]


def test_rule_rates_set_one_rules_rate_and_are_saved(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import dressing_sim.cli as cli

    ran: list[Any] = []
    monkeypatch.setattr(cli, "_run_and_summarise", lambda _p, configs, *_a: ran.extend(configs))
    out = tmp_path / "o"
    argv = ["experiment", "--compare-optimisers", "--learning-rate", "0.03"]
    assert main([*argv, "--rule-rates", "sgd=0.004", "momentum=0.005", "--out", str(out)]) == 0
    rates = {"sgd": 0.004, "momentum": 0.005, "adagrad": 0.03, "rmsprop": 0.03, "adam": 0.03}
    assert {c.optimiser: c.learning_rate for c in ran} == rates
    # Nothing else differs between the rules' configs.
    assert len({replace(c, optimiser="adam", learning_rate=0.03) for c in ran}) == 1
    assert json.loads((out / "config.json").read_text())["learning_rates"] == rates


def test_resume_conflicts_name_what_would_change_the_trials() -> None:
    from dressing_sim.dressing.experiment import resume_conflicts
    from dressing_sim.io import json_plain

    config = TrialConfig(optimiser="sgd", jacket="coarse")
    trial = json_plain(config.to_dict())
    old = {"users": ["user1"], "optimisers": ["sgd"], "trial": trial, "trials": 2}
    assert resume_conflicts(old, old) == []
    # More users, rules or trials add trials; a rule's rate as the trial's rate is the same.
    more = {**old, "users": ["user1", "user2"], "optimisers": ["sgd", "adam"], "trials": 5}
    assert resume_conflicts(old, {**more, "learning_rates": {"sgd": 0.02, "adam": 0.02}}) == []
    assert resume_conflicts(old, {**more, "learning_rates": {"sgd": 0.004, "adam": 0.02}}) == [
        "learning rate of sgd"
    ]
    other = json_plain(replace(config, jacket="default", seed=3).to_dict())
    assert resume_conflicts(old, {**old, "trial": other}) == ["trial.jacket", "trial.seed"]
    force = {**trial, "force": {**trial["force"], "direction": "signed"}}
    assert resume_conflicts(old, {**old, "trial": force}) == ["trial.force.direction"]
    assert resume_conflicts({**old, "user": {"name": "a"}}, {**old, "user": {"name": "b"}}) == [
        "user"
    ]
    assert resume_conflicts({"users": ["user1"]}, old) == ["trial"]
    own = {"spec": "mine.py:Rule", "class": "Rule", "file": "mine.py"}
    assert resume_conflicts(
        {**old, "own_rules": [{**own, "sha256": "1"}]},
        {**old, "own_rules": [{**own, "sha256": "2"}]},
    ) == ["code of mine.py:Rule"]


def test_resume_with_other_settings_is_refused_and_keeps_the_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import dressing_sim.cli as cli

    monkeypatch.setattr(cli, "_run_and_summarise", lambda *_a: [])
    monkeypatch.setattr(cli, "_arm_notes", lambda _r: "")
    out = tmp_path / "o"
    assert main(["dress", "--user", "user2", "--jacket", "coarse", "--out", str(out)]) == 0
    saved = (out / "config.json").read_text()
    again = ["dress", "--user", "user2", "--resume", "--out", str(out)]
    assert main([*again, "--jacket", "coarse", "--trials", "3"]) == 0
    capsys.readouterr()
    assert main([*again, "--rerun", "save", str(tmp_path / "r.rrd")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "resume" in err[0] and "(trial.jacket)" in err[0]
    assert json.loads((out / "config.json").read_text())["trial"] == json.loads(saved)["trial"]
    assert not (tmp_path / "r.rrd").exists()
    # Without --resume the run starts afresh, so any settings go.
    assert main(["dress", "--user", "user2", "--out", str(out)]) == 0
    for broken in ("{not json", '{"trial": [1, 2]}'):
        (out / "config.json").write_text(broken)
        assert main([*again, "--jacket", "coarse"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "resume: cannot read" in err[0] and "Traceback" not in err[0]


def test_settings_digest_changes_with_everything_a_trial_depends_on() -> None:
    from dressing_sim.dressing.trial import settings_digest
    from dressing_sim.sensing.force import ForceConfig

    user = builtin_user("user1")
    base = settings_digest(user, FAST)
    assert len(base) == 64 and base == settings_digest(builtin_user("user1"), replace(FAST))
    others = [
        settings_digest(user, replace(FAST, seed=1)),
        settings_digest(user, replace(FAST, jacket="default")),
        settings_digest(user, replace(FAST, force=ForceConfig(direction="signed"))),
        settings_digest(user, replace(FAST, optimiser="sgd")),
        settings_digest(builtin_user("user2"), FAST),
    ]
    assert len({base, *others}) == 1 + len(others)


def test_run_trials_resume_refuses_trials_made_with_other_settings(
    tmp_path: Path, records: list[dict[str, Any]]
) -> None:
    path = tmp_path / "trials.jsonl"
    text = json.dumps(records[0]) + "\n"
    assert records[0]["settings"]  # run_trial stamps its record
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=r"resume: 1 finished trial.*user1, adam, trial 0"):
        run_trials([builtin_user("user1")], [replace(FAST, t_max=3)], 1, tmp_path, resume=True)
    assert path.read_text(encoding="utf-8") == text  # nothing rerun, nothing lost
    # Another user's record is not this run's to check; it is kept as it is.
    other = {**records[0], "user": "user9", "settings": "0" * 64}
    # A record from before records carried a digest is kept unchecked.
    old = {k: v for k, v in records[0].items() if k != "settings"}
    path.write_text(json.dumps(other) + "\n" + json.dumps(old) + "\n", encoding="utf-8")
    out = run_trials([builtin_user("user1")], [FAST], 1, tmp_path, resume=True)
    assert [r["user"] for r in out] == ["user1", "user9"]
    assert len(path.read_text().strip().split("\n")) == 2


def test_cli_resume_refuses_records_from_other_settings_and_keeps_config(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    records: list[dict[str, Any]],
) -> None:
    import dressing_sim.cli as cli

    monkeypatch.setattr(cli, "_run_and_summarise", lambda *_a: [])
    monkeypatch.setattr(cli, "_arm_notes", lambda _r: "")
    out = tmp_path / "o"
    args = ["dress", "--user", "user1", "--jacket", "coarse", "--perception", "truth"]
    assert main([*args, "--t-max", "3", "--out", str(out)]) == 0
    saved = (out / "config.json").read_text()
    # config.json says t_max 3, but the record in trials.jsonl was run with t_max 2.
    (out / "trials.jsonl").write_text(json.dumps(records[0]) + "\n", encoding="utf-8")
    assert main([*args, "--t-max", "3", "--resume", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "resume: 1 finished trial" in err[0]
    assert (out / "config.json").read_text() == saved


def test_a_failed_parallel_trial_keeps_the_others_that_ran() -> None:
    import threading
    from concurrent.futures import Future

    from dressing_sim.dressing.experiment import collect

    done, failed, running, pending = (Future[dict[str, Any]]() for _ in range(4))
    done.set_result({"trial": 0})
    failed.set_exception(ConfigError("rule", "broken"))
    running.set_running_or_notify_cancel()

    def executor_later() -> None:
        running.set_result({"trial": 2})
        # What the pool does when it reaches a queued call: run it, or report it cancelled.
        assert not pending.set_running_or_notify_cancel()

    kept: list[dict[str, Any]] = []
    timer = threading.Timer(0.05, executor_later)
    timer.start()
    with pytest.raises(ConfigError, match="rule: broken"):
        collect([done, failed, running, pending], kept.append)
    timer.join()
    assert sorted(r["trial"] for r in kept) == [0, 2]
    assert pending.cancelled()


def test_errors_survive_a_trip_to_a_worker_process() -> None:
    import pickle

    from dressing_sim.dressing.motion import Unreachable
    from dressing_sim.dressing.rig import SafetyAbort

    for err in (
        ConfigError("threshold", "too high"),
        InvalidName("user", "ghost", ["user1", "user2"]),
        Unreachable("target 1.3 m from the shoulder"),
        SafetyAbort("36 N on the forearm"),
        DatasetError("line 2 is not valid JSON"),
    ):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err)
        assert back.__dict__ == err.__dict__
