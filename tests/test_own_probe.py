"""A force probe of your own (experiments/probes/wall.py) drives the unchanged Algorithm 1."""

from __future__ import annotations

import math
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from experiment_scripts import load_experiment

import dressing_sim as ds

ROOT = Path(__file__).resolve().parents[1]
W0 = np.array([[0.0, 0.0], [0.5, -0.3], [1.0, 0.0]])


@pytest.fixture(scope="module")
def wall() -> ModuleType:
    return load_experiment("probes/wall")


def test_the_wall_is_a_force_probe(wall: ModuleType) -> None:
    assert isinstance(wall.Wall(), ds.ForceProbe)


def test_the_first_resistance_and_adams_first_step_by_hand(wall: ModuleType) -> None:
    config = ds.OptimiserConfig(t_max=1)
    result = ds.optimise_path(W0, wall.Wall(), ds.Adam(learning_rate=0.1), config)
    first = result.detections[0]
    # Segment 0 is 0.583 long: 12 planned points; point k is 0.025 k deep, so k = 1 is the
    # first deeper than tau_g = 0.02.
    np.testing.assert_allclose(first.point, [0.5 / 12, -0.025], atol=1e-15)
    np.testing.assert_allclose(first.force, [0.0, -0.025], atol=1e-15)
    assert first.magnitude == pytest.approx(0.025, abs=1e-15)
    # Adam's bias-corrected first step is m_hat = g, v_hat = g^2, so per axis the rate times
    # |g| / (|g| + eps): the sign, less eps's share, and 0 for g = 0.
    step = 0.1 * 0.025 / (0.025 + 1e-8)
    np.testing.assert_allclose(first.updated_point, [0.5 / 12, -0.025 + step], atol=1e-15)
    np.testing.assert_array_equal(result.final_path[1], first.updated_point)


@pytest.mark.parametrize("rule", sorted(ds.RULES))
def test_algorithm_1_invariants_against_the_wall(wall: ModuleType, rule: str) -> None:
    result = ds.optimise_path(
        W0, wall.Wall(), ds.make_rule(rule, learning_rate=0.1), ds.OptimiserConfig()
    )
    assert result.termination == "converged"
    for path in result.paths:
        np.testing.assert_array_equal(path[0], W0[0])
        np.testing.assert_array_equal(path[-1], W0[-1])
    for t, energy in enumerate(result.energies, start=1):
        found = [d.magnitude for d in result.detections if d.iteration == t]
        assert energy == pytest.approx(math.fsum(found), rel=1e-12, abs=0.0)
        assert all(m > 0.02 for m in found)
    assert result.energies[-1] <= 0.05
    assert wall.deepest(result.final_path, wall.Wall()) < wall.deepest(W0, wall.Wall())


def test_the_script_prints_a_line_per_rule(
    wall: ModuleType, capsys: pytest.CaptureFixture[str]
) -> None:
    assert wall.main([]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("W0 goes 0.300 into the wall")
    assert sorted(line.split()[0] for line in lines[1:]) == sorted(ds.RULES)
    readme = (ROOT / "README.md").read_text().split("### Your own force probe", 1)[1]
    shown = readme.split("```text\n", 1)[1].split("```", 1)[0]
    assert shown.splitlines() == lines, "the README shows what the script prints"


def test_a_bad_height_names_the_field(wall: ModuleType, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        wall.main(["--height", "nan"])
    assert exit_info.value.code == 2
    assert "height: must be a finite number" in capsys.readouterr().err
