"""experiments/towards_truth.py: does an update step towards the ground-truth path?"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
from experiment_scripts import EXPERIMENTS, load_experiment


@pytest.fixture(scope="module")
def tt() -> ModuleType:
    return load_experiment("towards_truth")


def test_cosines_by_hand(tt: ModuleType, tmp_path: Path) -> None:
    # The truth is an L; a detection 0.1 m above its first leg is moved down (towards it),
    # one beside the corner is moved diagonally away, and one on the truth says nothing.
    truth = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    detections = [
        {"point": [0.5, 0.0, 0.1], "updated_point": [0.5, 0.0, 0.05]},
        {"point": [1.1, 0.5, 0.0], "updated_point": [1.2, 0.5, 0.1]},
        {"point": [0.3, 0.0, 0.0], "updated_point": [0.3, 0.2, 0.0]},
    ]
    record = {"arms": [{"truth": truth, "detections": detections}]}
    (tmp_path / "trials.jsonl").write_text(json.dumps(record) + "\n")
    got = tt.updates(tmp_path)
    assert [u.cos for u in got] == pytest.approx([1.0, -(2**-0.5)])
    assert [u.before for u in got] == pytest.approx([0.1, 0.1])
    assert [u.after for u in got] == pytest.approx([0.05, 0.05**0.5])
    assert [u.step for u in got] == pytest.approx([0.05, 0.02**0.5])


def test_updates_carry_the_change_they_were_detected_on(tt: ModuleType, tmp_path: Path) -> None:
    truth = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    detections = [
        {"point": [0.5, 0.0, 0.1], "updated_point": [0.5, 0.0, 0.05]},  # towards
        {"point": [0.5, 0.0, 0.1], "updated_point": [0.5, 0.0, 0.15]},  # away
    ]
    new = {"truth": truth, "detections": detections, "resistance_changes": [5.5, -6.0]}
    old = {"truth": truth, "detections": detections}  # a record from before the field
    lines = [json.dumps({"arms": [arm]}) for arm in (new, old)]
    (tmp_path / "trials.jsonl").write_text("\n".join(lines) + "\n")
    got = tt.updates(tmp_path)
    assert [u.cos for u in got] == pytest.approx([1.0, -1.0, 1.0, -1.0])
    assert [u.change for u in got] == [5.5, -6.0, None, None]


def test_a_step_towards_the_path_can_overshoot_it(tt: ModuleType, tmp_path: Path) -> None:
    # 2 cm above the truth, a 12 cm step straight down (SGD's 0.02 m/N x 6 N) points towards
    # the path and ends 10 cm beyond it; a 1 cm step ends closer.
    truth = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    detections = [
        {"point": [0.5, 0.0, 0.02], "updated_point": [0.5, 0.0, -0.10]},
        {"point": [0.5, 0.0, 0.02], "updated_point": [0.5, 0.0, 0.01]},
    ]
    record = {"optimiser": "sgd", "arms": [{"truth": truth, "detections": detections}]}
    (tmp_path / "trials.jsonl").write_text(json.dumps(record) + "\n")
    got = tt.updates(tmp_path)
    assert [u.cos for u in got] == pytest.approx([1.0, 1.0])
    assert [u.after < u.before for u in got] == [False, True]
    assert {u.optimiser for u in got} == {"sgd"}
    line = tt.summary("run", got)
    assert "2 updates, 2 towards the true path (100%)" in line
    assert "1 end closer to it (50%)" in line
    assert "median step 6.5 cm from 2.0 cm off" in line


def test_arms_adds_a_line_per_arm(tmp_path: Path) -> None:
    truth = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    towards = {"point": [0.5, 0.0, 0.1], "updated_point": [0.5, 0.0, 0.05]}
    away = {"point": [0.5, 0.0, 0.1], "updated_point": [0.5, 0.0, 0.15]}
    records = [
        {
            "user": "a",
            "trial": 0,
            "arms": [{"side": "right", "truth": truth, "detections": [towards]}],
        },
        {
            "user": "b",
            "trial": 3,
            "arms": [{"side": "right", "truth": truth, "detections": [away, towards]}],
        },
    ]
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    script = EXPERIMENTS / "towards_truth.py"
    done = subprocess.run(
        [sys.executable, str(script), "--arms", str(tmp_path)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith(f"{tmp_path}: 3 updates, 2 towards the true path (67%)")
    assert lines[1].startswith("  a trial 0 right: 1 updates, 1 towards the true path (100%)")
    assert lines[2].startswith("  b trial 3 right: 2 updates, 1 towards the true path (50%)")
    assert len(lines) == 3
    # In a comparison run each rule's arm is its own line.
    for record in records:
        record["optimiser"] = "sgd"
    records.append({**records[1], "optimiser": "adam"})
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    done = subprocess.run(
        [sys.executable, str(script), "--arms", str(tmp_path)], capture_output=True, text=True
    )
    arms = [line for line in done.stdout.splitlines() if " trial " in line]
    assert [line.split(":")[0] for line in arms] == [
        "  a trial 0 right (sgd)",
        "  b trial 3 right (sgd)",
        "  b trial 3 right (adam)",
    ]
