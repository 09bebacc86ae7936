"""An update rule of your own, as an example: Nesterov momentum.

Any frozen, keyword-only dataclass subclass of ``dressing_sim.UpdateRule`` can be compared with
the built-in rules, from a file, without changing the package:

    dressing-sim synthetic --methods adam momentum experiments/rules/nesterov.py:Nesterov
    dressing-sim dress --user user4 --optimiser experiments/rules/nesterov.py:Nesterov
    dressing-sim experiment --compare-optimisers --extra-optimisers \\
        experiments/rules/nesterov.py:Nesterov

A rule maps one detected force ``g`` (per axis) to the displacement Algorithm 1 subtracts from
the resisting point, and returns the state this detection leaves. Algorithm 1 starts every
detection of iteration t from iteration t-1's state and averages the states at the end of the
iteration (see ``dressing_sim/optim/rules.py``); ``state_keys`` names the per-axis arrays it
keeps, which start at zero. Hyperparameters are dataclass fields: ``learning_rate`` comes from
the command line, the others keep their defaults here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dressing_sim import ConfigError, UpdateRule

State = dict[str, np.ndarray]


@dataclass(frozen=True, kw_only=True)
class Nesterov(UpdateRule):
    """Nesterov momentum (Sutskever et al. 2013): ``u = mu u + lr g``, ``delta = mu u + lr g``.

    The step looks ahead along the updated velocity, so it reacts to a new force direction one
    detection sooner than classical momentum.
    """

    name: ClassVar[str] = "nesterov"
    state_keys: ClassVar[tuple[str, ...]] = ("u",)

    momentum: float = 0.9
    """Momentum coefficient mu (dimensionless, in [0, 1))."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (np.isfinite(self.momentum) and 0.0 <= self.momentum < 1.0):
            raise ConfigError("momentum", f"must be in [0, 1), got {self.momentum!r}")

    def step(self, state: State, g: np.ndarray, t: int) -> tuple[np.ndarray, State]:
        u = self.momentum * state["u"] + self.learning_rate * g
        return self.momentum * u + self.learning_rate * g, {"u": u}
