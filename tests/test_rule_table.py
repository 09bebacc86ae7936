"""experiments/rule_table.py: each rule's arm per user, and the counts docs/physics.md quotes."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import pytest
from experiment_scripts import load_experiment

from dressing_sim.errors import DatasetError


@pytest.fixture(scope="module")
def rt() -> ModuleType:
    return load_experiment("rule_table")


def _arm(
    termination: str, iterations: int, initial: float, final: float, side: str = "right"
) -> dict[str, object]:
    return {
        "side": side,
        "termination": termination,
        "optimised": termination != "skipped",
        "iterations": iterations,
        "error_initial": {"mean": initial},
        "error_final": {"mean": final},
    }


def _run(folder: Path, records: list[dict[str, object]], config: dict[str, object]) -> Path:
    folder.mkdir()
    (folder / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    (folder / "config.json").write_text(json.dumps(config))
    return folder


def _record(user: str, seed: int, rule: str, right: dict[str, object]) -> dict[str, object]:
    return {
        "user": user,
        "seed": seed,
        "optimiser": rule,
        "arms": [right, _arm("skipped", 0, 0.2, 0.2, side="left")],
    }


def test_cells_and_counts_by_hand(rt: ModuleType, tmp_path: Path) -> None:
    records = [
        _record("user10", 0, "mine", _arm("converged", 2, 0.05, 0.04)),
        _record("user10", 0, "sgd", _arm("safety_abort", 0, 0.05, 0.05)),
        _record("user2", 0, "sgd", _arm("t_max", 8, 0.07, 0.0705)),
        _record("user2", 0, "adam", _arm("safety_abort", 3, 0.07, 0.0699)),
    ]
    run = _run(
        tmp_path / "a",
        records,
        {
            "trial": {"optimiser": "sgd", "learning_rate": 0.02, "force": {"detect": "rising"}},
            "learning_rates": {"sgd": 0.004, "adam": 0.02},
        },
    )
    table = rt.cells(run)
    # user2 before user10; built-in rules in their order, then the user's own (whose rate
    # this config does not give).
    assert rt.markdown(table).splitlines() == [
        "| user | adam, 0.02 | sgd, 0.004 | mine |",
        "|---|---|---|---|",
        "| user2 | abort 3: 0.070 -> 0.070 | t_max 8: 0.070 -> 0.070 |  |",
        "| user10 |  | abort 0: 0.050 -> 0.050 | converged 2: 0.050 -> 0.040 |",
    ]
    # Lowered compares the unrounded errors: 0.0699 is, 0.0705 is not.
    assert rt.counts(table) == {
        "adam, 0.02": (1, 1, 1),
        "sgd, 0.004": (0, 1, 2),
        "mine": (1, 0, 1),
    }
    config = json.loads((run / "config.json").read_text())
    assert rt.resistance_test(config) == "rising"
    # One rule's run: its rate is the trial's.
    assert rt.rates({"trial": {"optimiser": "rmsprop", "learning_rate": 0.002}}) == {
        "rmsprop": 0.002
    }


def test_one_rule_per_run_merges_by_test(rt: ModuleType, tmp_path: Path) -> None:
    sgd = _run(
        tmp_path / "sgd",
        [_record("user1", 0, "sgd", _arm("converged", 2, 0.05, 0.04))],
        {"trial": {"optimiser": "sgd", "learning_rate": 0.004}},
    )
    sgd_signed = _run(
        tmp_path / "sgd-signed",
        [_record("user1", 0, "sgd", _arm("t_max", 8, 0.05, 0.03))],
        {"trial": {"optimiser": "sgd", "learning_rate": 0.004, "force": {"direction": "signed"}}},
    )
    rms = _run(
        tmp_path / "rms",
        [_record("user1", 0, "rmsprop", _arm("safety_abort", 1, 0.05, 0.06))],
        {"trial": {"optimiser": "rmsprop", "learning_rate": 0.002}},
    )
    paper = rt.merge([rt.cells(sgd), rt.cells(rms)])
    assert rt.markdown(paper).splitlines()[0] == "| user | sgd, 0.004 | rmsprop, 0.002 |"
    by_test = {"paper": paper, "signed": rt.cells(sgd_signed)}
    assert rt.summary(by_test).splitlines() == [
        "| rule and rate | lowered: paper / signed | aborts: paper / signed | arms |",
        "|---|---|---|---|",
        "| sgd, 0.004 | 1 / 1 | 0 / 0 | 1 / 1 |",
        "| rmsprop, 0.002 | 0 / - | 1 / - | 1 / - |",
    ]
    with pytest.raises(DatasetError, match=r"hold user1 seed 0 sgd, 0\.004: give them"):
        rt.merge([rt.cells(sgd), rt.cells(sgd)])


def test_several_seeds_name_the_seed(rt: ModuleType, tmp_path: Path) -> None:
    run = _run(
        tmp_path / "a",
        [
            _record("user4", 1, "adam", _arm("converged", 1, 0.08, 0.07)),
            _record("user4", 0, "adam", _arm("converged", 1, 0.08, 0.09)),
        ],
        {},
    )
    rows = rt.markdown(rt.cells(run)).splitlines()[2:]
    assert [r.split(" | ")[0] for r in rows] == ["| user4 seed 0", "| user4 seed 1"]
    # Without a config.json the rates are unknown, and the test is the paper's.
    assert rt.rates({}) == {} and rt.resistance_test({}) == "paper"


def test_the_same_trial_twice_is_an_error(rt: ModuleType, tmp_path: Path) -> None:
    record = _record("user1", 0, "adam", _arm("converged", 1, 0.05, 0.04))
    run = _run(tmp_path / "a", [record, record], {})
    with pytest.raises(DatasetError, match="user1 seed 0 adam appears twice"):
        rt.cells(run)


def test_a_folder_without_trials_is_an_error(rt: ModuleType, tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match=r"no trials\.jsonl"):
        rt.cells(tmp_path)
