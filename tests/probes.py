"""Small force probes for tests of the optimiser."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dressing_sim.optim.probe import Resistance
from dressing_sim.synthetic.geometry import straight_line_plan

ForceField = Callable[[np.ndarray], np.ndarray]


class FieldProbe:
    """Straight-line planning through an arbitrary force field (force = field(point))."""

    def __init__(self, field: ForceField, *, dim: int = 2, step: float = 0.05) -> None:
        self.field = field
        self._dim = dim
        self._step = step
        self.position = np.zeros(dim)
        self.moves: list[tuple[str, np.ndarray]] = []

    @property
    def dim(self) -> int:
        return self._dim

    @property
    def step(self) -> float:
        return self._step

    def move_to(self, point: np.ndarray) -> None:
        self.position = np.array(point, dtype=float)
        self.moves.append(("to", self.position.copy()))

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        self.moves.append(("towards", np.array(goal, dtype=float)))
        plan = straight_line_plan(self.position, np.asarray(goal, dtype=float), self._step)
        for n, point in enumerate(plan):
            force = self.field(point)
            magnitude = float(np.linalg.norm(force))
            if magnitude > threshold:
                self.position = point.copy()
                return Resistance(point.copy(), force, magnitude, at_goal=n == len(plan) - 1)
        self.position = np.array(goal, dtype=float)
        return None


def no_force(point: np.ndarray) -> np.ndarray:
    return np.zeros_like(point)


def disc_obstacle(centre: tuple[float, float], radius: float, strength: float = 1.0) -> ForceField:
    """Resistance inside a disc, pointing into it (subtracting moves the path out)."""
    c = np.asarray(centre, dtype=float)

    def field(point: np.ndarray) -> np.ndarray:
        d = c - point
        dist = float(np.linalg.norm(d))
        if dist >= radius or dist == 0.0:
            return np.zeros_like(point)
        return strength * d / dist

    return field
