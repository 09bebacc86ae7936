"""experiments/towards_truth.py: does an update step towards the ground-truth path?"""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import pytest
from experiment_scripts import load_experiment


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
    cos = [cos for cos, _ in tt.updates(tmp_path)]
    assert cos == pytest.approx([1.0, -(2**-0.5)])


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
    assert [cos for cos, _ in got] == pytest.approx([1.0, -1.0, 1.0, -1.0])
    assert [change for _, change in got] == [5.5, -6.0, None, None]
