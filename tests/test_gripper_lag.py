"""experiments/gripper_lag.py: how far the gripper trails its target, from the records."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
from experiment_scripts import EXPERIMENTS, load_experiment

from dressing_sim.dressing.rig import Tracking


@pytest.fixture(scope="module")
def gl() -> ModuleType:
    return load_experiment("gripper_lag")


def _phase(ticks: int, lag: float, behind: float = 0.0) -> dict[str, float]:
    summary = Tracking().to_dict()["watched"]
    summary["ticks"] = ticks
    for q in ("median", "p90", "max"):
        summary[f"lag_{q}"] = summary[f"servo_{q}"] = lag
        summary[f"behind_{q}"] = behind
    return summary


def _arm(watched: dict[str, float], **fields: object) -> dict[str, object]:
    idle = Tracking().to_dict()["unwatched"]
    arm: dict[str, object] = {"detections": [], "resistance_grippers": []}
    arm.update(fields)
    arm["tracking"] = {"watched": watched, "unwatched": idle}
    return arm


def _run(folder: Path, arms: list[dict[str, object]]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    lines = [json.dumps({"user": "user1", "arms": [a]}) for a in arms]
    (folder / "trials.jsonl").write_text("\n".join(lines) + "\n")
    return folder


def test_figures_by_hand(gl: ModuleType, tmp_path: Path) -> None:
    arms = [
        # Two resistances: 3-4-5 and 0-0-1 cm from the returned point.
        _arm(
            _phase(100, 0.02, 0.01),
            detections=[{"point": [0.03, 0.04, 0.0]}, {"point": [0.0, 0.0, 1.01]}],
            resistance_grippers=[[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        _arm(_phase(50, 0.04, 0.03), backoff={"lag_start": 0.025}),
        _arm(_phase(0, 0.0)),  # did not move: not counted
        {"detections": []},  # a record from before the field: skipped
    ]
    got = gl.arms(_run(tmp_path, arms))
    assert len(got) == 3
    assert gl.resistance_lags(got[0]) == pytest.approx([0.05, 0.01])
    text = gl.summary(got)
    head = "watched motions, 2 arms, 150 ticks: the arms' median distance 3.00 cm (2.00-4.00)"
    assert head in text
    assert "largest 4.00 cm" in text
    assert "of the servos' 3.00 cm (2.00-4.00), along the motion (behind) 2.00 cm" in text
    assert "90th percentiles of IK's part 0.00 cm (0.00-0.00), of the servos' 3.00 cm" in text
    assert "largest 0.00 and 4.00 cm" in text
    assert "unwatched motions: none" in text
    assert "at 2 resistances: the gripper 3.00 cm (1.00-5.00) from the returned point" in text
    assert "at 1 safety aborts: 2.50 cm (2.50-2.50) from its target" in text


def test_a_folder_without_trials_exits_2(tmp_path: Path) -> None:
    script = EXPERIMENTS / "gripper_lag.py"
    done = subprocess.run(
        [sys.executable, str(script), str(tmp_path)], capture_output=True, text=True
    )
    assert done.returncode == 2
    assert "no trials.jsonl here" in done.stderr
    assert "Traceback" not in done.stderr
