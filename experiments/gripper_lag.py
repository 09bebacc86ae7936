"""How far the simulated gripper trails its target: in motion, at resistances, at aborts.

    .venv/bin/python experiments/gripper_lag.py results/table2 results/compare-low10

The probe returns the gripper's target as the point of a resistance, and Algorithm 1 moves
that point; the simulated gripper is behind it, by IK's lag (its model of the robot held
back by its limits: joint velocities, collision avoidance) and the position servos' (the
simulated arm behind IK's joint angles). For every arm that moved, records with
``tracking`` summarise the distance per motion tick. This prints, per run and over all runs,
for watched motions (Algorithm 1's) and unwatched ones (the approach, the final path's run):
the arms' median and 90th-percentile distances (the median and range of those over the
arms) and the largest, the same for IK's and the servos' parts, and the part along the
motion (positive: behind). Then the distance from the gripper to the point at each
resistance (``resistance_grippers``) and to its target at each safety abort
(``backoff.lag_start``).
docs/physics.md quotes these figures ("How far the gripper trails its target").
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim.dressing.experiment import read_run
from dressing_sim.errors import DressingSimError


def arms(run: Path) -> list[dict[str, Any]]:
    """The arms of ``run`` whose records have the tracking summary."""
    return [arm for record in read_run(run) for arm in record["arms"] if "tracking" in arm]


def resistance_lags(arm: dict[str, Any]) -> list[float]:
    """Distance from the gripper to the returned point at each resistance (m)."""
    return [
        float(np.linalg.norm(np.array(d["point"]) - np.array(g)))
        for d, g in zip(arm["detections"], arm["resistance_grippers"], strict=True)
    ]


def _cm(values: list[float]) -> str:
    cm = [v * 100 for v in values]
    return f"{statistics.median(cm):.2f} cm ({min(cm):.2f}-{max(cm):.2f})"


def _phase_lines(phase: str, moved: list[dict[str, float]]) -> list[str]:
    """The lines of one phase over the arms that moved in it (``moved``: their summaries)."""
    ticks = sum(int(p["ticks"]) for p in moved)

    def over(key: str) -> str:
        return _cm([p[key] for p in moved])

    def largest(key: str) -> str:
        return f"{max(p[key] for p in moved) * 100:.2f}"

    return [
        f"  {phase} motions, {len(moved)} arms, {ticks} ticks: the arms' median distance"
        f" {over('lag_median')}, 90th percentile {over('lag_p90')},"
        f" largest {largest('lag_max')} cm",
        f"    medians of IK's part {over('ik_median')}, of the servos'"
        f" {over('servo_median')}, along the motion (behind) {over('behind_median')}",
        f"    90th percentiles of IK's part {over('ik_p90')}, of the servos'"
        f" {over('servo_p90')}; largest {largest('ik_max')} and {largest('servo_max')} cm",
    ]


def summary(got: list[dict[str, Any]]) -> str:
    """The figures over the arms ``got``, one line each."""
    lines = []
    for phase in ("watched", "unwatched"):
        moved = [a["tracking"][phase] for a in got if a["tracking"][phase]["ticks"] > 0]
        lines += _phase_lines(phase, moved) if moved else [f"  {phase} motions: none"]
    at = [v for a in got for v in resistance_lags(a)]
    lines.append(
        f"  at {len(at)} resistances: the gripper " + _cm(at) + " from the returned point"
        if at
        else "  no resistances"
    )
    aborts = [a["backoff"]["lag_start"] for a in got if a.get("backoff")]
    if aborts:
        lines.append(f"  at {len(aborts)} safety aborts: " + _cm(aborts) + " from its target")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    args = parser.parse_args()
    everything: list[dict[str, Any]] = []
    for run in args.runs:
        try:
            got = arms(run)
        except DressingSimError as err:
            parser.exit(2, f"error: {err}\n")
        everything += got
        print(f"{run}:\n" + (summary(got) if got else "  no arm records with tracking"))
    if len(args.runs) > 1 and everything:
        print("all runs:\n" + summary(everything))


if __name__ == "__main__":
    main()
