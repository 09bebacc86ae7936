"""experiments/backoff_forces.py: what backing off after an abort pressed on the person."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import pytest
from experiment_scripts import load_experiment

from dressing_sim.errors import DatasetError

AT = "safety_abort: abort: windowed wrist force 6.3 N, largest force on the person {:.1f} N (torso)"
BACK = "; backing off, the force on the person peaked at {:.1f} N ({})"


@pytest.fixture(scope="module")
def bf() -> ModuleType:
    return load_experiment("backoff_forces")


def _arm(termination: str, message: str, **fields: object) -> dict[str, object]:
    return {"termination": termination, "message": message, **fields}


def _run(folder: Path, arms: list[dict[str, object]]) -> Path:
    """A run folder of user1's Adam trials, one arm each."""
    lines = [json.dumps({"user": "user1", "optimiser": "adam", "arms": [a]}) for a in arms]
    (folder / "trials.jsonl").write_text("\n".join(lines) + "\n")
    return folder


def test_each_record_format_by_hand(bf: ModuleType, tmp_path: Path) -> None:
    arms = [
        # The field: it wins over the message, and names the most pressed part.
        _arm(
            "safety_abort",
            AT.format(36.0) + BACK.format(40.0, "torso"),
            peak_person_backoff={"torso": 40.04, "right_hand": 2.0},
        ),
        # Before the field: the message alone.
        _arm("safety_abort", AT.format(35.5) + BACK.format(30.2, "right_hand")),
        # The gripper had not moved: the field is empty, nothing pressed.
        _arm("safety_abort", AT.format(35.2), peak_person_backoff={}),
        # Before the back-off was reported at all: unknown, not zero.
        _arm("safety_abort", AT.format(41.0)),
        # Not an abort: ignored.
        _arm("converged", "", peak_person_backoff={}),
    ]
    got = bf.aborts(_run(tmp_path, arms))
    assert [(a.at_abort, a.backing_off, a.backing_off_part) for a in got] == [
        (36.0, 40.04, "torso"),
        (35.5, 30.2, "right_hand"),
        (35.2, 0.0, ""),
        (41.0, None, ""),
    ]
    text = bf.summary(got, 35.0)
    assert "4 aborts, a median 35.8 N on the person at the abort" in text
    assert "1 from before the back-off was recorded" in text
    assert "backing off: a median 30.2 N, at most 40.0 N" in text
    assert "harder than at the abort in 1 of 3 (by 4.0 N)" in text
    assert "above the abort tier (35 N) in 1" in text
    assert "on the part that aborted in 1" in text


def test_a_folder_without_trials_is_an_error(bf: ModuleType, tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match=r"no trials\.jsonl"):
        bf.aborts(tmp_path)


def test_the_same_abort_in_two_runs_counts_once(bf: ModuleType) -> None:
    # One from the message (0.1 N), one from the field: the same trial.
    a = bf.Abort("user5", "rmsprop", 35.3, "right_upper_arm", 35.8, "right_upper_arm")
    b = a._replace(backing_off=35.81)
    c = a._replace(user="user1")
    assert bf.distinct([a, b, c]) == [a, c]
    # Another rule with the same first step gives the same trial; the copy that says where
    # the retreat ended is kept, wherever it comes.
    d = a._replace(optimiser="adagrad", retreat={"person_end": {"torso": 1.0}})
    assert bf.distinct([a, d, c]) == [d, c]
    assert bf.distinct([d, a]) == [d]
    # A different force is a different trial.
    assert len(bf.distinct([a, a._replace(at_abort=35.4)])) == 2


def test_where_the_retreat_ended_by_hand(bf: ModuleType, tmp_path: Path) -> None:
    arms = [
        _arm(
            "safety_abort",
            AT.format(36.0),
            peak_person_backoff={"torso": 36.5, "right_hand": 1.0},
            backoff={
                "commanded": 0.05,
                "travel": 0.012,
                "lag_start": 0.031,
                "lag_end": 0.002,
                "ticks": 50,
                "above_abort": 2,
                "person_end": {"torso": 16.0, "right_hand": 1.0},
                "sources_start": {"cloth": 2.0, "robot": 30.0},
                "sources_end": {"cloth": 1.0, "robot": 14.0},
            },
        ),
        _arm(
            "safety_abort",
            AT.format(35.5),
            peak_person_backoff={"right_upper_arm": 36.2},
            backoff={
                "commanded": 0.03,
                "travel": 0.02,
                "lag_start": 0.005,
                "lag_end": 0.004,
                "ticks": 30,
                "above_abort": 7,
                "person_end": {"right_upper_arm": 36.0},
                "sources_start": {"cloth": 20.0, "robot": 5.0},
                "sources_end": {"cloth": 25.0, "robot": 3.0},
            },
        ),
        # Before the field: counted above, not here.
        _arm("safety_abort", AT.format(41.0), peak_person_backoff={"torso": 40.0}),
    ]
    got = bf.aborts(_run(tmp_path, arms))
    assert [a.at_end for a in got] == [16.0, 36.0, None]
    text = bf.summary(got, 35.0)
    assert "at the retreat's last tick (2 recorded): a median 26.0 N, 16.0-36.0 N" in text
    assert "lower than at the abort in 1, still above the abort tier in 1" in text
    assert "the gripper moved a median 1.6 cm (1.2-2.0) of the 4.0 cm commanded" in text
    assert "it lagged its target by a median 1.8 cm (0.5-3.1) at the abort, 0.3 cm at" in text
    assert "ticks above the abort tier: some in 2; at most 7 of 30, 9 of 80 in all" in text
    assert (
        "at the abort, normal force on the person from the robot a median 17.5 N, "
        "from the cloth 11.0 N; the robot's the larger in 1"
    ) in text
    assert "at the last tick, normal force on the person from the robot a median 8.5 N, " in text
    assert "from the cloth 13.0 N; the robot's the larger in 1" in text
