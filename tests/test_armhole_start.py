"""experiments/armhole_start.py: where each armhole started, against whether it ended on."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import pytest
from experiment_scripts import load_experiment

from dressing_sim.errors import DatasetError


@pytest.fixture(scope="module")
def hs() -> ModuleType:
    return load_experiment("armhole_start")


def _arm(side: str, on: bool, start: dict[str, float]) -> dict[str, object]:
    return {"side": side, "jacket_on": {"on": on}, "armhole_start": start}


def _start(to_hand: float, aim: float, across: float = 0.02) -> dict[str, float]:
    return {"to_hand": to_hand, "aim_to_hand": aim, "to_aim": to_hand - aim, "across_hand": across}


def _run(folder: Path) -> Path:
    records = [
        {
            "user": "user1",
            "seed": 0,
            "arms": [_arm("right", True, _start(-0.01, -0.02)), _arm("left", False, {})],
        },
        {"user": "user1", "seed": 1, "arms": [_arm("right", False, _start(-0.05, -0.02, 0.09))]},
        {"user": "user2", "seed": 0, "arms": [_arm("right", True, _start(-0.04, 0.00, 0.05))]},
        # From before across_hand was recorded: shown as "-", left out of its median.
        {
            "user": "user2",
            "seed": 1,
            "arms": [_arm("right", True, {"to_hand": 0.01, "aim_to_hand": -0.01, "to_aim": 0.02})],
        },
        # Before the field: skipped, not counted.
        {"user": "user3", "seed": 0, "arms": [{"side": "right", "jacket_on": {"on": True}}]},
    ]
    (folder / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return folder


def test_counts_and_medians_by_hand(hs: ModuleType, tmp_path: Path) -> None:
    got = hs.starts(_run(tmp_path))
    # Sorted by to_hand; the left arm (not attempted) and the record without the field left out.
    assert [(s.user, s.seed, s.on) for s in got] == [
        ("user1", 1, False),
        ("user2", 0, True),
        ("user1", 0, True),
        ("user2", 1, True),
    ]
    text = hs.summary(got, 0.03)
    assert "3 of 4 armholes ended on" in text
    assert "started more than 3.0 cm short of the hand: 1 of 2 on" in text
    assert "the rest: 2 of 2 on" in text
    # Medians over the three that ended on: to_hand of (-1, -4, +1), aim of (-2, 0, -1),
    # to_aim of (+1, -4, +2) and across_hand of (2, 5) cm.
    medians = {
        line.split("(")[0].strip(): line.split(")")[1].split()
        for line in text.splitlines()
        if "ended o" in line and "(" in line
    }
    assert medians == {
        "ended on": ["-1.0", "-1.0", "+1.0", "3.5"],
        "ended off": ["-5.0", "-2.0", "-3.0", "9.0"],
    }
    rows = hs.table(got).splitlines()
    assert rows[2] == "| user1 | 1 | right | -5.0 | -2.0 | -3.0 | 9.0 | no |"
    assert rows[-1] == "| user2 | 1 | right | +1.0 | -1.0 | +2.0 | - | yes |"


def test_a_folder_without_trials_is_an_error(hs: ModuleType, tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match=r"no trials\.jsonl"):
        hs.starts(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        hs.main([str(tmp_path)])
    assert exit_.value.code == 2
