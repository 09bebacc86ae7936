"""Movement space GMM: model selection, start choice, persistence and plot."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dressing_sim.errors import ConfigError, DatasetError
from dressing_sim.vision.movement import (
    MovementSpace,
    choose_start,
    fit_movement_space,
    mixture_model,
    plot_movement_space,
)

MEAN_A = np.array([0.45, -0.25, 0.95])  # right hand forward and low (m)
MEAN_B = np.array([0.30, -0.45, 1.25])  # right hand raised to the side (m)


def _two_clusters(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.multivariate_normal(MEAN_A, np.diag([0.03, 0.02, 0.02]) ** 2, size=280)
    b = rng.multivariate_normal(MEAN_B, np.diag([0.02, 0.03, 0.025]) ** 2, size=120)
    return np.vstack([a, b])


@pytest.fixture(scope="module")
def two() -> MovementSpace:
    return fit_movement_space(_two_clusters(), max_components=5, seed=1)


def test_two_components_recovered(two: MovementSpace) -> None:
    assert two.n_components == 2 and two.n_points == 400
    assert min(two.bic, key=two.bic.__getitem__) == 2 and sorted(two.bic) == [1, 2, 3, 4, 5]
    order = np.argsort(-two.weights)
    np.testing.assert_allclose(two.means[order[0]], MEAN_A, atol=0.01)
    np.testing.assert_allclose(two.means[order[1]], MEAN_B, atol=0.01)
    np.testing.assert_allclose(two.weights[order], [0.7, 0.3], atol=0.02)


def test_one_cluster() -> None:
    rng = np.random.default_rng(4)
    pts = rng.multivariate_normal(MEAN_A, np.diag([0.04, 0.03, 0.02]) ** 2, size=300)
    space = fit_movement_space(pts, seed=0)
    assert space.n_components == 1
    np.testing.assert_allclose(space.means[0], MEAN_A, atol=0.01)


def test_deterministic_for_a_seed(two: MovementSpace) -> None:
    again = fit_movement_space(_two_clusters(), max_components=5, seed=1)
    assert np.array_equal(again.weights, two.weights)
    assert np.array_equal(again.means, two.means)
    assert np.array_equal(again.covariances, two.covariances)
    assert again.bic == two.bic


def test_same_fit_on_any_number_of_threads(two: MovementSpace) -> None:
    # The fit runs on one BLAS / OpenMP thread (for speed); the result must be the one
    # sklearn gives on however many threads this machine has.
    gmm = mixture_model(2, 1).fit(_two_clusters())
    assert np.array_equal(gmm.weights_, two.weights)
    assert np.array_equal(gmm.means_, two.means)
    assert np.array_equal(gmm.covariances_, two.covariances)


def test_json_round_trip(two: MovementSpace, tmp_path: Path) -> None:
    path = tmp_path / "space.json"
    two.save_json(path)
    back = MovementSpace.load_json(path)
    assert np.array_equal(back.means, two.means)
    assert np.array_equal(back.covariances, two.covariances)
    assert np.array_equal(back.weights, two.weights)
    assert back.bic == two.bic and back.seed == 1 and back.n_points == 400
    assert [p.name for p in tmp_path.iterdir()] == ["space.json"]  # no temp file left
    bad = tmp_path / "bad.json"
    data = two.to_dict()
    data["means"] = data["means"][:1]
    bad.write_text(json.dumps(data))
    with pytest.raises(DatasetError):
        MovementSpace.load_json(bad)
    with pytest.raises(DatasetError):
        MovementSpace.load_json(tmp_path / "missing.json")
    # Values log_density cannot use are refused on load, not when first used.
    for field, value, needle in (
        ("weights", [-0.5, 1.5], "weights must be >= 0"),
        ("weights", [0.5, 0.6], "sum to 1"),
        ("covariances", [[[-1.0, 0, 0], [0, 1, 0], [0, 0, 1]]] * 2, "positive definite"),
    ):
        data = two.to_dict()
        data[field] = value
        with pytest.raises(DatasetError, match=needle):
            MovementSpace.from_dict(data)


def test_log_density_matches_sklearn(two: MovementSpace) -> None:
    from sklearn.mixture import GaussianMixture

    pts = _two_clusters()[:50]
    gmm = GaussianMixture(n_components=2, covariance_type="full", random_state=1, n_init=3)
    gmm.fit(_two_clusters())
    # Same fit, so the same density (up to rounding).
    np.testing.assert_allclose(two.log_density(pts), gmm.score_samples(pts), rtol=1e-9)
    assert two.log_density(MEAN_A).shape == (1,)


def test_choose_start(two: MovementSpace) -> None:
    heavy = int(np.argmax(two.weights))
    light = 1 - heavy
    i, mean = choose_start(two, lambda p: True)
    assert i == heavy and np.array_equal(mean, two.means[heavy])
    # The heavy cluster (low, forward) is out of reach: the light one is chosen.
    i, mean = choose_start(two, lambda p: bool(p[2] > 1.1))
    assert i == light
    with pytest.raises(ConfigError) as info:
        choose_start(two, lambda p: False)
    assert info.value.field == "start_position"


@pytest.mark.parametrize(
    ("points", "field"),
    [
        (np.zeros((9, 3)), "points"),
        (np.zeros((20, 2)), "points"),
        (np.full((20, 3), np.nan), "points"),
    ],
)
def test_bad_points(points: np.ndarray, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        fit_movement_space(points)
    assert info.value.field == field


def test_bad_max_components() -> None:
    with pytest.raises(ConfigError) as info:
        fit_movement_space(_two_clusters(), max_components=0)
    assert info.value.field == "max_components"


def test_plot_writes_png(two: MovementSpace, tmp_path: Path) -> None:
    path = tmp_path / "space.png"
    _, start = choose_start(two, lambda p: True)
    plot_movement_space(two, _two_clusters(), start, path)
    data = path.read_bytes()
    assert len(data) > 1000 and data[:8] == b"\x89PNG\r\n\x1a\n"
