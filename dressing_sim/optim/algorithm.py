"""Algorithm 1 of Gao, Chang & Demiris (IROS 2016): iterative path optimisation.

Reading of the paper (each choice is documented in the README):

- The loop runs while ``t < t_max`` AND ``energy > tau_energy`` (the text: stop when either
  t_max is reached or the energy falls to the threshold).
- Every waypoint pair (P_i, P_{i+1}) of the previous path W^{t-1} is a segment. The probe
  relocates to P_i and moves towards P_{i+1}. At each resistance the point p(n) and the
  segment's goal are both moved by the rule's displacement, the moved point is added to W^t,
  its magnitude to the energy, and the motion continues from the moved point to the moved
  goal (the paper's recursion, written as a loop). A segment that ends without resistance
  adds its (possibly moved) goal.
- A resistance felt at the goal itself moves the goal once and adds it once (a naive reading
  adds the same point twice and doubles the waypoint count every iteration).
- The first and last waypoints of the path never move: a resistance in the last segment
  moves the point but not the final goal; one felt at the final goal is recorded (energy and
  detection) and the segment ends there.
- A path that grows past ``max_waypoints`` ends the run (``waypoint_limit``): the result's
  final path is then the last complete one.
- Detections per segment are bounded by the segment's planned point count
  (``ceil(length / probe.step)``, at least 1) or by ``max_detections_per_segment`` when set;
  when the bound is hit the segment ends at its current goal and the hit is counted.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dressing_sim._checks import integer, real
from dressing_sim.errors import ConfigError, ProbeAborted
from dressing_sim.optim.probe import ForceProbe
from dressing_sim.optim.rules import UpdateRule, mean_state

CONVERGED = "converged"
T_MAX = "t_max"
WAYPOINT_LIMIT = "waypoint_limit"


@dataclass(frozen=True, kw_only=True)
class OptimiserConfig:
    """Thresholds and bounds of Algorithm 1 (defaults: the paper's synthetic benchmark)."""

    tau_g: float = 0.02
    """Resistance threshold on the force magnitude (force units; the paper's tau_g = tau_f)."""
    tau_energy: float = 0.05
    """Stop when an iteration's energy is at or below this (force units; 0 on the robot)."""
    t_max: int = 40
    """Maximum number of iterations (8 on the robot)."""
    max_detections_per_segment: int | None = None
    """Bound on resistances handled within one segment of one iteration (count); None
    means the segment's planned point count, ``ceil(length / probe.step)``."""
    max_waypoints: int = 500
    """Divergence guard: stop (termination ``waypoint_limit``) as soon as a path being built
    has more waypoints than this (count). A rule whose steps overshoot keeps lengthening
    the path, and every extra waypoint costs one more motion per iteration."""

    def __post_init__(self) -> None:
        real("tau_g", self.tau_g, 0.0, unit="N")
        real("tau_energy", self.tau_energy, 0.0, unit="N")
        integer("max_waypoints", self.max_waypoints, 2)
        integer("t_max", self.t_max, 1)
        if self.max_detections_per_segment is not None:
            integer("max_detections_per_segment", self.max_detections_per_segment, 1)


@dataclass(frozen=True)
class Detection:
    """One resistance handled by the optimiser."""

    iteration: int
    """Iteration counter t (from 1)."""
    segment: int
    """Index i of the segment (P_i, P_{i+1}) of W^{t-1}."""
    point: np.ndarray
    """Where the resistance was felt."""
    force: np.ndarray
    """The force vector g used for the update."""
    magnitude: float
    """The magnitude added to the energy."""
    updated_point: np.ndarray
    """The point after the update. A resistance felt at the fixed final goal moves nothing:
    this is then that goal itself, which differs from ``point`` when the probe returns
    where it is rather than where it was sent (see :func:`moves_waypoint`)."""


@dataclass(frozen=True)
class OptimisationResult:
    """Everything one run of Algorithm 1 produced."""

    paths: list[np.ndarray]
    """W^0 (the initial path), W^1, ..., W^T: one (N_k, dim) array per iteration."""
    energies: list[float]
    """Energy of each iteration 1..T (force units)."""
    detections: list[Detection]
    """Every resistance, in the order handled, including those of an iteration that a probe
    abort or the waypoint limit cut short (``iteration == iterations + 1``; such an
    iteration has no energy and no path)."""
    termination: str
    """``converged``, ``t_max``, or the reason a probe aborted (e.g. ``unstable``)."""
    wall_time: float
    """Wall-clock time of the run (s); excluded from equality checks of results."""
    segment_bound_hits: int = 0
    """How many segments ended because ``max_detections_per_segment`` was reached."""
    message: str = ""
    """Details of an abnormal termination (empty otherwise)."""
    rule: dict[str, Any] = field(default_factory=dict)
    """The rule's name and hyperparameters."""
    config: dict[str, Any] = field(default_factory=dict)
    """The resolved OptimiserConfig."""

    @property
    def iterations(self) -> int:
        """Number of completed iterations T."""
        return len(self.energies)

    @property
    def initial_path(self) -> np.ndarray:
        return self.paths[0]

    @property
    def final_path(self) -> np.ndarray:
        return self.paths[-1]

    def to_dict(self, *, include_time: bool = True) -> dict[str, Any]:
        """A JSON-ready dict; ``include_time=False`` drops the wall time for comparisons."""
        out: dict[str, Any] = {
            "rule": self.rule,
            "config": self.config,
            "termination": self.termination,
            "message": self.message,
            "iterations": self.iterations,
            "energies": list(self.energies),
            "segment_bound_hits": self.segment_bound_hits,
            "paths": [p.tolist() for p in self.paths],
            "detections": [
                {
                    "iteration": d.iteration,
                    "segment": d.segment,
                    "point": d.point.tolist(),
                    "force": d.force.tolist(),
                    "magnitude": d.magnitude,
                    "updated_point": d.updated_point.tolist(),
                }
                for d in self.detections
            ],
        }
        if include_time:
            out["wall_time"] = self.wall_time
        return out

    def to_json(self, *, include_time: bool = True) -> str:
        return json.dumps(self.to_dict(include_time=include_time))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> OptimisationResult:
        return cls(
            paths=[np.asarray(p, dtype=float) for p in data["paths"]],
            energies=[float(e) for e in data["energies"]],
            detections=[
                Detection(
                    iteration=int(d["iteration"]),
                    segment=int(d["segment"]),
                    point=np.asarray(d["point"], dtype=float),
                    force=np.asarray(d["force"], dtype=float),
                    magnitude=float(d["magnitude"]),
                    updated_point=np.asarray(d["updated_point"], dtype=float),
                )
                for d in data["detections"]
            ],
            termination=str(data["termination"]),
            wall_time=float(data.get("wall_time", 0.0)),
            segment_bound_hits=int(data.get("segment_bound_hits", 0)),
            message=str(data.get("message", "")),
            rule=dict(data.get("rule", {})),
            config=dict(data.get("config", {})),
        )


class _WaypointLimit(Exception):
    """Internal: the path being built outgrew ``max_waypoints``."""


IterationCallback = Callable[[int, np.ndarray, float, list[Detection]], None]
"""Called after each iteration with (t, W^t, energy, that iteration's detections)."""


def moves_waypoint(segment: int, updated_point: np.ndarray, previous_path: np.ndarray) -> bool:
    """Whether a detection moved the path: False for a resistance felt at the fixed final
    goal of ``previous_path`` (W^{t-1}), which is recorded (energy, detection) but keeps the
    goal where it was. Its ``updated_point - point`` is then no step of the rule: under a
    probe whose point is where the gripper actually is, it is the gripper's lag behind the
    goal."""
    last = len(previous_path) - 2
    return not (segment == last and np.array_equal(updated_point, previous_path[-1]))


def validate_path(path: object, dim: int, field: str = "initial_path") -> np.ndarray:
    """An (N, dim) array of finite waypoints, N >= 2, or a ConfigError naming ``field``."""
    arr = np.asarray(path, dtype=float)
    if arr.ndim != 2:
        raise ConfigError(
            field, f"must be a 2D array of waypoints (N, {dim}), got shape {arr.shape}"
        )
    if arr.shape[1] != dim:
        raise ConfigError(
            field, f"waypoints have {arr.shape[1]} coordinates but the probe has {dim} axes"
        )
    if arr.shape[0] < 2:
        raise ConfigError(field, f"needs at least 2 waypoints, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, "contains NaN or Inf")
    return arr


def optimise_path(
    initial_path: np.ndarray,
    probe: ForceProbe,
    rule: UpdateRule,
    config: OptimiserConfig | None = None,
    *,
    on_iteration: IterationCallback | None = None,
) -> OptimisationResult:
    """Run Algorithm 1 from ``initial_path`` against ``probe`` with ``rule``."""
    config = OptimiserConfig() if config is None else config
    path = validate_path(initial_path, probe.dim)
    start_time = time.perf_counter()

    state = rule.init_state(probe.dim)
    paths = [path.copy()]
    energies: list[float] = []
    detections: list[Detection] = []
    bound_hits = 0
    termination, message = T_MAX, ""
    energy = math.inf
    t = 0
    iteration_detections: list[Detection] = []
    try:
        while t < config.t_max and energy > config.tau_energy:
            t += 1
            energy = 0.0
            new_path = [path[0].copy()]
            detection_states = []
            last = len(path) - 2
            for i in range(len(path) - 1):
                goal = path[i + 1].copy()
                goal_fixed = i == last
                probe.move_to(path[i])
                handled = 0
                diff = goal - path[i]
                bound = config.max_detections_per_segment or max(
                    1, math.ceil(math.sqrt(float(diff @ diff)) / probe.step - 1e-9)
                )
                while True:
                    hit = probe.move_towards(goal, config.tau_g)
                    if hit is None:
                        new_path.append(goal)
                        break
                    g = np.asarray(hit.force, dtype=float)
                    delta, det_state = rule.step(state, g, t)
                    detection_states.append(det_state)
                    energy += float(hit.magnitude)
                    handled += 1
                    if hit.at_goal and goal_fixed:
                        updated = goal.copy()
                    else:
                        updated = np.asarray(hit.point, dtype=float) - delta
                    iteration_detections.append(
                        Detection(
                            t, i, np.array(hit.point, dtype=float), g, float(hit.magnitude), updated
                        )
                    )
                    if hit.at_goal:
                        new_path.append(updated)
                        break
                    if not goal_fixed:
                        goal = goal - delta
                    new_path.append(updated)
                    if handled >= bound:
                        bound_hits += 1
                        new_path.append(goal)
                        break
                    probe.move_to(updated)
                if len(new_path) > config.max_waypoints:
                    raise _WaypointLimit
            state = mean_state(detection_states, state)
            path = np.asarray(new_path)
            paths.append(path)
            energies.append(energy)
            detections.extend(iteration_detections)
            done, iteration_detections = iteration_detections, []
            if on_iteration is not None:
                on_iteration(t, path, energy, done)
        if energy <= config.tau_energy:
            termination = CONVERGED
    except ProbeAborted as err:
        # The resistances met before the abort were real contact; a record without them
        # would claim the arm aborted before any detection.
        detections.extend(iteration_detections)
        termination, message = err.reason, str(err)
    except _WaypointLimit:
        detections.extend(iteration_detections)
        termination = WAYPOINT_LIMIT
        message = f"iteration {t} built a path of more than {config.max_waypoints} waypoints"

    return OptimisationResult(
        paths=paths,
        energies=energies,
        detections=detections,
        termination=termination,
        wall_time=time.perf_counter() - start_time,
        segment_bound_hits=bound_hits,
        message=message,
        rule={"name": rule.name, **rule.hyperparameters()},
        config={
            "tau_g": config.tau_g,
            "tau_energy": config.tau_energy,
            "t_max": config.t_max,
            "max_detections_per_segment": config.max_detections_per_segment,
            "max_waypoints": config.max_waypoints,
        },
    )
