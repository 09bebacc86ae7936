"""The synthetic benchmark: geometry, the distance oracle, datasets and the runner."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from dressing_sim.errors import ConfigError, DatasetError, InvalidName
from dressing_sim.synthetic.benchmark import SyntheticConfig, run_benchmark, summarise
from dressing_sim.synthetic.dataset import (
    FORMAT,
    PathPair,
    generate_pairs,
    load_pairs,
    save_pairs,
)
from dressing_sim.synthetic.geometry import Polyline, distances_to_polyline, straight_line_plan
from dressing_sim.synthetic.oracle import DistanceOracle

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "experiments" / "data" / "synthetic_pairs_seed0.json"


def test_distances_to_a_polyline_by_hand() -> None:
    line = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    points = np.array([[1.0, 1.0], [-3.0, 4.0], [3.0, 1.0], [2.0, 0.0], [1.0, -0.5]])
    np.testing.assert_allclose(distances_to_polyline(points, line), [1.0, 5.0, 1.0, 0.0, 0.5])


def test_closest_points_match_a_dense_brute_force() -> None:
    rng = np.random.default_rng(0)
    line = np.cumsum(rng.normal(size=(30, 3)), axis=0)
    points = rng.normal(scale=3.0, size=(50, 3))
    closest, dist = Polyline(line).closest(points)
    s = np.linspace(0, 1, 2001)[:, None]
    dense = np.concatenate([a + s * (b - a) for a, b in itertools.pairwise(line)])
    brute = np.linalg.norm(points[:, None] - dense[None], axis=2).min(axis=1)
    np.testing.assert_allclose(dist, brute, atol=1e-2)
    np.testing.assert_allclose(np.linalg.norm(points - closest, axis=1), dist, atol=1e-9)
    assert np.all(dist <= brute + 1e-12)


def test_zero_length_segments_are_handled() -> None:
    line = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    np.testing.assert_allclose(distances_to_polyline(np.array([[0.5, 2.0]]), line), [2.0])


def test_straight_line_plan_spacing_and_exact_goal() -> None:
    start, goal = np.array([0.0, 0.0]), np.array([0.3, 0.4])
    plan = straight_line_plan(start, goal, 0.05)
    assert len(plan) == 10
    np.testing.assert_array_equal(plan[-1], goal)
    gaps = np.linalg.norm(np.diff(np.vstack([start, plan]), axis=0), axis=1)
    assert np.all(gaps <= 0.05 + 1e-12)
    assert len(straight_line_plan(goal, goal, 0.05)) == 1


def test_oracle_stops_at_the_first_point_beyond_the_threshold() -> None:
    optimal = np.array([[0.0, 0.0], [2.0, 0.0]])
    oracle = DistanceOracle(optimal, step=0.05)
    oracle.move_to(np.array([0.0, 0.0]))
    # 1.005 long at step 0.05: 21 points, point k at k/21 of the way, y = k * 0.1 / 21.
    # Points 1-4 are within 0.02 of the line (point 4: 0.0190); point 5 is the first beyond.
    hit = oracle.move_towards(np.array([1.0, 0.1]), threshold=0.02)
    assert hit is not None and not hit.at_goal
    np.testing.assert_allclose(hit.point, [5 / 21, 0.5 / 21], rtol=0, atol=1e-12)
    assert hit.magnitude == pytest.approx(0.5 / 21, abs=1e-12)
    np.testing.assert_allclose(hit.force, [0.0, 0.5 / 21], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(oracle.position, hit.point)
    assert oracle.planned_points == 5


def test_oracle_resistance_at_the_goal_itself() -> None:
    optimal = np.array([[0.0, 0.0], [2.0, 0.0]])
    oracle = DistanceOracle(optimal, step=0.05)
    oracle.move_to(np.array([0.0, 0.0]))
    # 21 points again; only the last (the goal, 0.0205 off) is beyond 0.02 (point 20: 0.0195).
    goal = np.array([1.0, 0.0205])
    hit = oracle.move_towards(goal, threshold=0.02)
    assert hit is not None and hit.at_goal
    np.testing.assert_array_equal(hit.point, goal)
    assert hit.magnitude == pytest.approx(0.0205, abs=1e-12)
    assert oracle.planned_points == 21


def test_oracle_without_resistance_arrives_at_the_goal() -> None:
    oracle = DistanceOracle(np.array([[0.0, 0.0], [2.0, 0.0]]))
    assert oracle.move_towards(np.array([2.0, 0.01]), threshold=0.02) is None
    np.testing.assert_array_equal(oracle.position, [2.0, 0.01])


def test_generator_is_deterministic_and_pairs_share_endpoints() -> None:
    a, b = generate_pairs(10, 42), generate_pairs(10, 42)
    for pa, pb in zip(a, b, strict=True):
        np.testing.assert_array_equal(pa.optimal, pb.optimal)
        np.testing.assert_array_equal(pa.initial, pb.initial)
        np.testing.assert_array_equal(pa.optimal[0], pa.initial[0])
        np.testing.assert_array_equal(pa.optimal[-1], pa.initial[-1])
        assert len(pa.initial) == 3
        offset = distances_to_polyline(pa.initial[1:2], pa.optimal)[0]
        assert 0.0 < offset <= 0.6 + 1e-9
    assert not np.array_equal(generate_pairs(1, 1)[0].optimal, generate_pairs(1, 2)[0].optimal)


def test_shipped_dataset_is_what_the_generator_makes() -> None:
    # Regenerate with:
    # dressing-sim dataset --seed 0 --pairs 100 --out experiments/data/synthetic_pairs_seed0.json
    shipped = load_pairs(SHIPPED)
    fresh = generate_pairs(100, 0)
    assert len(shipped) == 100
    for s, f in zip(shipped, fresh, strict=True):
        np.testing.assert_allclose(s.optimal, f.optimal, rtol=0, atol=1e-12)
        np.testing.assert_allclose(s.initial, f.initial, rtol=0, atol=1e-12)


def test_dataset_round_trip(tmp_path: Path) -> None:
    pairs = generate_pairs(3, 0)
    save_pairs(tmp_path / "p.json", pairs, {"note": "x"})
    again = load_pairs(tmp_path / "p.json")
    for p, q in zip(pairs, again, strict=True):
        np.testing.assert_array_equal(p.optimal, q.optimal)


def _write(tmp_path: Path, payload: object) -> Path:
    path = tmp_path / "bad.json"
    path.write_text(payload if isinstance(payload, str) else json.dumps(payload))
    return path


GOOD = {"optimal": [[0, 0], [1, 0], [2, 0]], "initial": [[0, 0], [1, 1], [2, 0]]}


@pytest.mark.parametrize(
    ("payload", "needle"),
    [
        ("{not json", "not readable JSON"),
        ({"format": "other", "pairs": [GOOD]}, "'format'"),
        ({"format": FORMAT, "pairs": []}, "'pairs'"),
        ({"format": FORMAT, "pairs": [GOOD, {"optimal": [[0, 0], [1, 1]]}]}, "pairs[1]"),
        (
            {
                "format": FORMAT,
                "pairs": [{"optimal": [[0, 0], [2, 0]], "initial": [[0, 0, 0], [2, 0, 0]]}],
            },
            "coordinates",
        ),
        (
            {
                "format": FORMAT,
                "pairs": [{"optimal": [[0, 0], [2, 0]], "initial": [[0, 0], [2, 1]]}],
            },
            "last",
        ),
        (
            {"format": FORMAT, "pairs": [{"optimal": [[0, 0], [2, 0]], "initial": [[0, 0]]}]},
            "at least 2",
        ),
        (
            {
                "format": FORMAT,
                "pairs": [{"optimal": [[0, 0], [2, "x"]], "initial": [[0, 0], [2, 0]]}],
            },
            "pairs[0].optimal",
        ),
        (
            {
                "format": FORMAT,
                "pairs": [{"optimal": [[0, 0], [1], [2, 0]], "initial": [[0, 0], [2, 0]]}],
            },
            "pairs[0].optimal",
        ),
    ],
)
def test_malformed_datasets_are_rejected_with_the_place(
    tmp_path: Path, payload: object, needle: str
) -> None:
    with pytest.raises(DatasetError) as err:
        load_pairs(_write(tmp_path, payload))
    assert needle in str(err.value)


def test_missing_dataset_file(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="no such file"):
        load_pairs(tmp_path / "nope.json")


def test_config_validation() -> None:
    with pytest.raises(InvalidName, match="adam"):
        SyntheticConfig(methods=("adamw",))
    with pytest.raises(ConfigError) as err:
        SyntheticConfig(learning_rate=-0.1)
    assert err.value.field == "learning_rate"
    with pytest.raises(ConfigError) as err:
        SyntheticConfig(methods=())
    assert err.value.field == "methods"


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": None}, "seed"),
        ({"seed": True}, "seed"),
        ({"methods": "adam"}, "methods"),
        ({"optimiser": {}}, "optimiser"),
        ({"dataset": 123}, "dataset"),
        ({"rmsprop_bias_correction": "no"}, "rmsprop_bias_correction"),
        ({"rmsprop_bias_correction": 0}, "rmsprop_bias_correction"),
        # Recorded in config.json, so checked even when no chosen rule uses it.
        ({"decay": 1.5, "methods": ("adam",)}, "decay"),
        ({"momentum": -1.0, "methods": ("adam",)}, "momentum"),
    ],
)
def test_config_rejects_each_bad_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError) as err:
        SyntheticConfig(**kwargs)  # type: ignore[arg-type]
    assert err.value.field == field


def test_config_normalises_lists_and_paths() -> None:
    config = SyntheticConfig(methods=["adam", "sgd"], dataset="pairs.json")  # type: ignore[arg-type]
    assert config.methods == ("adam", "sgd")
    assert config.dataset == Path("pairs.json")
    assert hash(config) == hash(
        SyntheticConfig(methods=("adam", "sgd"), dataset=Path("pairs.json"))
    )


def test_generator_rejects_a_bad_seed() -> None:
    with pytest.raises(ConfigError) as err:
        generate_pairs(2, -1)
    assert err.value.field == "seed"


def test_parallel_and_serial_runs_give_the_same_records() -> None:
    pairs: list[PathPair] = generate_pairs(6, 1)
    serial = run_benchmark(SyntheticConfig(methods=("adam", "sgd"), jobs=1), pairs)
    parallel = run_benchmark(SyntheticConfig(methods=("adam", "sgd"), jobs=2), pairs)
    strip = [{k: v for k, v in r.items() if k != "time"} for r in serial]
    assert strip == [{k: v for k, v in r.items() if k != "time"} for r in parallel]
    assert [(r["method"], r["pair"]) for r in serial] == [
        (m, i) for m in ("adam", "sgd") for i in range(6)
    ]
    summary = summarise(serial)
    assert summary["adam"]["runs"] == 6
    errors = [r["error"] for r in serial if r["method"] == "adam"]
    assert summary["adam"]["error"][0] == pytest.approx(np.mean(errors))
