"""The path-iteration figure (the paper's Fig. 3 in physics): its frame and what it draws."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dressing_sim.dressing.figures import (
    _first_trials,
    arm_frame,
    plot_path_iterations,
    to_arm_frame,
)


def test_the_arm_frame_by_hand() -> None:
    # Hand at (1, 1, 1), shoulder 0.3 m along +y and 0.4 m up: along = +y, across = z x y = -x.
    truth = np.array([[1.0, 1.0, 1.0], [1.0, 1.1, 1.2], [1.0, 1.3, 1.4]])
    origin, rows = arm_frame(truth)
    np.testing.assert_array_equal(origin, truth[0])
    np.testing.assert_allclose(rows, [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], atol=1e-15)
    q = to_arm_frame(np.array([[2.0, 3.0, 4.0]]), truth)
    np.testing.assert_allclose(q, [[2.0, -1.0, 3.0]], atol=1e-15)
    ends = to_arm_frame(truth, truth)
    np.testing.assert_allclose(ends[0], 0.0, atol=1e-15)
    assert ends[-1, 1] == pytest.approx(0.0, abs=1e-15)  # the shoulder is straight along
    assert ends[-1, 0] == pytest.approx(0.3) and ends[-1, 2] == pytest.approx(0.4)


def test_the_frame_is_orthonormal_and_survives_a_vertical_arm() -> None:
    rng = np.random.default_rng(0)
    for truth in (rng.normal(size=(5, 3)), np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]])):
        _, rows = arm_frame(truth)
        np.testing.assert_allclose(rows @ rows.T, np.eye(3), atol=1e-12)
        assert np.all(np.isfinite(rows))


def _arm(side: str, paths: int, detections: int = 0) -> dict[str, Any]:
    truth = [[0.0, 0.0, 0.0], [0.2, 0.0, 0.2], [0.3, 0.0, 0.45]]
    w = [[0.0, 0.0, 0.0], [0.2, 0.0, 0.1], [0.3, 0.0, 0.35]]
    return {
        "side": side,
        "termination": "converged" if paths > 1 else "unreachable",
        "truth": truth,
        "paths": [w] * paths,
        "energies": [6.0] * (paths - 1),
        "detections": [{"point": [0.25, 0.0, 0.2]}] * detections,
    }


def _record(user: str, optimiser: str, trial: int, left_paths: int = 1) -> dict[str, Any]:
    arms = [_arm("right", 3, 2), _arm("left", left_paths)]
    return {"user": user, "optimiser": optimiser, "trial": trial, "arms": arms}


def test_one_row_per_user_and_rule_from_its_first_trial() -> None:
    records = [
        _record("user2", "adam", 1),
        _record("user1", "sgd", 0),
        _record("user2", "adam", 0),
        _record("user1", "adam", 4),
        _record("random10", "adam", 0),
        _record("random2", "adam", 0),
    ]
    rows = _first_trials(records)
    assert [(r["user"], r["optimiser"], r["trial"]) for r in rows] == [
        ("random2", "adam", 0),
        ("random10", "adam", 0),
        ("user1", "adam", 4),
        ("user1", "sgd", 0),
        ("user2", "adam", 0),
    ]


def test_the_left_arm_is_drawn_only_when_some_row_dressed_it(tmp_path: Path) -> None:
    path = tmp_path / "paths.png"
    assert plot_path_iterations([_record("user1", "adam", 0)], path) == ["right"]
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    both = [_record("user1", "adam", 0), _record("user2", "adam", 0, left_paths=2)]
    assert plot_path_iterations(both, path) == ["right", "left"]
    assert [p.name for p in tmp_path.iterdir()] == ["paths.png"]  # no temporary file left
