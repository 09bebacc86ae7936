"""experiments/towards_truth.py: does an update step towards the ground-truth path?"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
from experiment_scripts import EXPERIMENTS, load_experiment
from probes import FieldProbe, no_force

from dressing_sim.dressing.trial import det_to_dict
from dressing_sim.optim.algorithm import OptimiserConfig, optimise_path
from dressing_sim.optim.probe import Resistance
from dressing_sim.optim.rules import Adam


@pytest.fixture(scope="module")
def tt() -> ModuleType:
    return load_experiment("towards_truth")


W0 = [[0.0, 0.0, 0.2], [0.5, 0.0, 0.2], [2.0, 0.0, 0.2]]


def arm(truth: list[list[float]], detections: list[dict[str, Any]], **more: Any) -> dict[str, Any]:
    """A trial's arm: each detection in W0's first segment, unless it says otherwise."""
    return {
        "truth": truth,
        "paths": [W0],
        "detections": [{"iteration": 1, "segment": 0, **d} for d in detections],
        **more,
    }


def test_cosines_by_hand(tt: ModuleType, tmp_path: Path) -> None:
    # The truth is an L; a detection 0.1 m above its first leg is moved down (towards it),
    # one beside the corner is moved diagonally away, and one on the truth says nothing.
    truth = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    detections = [
        {"point": [0.5, 0.0, 0.1], "updated_point": [0.5, 0.0, 0.05]},
        {"point": [1.1, 0.5, 0.0], "updated_point": [1.2, 0.5, 0.1]},
        {"point": [0.3, 0.0, 0.0], "updated_point": [0.3, 0.2, 0.0]},
    ]
    record = {"arms": [arm(truth, detections)]}
    (tmp_path / "trials.jsonl").write_text(json.dumps(record) + "\n")
    got, at_end = tt.updates(tmp_path)
    assert at_end == 0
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
    new = arm(truth, detections, resistance_changes=[5.5, -6.0])
    old = arm(truth, detections)  # a record from before the field
    lines = [json.dumps({"arms": [a]}) for a in (new, old)]
    (tmp_path / "trials.jsonl").write_text("\n".join(lines) + "\n")
    got, _ = tt.updates(tmp_path)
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
    record = {"optimiser": "sgd", "arms": [arm(truth, detections)]}
    (tmp_path / "trials.jsonl").write_text(json.dumps(record) + "\n")
    got, _ = tt.updates(tmp_path)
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
            "arms": [arm(truth, [towards], side="right")],
        },
        {
            "user": "b",
            "trial": 3,
            "arms": [arm(truth, [away, towards], side="right")],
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


def test_a_resistance_at_the_fixed_final_waypoint_is_no_update(
    tt: ModuleType, tmp_path: Path
) -> None:
    # W0's last waypoint stays put; a gripper 3 cm short of it, "updated" to it, steps nowhere.
    truth = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    detections = [
        {"point": [0.3, 0.0, 0.2], "updated_point": [0.3, 0.0, 0.15]},
        {"segment": 1, "point": [1.97, 0.0, 0.2], "updated_point": W0[-1]},
        # In the last segment but moved: an update.
        {"segment": 1, "point": [1.5, 0.0, 0.2], "updated_point": [1.5, 0.0, 0.25]},
    ]
    (tmp_path / "trials.jsonl").write_text(json.dumps({"arms": [arm(truth, detections)]}) + "\n")
    got, at_end = tt.updates(tmp_path)
    assert at_end == 1
    assert [u.cos for u in got] == pytest.approx([1.0, -1.0])
    done = subprocess.run(
        [sys.executable, str(EXPERIMENTS / "towards_truth.py"), str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert done.stdout.splitlines()[0] == (
        f"{tmp_path}: 1 resistances at the fixed final waypoint (no update) left out"
    )


class Scripted(FieldProbe):
    """Resists at the origin with each force of iteration 1, then with iteration 2's, and
    never otherwise (an iteration starts with a relocation to the path's fixed start)."""

    def __init__(self, first: list[list[float]], second: list[list[float]]) -> None:
        super().__init__(no_force, dim=3)
        self.forces, self.second, self.starts = list(first), list(second), 0

    def move_to(self, point: np.ndarray) -> None:
        if np.array_equal(point, W0[0]):
            self.starts += 1
            if self.starts == 2:
                self.forces = self.second
        super().move_to(point)

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        if not self.forces:
            return super().move_towards(goal, threshold)
        g = np.asarray(self.forces.pop(0), dtype=float)
        return Resistance(np.zeros(3), g, float(np.linalg.norm(g)))


def _adam_run(tmp_path: Path, forces: list[list[float]], truth: list[list[float]]) -> None:
    """A run whose detections are Algorithm 1's own, with Adam at 0.02 m: iteration 1 meets
    forces[:-1], iteration 2 forces[-1]."""
    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=2)
    probe = Scripted(forces[:-1], forces[-1:])
    result = optimise_path(np.asarray(W0), probe, Adam(learning_rate=0.02), config)
    assert [d.iteration for d in result.detections] == [1] * (len(forces) - 1) + [2]
    arm_record = {
        "truth": truth,
        "paths": [p.tolist() for p in result.paths],
        "detections": [det_to_dict(d) for d in result.detections],
    }
    record = {"optimiser": "adam", "arms": [arm_record]}
    (tmp_path / "trials.jsonl").write_text(json.dumps(record) + "\n")
    config_file = {"trial": {"optimiser": "adam", "learning_rate": 0.02}}
    (tmp_path / "config.json").write_text(json.dumps(config_file))


# A vertical true path at (1, 1.2): from the origin the way back is (1, 1.2, 0).
BESIDE = [[1.0, 1.2, -1.0], [1.0, 1.2, 1.0]]


def test_why_sorts_the_steps_away_by_hand(tt: ModuleType, tmp_path: Path) -> None:
    forces = [
        [-1.0, -1.0, 0.0],  # -g and Adam's first step (2 cm along sign(-g)) go towards
        [10.0, 0.0, 0.0],  # -g = (-10, 0, 0) goes away
        [-3.0, 1.5, 0.0],  # -g = (3, -1.5, 0) towards (1.2 > 0); sign(-g) . back = -0.2
        # Iteration 2: -g and sign(-g) = (0, 1, 0) towards, but Adam's moments from
        # iteration 1, m = 0.1 (2, 0.17, 0) and v led by the 10 N, step along (-0.94, -0.43).
        [0.0, -0.01, 0.0],
    ]
    _adam_run(tmp_path, forces, BESIDE)
    got, at_end = tt.updates(tmp_path, why=True)
    assert at_end == 0
    assert [u.why for u in got] == [None, tt.WHY[0], tt.WHY[1], tt.WHY[2]]
    assert tt.why_line(got) == (
        "3 away: the force points away 1, the rule's first step turns it 1, "
        "the rule's state turns it 1"
    )
    # Without --why nothing is replayed and no reason given.
    assert {u.why for u in tt.updates(tmp_path)[0]} == {None}


def test_why_refuses_a_run_it_cannot_replay(tmp_path: Path) -> None:
    _adam_run(tmp_path, [[-1.0, -1.0, 0.0], [0.0, -0.01, 0.0]], BESIDE)
    record = json.loads((tmp_path / "trials.jsonl").read_text())
    record["arms"][0]["detections"][1]["updated_point"][0] += 1e-9
    (tmp_path / "trials.jsonl").write_text(json.dumps(record) + "\n")
    script = [sys.executable, str(EXPERIMENTS / "towards_truth.py"), "--why", str(tmp_path)]
    done = subprocess.run(script, capture_output=True, text=True)
    assert done.returncode == 2
    assert "adam does not replay iteration 2's update" in done.stderr
    assert "Traceback" not in done.stderr
    (tmp_path / "config.json").unlink()
    done = subprocess.run(script, capture_output=True, text=True)
    assert done.returncode == 2
    assert "no config.json, so the rules' learning rates are unknown" in done.stderr
