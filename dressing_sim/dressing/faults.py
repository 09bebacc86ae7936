"""Fault injection: make a trial go wrong on purpose, to test that it fails cleanly.

A :class:`FaultConfig` fires once, at a simulated time, inside the rig's control tick:

* ``nan_ctrl``: a NaN in the right shoulder actuator's control (MuJoCo flags BADCTRL);
* ``force_spike``: an external push of ``magnitude`` N on the active gripper for
  ``duration`` s (a collision the sensor must see; above the abort tier the motion stops);
* ``arm_jerk``: the person's dressed arm jumps to the end of its shoulder-flexion range, with
  the stiffness multiplied by ``magnitude``, pulling hard against the jacket;
* ``cloth_stiffness``: the jacket's fold springs become ``magnitude`` times stiffer, beyond
  what the integrator can keep stable (the simulation diverges).

The trial records what happened (``unstable``, ``safety_abort``...) and the experiment goes on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from dressing_sim._checks import real
from dressing_sim.errors import ConfigError, InvalidName

if TYPE_CHECKING:
    from dressing_sim.dressing.rig import DressingRig

FAULTS = ("none", "nan_ctrl", "force_spike", "arm_jerk", "cloth_stiffness")


@dataclass(frozen=True, kw_only=True)
class FaultConfig:
    """One injected fault (off by default)."""

    kind: str = "none"
    """none, nan_ctrl, force_spike, arm_jerk or cloth_stiffness."""
    at: float = 0.0
    """Simulated time at which it fires, counted from the start of the trial's physics (s)."""
    magnitude: float = 80.0
    """force_spike: push (N); arm_jerk: stiffness factor; cloth_stiffness: stiffness factor."""
    duration: float = 0.05
    """force_spike: how long the push lasts (s)."""

    def __post_init__(self) -> None:
        if self.kind not in FAULTS:
            raise InvalidName("fault.kind", self.kind, FAULTS)
        real("fault.at", self.at, 0.0, 1e4, "s")
        real("fault.magnitude", self.magnitude, 0.0, 1e9)
        real("fault.duration", self.duration, 0.0, 10.0, "s")


class FaultInjector:
    """Fires a :class:`FaultConfig` once when the rig's simulated time reaches ``at``."""

    def __init__(self, fault: FaultConfig) -> None:
        self.fault = fault
        self.fired = False
        self._until: float | None = None
        self._saved: list[tuple[np.ndarray, Any, np.ndarray]] = []

    def _change(self, array: np.ndarray, index: Any, factor: float) -> None:
        self._saved.append((array, index, array[index].copy()))
        array[index] *= factor

    def undo(self) -> None:
        """Put back the model parameters the fault changed (the scene may be used again)."""
        for array, index, values in reversed(self._saved):
            array[index] = values
        self._saved.clear()

    def __call__(self, rig: DressingRig) -> None:
        f = self.fault
        if f.kind == "none":
            return
        t = rig.timing.sim_time
        m, d = rig.scene.model, rig.scene.data
        if self._until is not None and t >= self._until:
            d.xfrc_applied[:] = 0.0
            self._until = None
        if self.fired or t < f.at:
            return
        self.fired = True
        if f.kind == "nan_ctrl":
            d.ctrl[m.actuator("robot/right_s0").id] = np.nan
        elif f.kind == "force_spike":
            body = m.body(rig.scene.handles.gripper_body[rig.active]).id
            d.xfrc_applied[body, :3] = [0.0, 0.0, f.magnitude]
            self._until = t + f.duration
        elif f.kind == "arm_jerk":
            h = rig.scene.handles.human
            side = rig.person.side
            acts = h.actuator_ids(m, side)
            flex = acts[0]  # shoulder_flex comes first in ARM_JOINTS
            self._change(m.actuator_gainprm, (acts, 0), f.magnitude)
            self._change(m.actuator_biasprm, (acts, 1), f.magnitude)
            d.ctrl[flex] = rig.scene.body.shoulder_flex_range[1]
            rig.person.following = False
        elif f.kind == "cloth_stiffness":
            fold = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_FLEX, "jacket/cloth_fold")
            if fold < 0:
                raise ConfigError(
                    "fault.kind", "cloth_stiffness needs the edge cloth's fold springs"
                )
            self._change(m.flex_edgestiffness, fold, f.magnitude)
