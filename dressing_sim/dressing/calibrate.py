"""Does the paper's premise hold in the simulation? Peak windowed wrist force against path offset.

For one user and arm, the robot threads the armhole over the hand exactly as in a trial
(:func:`dressing_sim.dressing.trial.approach`, with the jacket squared to W0's upper arm and
the armhole brought to the ground-truth path's start), the scene is saved, and then for each
offset ``d`` the gripper runs once along the ground-truth path (resampled to a few waypoints)
with every waypoint after the first moved by ``d`` along ``direction`` (default: perpendicular to
the upper arm, downwards, i.e. a path that runs below the arm). Nothing is detected or
updated: the run records the peak windowed force |F|, the peak tared force, the peak force on
the person, where |F| first exceeded the threshold, and whether the jacket ended on. The
ground truth is used here on purpose: this is a measurement of the simulator, not a trial.

At the first detection it also records what Algorithm 1 would do with that force (the
paper's second premise: the force *direction* says where the path should be):

* ``corrective``: cos of the angle between the update step ``-(Fx, Fy, Fz)`` and the way
  back to the true path ``-direction``; +1 means the step points straight back, <= 0 means
  it makes the offset no smaller;
* ``along_motion``: cos of the angle between ``(Fx, Fy, Fz)`` and the gripper's motion; near
  +1 means the force is drag against the motion, which says nothing about the offset;
* ``sources``: the normal contact force on the person from the cloth and from the robot.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from dressing_sim.dressing.probe import Snapshot
from dressing_sim.dressing.rig import SafetyAbort
from dressing_sim.dressing.trial import (
    TrialConfig,
    approach,
    below_arm,
    jacket_on,
    start_trial,
)
from dressing_sim.errors import ConfigError, ProbeAborted
from dressing_sim.users import UserProfile
from dressing_sim.users.truth import ArmKinematics, ground_truth_path


def _below_arm(truth: np.ndarray) -> np.ndarray:
    """Unit vector perpendicular to the path's last third (the upper arm), pointing down."""
    return below_arm(truth[(2 * len(truth)) // 3], truth[-1])


def _cos(a: np.ndarray, b: np.ndarray) -> float | None:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na < 1e-12 or nb < 1e-12:
        return None
    return round(float(a @ b) / (na * nb), 3)


def update_alignment(
    force: np.ndarray, offset_direction: np.ndarray, motion: np.ndarray
) -> dict[str, float | None]:
    """How well a detected force (the paper's (Fx, Fy, Fz)) would correct an offset path.

    ``corrective`` is cos(-force, -offset_direction): Algorithm 1 subtracts a multiple of the
    force from the point, so the step reduces the offset when this is positive.
    ``along_motion`` is cos(force, motion). None when a vector is zero.
    """
    f = np.asarray(force, dtype=float)
    return {
        "corrective": _cos(f, np.asarray(offset_direction, dtype=float)),
        "along_motion": _cos(f, np.asarray(motion, dtype=float)),
    }


def calibration_curve(
    profile: UserProfile,
    offsets: Sequence[float],
    config: TrialConfig | None = None,
    *,
    side: str = "right",
    direction: np.ndarray | None = None,
    waypoints: int = 6,
) -> list[dict[str, Any]]:
    """One row per offset (m): peak windowed |F|, peak tared |f|, peak person force (N), first
    detection, safety abort and jacket_on."""
    config = config or TrialConfig(jacket="coarse", perception="truth")
    if side == "left":
        raise ConfigError(
            "side",
            "only the right arm can be calibrated (the left needs the right dressed "
            "first); valid values are: right",
        )
    start = start_trial(profile, config)
    scene, offset, person, rig = start.scene, start.offset, start.person, start.rig
    plan = start.perception.plans[side]
    rig.set_active(side)
    truth = ground_truth_path(
        profile, side, plan.start_pose, grip_offset=offset, kinematics=ArmKinematics(profile)
    )
    idx = np.unique(np.linspace(0, len(truth) - 1, waypoints).round().astype(int))
    base = truth[idx]
    n = _below_arm(truth) if direction is None else np.asarray(direction, float)
    n = n / max(float(np.linalg.norm(n)), 1e-9)
    # The approach reads hand, elbow and shoulder from its W0: square the jacket to W0's
    # upper arm as a trial does, not to two points of the resampled forearm.
    w0 = np.vstack([base[0], plan.initial_path[1:]])
    approach(rig, person, side, plan.start_pose, w0, config)
    snap = Snapshot(rig)
    rows: list[dict[str, Any]] = []
    for d in offsets:
        snap.restore(rig)
        rig.restart_window()
        rig.peaks.reset()
        person.begin(side, plan.start_pose)
        person.progress = snap.progress
        path = base.copy()
        path[1:] += float(d) * n
        first: dict[str, Any] | None = None
        status = "ok"
        try:
            for p in path[1:]:
                seg_start = rig.targets[side].copy()
                sample = rig.move_line(p, watch=True)
                while sample is not None:
                    if first is None:
                        first = {
                            "point": rig.targets[side].round(4).tolist(),
                            "magnitude": round(abs(sample.F), 2),
                            "force": np.round(sample.F_axes, 2).tolist(),
                            **update_alignment(sample.F_axes, n, p - seg_start),
                            "sources": {k: round(v, 2) for k, v in rig.contact_sources().items()},
                        }
                    sample = rig.move_line(p, watch=True, threshold=1e9)
        except SafetyAbort as err:
            status = f"safety_abort: {err}"
        except ProbeAborted as err:
            status = f"{err.reason}: {err}"
        rows.append(
            {
                "offset": float(d),
                "direction": n.round(3).tolist(),
                "peak_windowed": round(rig.peaks.wrist_windowed, 2),
                "peak_combined": round(rig.peaks.wrist_combined, 2),
                "peak_person": round(rig.peaks.person_max(), 2),
                "peak_person_sustained": round(rig.peaks.person_sustained_max(), 2),
                "first_detection": first,
                "status": status,
                "jacket_on": jacket_on(scene, side)["on"],
            }
        )
    return rows


__all__ = ["calibration_curve", "update_alignment"]
