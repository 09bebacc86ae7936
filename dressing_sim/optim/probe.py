"""The seam between the path optimiser and the world it moves in.

Algorithm 1 only ever asks two things of the world: "go to this point" and "move
from where you are towards this goal and tell me where you first felt resistance".
The synthetic distance oracle and the MuJoCo dressing scene both answer them; the
optimiser never knows which one it talks to.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Resistance:
    """The first point of a motion where the force exceeded the threshold."""

    point: np.ndarray
    """Where the probe was when it detected the resistance (path units, probe frame)."""
    force: np.ndarray
    """The detected force vector g, one value per axis. It points from where the path
    should be towards where it is, so subtracting a positive multiple moves the point
    closer (force units)."""
    magnitude: float
    """The scalar tested against the threshold and added to the energy (force units).
    For the distance oracle it equals ``|force|``; in physics it is the windowed
    combined-force difference F, which need not equal ``|(Fx, Fy, Fz)|``."""
    at_goal: bool = False
    """True when the resistance was felt at the goal itself (the motion had arrived)."""


@runtime_checkable
class ForceProbe(Protocol):
    """What the path optimiser needs from the world."""

    @property
    def dim(self) -> int:
        """Number of spatial axes of points and forces (2 synthetic, 3 in physics)."""
        ...

    @property
    def step(self) -> float:
        """Distance between consecutive planned points of a motion (path units).

        The optimiser bounds the resistances it handles in a segment by the segment's
        planned point count, ``ceil(length / step)``.
        """
        ...

    def move_to(self, point: np.ndarray) -> None:
        """Relocate to ``point`` without watching for resistance."""
        ...

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        """Move from the current position towards ``goal`` and stop at the first resistance.

        Returns the first planned point whose force magnitude exceeds ``threshold``
        (the probe then stays there), or None when the goal was reached without any
        (the probe is then at the goal).

        Raises:
            ProbeAborted: the motion cannot go on (safety abort, instability, unreachable).
        """
        ...
