"""The physics force probe: Algorithm 1's view of the MuJoCo dressing scene.

It implements :class:`dressing_sim.optim.probe.ForceProbe`, the same interface the synthetic
distance oracle implements, so ``optimise_path`` runs unchanged on either.

* ``move_towards(goal, threshold)`` moves the active gripper in a straight line at the set
  speed while the force pipeline watches every 100 Hz sample, and stops at the first sample
  whose windowed force |F| exceeds ``threshold``. It returns the commanded gripper point there
  (or, with ``point="gripper"``, where the simulated gripper is: it trails the commanded
  point by about a centimetre), the windowed per-axis force (Fx, Fy, Fz) in the paper's
  gripper-force axes as the update direction, and |F| as the magnitude.
* ``move_to(point)`` relocates the gripper without watching. Relocating to the path's start
  (the hand) begins a new iteration: the scene is restored to the state saved when the
  gripper first arrived at the hand with the armhole around it. On the robot this is taking
  the jacket off and presenting it at the hand again; simulating that would only add time
  and the same start every iteration makes iterations comparable and runs deterministic.
  Any other relocation (to an updated point, or to a segment's start) is a real, unwatched
  motion.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from dressing_sim.dressing.rig import DressingRig
from dressing_sim.errors import InvalidName
from dressing_sim.optim.probe import Resistance

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION

RESISTANCE_POINTS = ("target", "gripper")
"""What a resistance's point is: the gripper's commanded target (the default) or where the
simulated gripper endpoint is."""


class Snapshot:
    """Everything needed to restart an iteration bit for bit."""

    def __init__(self, rig: DressingRig) -> None:
        m, d = rig.scene.model, rig.scene.data
        self.state = np.empty(mujoco.mj_stateSize(m, _STATE))
        mujoco.mj_getState(m, d, self.state, _STATE)
        self.ik_q = rig.ik.configuration.q.copy()
        self.targets = {k: v.copy() for k, v in rig.targets.items()}
        self.progress = rig.person.progress
        self.last_sample = rig.last_sample

    def restore(self, rig: DressingRig) -> None:
        m, d = rig.scene.model, rig.scene.data
        mujoco.mj_setState(m, d, self.state, _STATE)
        mujoco.mj_forward(m, d)
        rig.ik.configuration.update(self.ik_q.copy())
        rig.targets = {k: v.copy() for k, v in self.targets.items()}
        rig.person.progress = self.progress
        rig.last_sample = self.last_sample


class PhysicsProbe:
    """Force probe on the active gripper of a :class:`DressingRig`."""

    def __init__(
        self,
        rig: DressingRig,
        start: np.ndarray,
        *,
        step: float = 0.02,
        point: str = "target",
        on_restart: Callable[[], None] | None = None,
    ) -> None:
        if point not in RESISTANCE_POINTS:
            raise InvalidName("resistance_point", point, RESISTANCE_POINTS)
        self.rig = rig
        self._point = point
        self._start = np.asarray(start, dtype=float).copy()
        self._step = float(step)
        self._snapshot = Snapshot(rig)
        self._on_restart = on_restart
        self.executed: list[np.ndarray] = []
        """Commanded gripper positions of the current iteration, one per control tick."""
        self.sources: list[dict[str, float]] = []
        """Per resistance returned, in order: the normal contact force on the person from
        the cloth and from the robot at that moment (N; see ``DressingRig.contact_sources``)."""
        self.changes: list[float] = []
        """Per resistance returned, in order: the windowed change F it was detected on (N),
        positive for a force that grew, negative for one that fell (which only
        ``detect="both"``, the paper's test, counts)."""
        self.grippers: list[list[float]] = []
        """Per resistance returned, in order: where the simulated gripper endpoint was (m,
        world). The returned point is the endpoint's target, which it trails, unless
        ``point="gripper"``, when it is this."""

    @property
    def dim(self) -> int:
        return 3

    @property
    def step(self) -> float:
        """Spacing used to bound the detections per segment (m); motion itself advances
        ``MotionConfig.step`` per tick."""
        return self._step

    def move_to(self, point: np.ndarray) -> None:
        point = np.asarray(point, dtype=float)
        if np.array_equal(point, self._start):
            self._snapshot.restore(self.rig)
            self.executed = [self.rig.targets[self.rig.active].copy()]
            if self._on_restart is not None:
                self._on_restart()
            return
        self.rig.move_line(point, watch=False)
        self.executed.append(self.rig.targets[self.rig.active].copy())

    def move_towards(self, goal: np.ndarray, threshold: float) -> Resistance | None:
        rig = self.rig
        rig.restart_window()
        sample = rig.move_line(np.asarray(goal, dtype=float), watch=True, threshold=threshold)
        here = rig.targets[rig.active].copy()
        self.executed.append(here)
        if sample is None:
            return None
        gripper = rig.gripper(rig.active)
        self.sources.append({k: round(v, 3) for k, v in rig.contact_sources().items()})
        self.changes.append(float(sample.F))
        self.grippers.append(gripper.tolist())
        return Resistance(
            point=gripper if self._point == "gripper" else here,
            force=rig.force_config.vector(sample.F, sample.F_axes),
            magnitude=abs(sample.F),
            at_goal=bool(np.linalg.norm(here - goal) < 0.5 * rig.motion.step),
        )
