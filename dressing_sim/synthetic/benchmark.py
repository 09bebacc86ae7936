"""The synthetic benchmark of the paper's Section V-A (its Table I)."""

from __future__ import annotations

import multiprocessing
import os
import statistics
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim._checks import boolean, integer, real
from dressing_sim._pool import worker_pool
from dressing_sim.errors import ConfigError
from dressing_sim.optim.algorithm import OptimisationResult, OptimiserConfig, optimise_path
from dressing_sim.optim.rules import RULES, UpdateRule, make_rule, resolve_rule, rule_source
from dressing_sim.synthetic.dataset import PathPair, generate_pairs, load_pairs
from dressing_sim.synthetic.geometry import Polyline
from dressing_sim.synthetic.oracle import DistanceOracle

PAPER_TABLE_I: dict[str, tuple[tuple[float, float], tuple[float, float], tuple[float, float]]] = {
    # method: (error, iterations, time in s), each (mean, std); Gao et al. 2016, Table I.
    "sgd": ((12.23, 4.79), (35.51, 3.01), (1143.58, 781.94)),
    "momentum": ((7.23, 3.49), (30.89, 5.65), (1118.02, 724.63)),
    "adagrad": ((4.99, 2.34), (17.17, 4.54), (609.83, 402.64)),
    "rmsprop": ((3.27, 1.28), (13.42, 3.25), (554.62, 297.35)),
    "adam": ((2.08, 0.93), (7.99, 2.18), (377.90, 253.71)),
}
METHOD_LABELS = {
    "sgd": "SGD",
    "momentum": "Momentum",
    "adagrad": "Adagrad",
    "rmsprop": "RMSProp",
    "adam": "Proposed (Adam)",
}


@dataclass(frozen=True, kw_only=True)
class SyntheticConfig:
    """The synthetic benchmark: which pairs, which rules, which thresholds."""

    seed: int = 0
    """Seed of the random pair generator (ignored with ``dataset``)."""
    pairs: int = 100
    """Number of generated pairs (ignored with ``dataset``)."""
    methods: tuple[str, ...] = tuple(RULES)
    """Update rules to compare: sgd, momentum, adagrad, rmsprop, adam, or your own as
    MODULE:CLASS or FILE.py:CLASS."""
    dataset: Path | None = None
    """A pairs file in the documented JSON format, instead of generated pairs."""
    step: float = 0.05
    """Straight-line planning step (path units)."""
    learning_rate: float = 0.1
    """Learning rate alpha of every rule (path units per unit force or normalised force)."""
    momentum: float = 0.9
    """Momentum coefficient of the momentum rule (dimensionless)."""
    decay: float = 0.99
    """Decay rate of RMSProp (dimensionless)."""
    rmsprop_bias_correction: bool = False
    """Bias-correct RMSProp's mean square like Adam's (not in the usual RMSProp)."""
    beta1: float = 0.9
    """Adam's first-moment decay (dimensionless)."""
    beta2: float = 0.999
    """Adam's second-moment decay (dimensionless)."""
    eps: float = 1e-8
    """Denominator offset of Adagrad, RMSProp and Adam (force units)."""
    optimiser: OptimiserConfig = field(default_factory=OptimiserConfig)
    """Thresholds and bounds of Algorithm 1 (paper: tau_g 0.02, tau_energy 0.05, t_max 40)."""
    jobs: int = 0
    """Worker processes (0: one per core)."""

    def __post_init__(self) -> None:
        # A bare string would be read as a list of one-letter names.
        if isinstance(self.methods, str) or not isinstance(self.methods, Sequence):
            raise ConfigError(
                "methods", f"must be a list of names of: {', '.join(RULES)}; got {self.methods!r}"
            )
        object.__setattr__(self, "methods", tuple(self.methods))
        if not self.methods:
            raise ConfigError("methods", f"give at least one of: {', '.join(RULES)}")
        for name in self.methods:
            resolve_rule(name, "methods")
        if len(set(self.methods)) != len(self.methods):
            raise ConfigError("methods", "lists a method more than once")
        if isinstance(self.dataset, str | os.PathLike):
            object.__setattr__(self, "dataset", Path(self.dataset))
        elif self.dataset is not None:
            raise ConfigError("dataset", f"must be a file path or None; got {self.dataset!r}")
        if not isinstance(self.optimiser, OptimiserConfig):
            raise ConfigError("optimiser", f"must be an OptimiserConfig; got {self.optimiser!r}")
        integer("seed", self.seed, 0)
        integer("pairs", self.pairs, 1)
        integer("jobs", self.jobs, 0, note="(0: one per core)")
        real("step", self.step, 0.0, lo_open=True)
        boolean("rmsprop_bias_correction", self.rmsprop_bias_correction)
        # Every built-in rule's hyperparameters are checked, used or not, because config.json
        # records them all.
        for method in dict.fromkeys([*RULES, *self.methods]):
            self.rule(method)

    def rule(self, method: str) -> UpdateRule:
        return make_rule(
            method,
            learning_rate=self.learning_rate,
            momentum=self.momentum,
            decay=self.decay,
            bias_correction=self.rmsprop_bias_correction,
            beta1=self.beta1,
            beta2=self.beta2,
            eps=self.eps,
        )

    def load_pairs(self) -> list[PathPair]:
        if self.dataset is not None:
            return load_pairs(self.dataset)
        return generate_pairs(self.pairs, self.seed)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["dataset"] = None if self.dataset is None else str(self.dataset)
        out["methods"] = list(self.methods)
        own = [src for m in self.methods if (src := rule_source(m)) is not None]
        if own:
            out["own_rules"] = own
        return out


def evaluate(result: OptimisationResult, optimal: np.ndarray) -> dict[str, Any]:
    """The paper's error (sum of final waypoints' distances to the optimal path) and more."""
    distances = Polyline(optimal).distances(result.final_path)
    return {
        "error": float(distances.sum()),
        "waypoints": len(result.final_path),
        "mean_distance": float(distances.mean()),
        "max_distance": float(distances.max()),
    }


def run_one(
    pair: PathPair, rule: UpdateRule, config: OptimiserConfig, step: float
) -> OptimisationResult:
    """One pair, one rule."""
    return optimise_path(pair.initial, DistanceOracle(pair.optimal, step=step), rule, config)


def _record(method: str, index: int, pair: PathPair, result: OptimisationResult) -> dict[str, Any]:
    return {
        "method": method,
        "pair": index,
        **evaluate(result, pair.optimal),
        "iterations": result.iterations,
        "time": result.wall_time,
        "termination": result.termination,
        "energies": result.energies,
        "segment_bound_hits": result.segment_bound_hits,
    }


# Worker-process state: the pairs are sent once per worker, not once per task.
_WORKER: dict[str, Any] = {}


def _init_worker(pairs: list[PathPair], config: SyntheticConfig) -> None:
    _WORKER["pairs"] = pairs
    _WORKER["config"] = config


def _task(method: str, index: int) -> dict[str, Any]:
    pairs: list[PathPair] = _WORKER["pairs"]
    config: SyntheticConfig = _WORKER["config"]
    result = run_one(pairs[index], config.rule(method), config.optimiser, config.step)
    return _record(method, index, pairs[index], result)


def run_benchmark(
    config: SyntheticConfig,
    pairs: Sequence[PathPair],
    *,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    on_method_done: Callable[[str, list[dict[str, Any]]], None] | None = None,
) -> list[dict[str, Any]]:
    """Every method on every pair; records come back ordered by (method, pair)."""
    pairs = list(pairs)
    jobs = config.jobs or os.cpu_count() or 1
    records: list[dict[str, Any]] = []
    if jobs == 1:
        _init_worker(pairs, config)
        for method in config.methods:
            done = []
            for i in range(len(pairs)):
                done.append(_task(method, i))
                if on_record:
                    on_record(done[-1])
            records.extend(done)
            if on_method_done:
                on_method_done(method, records)
        return records
    tasks = [(m, i) for m in config.methods for i in range(len(pairs))]
    # The default context (fork on Linux): a worker needs only the pairs it is handed.
    ctx = multiprocessing.get_context()
    with worker_pool(jobs, context=ctx, initializer=_init_worker, initargs=(pairs, config)) as pool:
        # One ordered map over all tasks keeps both cores busy across method boundaries.
        stream = pool.map(_task, *zip(*tasks, strict=True), chunksize=4)
        for record in stream:
            records.append(record)
            if on_record:
                on_record(record)
            if on_method_done and record["pair"] == len(pairs) - 1:
                on_method_done(record["method"], records)
    return records


def summarise(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per method: mean and std (population, as numpy's default) of each figure."""
    out: dict[str, dict[str, Any]] = {}
    for method in dict.fromkeys(r["method"] for r in records):
        rows = [r for r in records if r["method"] == method]
        stats: dict[str, Any] = {"runs": len(rows)}
        for key in ("error", "iterations", "time", "waypoints", "mean_distance"):
            values = np.array([r[key] for r in rows], dtype=float)
            stats[key] = (float(values.mean()), float(values.std()))
        stats["terminations"] = dict(Counter(r["termination"] for r in rows))
        out[method] = stats
    return out


def _ms(value: tuple[float, float], digits: int = 2) -> str:
    return f"{value[0]:.{digits}f} ({value[1]:.{digits}f})"


def table_markdown(summary: dict[str, dict[str, Any]]) -> str:
    """Table I: ours beside the paper's, plus waypoint counts and terminations."""
    lines = [
        "| method | error (ours) | error (paper) | iterations (ours) | iterations (paper) "
        "| time s (ours) | time s (paper) | final waypoints | mean distance per waypoint "
        "| terminations |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for method, s in summary.items():
        paper = PAPER_TABLE_I.get(method)
        p_err, p_it, p_time = (_ms(v) for v in paper) if paper else ("-", "-", "-")
        terms = ", ".join(f"{k} {v}" for k, v in sorted(s["terminations"].items()))
        lines.append(
            f"| {METHOD_LABELS.get(method, method)} | {_ms(s['error'])} | {p_err} "
            f"| {_ms(s['iterations'])} | {p_it} | {_ms(s['time'], 4)} | {p_time} "
            f"| {_ms(s['waypoints'], 1)} | {_ms(s['mean_distance'], 4)} | {terms} |"
        )
    return "\n".join(lines) + "\n"


def time_table_i(config: SyntheticConfig, repeats: int) -> dict[str, Any]:
    """Wall time of the full benchmark, ``repeats`` times; median and all runs."""
    pairs = config.load_pairs()
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        run_benchmark(config, pairs)
        walls.append(time.perf_counter() - start)
    return {
        "runs": len(config.methods) * len(pairs),
        "jobs": config.jobs or os.cpu_count() or 1,
        "wall_times": walls,
        "median": statistics.median(walls),
    }
