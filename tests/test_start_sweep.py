"""experiments/start_sweep.py: the asked start pose, pose ranges and the summary."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from experiment_scripts import load_experiment

from dressing_sim.dressing import perceive as perceive_module
from dressing_sim.dressing.trial import TrialConfig, grip_offset
from dressing_sim.errors import ConfigError
from dressing_sim.scene.compose import SceneOptions, build_scene
from dressing_sim.users import builtin_user


@pytest.fixture(scope="module")
def ss() -> ModuleType:
    return load_experiment("start_sweep")


def test_perception_starts_at_the_asked_pose_and_is_restored(ss: ModuleType) -> None:
    profile = builtin_user("user4")
    config = TrialConfig(jacket="coarse", perception="truth", seed=0)
    scene = build_scene(profile.body, SceneOptions(jacket="coarse"))
    sampled = perceive_module._sample_poses(profile, "right", np.random.default_rng([0, 0]))
    chosen = perceive_module.perceive(scene, profile, config, grip_offset(scene))
    usual = sampled.index(chosen.summary["right"]["start_pose"])
    asked = (usual + 1) % len(sampled)
    with ss.asked_start(asked):
        got = perceive_module.perceive(scene, profile, config, grip_offset(scene))
    assert got.summary["right"]["start_pose"] == sampled[asked]
    # The left arm is perceived as usual, and outside the block so is the right.
    assert got.summary["left"]["start_pose"] == chosen.summary["left"]["start_pose"]
    again = perceive_module.perceive(scene, profile, config, grip_offset(scene))
    assert again.summary["right"]["start_pose"] == sampled[usual]


def test_pose_ranges(ss: ModuleType) -> None:
    assert ss.parse_range("0-3") == [0, 1, 2, 3]
    assert ss.parse_range("5,2,59") == [5, 2, 59]
    for bad in ("a-b", "3-60", "-1", "", "7,x"):
        with pytest.raises(ConfigError, match="--poses"):
            ss.parse_range(bad)


def _row(i: int, flex: float, resisted: bool) -> dict[str, object]:
    return {
        "user": "user4",
        "pose_index": i,
        "pose": {"shoulder_flex": flex, "shoulder_rot": 0.0, "elbow_flex": 0.1 * i},
        "hand": [0.4 + 0.01 * i, -0.4, 0.6],
        "termination": "t_max" if resisted else ("safety_abort" if i == 7 else "converged"),
        "resisted": resisted,
        "jacket_on": i % 2 == 0,
    }


def _write(folder: Path, rows: list[dict[str, object]]) -> Path:
    folder.mkdir()
    (folder / "sweep.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return folder


def test_summary_ranges_and_flips(ss: ModuleType, tmp_path: Path) -> None:
    flexes = [-0.6, -0.7, -0.8, -0.9, -1.0, -1.1, -1.2, -1.3]
    rows = [_row(i, f, f > -0.85) for i, f in enumerate(flexes)]
    out = {"user": "user4", "pose_index": 8, "pose": None, "hand": [0.0, 0.0, 0.0]}
    a = _write(tmp_path / "a", [*rows, {**out, "termination": "start_out_of_reach"}])
    # A threshold on one joint separates them, so the tree predicts every left-out pose.
    assert ss.summarise([a]).splitlines()[2] == "| user4 | 9 | 8 | 3 | 1 | 4 | 1.00 | 0.62 |"
    table = ss.ranges([a], "user4")
    assert "| shoulder_flex | -0.800 / -0.700 / -0.600 | -1.300 / -1.100 / -0.900 |" in table
    assert "| hand x | 0.400 / 0.410 / 0.420 | 0.430 / 0.450 / 0.470 |" in table
    assert "shoulder_rot" not in table and "hand y" not in table  # constant: left out
    changed = [dict(r, resisted=not r["resisted"]) if r["pose_index"] == 3 else r for r in rows]
    assert ss.flips([a], [_write(tmp_path / "b", changed)]) == [("user4", 3, False, True)]
    # A variant profile's sweep of the same poses is matched pose by pose across the names.
    variant = [dict(r, user="user4-still") for r in changed]
    assert ss.flips([a], [_write(tmp_path / "c", variant)]) == [
        ("user4 / user4-still", 3, False, True)
    ]


def test_auc_by_hand(ss: ModuleType) -> None:
    # Resisting scores 2 and 4 against quiet 1 and 3: three of the four pairs are ordered.
    assert ss.auc(np.array([1.0, 2.0, 3.0, 4.0]), np.array([False, True, False, True])) == 0.75
    assert ss.auc(np.array([1.0, 1.0]), np.array([True, False])) == 0.5


def test_central_orders_poses_by_distance_from_the_start(ss: ModuleType, tmp_path: Path) -> None:
    # One Gaussian blob: the movement space has one component, whose mean is the hands' mean.
    hands = np.array([0.45, -0.4, 0.55]) + 0.05 * np.random.default_rng(3).standard_normal((60, 3))
    dist = np.linalg.norm(hands - hands.mean(axis=0), axis=1)
    far = dist > np.median(dist)
    rows = [
        {**_row(i, -0.6, bool(far[i])), "hand": hands[i].tolist(), "jacket_on": True}
        for i in range(60)
    ]
    folder = _write(tmp_path / "a", rows)
    (folder / "config.json").write_text(json.dumps({"trial": {"seed": 0}}))
    line = ss.central([folder], "user4")
    nearest = int(np.argmin(dist))
    assert line.startswith(f"user4: the start is nearest pose {nearest}; 0 of the 10 poses")
    assert "AUC 1.00, p = 0.000" in line
    # Poses missing: the fit would not be perception's, so it refuses.
    part = _write(tmp_path / "b", rows[:30])
    (part / "config.json").write_text(json.dumps({"trial": {"seed": 0}}))
    with pytest.raises(ConfigError, match="--central"):
        ss.central([part], "user4")


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--user", "user9", "--poses", "0"], "user6"),
        (["--poses", "60"], "--poses"),
        (["--summary", "nowhere"], "no sweep.jsonl"),
        (["--user-file", "nowhere.toml", "--poses", "0"], "user_file"),
    ],
)
def test_bad_input_exits_2_and_writes_nothing(
    ss: ModuleType,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    needle: str,
) -> None:
    out = tmp_path / "out"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.argv", ["start_sweep.py", *argv, "--out", str(out)])
    with pytest.raises(SystemExit) as err:
        ss.main()
    assert err.value.code == 2
    message = capsys.readouterr().err
    assert needle in message and "Traceback" not in message
    assert not out.exists()
