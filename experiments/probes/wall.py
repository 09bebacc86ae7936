"""A force probe of your own, as an example: a world whose one obstacle is a wall.

Algorithm 1 talks to the world through ``dressing_sim.ForceProbe`` only, so any world that
answers its two calls can be optimised against, with every built-in rule or your own:

    python experiments/probes/wall.py [--height 0.0] [--dip 0.3] [--learning-rate 0.1]

Here the wall is the half-plane below ``y = height``. A planned point inside it meets a force
as deep as the point is, pointing into the wall: from where the path should be (on the wall's
face) towards where it is, so that subtracting a positive multiple moves the point out. That
is the sign convention of the synthetic distance oracle and of the physics probe
(``dressing_sim/optim/probe.py``). Unlike those two, no optimal path is known here: a path is
as good as any other once it is out of the wall, and the example prints how deep each rule's
final path still goes.
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Sequence

import numpy as np

import dressing_sim as ds


class Wall:
    """A 2D force probe: points below ``y = height`` resist by their depth (path units)."""

    dim = 2

    def __init__(self, *, height: float = 0.0, step: float = 0.05) -> None:
        if not math.isfinite(height):
            raise ds.ConfigError("height", f"must be a finite number; got {height}")
        if not (math.isfinite(step) and step > 0.0):
            raise ds.ConfigError("step", f"must be a finite number > 0; got {step}")
        self.height = float(height)
        self._step = float(step)
        self.position = np.zeros(2)

    @property
    def step(self) -> float:
        return self._step

    def depth(self, point: np.ndarray) -> float:
        """How far ``point`` is inside the wall (0 outside)."""
        return max(self.height - float(point[1]), 0.0)

    def move_to(self, point: np.ndarray) -> None:
        self.position = np.array(point, dtype=float)

    def move_towards(self, goal: np.ndarray, threshold: float) -> ds.Resistance | None:
        start, goal = self.position, np.asarray(goal, dtype=float)
        n = max(1, math.ceil(float(np.linalg.norm(goal - start)) / self._step))
        for k in range(1, n + 1):
            point = start + (goal - start) * (k / n)
            depth = self.depth(point)
            if depth > threshold:
                self.position = point
                force = np.array([0.0, -depth])
                return ds.Resistance(point, force, depth, at_goal=k == n)
        self.position = goal
        return None


def deepest(path: np.ndarray, wall: Wall) -> float:
    """The largest depth along ``path``, sampled every ``wall.step`` along each segment."""
    worst = 0.0
    for a, b in itertools.pairwise(path):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / wall.step))
        worst = max(worst, *(wall.depth(a + (b - a) * (k / n)) for k in range(n + 1)))
    return worst


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--height", type=float, default=0.0, help="the wall's face, y (units)")
    parser.add_argument("--dip", type=float, default=0.3, help="how deep W0's middle goes")
    parser.add_argument("--learning-rate", type=float, default=0.1)
    args = parser.parse_args(argv)
    try:
        wall = Wall(height=args.height)
        w0 = np.array([[0.0, args.height], [0.5, args.height - args.dip], [1.0, args.height]])
        config = ds.OptimiserConfig()  # the synthetic benchmark's tau_g, tau_energy, t_max
        print(f"W0 goes {deepest(w0, wall):.3f} into the wall; tau_g {config.tau_g}")
        for name in ds.RULES:
            rule = ds.make_rule(name, learning_rate=args.learning_rate)
            result = ds.optimise_path(w0, Wall(height=args.height), rule, config)
            final = result.final_path
            print(
                f"{name:8} {result.termination:10} {result.iterations:2} iterations, "
                f"{len(final):3} waypoints, deepest {deepest(final, wall):.3f}"
            )
    except ds.DressingSimError as err:
        parser.exit(2, f"wall.py: error: {err}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
