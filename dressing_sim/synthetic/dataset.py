"""Synthetic path pairs (paper Section V-A): a generator and a JSON file format.

The paper only says it generated 100 random pairs. Our family (documented in the
README) is fixed before looking at any result and is the same for every method:

- both paths run from (0, 0) to (length, 0);
- the optimal path is a smooth curve, ``y(s) = sum_k a_k sin(k pi s)`` for k = 1..modes,
  ``x = length * s``, with ``a_k ~ N(0, (amplitude / k)^2)``, sampled at ``samples`` points;
- the initial path has three waypoints like the robot's hand -> elbow -> shoulder path:
  the two endpoints and a middle point, taken on the optimal curve at ``s ~ U(middle)``
  and pushed off it by a distance ``~ U(offset)`` in a uniformly random direction.

File format (JSON)::

    {"format": "dressing_sim.synthetic-pairs/1",
     "meta": {...free-form: generator, seed, command...},
     "pairs": [{"optimal": [[x, y], ...], "initial": [[x, y], ...]}, ...]}

Each path is a list of points with the same number of coordinates (2 for the paper's
benchmark, any D >= 1 is accepted); a pair's two paths share their first and last
points (within 1e-9).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim._checks import integer, real
from dressing_sim.errors import ConfigError, DatasetError
from dressing_sim.io import write_json_atomic

FORMAT = "dressing_sim.synthetic-pairs/1"


@dataclass(frozen=True)
class PathPair:
    """A ground-truth optimal path and an initial path with the same endpoints."""

    optimal: np.ndarray
    """(K, D) points of the optimal path, dense enough to measure distances to."""
    initial: np.ndarray
    """(N, D) waypoints the optimiser starts from."""


@dataclass(frozen=True, kw_only=True)
class GeneratorConfig:
    """Parameters of the random path family (all lengths in path units)."""

    length: float = 2.0
    """Distance between the shared endpoints."""
    modes: int = 3
    """Number of sine modes of the optimal curve."""
    amplitude: float = 0.4
    """Standard deviation of the first mode's amplitude; mode k has amplitude / k."""
    samples: int = 101
    """Points sampled along the optimal curve."""
    middle_min: float = 0.3
    """Lower bound of the curve parameter s of the initial middle waypoint (fraction)."""
    middle_max: float = 0.7
    """Upper bound of the curve parameter s of the initial middle waypoint (fraction)."""
    offset_min: float = 0.2
    """Smallest distance the middle waypoint is pushed off the optimal curve."""
    offset_max: float = 0.6
    """Largest distance the middle waypoint is pushed off the optimal curve."""

    def __post_init__(self) -> None:
        for name in ("length", "amplitude", "offset_max"):
            real(name, getattr(self, name), 0.0, lo_open=True)
        real("offset_min", self.offset_min, 0.0, self.offset_max)
        real("middle_min", self.middle_min, 0.0, 1.0, lo_open=True, hi_open=True)
        real("middle_max", self.middle_max, 0.0, 1.0, lo_open=True, hi_open=True)
        if not 0 < self.middle_min <= self.middle_max < 1:
            raise ConfigError("middle_min", "need 0 < middle_min <= middle_max < 1")
        integer("modes", self.modes, 1)
        integer("samples", self.samples, 3)


def _curve(s: np.ndarray, amplitudes: np.ndarray, length: float) -> np.ndarray:
    k = np.arange(1, len(amplitudes) + 1)
    y = np.sin(np.pi * np.outer(s, k)) @ amplitudes
    return np.column_stack([length * s, y])


def generate_pairs(n: int, seed: int, config: GeneratorConfig | None = None) -> list[PathPair]:
    """``n`` random pairs from ``seed``; the same seed gives the same pairs."""
    integer("pairs", n, 1)
    integer("seed", seed, 0)
    config = config or GeneratorConfig()
    rng = np.random.default_rng(seed)
    pairs = []
    scales = config.amplitude / np.arange(1, config.modes + 1)
    s = np.linspace(0.0, 1.0, config.samples)
    for _ in range(n):
        amplitudes = rng.normal(0.0, scales)
        optimal = _curve(s, amplitudes, config.length)
        s_mid = rng.uniform(config.middle_min, config.middle_max)
        offset = rng.uniform(config.offset_min, config.offset_max)
        angle = rng.uniform(0.0, 2.0 * np.pi)
        middle = _curve(np.array([s_mid]), amplitudes, config.length)[0]
        middle = middle + offset * np.array([np.cos(angle), np.sin(angle)])
        initial = np.array([optimal[0], middle, optimal[-1]])
        pairs.append(PathPair(optimal=optimal, initial=initial))
    return pairs


def save_pairs(path: Path, pairs: list[PathPair], meta: dict[str, Any] | None = None) -> None:
    """Write pairs in the documented JSON format (atomically)."""
    payload = {
        "format": FORMAT,
        "meta": meta or {},
        "pairs": [{"optimal": p.optimal.tolist(), "initial": p.initial.tolist()} for p in pairs],
    }
    write_json_atomic(path, payload, indent=None)


def _as_path(value: object, where: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DatasetError(f"{where}: must be a list of [x, y, ...] points") from None
    if arr.ndim != 2 or arr.shape[1] < 1:
        raise DatasetError(f"{where}: must be a list of points with equal coordinate counts")
    if arr.shape[0] < 2:
        raise DatasetError(f"{where}: needs at least 2 points, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise DatasetError(f"{where}: contains NaN or Inf")
    return arr


def load_pairs(path: Path) -> list[PathPair]:
    """Read and validate a dataset file; errors name the pair and the field."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise DatasetError(f"dataset: no such file {str(path)!r}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise DatasetError(f"dataset: {str(path)!r} is not readable JSON ({err})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise DatasetError(f"dataset: 'format' must be {FORMAT!r}")
    raw_pairs = data.get("pairs")
    if not isinstance(raw_pairs, list) or not raw_pairs:
        raise DatasetError("dataset: 'pairs' must be a non-empty list")
    pairs = []
    for i, raw in enumerate(raw_pairs):
        if not isinstance(raw, dict) or "optimal" not in raw or "initial" not in raw:
            raise DatasetError(f"dataset: pairs[{i}] must have 'optimal' and 'initial'")
        optimal = _as_path(raw["optimal"], f"dataset: pairs[{i}].optimal")
        initial = _as_path(raw["initial"], f"dataset: pairs[{i}].initial")
        if optimal.shape[1] != initial.shape[1]:
            raise DatasetError(
                f"dataset: pairs[{i}].initial has {initial.shape[1]} coordinates per point "
                f"but pairs[{i}].optimal has {optimal.shape[1]}"
            )
        for end, a, b in (("first", optimal[0], initial[0]), ("last", optimal[-1], initial[-1])):
            if not np.allclose(a, b, rtol=0.0, atol=1e-9):
                raise DatasetError(
                    f"dataset: pairs[{i}]: the {end} points of 'optimal' and 'initial' differ"
                )
        pairs.append(PathPair(optimal=optimal, initial=initial))
    return pairs


def generator_meta(seed: int, n: int, config: GeneratorConfig) -> dict[str, Any]:
    return {"generator": asdict(config), "seed": seed, "pairs": n}
