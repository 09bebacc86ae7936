"""experiments/compare_runs.py: pairing two runs' trials and counting what changed."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
from experiment_scripts import load_experiment

from dressing_sim.errors import DatasetError


@pytest.fixture(scope="module")
def cr() -> ModuleType:
    return load_experiment("compare_runs")


def _record(user: str, seed: int, on: bool, detections: int, termination: str) -> dict[str, Any]:
    arms = [
        {"side": "right", "termination": termination, "detections": [{}] * detections},
        {"side": "left", "termination": "unreachable", "detections": []},
    ]
    ends = {"right": {"on": on}, "left": {"on": False}}
    return {"user": user, "seed": seed, "optimiser": "adam", "arms": arms, "jacket_on_end": ends}


def _run(folder: Path, records: list[dict[str, Any]]) -> Path:
    folder.mkdir()
    (folder / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return folder


def test_counts_and_changes(cr: ModuleType, tmp_path: Path) -> None:
    a = _run(
        tmp_path / "a",
        [
            _record("user1", 0, True, 0, "converged"),
            _record("user1", 1, False, 0, "converged"),
            _record("user4", 0, False, 3, "t_max"),
        ],
    )
    b = _run(
        tmp_path / "b",
        [
            _record("user1", 0, True, 0, "converged"),
            _record("user1", 1, True, 0, "converged"),
            _record("user4", 0, False, 1, "safety_abort"),
            _record("user5", 0, True, 0, "converged"),  # only in b: counted, not paired
        ],
    )
    oa, ob = cr.outcomes(a), cr.outcomes(b)
    assert cr.counts(oa) == "3 right arms: armhole on 1, met resistance 1, safety aborts 0"
    assert cr.counts(ob) == "4 right arms: armhole on 3, met resistance 1, safety aborts 1"
    diff = cr.changes(oa, ob)
    assert diff["on"] == [(("user1", 1, "adam", "right"), False, True)]
    assert diff["resisted"] == []  # three detections and one are both "met resistance"
    assert diff["termination"] == [(("user4", 0, "adam", "right"), "t_max", "safety_abort")]


def test_a_side_may_be_several_folders_but_not_twice_the_same_trial(
    cr: ModuleType, tmp_path: Path
) -> None:
    a = _run(tmp_path / "a", [_record("user1", 0, True, 0, "converged")])
    b = _run(tmp_path / "b", [_record("user1", 1, False, 2, "t_max")])
    both = cr.outcomes(a, b)
    assert cr.counts(both) == "2 right arms: armhole on 1, met resistance 1, safety aborts 0"
    with pytest.raises(DatasetError, match="appears twice"):
        cr.outcomes(a, a)
