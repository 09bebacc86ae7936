"""experiments/path_deviation.py: sampling along a path and the distance to the true path."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from experiment_scripts import load_experiment

from dressing_sim.errors import DatasetError


@pytest.fixture(scope="module")
def dev() -> ModuleType:
    return load_experiment("path_deviation")


def test_samples_keep_the_ends_and_the_spacing(dev: ModuleType) -> None:
    line = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.3, 0.25, 0.1]])
    s = dev.sample_polyline(line, 0.01)
    assert np.array_equal(s[0], line[0]) and np.allclose(s[-1], line[-1])
    assert np.linalg.norm(np.diff(s, axis=0), axis=1).max() <= 0.01 + 1e-12
    # The project's distance expands |p - a - s ab|^2, which rounds to nanometres on the line.
    assert np.allclose(dev.distances_to_polyline(s, line), 0.0, atol=1e-8)
    assert any(np.allclose(p, line[1]) for p in s)  # corners are kept


def test_distances_by_hand(dev: ModuleType) -> None:
    line = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    pts = np.array([[0.5, 0.3, 0.0], [-0.4, 0.0, 0.3], [1.0, 0.0, -0.2]])
    np.testing.assert_allclose(dev.distances_to_polyline(pts, line), [0.3, 0.5, 0.2])


def test_a_parallel_path_deviates_by_its_offset(dev: ModuleType) -> None:
    truth = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [0.4, 0.1, 0.0]])
    assert dev.mean_deviation(truth + np.array([0.0, 0.0, 0.05]), truth, 0.01) == pytest.approx(
        0.05
    )


def test_waypoints_on_the_truth_do_not_make_the_path_true(dev: ModuleType) -> None:
    # The diagonal of an L has both waypoints on the L (the paper's error: 0) and lies
    # min(t, 1 - t) from it, 0.25 m on average.
    truth = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    path = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    assert np.allclose(dev.distances_to_polyline(path, truth), 0.0)
    assert dev.mean_deviation(path, truth, 0.001) == pytest.approx(0.25, abs=1e-3)


def test_a_failed_trial_without_arms_is_skipped_and_a_missing_run_refused(
    dev: ModuleType, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    truth = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    arm = {"side": "right", "truth": truth, "initial_path": [[0.0, 0.1, 0.0], [1.0, 0.1, 0.0]]}
    records = [{"user": "u", "arms": []}, {"user": "u", "arms": [arm]}]
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    dev.w0_by_user(tmp_path, 0.01)
    assert "u (1 arms): W0 from the true path 0.100 m on average" in capsys.readouterr().out
    with pytest.raises(DatasetError, match=r"no trials\.jsonl"):
        dev.w0_by_user(tmp_path / "mistyped", 0.01)
