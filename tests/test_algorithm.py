"""Algorithm 1 on small cases where the answer is known."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from probes import FieldProbe, disc_obstacle, no_force

from dressing_sim.errors import ConfigError, ProbeAborted
from dressing_sim.optim.algorithm import (
    OptimisationResult,
    OptimiserConfig,
    moves_waypoint,
    optimise_path,
)
from dressing_sim.optim.probe import ForceProbe, Resistance
from dressing_sim.optim.rules import RULES, Momentum, make_rule
from dressing_sim.synthetic.dataset import generate_pairs
from dressing_sim.synthetic.oracle import DistanceOracle

STRAIGHT = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])


def test_probes_implement_the_protocol() -> None:
    assert isinstance(FieldProbe(no_force), ForceProbe)
    assert isinstance(DistanceOracle(STRAIGHT), ForceProbe)


def test_no_resistance_leaves_the_path_unchanged_after_one_iteration() -> None:
    result = optimise_path(STRAIGHT, FieldProbe(no_force), make_rule("adam"))
    assert result.iterations == 1
    assert result.energies == [0.0]
    assert result.termination == "converged"
    assert result.detections == []
    np.testing.assert_array_equal(result.final_path, STRAIGHT)


def test_a_single_obstacle_adds_one_waypoint_that_moves_out_of_it() -> None:
    path = np.array([[0.0, 0.0], [2.0, 0.0]])
    probe = FieldProbe(disc_obstacle((1.0, -0.02), 0.04))
    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=5)
    result = optimise_path(path, probe, make_rule("adam"), config)
    first = [d for d in result.detections if d.iteration == 1]
    assert len(first) == 1
    assert len(result.paths[1]) == 3
    # Adam's first step is lr * sign(g) per axis; g points into the disc (down), so up.
    assert result.paths[1][1][1] == pytest.approx(first[0].point[1] + 0.1, abs=1e-6)
    assert result.termination == "converged"
    assert result.energies[-1] == 0.0


def test_energy_is_the_sum_of_detected_magnitudes() -> None:
    for pair in generate_pairs(5, 3):
        result = optimise_path(pair.initial, DistanceOracle(pair.optimal), make_rule("adam"))
        assert result.detections
        for t, energy in enumerate(result.energies, start=1):
            magnitudes = [d.magnitude for d in result.detections if d.iteration == t]
            assert energy == pytest.approx(sum(magnitudes), rel=1e-12, abs=0.0)
        # Each magnitude is the detected point's distance to the optimal path (the oracle's
        # force), measured here segment by segment, and is above tau_g.
        a, b = pair.optimal[:-1], pair.optimal[1:]
        for d in result.detections:
            u = np.clip(np.einsum("ij,ij->i", d.point - a, b - a) / np.sum((b - a) ** 2, 1), 0, 1)
            distance = np.linalg.norm(a + u[:, None] * (b - a) - d.point, axis=1).min()
            assert d.magnitude == pytest.approx(distance, abs=1e-12)
            assert d.magnitude > OptimiserConfig().tau_g


@pytest.mark.parametrize("method", list(RULES))
def test_endpoints_never_move(method: str) -> None:
    for pair in generate_pairs(8, 11):
        result = optimise_path(pair.initial, DistanceOracle(pair.optimal), make_rule(method))
        for path in result.paths:
            np.testing.assert_array_equal(path[0], pair.initial[0])
            np.testing.assert_array_equal(path[-1], pair.initial[-1])


def test_resistance_at_a_moving_goal_adds_it_once() -> None:
    # Resistance exactly at the middle waypoint (the first segment's goal) only.
    def at_middle(point: np.ndarray) -> np.ndarray:
        if np.allclose(point, [1.0, 0.0], atol=1e-12):
            return np.array([0.0, -1.0])
        return np.zeros(2)

    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=3)
    result = optimise_path(STRAIGHT, FieldProbe(at_middle), make_rule("sgd"), config)
    assert [len(p) for p in result.paths] == [3, 3, 3]
    np.testing.assert_allclose(result.paths[1][1], [1.0, 0.1])
    assert result.iterations == 2 and result.termination == "converged"


def test_resistance_at_the_fixed_final_goal_does_not_move_it() -> None:
    def at_end(point: np.ndarray) -> np.ndarray:
        return np.array([0.0, -1.0]) if point[0] >= 2.0 - 1e-12 else np.zeros(2)

    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=3)
    result = optimise_path(STRAIGHT, FieldProbe(at_end), make_rule("sgd"), config)
    assert result.termination == "t_max"
    for path in result.paths:
        np.testing.assert_array_equal(path, STRAIGHT)
    assert result.energies == [1.0, 1.0, 1.0]


class TrailingProbe(FieldProbe):
    """Returns where it lags behind (0.01 short of the goal), like the physics probe with
    ``resistance_point="gripper"``, and resists at every goal past x = 1.5."""

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        goal = np.asarray(goal, dtype=float)
        self.position = goal.copy()
        if goal[0] < 1.5:
            return None
        return Resistance(goal - [0.01, 0.0], np.array([0.0, -1.0]), 1.0, at_goal=True)


def test_a_resistance_at_the_fixed_final_goal_moves_no_waypoint() -> None:
    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=2)
    result = optimise_path(STRAIGHT, TrailingProbe(no_force), make_rule("sgd"), config)
    assert [d.segment for d in result.detections] == [1, 1]
    for d in result.detections:
        previous = result.paths[d.iteration - 1]
        # Recorded at the goal, which stays: "updated minus point" is the lag, not a step.
        np.testing.assert_array_equal(d.updated_point, STRAIGHT[-1])
        np.testing.assert_allclose(d.updated_point - d.point, [0.01, 0.0])
        assert not moves_waypoint(d.segment, d.updated_point, previous)
    for path in result.paths:
        np.testing.assert_array_equal(path, STRAIGHT)
    # Every detection of a run whose final goal never resists moved a waypoint.
    moved = optimise_path(STRAIGHT, FieldProbe(disc_obstacle((1.0, 0.05), 0.2)), make_rule("sgd"))
    assert moved.detections
    for d in moved.detections:
        assert moves_waypoint(d.segment, d.updated_point, moved.paths[d.iteration - 1])


def test_moments_start_from_the_previous_iteration_and_average_at_its_end() -> None:
    # Resistance at x = 0.5 (first segment) and x = 1.5 (second), with different forces.
    def two_bumps(point: np.ndarray) -> np.ndarray:
        if abs(point[0] - 0.5) < 1e-9:
            return np.array([0.0, 2.0])
        if abs(point[0] - 1.5) < 1e-9:
            return np.array([0.0, 4.0])
        return np.zeros(2)

    rule = Momentum()
    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=2)
    result = optimise_path(STRAIGHT, FieldProbe(two_bumps, step=0.5), rule, config)
    steps = [d.point - d.updated_point for d in result.detections]
    # Iteration 1: both start from u = 0, so delta = 0.1 * g (not momentum between them).
    np.testing.assert_allclose(steps[0], [0.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(steps[1], [0.0, 0.4], atol=1e-12)
    # u^1 = mean(0.2, 0.4) = 0.3; iteration 2's first detection: 0.9 * 0.3 + 0.1 * g.
    it2 = [d for d in result.detections if d.iteration == 2]
    assert it2, "the moved path should still meet a bump"
    expected = 0.9 * 0.3 + 0.1 * it2[0].force[1]
    np.testing.assert_allclose(it2[0].point - it2[0].updated_point, [0.0, expected], atol=1e-12)


def test_termination_t_max() -> None:
    pair = generate_pairs(1, 0)[0]
    config = OptimiserConfig(t_max=1)
    result = optimise_path(pair.initial, DistanceOracle(pair.optimal), make_rule("sgd"), config)
    assert result.iterations == 1
    assert result.termination == "t_max"


def test_termination_waypoint_limit_keeps_the_last_complete_path() -> None:
    # Momentum on pair 1 of seed 0 completes 9 iterations within 80 waypoints, and the tenth
    # grows past them: the run must keep iteration 9's path and its energies unchanged.
    pair = generate_pairs(2, 0)[1]
    rule = make_rule("momentum")
    limited = optimise_path(
        pair.initial, DistanceOracle(pair.optimal), rule, OptimiserConfig(max_waypoints=80)
    )
    assert limited.termination == "waypoint_limit"
    assert limited.iterations == 9
    free = optimise_path(pair.initial, DistanceOracle(pair.optimal), rule, OptimiserConfig(t_max=9))
    assert free.termination == "t_max" and len(free.paths) == 10
    assert len(limited.paths) == 10
    for a, b in zip(limited.paths, free.paths, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(limited.final_path, free.paths[-1])
    assert limited.energies == free.energies
    # The cut iteration's detections are kept after the complete ones.
    cut = [d for d in limited.detections if d.iteration == 10]
    assert cut and len(limited.detections) == len(free.detections) + len(cut)
    for a, b in zip(limited.detections, free.detections, strict=False):
        assert (a.iteration, a.segment, a.magnitude) == (b.iteration, b.segment, b.magnitude)
        np.testing.assert_array_equal(a.updated_point, b.updated_point)


def test_the_segment_bound_stops_a_probe_that_always_resists() -> None:
    def everywhere(point: np.ndarray) -> np.ndarray:
        return np.array([0.0, -1.0])

    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=1)
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    result = optimise_path(path, FieldProbe(everywhere), make_rule("sgd"), config)
    assert result.segment_bound_hits == 1
    assert len(result.detections) == math.ceil(1.0 / 0.05)
    np.testing.assert_array_equal(result.final_path[-1], [1.0, 0.0])


class AbortingProbe(FieldProbe):
    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        raise ProbeAborted("safety_abort", "force on the person above 35 N")


def test_a_probe_abort_becomes_the_termination_reason() -> None:
    result = optimise_path(STRAIGHT, AbortingProbe(no_force), make_rule("adam"))
    assert result.termination == "safety_abort"
    assert "35 N" in result.message
    assert result.iterations == 0
    np.testing.assert_array_equal(result.final_path, STRAIGHT)


class ResistThenAbortProbe(FieldProbe):
    """Resists at every move until the third, which aborts (a squeeze after two detections)."""

    def __init__(self) -> None:
        super().__init__(lambda p: np.array([0.0, -1.0]))
        self.calls = 0

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        self.calls += 1
        if self.calls == 3:
            raise ProbeAborted("safety_abort", "force on the person above 35 N")
        return super().move_towards(goal, threshold)


def test_an_abort_keeps_the_detections_of_the_iteration_it_cut_short() -> None:
    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=3)
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    result = optimise_path(path, ResistThenAbortProbe(), make_rule("sgd"), config)
    assert result.termination == "safety_abort"
    assert result.iterations == 0 and result.energies == []
    assert [d.iteration for d in result.detections] == [1, 1]
    assert [d.magnitude for d in result.detections] == [1.0, 1.0]
    assert json.loads(result.to_json())["detections"][1]["iteration"] == 1


class ScriptedProbe(FieldProbe):
    """Answers move_towards from a script: a force to resist with, None, or "abort"."""

    def __init__(self, script: list[object]) -> None:
        super().__init__(no_force)
        self.script = list(script)

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        self.moves.append(("towards", np.array(goal, dtype=float)))
        answer = self.script.pop(0)
        if answer == "abort":
            raise ProbeAborted("safety_abort", "squeeze")
        if answer is None:
            self.position = np.array(goal, dtype=float)
            return None
        force = np.asarray(answer, dtype=float)
        point = (self.position + np.asarray(goal)) / 2
        self.position = point
        return Resistance(point, force, float(np.linalg.norm(force)), at_goal=False)


def test_completed_iterations_are_not_recorded_twice_when_a_later_one_aborts() -> None:
    # Iteration 1: a 2 N resistance, then free; iteration 2: a 3 N one, then the abort.
    script: list[object] = [[0.0, -2.0], None, [0.0, -3.0], "abort"]
    config = OptimiserConfig(tau_g=0.5, tau_energy=0.0, t_max=5)
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    result = optimise_path(path, ScriptedProbe(script), make_rule("sgd"), config)
    assert result.termination == "safety_abort"
    assert result.energies == [2.0]
    assert [(d.iteration, d.magnitude) for d in result.detections] == [(1, 2.0), (2, 3.0)]


def test_same_inputs_give_bitwise_equal_results() -> None:
    for method in RULES:
        runs = [
            optimise_path(p.initial, DistanceOracle(p.optimal), make_rule(method)).to_json(
                include_time=False
            )
            for p in (generate_pairs(3, 7)[2], generate_pairs(3, 7)[2])
        ]
        assert runs[0] == runs[1]


def test_results_round_trip_through_json() -> None:
    pair = generate_pairs(1, 5)[0]
    result = optimise_path(pair.initial, DistanceOracle(pair.optimal), make_rule("adam"))
    again = OptimisationResult.from_dict(json.loads(result.to_json()))
    assert again.to_json() == result.to_json()
    assert again.iterations == result.iterations


@pytest.mark.parametrize(
    ("path", "field"),
    [
        ([[0.0, 0.0], [np.nan, 1.0]], "initial_path"),
        ([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]], "initial_path"),
        ([[0.0, 0.0]], "initial_path"),
        ([0.0, 1.0], "initial_path"),
    ],
)
def test_bad_initial_paths_name_the_field(path: list, field: str) -> None:
    with pytest.raises(ConfigError) as err:
        optimise_path(np.array(path), FieldProbe(no_force), make_rule("adam"))
    assert err.value.field == field


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"t_max": 0}, "t_max"),
        ({"tau_g": -1.0}, "tau_g"),
        ({"tau_energy": float("nan")}, "tau_energy"),
        ({"max_detections_per_segment": 0}, "max_detections_per_segment"),
        ({"max_waypoints": 1}, "max_waypoints"),
    ],
)
def test_bad_config_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ConfigError) as err:
        OptimiserConfig(**kwargs)
    assert err.value.field == field
