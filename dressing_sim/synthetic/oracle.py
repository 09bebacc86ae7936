"""The paper's synthetic force: the distance to the ground-truth optimal path."""

from __future__ import annotations

import numpy as np

from dressing_sim._checks import real
from dressing_sim.errors import ConfigError
from dressing_sim.optim.probe import Resistance
from dressing_sim.synthetic.geometry import Polyline, straight_line_plan


class DistanceOracle:
    """A force probe whose force is the vector from the optimal path to the current point.

    Motions are planned as straight lines with points ``step`` apart (the paper's
    straight-line planning with step length 0.05). The optimal path is known here and
    only here: the optimiser sees nothing but the returned resistances.
    """

    def __init__(self, optimal_path: np.ndarray, *, step: float = 0.05) -> None:
        optimal = np.asarray(optimal_path, dtype=float)
        if optimal.ndim != 2 or optimal.shape[0] < 2 or not np.all(np.isfinite(optimal)):
            raise ConfigError("optimal_path", "must be a finite (K >= 2, D) array of points")
        real("step", step, 0.0, lo_open=True)
        self._optimal = optimal
        self._polyline = Polyline(optimal)
        self._step = float(step)
        self._position = optimal[0].copy()
        self.planned_points = 0
        """How many planned points were evaluated so far (a cost measure)."""

    @property
    def dim(self) -> int:
        return int(self._optimal.shape[1])

    @property
    def step(self) -> float:
        return self._step

    @property
    def position(self) -> np.ndarray:
        return self._position.copy()

    def move_to(self, point: np.ndarray) -> None:
        self._position = np.asarray(point, dtype=float).copy()

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        goal = np.asarray(goal, dtype=float)
        plan = straight_line_plan(self._position, goal, self._step)
        s, d2 = self._polyline.projection(plan)
        dist2 = d2.min(axis=1)
        over = dist2 > threshold * threshold
        n = int(over.argmax())  # the first resisting point, if any
        if not over[n]:
            self.planned_points += len(plan)
            self._position = goal.copy()
            return None
        self.planned_points += n + 1
        point = plan[n]
        closest = self._polyline.closest_row(s, d2, n)
        self._position = point
        return Resistance(
            point=point,
            force=point - closest,
            magnitude=float(np.sqrt(dist2[n])),
            at_goal=n == len(plan) - 1,
        )
